// V4L2 mmap streaming (v4l2.hpp). One object per configured node; open() may be called again
// after close() to reopen it with the same request.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstring>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <sys/mman.h>
#include <unistd.h>

#include "tvp/capture/v4l2.hpp"
#include "../text.hpp"
#include "v4l2_common.hpp"

namespace tvp::capture::v4l2 {
namespace {

using detail::xioctl;

/// V4L2_CID_EXPOSURE_ABSOLUTE counts in units of 100 µs (V4L2 camera control reference).
constexpr std::int64_t kExposureAbsoluteUnitUs = 100;
/// With automatic exposure the exposure time is read back this often (a UVC control read is
/// a USB transfer; exposure changes over many frames).
constexpr std::int64_t kExposureReadbackPeriodNs = 1'000'000'000;
/// A rate the device grants within this fraction of the request is the request (29.97 for 30).
constexpr double kFpsTolerance = 0.01;
/// Fewer driver buffers than this cannot keep one queued while the hand-off and the consumer
/// each hold one.
constexpr std::uint32_t kMinGrantedBuffers = 3;
/// S_PARM interval numerator: 1000/(fps·1000) expresses 12.5 or 29.97 Hz exactly enough.
constexpr std::uint32_t kIntervalScale = 1000;

std::string errno_text(int negative_errno) { return std::strerror(-negative_errno); }

/// A v4l2_buffer of an mmap queue with its plane array (multi-planar API). Not copyable:
/// the buffer points into its own plane array.
struct BufferDesc {
  v4l2_buffer b{};
  v4l2_plane planes[VIDEO_MAX_PLANES]{};
  BufferDesc(std::uint32_t type, bool mplane, std::uint32_t plane_count, std::uint32_t index = 0) noexcept {
    b.index = index;
    b.type = type;
    b.memory = V4L2_MEMORY_MMAP;
    if (mplane) {
      b.m.planes = planes;
      b.length = plane_count;
    }
  }
  BufferDesc(const BufferDesc&) = delete;
  BufferDesc& operator=(const BufferDesc&) = delete;
};

std::string colorimetry_text(std::uint32_t ycbcr_enc, std::uint32_t quantization) {
  std::string enc;
  switch (ycbcr_enc) {
    case V4L2_YCBCR_ENC_601: enc = "ITU-R 601"; break;
    case V4L2_YCBCR_ENC_709: enc = "Rec. 709"; break;
    case V4L2_YCBCR_ENC_BT2020: enc = "BT.2020"; break;
    case V4L2_YCBCR_ENC_DEFAULT: enc = "default encoding"; break;
    default: enc = "encoding " + std::to_string(ycbcr_enc); break;
  }
  switch (quantization) {
    case V4L2_QUANTIZATION_FULL_RANGE: return enc + ", full range 0–255";
    case V4L2_QUANTIZATION_LIM_RANGE: return enc + ", limited range 16–235";
    default: return enc + ", default range";
  }
}

class Device final : public V4l2Device {
 public:
  Device(const CaptureParams& params, const Logger& log)
      : params_(params), log_(log), path_(params.device_or_default()) {
    info_.source = SourceKind::v4l2;
    info_.device = path_;
    info_.readout_us = params.readout_us;
  }
  ~Device() override { close(); }

  int open(std::string& error) override;
  int dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept override;
  void release(std::uint32_t slot) noexcept override;
  void close() noexcept override;
  const StreamInfo& info() const noexcept override { return info_; }
  int max_outstanding() const noexcept override {
    // Planar: the frames outside are driver buffers, and two stay queued so the driver
    // always has one to fill. Packed: the frames outside are our luma buffers; one stays
    // free for the next extraction.
    const int n = layout_.planar ? static_cast<int>(maps_.size()) - 2 : luma_slots_ - 1;
    return std::max(2, n);
  }
  std::uint64_t errored() const noexcept override { return errored_.load(); }
  int restart_stream(std::string& error) override;

 private:
  struct Mapping {
    std::uint8_t* data = nullptr;
    std::size_t length = 0;
  };

  int fail(std::string& error, int code, std::string text) {
    error = std::move(text);
    close();
    return code;
  }
  std::string who() const { return path_ + " (" + card_ + ")"; }
  std::string offers() const {
    try {
      return offer_summary(describe(path_));
    } catch (const std::exception& e) {
      return std::string("unknown (") + e.what() + ")";
    }
  }
  void log(LogLevel level, const std::string& message) const { log_.log(level, log_category::v4l2, message); }

  int configure_format(std::string& error);
  int configure_rate(std::string& error);
  int configure_controls(std::string& error);
  int setup_buffers(std::string& error);
  int queue(std::uint32_t index) noexcept;
  int stream(bool on) noexcept {
    int t = static_cast<int>(type_);
    return xioctl(fd_, on ? VIDIOC_STREAMON : VIDIOC_STREAMOFF, &t);
  }

  std::optional<v4l2_query_ext_ctrl> query_control(std::uint32_t id) const {
    v4l2_query_ext_ctrl q{};
    q.id = id;
    if (xioctl(fd_, VIDIOC_QUERY_EXT_CTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED) != 0) return std::nullopt;
    return q;
  }
  bool menu_has(std::uint32_t id, std::int64_t index) const {
    v4l2_querymenu m{};
    m.id = id;
    m.index = static_cast<std::uint32_t>(index);
    return xioctl(fd_, VIDIOC_QUERYMENU, &m) == 0;
  }
  int set_control(std::uint32_t id, std::int64_t value) const {
    v4l2_control c{};
    c.id = id;
    c.value = static_cast<std::int32_t>(value);
    return xioctl(fd_, VIDIOC_S_CTRL, &c);
  }
  std::optional<std::int64_t> get_control(std::uint32_t id) const noexcept {
    v4l2_control c{};
    c.id = id;
    if (xioctl(fd_, VIDIOC_G_CTRL, &c) != 0) return std::nullopt;
    return c.value;
  }
  std::string control_names() const {
    std::string names;
    try {
      for (const auto& c : describe(path_).controls) capture::detail::append_item(names, ", ", c.name);
    } catch (const std::exception&) {
    }
    return names.empty() ? "none" : names;
  }
  static std::int64_t clamp_to(const v4l2_query_ext_ctrl& q, std::int64_t v) {
    v = std::clamp<std::int64_t>(v, q.minimum, q.maximum);
    if (q.step > 1) v = q.minimum + (v - q.minimum) / static_cast<std::int64_t>(q.step) * static_cast<std::int64_t>(q.step);
    return v;
  }

  CaptureParams params_;
  Logger log_;
  std::string path_;
  std::string card_;
  int fd_ = -1;
  std::uint32_t type_ = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  bool mplane_ = false;
  std::uint32_t num_planes_ = 1;
  std::uint32_t fourcc_ = 0;
  int width_ = 0, height_ = 0;
  std::ptrdiff_t stride_ = 0;
  LumaLayout layout_;
  std::size_t luma_need_ = 0;  // plane-0 bytes holding every luma sample
  std::vector<Mapping> maps_;

  // Packed formats: luma buffers we own, one bit per free buffer.
  std::vector<std::uint8_t> luma_store_;
  int luma_slots_ = 0;
  std::atomic<std::uint64_t> free_luma_{0};

  bool has_exposure_absolute_ = false;
  std::int64_t exposure_us_ = 0;  // E of the timestamp model
  std::int64_t last_readback_ns_ = 0;
  bool logged_first_frame_ = false;
  std::string stamp_text_;  // the timestamp model as last logged
  bool logged_short_buffer_ = false;
  std::atomic<std::uint64_t> errored_{0};
  StreamInfo info_;
};

int Device::open(std::string& error) {
  close();
  fd_ = ::open(path_.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    const int e = errno;
    error = detail::open_error_text(path_, e);
    return -e;
  }
  v4l2_capability cap{};
  if (const int r = xioctl(fd_, VIDIOC_QUERYCAP, &cap); r != 0)
    return fail(error, r, path_ + ": not a V4L2 device (VIDIOC_QUERYCAP: " + errno_text(r) + ")");
  const std::uint32_t caps = detail::node_caps(cap);
  card_ = detail::cstr(cap.driver, sizeof cap.driver) + ", " + detail::cstr(cap.card, sizeof cap.card);
  info_.description = card_ + ", " + detail::cstr(cap.bus_info, sizeof cap.bus_info);
  const bool single = (caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
  const bool multi = (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0;
  if (!single && !multi)
    return fail(error, -ENOTTY,
                who() + " is not a video capture node (a metadata or output node? tvp-capture --list shows them all)");
  if ((caps & V4L2_CAP_STREAMING) == 0)
    return fail(error, -ENOTSUP, who() + " does not support streaming I/O (mmap), which tvp needs");
  mplane_ = !single;
  type_ = mplane_ ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;

  if (int r = configure_format(error); r != 0) return r;
  if (int r = configure_rate(error); r != 0) return r;
  if (int r = configure_controls(error); r != 0) return r;
  if (int r = setup_buffers(error); r != 0) return r;
  if (const int r = stream(true); r != 0) return fail(error, r, who() + ": VIDIOC_STREAMON failed: " + errno_text(r));

  logged_first_frame_ = false;
  last_readback_ns_ = monotonic_now_ns();
  std::string exposure = params_.exposure_auto()
                             ? (has_exposure_absolute_ ? "automatic (" + std::to_string(exposure_us_) + " µs now)"
                                                       : "automatic (not reported by the device)")
                             : std::to_string(exposure_us_) + " µs";
  std::string gain = info_.gain_auto ? (info_.gain > 0 ? std::to_string(static_cast<long>(info_.gain)) + " (automatic)"
                                                       : "automatic")
                                     : std::to_string(static_cast<long>(info_.gain));
  log(LogLevel::info, "opened " + who() + ": " + info_.device_format + " " + std::to_string(width_) + "x" +
                          std::to_string(height_) + " @" + detail::fps_text(info_.fps) + " Hz, stride " +
                          std::to_string(stride_) + ", " + std::to_string(maps_.size()) + " buffers, luma " +
                          (layout_.planar ? "in place" : "extracted in one pass") + " (" + info_.colorimetry +
                          "); exposure " + exposure +
                          "; gain " + gain);
  return 0;
}

int Device::configure_format(std::string& error) {
  std::vector<std::uint32_t> offered;
  v4l2_fmtdesc d{};
  d.type = type_;
  for (d.index = 0; xioctl(fd_, VIDIOC_ENUM_FMT, &d) == 0; ++d.index) offered.push_back(d.pixelformat);
  auto fourcc_for = [&](PixelFormat f) -> std::uint32_t {
    // The contiguous fourcc, or on a multi-planar node its per-plane ("M") variant.
    for (std::uint32_t fc : offered)
      if (from_fourcc(fc) == f) return fc;
    return 0;
  };
  PixelFormat want = params_.pixel_format;
  if (want == PixelFormat::auto_select) {
    for (PixelFormat f : kPreferredFormats)
      if (fourcc_for(f) != 0) {
        want = f;
        break;
      }
    if (want == PixelFormat::auto_select)
      return fail(error, -EINVAL, who() + " offers no format tvp reads; it offers " + offers());
  }
  fourcc_ = fourcc_for(want);
  if (fourcc_ == 0) fourcc_ = to_fourcc(want);  // not listed: S_FMT below reports what it gets

  int w = params_.width_px, h = params_.height_px;
  v4l2_format f{};
  f.type = type_;
  if (w == 0 || h == 0) {  // no size asked: keep the device's
    if (const int r = xioctl(fd_, VIDIOC_G_FMT, &f); r != 0)
      return fail(error, r, who() + ": VIDIOC_G_FMT failed: " + errno_text(r));
    w = static_cast<int>(mplane_ ? f.fmt.pix_mp.width : f.fmt.pix.width);
    h = static_cast<int>(mplane_ ? f.fmt.pix_mp.height : f.fmt.pix.height);
    f = v4l2_format{};
    f.type = type_;
  }
  if (mplane_) {
    f.fmt.pix_mp.width = static_cast<std::uint32_t>(w);
    f.fmt.pix_mp.height = static_cast<std::uint32_t>(h);
    f.fmt.pix_mp.pixelformat = fourcc_;
    f.fmt.pix_mp.field = V4L2_FIELD_NONE;
  } else {
    f.fmt.pix.width = static_cast<std::uint32_t>(w);
    f.fmt.pix.height = static_cast<std::uint32_t>(h);
    f.fmt.pix.pixelformat = fourcc_;
    f.fmt.pix.field = V4L2_FIELD_NONE;
  }
  if (const int r = xioctl(fd_, VIDIOC_S_FMT, &f); r != 0)
    return fail(error, r,
                r == -EBUSY ? who() + " is busy (another program is streaming from it)"
                            : who() + ": VIDIOC_S_FMT " + fourcc_text(fourcc_) + " failed: " + errno_text(r));
  const std::uint32_t got_fc = mplane_ ? f.fmt.pix_mp.pixelformat : f.fmt.pix.pixelformat;
  const int got_w = static_cast<int>(mplane_ ? f.fmt.pix_mp.width : f.fmt.pix.width);
  const int got_h = static_cast<int>(mplane_ ? f.fmt.pix_mp.height : f.fmt.pix.height);
  const std::uint32_t field = mplane_ ? f.fmt.pix_mp.field : f.fmt.pix.field;
  if (got_fc != fourcc_ || got_w != w || got_h != h)
    return fail(error, -EINVAL,
                fourcc_text(fourcc_) + " " + std::to_string(w) + "x" + std::to_string(h) + " not offered by " + who() +
                    "; it offers " + offers());
  if (field != V4L2_FIELD_NONE && field != V4L2_FIELD_ANY)
    return fail(error, -EINVAL, who() + " delivers interlaced frames (field " + std::to_string(field) +
                                    "); tvp needs progressive frames");
  width_ = w;
  height_ = h;
  layout_ = *luma_layout(want);
  stride_ = mplane_ ? f.fmt.pix_mp.plane_fmt[0].bytesperline : f.fmt.pix.bytesperline;
  if (stride_ == 0) stride_ = min_stride_bytes(want, width_);
  if (stride_ < min_stride_bytes(want, width_))
    return fail(error, -EINVAL, who() + ": driver reports a row pitch of " + std::to_string(stride_) +
                                    " bytes, less than " + std::to_string(min_stride_bytes(want, width_)));
  num_planes_ = mplane_ ? std::max<std::uint32_t>(1, f.fmt.pix_mp.num_planes) : 1;
  info_.colorimetry = colorimetry_text(mplane_ ? f.fmt.pix_mp.ycbcr_enc : f.fmt.pix.ycbcr_enc,
                                       mplane_ ? f.fmt.pix_mp.quantization : f.fmt.pix.quantization);
  luma_need_ = luma_bytes(want, width_, height_, stride_);
  info_.format = want;
  info_.device_format = fourcc_text(fourcc_);
  info_.width_px = width_;
  info_.height_px = height_;
  return 0;
}

int Device::configure_rate(std::string& error) {
  v4l2_streamparm sp{};
  sp.type = type_;
  const bool can_get = xioctl(fd_, VIDIOC_G_PARM, &sp) == 0;
  const bool can_set = can_get && (sp.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0;
  if (params_.fps > 0.0) {
    if (!can_set) {
      log(LogLevel::warning, who() + " cannot set its frame rate (no V4L2_CAP_TIMEPERFRAME); fps " +
                                 detail::fps_text(params_.fps) + " is not enforced");
    } else {
      sp = v4l2_streamparm{};
      sp.type = type_;
      sp.parm.capture.timeperframe.numerator = kIntervalScale;
      sp.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(std::lround(params_.fps * kIntervalScale));
      if (const int r = xioctl(fd_, VIDIOC_S_PARM, &sp); r != 0)
        return fail(error, r, who() + ": VIDIOC_S_PARM failed: " + errno_text(r));
      sp = v4l2_streamparm{};
      sp.type = type_;
      xioctl(fd_, VIDIOC_G_PARM, &sp);
      const double got = detail::interval_fps(sp.parm.capture.timeperframe);
      if (std::abs(got - params_.fps) > kFpsTolerance * params_.fps) {
        std::string rates;
        try {
          rates = rates_at(describe(path_), fourcc_, width_, height_);
        } catch (const std::exception&) {
        }
        return fail(error, -EINVAL,
                    fourcc_text(fourcc_) + " " + std::to_string(width_) + "x" + std::to_string(height_) + " @" +
                        detail::fps_text(params_.fps) + " Hz not offered by " + who() + "; at that size it offers " +
                        (rates.empty() ? "@" + detail::fps_text(got) + " (the rate it chose)" : rates));
      }
    }
  }
  info_.fps = detail::interval_fps(sp.parm.capture.timeperframe);
  return 0;
}

int Device::configure_controls(std::string& error) {
  const auto exposure_auto = query_control(V4L2_CID_EXPOSURE_AUTO);
  const auto exposure_abs = query_control(V4L2_CID_EXPOSURE_ABSOLUTE);
  has_exposure_absolute_ = exposure_abs.has_value();
  exposure_us_ = 0;
  if (!params_.exposure_auto()) {
    if (!exposure_abs)
      return fail(error, -EINVAL,
                  "exposure_us: " + who() + " has no exposure-time control (V4L2_CID_EXPOSURE_ABSOLUTE); its controls: " +
                      control_names() + "; set exposure_us = 0 for automatic exposure");
    if (exposure_auto) {
      if (!menu_has(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL))
        return fail(error, -EINVAL, "exposure_us: " + who() + " offers no manual exposure mode");
      if (const int r = set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL); r != 0)
        return fail(error, r, "exposure_us: " + who() + ": cannot select manual exposure: " + errno_text(r));
    }
    const std::int64_t want = clamp_to(*exposure_abs, (params_.exposure_us + kExposureAbsoluteUnitUs / 2) /
                                                          kExposureAbsoluteUnitUs);
    if (const int r = set_control(V4L2_CID_EXPOSURE_ABSOLUTE, want); r != 0)
      return fail(error, r, "exposure_us: " + who() + ": cannot set the exposure time: " + errno_text(r));
    const std::int64_t got_us = get_control(V4L2_CID_EXPOSURE_ABSOLUTE).value_or(want) * kExposureAbsoluteUnitUs;
    if (params_.max_exposure_us > 0 && got_us > params_.max_exposure_us)
      return fail(error, -EINVAL, "exposure_us: " + who() + " set " + std::to_string(got_us) +
                                      " µs, above max_exposure_us " + std::to_string(params_.max_exposure_us));
    if (std::abs(got_us - params_.exposure_us) >= kExposureAbsoluteUnitUs)
      log(LogLevel::warning, "exposure_us " + std::to_string(params_.exposure_us) + " set as " +
                                 std::to_string(got_us) + " µs (the device's range " +
                                 std::to_string(exposure_abs->minimum * kExposureAbsoluteUnitUs) + "–" +
                                 std::to_string(exposure_abs->maximum * kExposureAbsoluteUnitUs) + " µs, step " +
                                 std::to_string(exposure_abs->step * kExposureAbsoluteUnitUs) + ")");
    exposure_us_ = got_us;
  } else {
    if (params_.max_exposure_us > 0)
      return fail(error, -EINVAL,
                  "max_exposure_us: " + who() +
                      "'s automatic exposure cannot be limited through V4L2 (no control for it); set exposure_us "
                      "for a fixed exposure, or max_exposure_us = 0");
    if (exposure_auto) {
      // UVC cameras often offer only aperture priority (automatic time, fixed iris).
      const std::int64_t mode = menu_has(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_AUTO) ? V4L2_EXPOSURE_AUTO
                                                                                     : V4L2_EXPOSURE_APERTURE_PRIORITY;
      if (const int r = set_control(V4L2_CID_EXPOSURE_AUTO, mode); r != 0)
        return fail(error, r, "exposure_us: " + who() + ": cannot select automatic exposure: " + errno_text(r));
    }
    if (exposure_abs) exposure_us_ = get_control(V4L2_CID_EXPOSURE_ABSOLUTE).value_or(0) * kExposureAbsoluteUnitUs;
  }
  info_.exposure_auto = params_.exposure_auto();
  info_.exposure_us = exposure_us_;

  const auto autogain = query_control(V4L2_CID_AUTOGAIN);
  auto gain_ctrl = query_control(V4L2_CID_GAIN);
  std::uint32_t gain_id = V4L2_CID_GAIN;
  if (!gain_ctrl) {
    gain_ctrl = query_control(V4L2_CID_ANALOGUE_GAIN);
    gain_id = V4L2_CID_ANALOGUE_GAIN;
  }
  info_.gain_auto = params_.gain_auto();
  if (!params_.gain_auto()) {
    if (!gain_ctrl)
      return fail(error, -EINVAL, "gain: " + who() + " has no gain control (V4L2_CID_GAIN, V4L2_CID_ANALOGUE_GAIN); its controls: " +
                                      control_names() + "; set gain = 0 for automatic gain");
    if (autogain)
      if (const int r = set_control(V4L2_CID_AUTOGAIN, 0); r != 0)
        return fail(error, r, "gain: " + who() + ": cannot turn automatic gain off: " + errno_text(r));
    const std::int64_t want = clamp_to(*gain_ctrl, std::llround(params_.gain));
    if (const int r = set_control(gain_id, want); r != 0)
      return fail(error, r, "gain: " + who() + ": cannot set the gain: " + errno_text(r));
    const std::int64_t got = get_control(gain_id).value_or(want);
    if (std::llabs(got - std::llround(params_.gain)) > 0)
      log(LogLevel::warning, "gain " + std::to_string(std::llround(params_.gain)) + " set as " + std::to_string(got) +
                                 " (the device's range " + std::to_string(gain_ctrl->minimum) + "–" +
                                 std::to_string(gain_ctrl->maximum) + ")");
    info_.gain = static_cast<double>(got);
  } else {
    if (autogain) {
      if (const int r = set_control(V4L2_CID_AUTOGAIN, 1); r != 0)
        return fail(error, r, "gain: " + who() + ": cannot turn automatic gain on: " + errno_text(r));
    }
    info_.gain = gain_ctrl ? static_cast<double>(get_control(gain_id).value_or(0)) : 0.0;
  }
  return 0;
}

int Device::setup_buffers(std::string& error) {
  v4l2_requestbuffers rb{};
  rb.count = static_cast<std::uint32_t>(params_.buffers);
  rb.type = type_;
  rb.memory = V4L2_MEMORY_MMAP;
  if (const int r = xioctl(fd_, VIDIOC_REQBUFS, &rb); r != 0)
    return fail(error, r,
                r == -EBUSY ? who() + " is busy (another program holds its buffers)"
                            : who() + ": VIDIOC_REQBUFS (mmap) failed: " + errno_text(r));
  if (rb.count < kMinGrantedBuffers)
    return fail(error, -ENOMEM, who() + " granted only " + std::to_string(rb.count) + " buffers; tvp needs at least " +
                                    std::to_string(kMinGrantedBuffers));
  if (rb.count < static_cast<std::uint32_t>(params_.buffers))
    log(LogLevel::warning, who() + " granted " + std::to_string(rb.count) + " of " + std::to_string(params_.buffers) +
                               " buffers");
  maps_.assign(rb.count, Mapping{});
  for (std::uint32_t i = 0; i < rb.count; ++i) {
    BufferDesc d(type_, mplane_, VIDEO_MAX_PLANES, i);
    v4l2_buffer& b = d.b;
    const v4l2_plane* planes = d.planes;
    if (const int r = xioctl(fd_, VIDIOC_QUERYBUF, &b); r != 0)
      return fail(error, r, who() + ": VIDIOC_QUERYBUF failed: " + errno_text(r));
    // Only plane 0 is mapped: luma is all tvp reads.
    const std::size_t length = mplane_ ? planes[0].length : b.length;
    const off_t offset = static_cast<off_t>(mplane_ ? planes[0].m.mem_offset : b.m.offset);
    void* p = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, fd_, offset);
    if (p == MAP_FAILED) return fail(error, -errno, who() + ": mmap of buffer " + std::to_string(i) + " failed: " +
                                                        std::strerror(errno));
    maps_[i] = Mapping{static_cast<std::uint8_t*>(p), length};
    if (length < luma_need_)
      return fail(error, -EINVAL, who() + ": buffer of " + std::to_string(length) + " bytes is smaller than one frame's luma (" +
                                      std::to_string(luma_need_) + ")");
  }
  for (std::uint32_t i = 0; i < rb.count; ++i)
    if (const int r = queue(i); r != 0) return fail(error, r, who() + ": VIDIOC_QBUF failed: " + errno_text(r));
  info_.buffers = static_cast<int>(rb.count);

  if (!layout_.planar) {
    luma_slots_ = static_cast<int>(rb.count);
    const std::size_t need = static_cast<std::size_t>(luma_slots_) * static_cast<std::size_t>(width_) *
                             static_cast<std::size_t>(height_);
    if (luma_store_.size() != need) luma_store_.assign(need, 0);  // once: a reopen asks for the same
    free_luma_.store(luma_slots_ >= 64 ? ~0ULL : (1ULL << luma_slots_) - 1);
  } else {
    luma_slots_ = 0;
  }
  return 0;
}

int Device::queue(std::uint32_t index) noexcept {
  BufferDesc d(type_, mplane_, num_planes_, index);
  return xioctl(fd_, VIDIOC_QBUF, &d.b);
}

int Device::dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept {
  if (fd_ < 0) return -ENODEV;
  const std::int64_t deadline = monotonic_now_ns() + timeout.count();
  for (;;) {
    const std::int64_t left_ns = deadline - monotonic_now_ns();
    if (left_ns <= 0) return -ETIMEDOUT;
    pollfd p{fd_, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>((left_ns + 999'999) / 1'000'000));
    if (n < 0) {
      if (errno == EINTR) continue;
      return -errno;
    }
    if (n == 0) return -ETIMEDOUT;
    BufferDesc d(type_, mplane_, num_planes_);
    v4l2_buffer& b = d.b;
    const v4l2_plane* planes = d.planes;
    if (const int r = xioctl(fd_, VIDIOC_DQBUF, &b); r != 0) {
      if (r == -EAGAIN && (p.revents & (POLLERR | POLLHUP)) == 0) continue;  // spurious wake-up
      // POLLERR with nothing to dequeue: the queue is in error or the node unregistered.
      return r == -EAGAIN ? -EIO : r;
    }
    const std::int64_t dequeue_ns = monotonic_now_ns();
    if (b.index >= maps_.size()) return -EIO;  // not a buffer we asked for: a driver bug
    const std::size_t used = mplane_ ? planes[0].bytesused : b.bytesused;
    const std::size_t data_offset = mplane_ ? planes[0].data_offset : 0;
    if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0 || (used != 0 && used < data_offset + luma_need_)) {
      if ((b.flags & V4L2_BUF_FLAG_ERROR) == 0 && !logged_short_buffer_) {
        log(LogLevel::warning, who() + ": a buffer held " + std::to_string(used) + " bytes, less than one frame's luma (" +
                                   std::to_string(luma_need_) + "); such buffers are dropped");
        logged_short_buffer_ = true;
      }
      errored_.fetch_add(1);
      queue(b.index);
      return -EAGAIN;
    }

    const StampEvent event = stamp_event(b.flags);
    const std::int64_t stamp_ns =
        event == StampEvent::dequeue ? dequeue_ns : timeval_ns(b.timestamp.tv_sec, b.timestamp.tv_usec);
    if (params_.exposure_auto() && has_exposure_absolute_ && dequeue_ns - last_readback_ns_ >= kExposureReadbackPeriodNs) {
      if (const auto v = get_control(V4L2_CID_EXPOSURE_ABSOLUTE)) exposure_us_ = *v * kExposureAbsoluteUnitUs;
      last_readback_ns_ = dequeue_ns;
    }
    const std::int64_t exposure_us = model_exposure_us(exposure_us_, params_.exposure_us);
    if (!logged_first_frame_) {  // once per open, logged when it differs from the last open's
      logged_first_frame_ = true;
      std::string text = who() + ": timestamps " +
                         (event == StampEvent::dequeue ? "are not CLOCK_MONOTONIC; using the dequeue time"
                                                       : std::string("CLOCK_MONOTONIC at ") + to_string(event)) +
                         "; t_ns = " + (event == StampEvent::start_of_exposure ? "stamp + " : "stamp − ") +
                         "(readout " + std::to_string(params_.readout_us) + " µs + exposure " +
                         (exposure_us > 0 ? std::to_string(exposure_us) + " µs" : std::string("unknown → 0")) + ")/2";
      if (text != stamp_text_) {
        log(event == StampEvent::dequeue || exposure_us == 0 ? LogLevel::warning : LogLevel::info, text);
        stamp_text_ = std::move(text);
      }
    }
    frame.t_ns = exposure_midpoint_ns(event, stamp_ns, exposure_us * 1000, std::int64_t{params_.readout_us} * 1000);
    frame.exposure_us = exposure_us;
    frame.sequence = b.sequence;
    frame.dequeue_ns = dequeue_ns;
    const std::uint8_t* plane0 = maps_[b.index].data + data_offset;
    if (layout_.planar) {
      frame.luma = LumaView{plane0, width_, height_, stride_};
      frame.slot = b.index;
      return 0;
    }
    // Packed: take a free luma buffer, extract, and give the driver buffer back at once.
    std::uint64_t mask = free_luma_.load();
    while (mask != 0 && !free_luma_.compare_exchange_weak(mask, mask & (mask - 1))) {
    }
    if (mask == 0) {  // the consumer holds every luma buffer (max_outstanding prevents this)
      queue(b.index);
      return -EAGAIN;
    }
    const int slot = std::countr_zero(mask);
    std::uint8_t* dst = luma_store_.data() + static_cast<std::size_t>(slot) * static_cast<std::size_t>(width_) *
                                                 static_cast<std::size_t>(height_);
    extract_packed_luma(plane0, stride_, width_, height_, layout_.luma_offset, dst, width_);
    queue(b.index);
    frame.luma = LumaView{dst, width_, height_, width_};
    frame.slot = static_cast<std::uint32_t>(slot);
    return 0;
  }
}

void Device::release(std::uint32_t slot) noexcept {
  if (layout_.planar) {
    if (fd_ >= 0) queue(slot);  // a failure means the device is gone; the capture thread sees it
  } else {
    free_luma_.fetch_or(1ULL << slot);
  }
}

void Device::close() noexcept {
  if (fd_ < 0) return;
  stream(false);
  for (auto& m : maps_)
    if (m.data != nullptr) ::munmap(m.data, m.length);
  maps_.clear();
  // Buffers are freed only now that none is mapped (a mapping keeps the file, and with it
  // the device, open: vivid re-registers a disconnected node only after the last close).
  v4l2_requestbuffers rb{};
  rb.count = 0;
  rb.type = type_;
  rb.memory = V4L2_MEMORY_MMAP;
  xioctl(fd_, VIDIOC_REQBUFS, &rb);
  ::close(fd_);
  fd_ = -1;
}

int Device::restart_stream(std::string& error) {
  if (fd_ < 0) {
    error = path_ + ": not open";
    return -ENODEV;
  }
  if (const int r = stream(false); r != 0) {
    error = who() + ": VIDIOC_STREAMOFF failed: " + errno_text(r);
    return r;
  }
  // STREAMOFF returned every buffer to us; queue them all again.
  for (std::uint32_t i = 0; i < maps_.size(); ++i)
    if (const int r = queue(i); r != 0) {
      error = who() + ": VIDIOC_QBUF failed: " + errno_text(r);
      return r;
    }
  if (!layout_.planar) free_luma_.store(luma_slots_ >= 64 ? ~0ULL : (1ULL << luma_slots_) - 1);
  if (const int r = stream(true); r != 0) {
    error = who() + ": VIDIOC_STREAMON failed: " + errno_text(r);
    return r;
  }
  logged_first_frame_ = false;
  return 0;
}

}  // namespace

std::unique_ptr<V4l2Device> make_device(const CaptureParams& params, const Logger& log) {
  return std::make_unique<Device>(params, log);
}

std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log) {
  require_valid(params);
  return make_threaded_source(make_device(params, log), log, source_options(params));
}

}  // namespace tvp::capture::v4l2
