// libcamera as a Device (libcamera.hpp).
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <vector>

#include <sys/mman.h>
#include <unistd.h>

#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/control_ids.h>
#include <libcamera/formats.h>
#include <libcamera/framebuffer_allocator.h>
#include <libcamera/logging.h>
#include <libcamera/property_ids.h>
#include <libcamera/request.h>
#include <libcamera/stream.h>

#include "tvp/capture/libcamera.hpp"
#include "../text.hpp"

namespace tvp::capture::libcamera {
namespace {

namespace lc = ::libcamera;
constexpr double kUsPerS = 1e6;

// libcamera aborts the process when a second CameraManager is created (camera_manager.cpp:
// "Multiple CameraManager objects are not allowed"); this flag turns that into an error.
// It mirrors libcamera's own process-wide singleton and is the only mutable static here.
std::atomic<bool> g_manager_in_use{false};

/// Forwards libcamera's log lines to our Logger (category capture.libcamera).
class LogBuf final : public std::streambuf {
 public:
  explicit LogBuf(const Logger& log) : log_(log) {}

 protected:
  int overflow(int c) override {
    const std::lock_guard lock(m_);
    if (c == '\n') {
      flush_line();
    } else if (c != traits_type::eof()) {
      line_ += static_cast<char>(c);
    }
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    for (std::streamsize i = 0; i < n; ++i) overflow(static_cast<unsigned char>(s[i]));
    return n;
  }

 private:
  void flush_line() {
    // libcamera writes "[time] [pid] LEVEL Category file:line message".
    // libcamera's INFO lines (its version, pipeline matching) are debug detail for tvp.
    LogLevel level = LogLevel::debug;
    if (line_.find(" ERROR ") != std::string::npos || line_.find(" FATAL ") != std::string::npos) {
      level = LogLevel::error;
    } else if (line_.find(" WARN ") != std::string::npos) {
      level = LogLevel::warning;
    }
    log_.log(level, log_category::libcamera, line_);
    line_.clear();
  }
  Logger log_;
  std::mutex m_;
  std::string line_;
};

/// The process's one camera manager, with libcamera's log routed to our Logger.
class Manager {
 public:
  explicit Manager(const Logger& log) : buf_(log), stream_(&buf_) {
    if (g_manager_in_use.exchange(true))
      throw CaptureError("libcamera: another libcamera camera manager is running in this process (one at a time)");
    lc::logSetStream(&stream_);
    // Only warnings and errors unless the user asked for more (libcamera's own variable).
    if (std::getenv("LIBCAMERA_LOG_LEVELS") == nullptr) lc::logSetLevel("*", "WARN");
    cm_ = std::make_unique<lc::CameraManager>();
    if (const int r = cm_->start(); r != 0) {
      cm_.reset();
      restore();
      throw CaptureError(std::string("libcamera ") + lc::CameraManager::version() +
                         ": the camera manager failed to start (" + std::strerror(-r) + ")");
    }
  }
  ~Manager() {
    cm_->stop();
    cm_.reset();
    restore();
  }
  Manager(const Manager&) = delete;
  Manager& operator=(const Manager&) = delete;
  lc::CameraManager& get() { return *cm_; }

 private:
  void restore() {
    lc::logSetTarget(lc::LoggingTargetNone);
    g_manager_in_use.store(false);
  }
  LogBuf buf_;
  std::ostream stream_;
  std::unique_ptr<lc::CameraManager> cm_;
};

struct FormatName {
  PixelFormat format;
  lc::PixelFormat lc_format;
};
const FormatName kFormats[] = {
    {PixelFormat::grey, lc::formats::R8},     {PixelFormat::nv12, lc::formats::NV12},
    {PixelFormat::nv16, lc::formats::NV16},   {PixelFormat::yuv420, lc::formats::YUV420},
    {PixelFormat::yuyv, lc::formats::YUYV},   {PixelFormat::uyvy, lc::formats::UYVY},
};
std::optional<lc::PixelFormat> to_lc(PixelFormat f) {
  for (const auto& n : kFormats)
    if (n.format == f) return n.lc_format;
  return std::nullopt;
}

std::string camera_list(lc::CameraManager& cm) {
  std::string s;
  int i = 0;
  for (const auto& c : cm.cameras()) detail::append_item(s, ", ", std::to_string(i++) + ": " + c->id());
  return s.empty() ? "none" : s;
}

std::string formats_text(const lc::StreamFormats& f) {
  std::string s;
  for (const auto& pf : f.pixelformats()) {
    const lc::SizeRange r = f.range(pf);
    detail::append_item(s, "; ", pf.toString() + " " + r.min.toString() + "–" + r.max.toString());
  }
  return s.empty() ? "nothing" : s;
}

class CameraDevice final : public Device {
 public:
  CameraDevice(const CaptureParams& params, const Logger& log) : params_(params), log_(log) {
    info_.source = SourceKind::libcamera;
    info_.device = params.device_or_default();
    info_.readout_us = params.readout_us;
  }
  ~CameraDevice() override {
    close();
    manager_.reset();
  }

  int open(std::string& error) override;
  int dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept override;
  void release(std::uint32_t slot) noexcept override;
  void close() noexcept override;
  const StreamInfo& info() const noexcept override { return info_; }
  int max_outstanding() const noexcept override { return std::max(2, static_cast<int>(requests_.size()) - 2); }
  std::uint64_t errored() const noexcept override { return errored_.load(); }

 private:
  int fail(std::string& error, int code, std::string text) {
    error = "libcamera: " + std::move(text);
    close();
    return code;
  }
  void on_complete(lc::Request* request) {
    if (request->status() == lc::Request::RequestCancelled) return;  // stop() in progress
    {
      const std::lock_guard lock(mutex_);
      completed_.push_back(request);  // capacity reserved: one per request
    }
    cv_.notify_one();
  }
  void on_disconnect() {
    {
      const std::lock_guard lock(mutex_);
      disconnected_ = true;
    }
    cv_.notify_one();
  }
  int configure_controls(std::string& error, lc::ControlList& controls);

  CaptureParams params_;
  Logger log_;
  StreamInfo info_;
  std::unique_ptr<Manager> manager_;
  std::shared_ptr<lc::Camera> camera_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  struct Mapping {
    void* base = nullptr;
    std::size_t length = 0;
    const std::uint8_t* luma = nullptr;
  };
  std::vector<Mapping> maps_;
  std::ptrdiff_t stride_ = 0;
  bool started_ = false;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<lc::Request*> completed_;
  bool disconnected_ = false;
  std::atomic<std::uint64_t> errored_{0};
  bool logged_first_ = false;
};

int CameraDevice::open(std::string& error) {
  close();
  try {
    if (!manager_) manager_ = std::make_unique<Manager>(log_);
  } catch (const CaptureError& e) {
    error = e.what();
    return -EBUSY;
  }
  lc::CameraManager& cm = manager_->get();
  const auto cameras = cm.cameras();
  const std::string version = lc::CameraManager::version();
  if (cameras.empty())
    return fail(error, -ENODEV,
                version + " found no camera (a UVC webcam needs the uvcvideo driver, a CSI camera its pipeline "
                          "handler and device-tree overlay; `cam -l` from libcamera-tools lists what libcamera sees)");
  const std::string& want = info_.device;
  const bool by_index = !want.empty() && std::all_of(want.begin(), want.end(), [](char c) { return c >= '0' && c <= '9'; });
  if (by_index) {
    const std::size_t i = std::stoul(want);
    if (i >= cameras.size())
      return fail(error, -ENODEV, "no camera " + want + " (" + std::to_string(cameras.size()) + " found: " +
                                      camera_list(cm) + ")");
    camera_ = cameras[i];
  } else {
    camera_ = cm.get(want);
    if (!camera_) return fail(error, -ENODEV, "no camera \"" + want + "\" (found: " + camera_list(cm) + ")");
  }
  if (camera_->acquire() != 0) {
    const std::string id = camera_->id();
    camera_.reset();
    return fail(error, -EBUSY, "camera " + id + " is in use by another program");
  }
  const auto& props = camera_->properties();
  info_.description = camera_->id();
  if (const auto model = props.get(lc::properties::Model)) info_.description = *model + " (" + camera_->id() + ")";

  config_ = camera_->generateConfiguration({lc::StreamRole::VideoRecording});
  if (!config_ || config_->size() != 1) return fail(error, -EINVAL, camera_->id() + " gives no video stream");
  lc::StreamConfiguration& sc = config_->at(0);
  const lc::StreamFormats formats = sc.formats();
  PixelFormat chosen = params_.pixel_format;
  if (chosen == PixelFormat::auto_select) {
    const auto offered = formats.pixelformats();
    for (PixelFormat f : kPreferredFormats)
      if (std::find(offered.begin(), offered.end(), *to_lc(f)) != offered.end()) {
        chosen = f;
        break;
      }
    if (chosen == PixelFormat::auto_select)
      return fail(error, -EINVAL, camera_->id() + " offers no format tvp reads; it offers " + formats_text(formats));
  }
  const lc::PixelFormat lc_format = *to_lc(chosen);
  const lc::Size want_size = params_.width_px > 0 ? lc::Size(static_cast<unsigned>(params_.width_px),
                                                             static_cast<unsigned>(params_.height_px))
                                                  : sc.size;
  sc.pixelFormat = lc_format;
  sc.size = want_size;
  sc.bufferCount = static_cast<unsigned>(params_.buffers);
  const auto status = config_->validate();
  if (status == lc::CameraConfiguration::Invalid || sc.pixelFormat != lc_format || sc.size != want_size)
    return fail(error, -EINVAL, lc_format.toString() + " " + want_size.toString() + " not offered by camera " +
                                    camera_->id() + "; it offers " + formats_text(formats));
  if (const int r = camera_->configure(config_.get()); r != 0)
    return fail(error, r, "configuring " + camera_->id() + " failed: " + std::strerror(-r));
  stream_ = sc.stream();
  stride_ = sc.stride;
  info_.format = chosen;
  info_.device_format = lc_format.toString();
  info_.colorimetry = sc.colorSpace ? sc.colorSpace->toString() : "not reported";
  info_.width_px = static_cast<int>(sc.size.width);
  info_.height_px = static_cast<int>(sc.size.height);

  allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
  if (allocator_->allocate(stream_) < 0) return fail(error, -ENOMEM, "cannot allocate buffers for " + camera_->id());
  const auto& buffers = allocator_->buffers(stream_);
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    const lc::FrameBuffer::Plane& p0 = buffers[i]->planes()[0];
    // Map the dmabuf from its start (offsets need not be page aligned) to plane 0's end.
    const std::size_t length = static_cast<std::size_t>(p0.offset) + p0.length;
    void* base = ::mmap(nullptr, length, PROT_READ, MAP_SHARED, p0.fd.get(), 0);
    if (base == MAP_FAILED) return fail(error, -errno, "cannot map a buffer of " + camera_->id());
    maps_.push_back(Mapping{base, length, static_cast<const std::uint8_t*>(base) + p0.offset});
    auto request = camera_->createRequest(i);
    if (!request || request->addBuffer(stream_, buffers[i].get()) != 0)
      return fail(error, -ENOMEM, "cannot create a request for " + camera_->id());
    requests_.push_back(std::move(request));
  }
  info_.buffers = static_cast<int>(requests_.size());
  completed_.clear();
  completed_.reserve(requests_.size());
  disconnected_ = false;

  lc::ControlList controls(camera_->controls());
  if (int r = configure_controls(error, controls); r != 0) return r;
  camera_->requestCompleted.connect(this, &CameraDevice::on_complete);
  camera_->disconnected.connect(this, &CameraDevice::on_disconnect);
  if (const int r = camera_->start(&controls); r != 0)
    return fail(error, r, "starting " + camera_->id() + " failed: " + std::strerror(-r));
  started_ = true;
  for (auto& req : requests_)
    if (const int r = camera_->queueRequest(req.get()); r != 0)
      return fail(error, r, "queueing a request on " + camera_->id() + " failed: " + std::strerror(-r));
  logged_first_ = false;
  log_.log(LogLevel::info, log_category::libcamera,
           "opened " + info_.description + " (" + version + "): " + info_.device_format + " " + sc.size.toString() +
               ", stride " + std::to_string(stride_) + ", " + std::to_string(requests_.size()) + " buffers");
  return 0;
}

int CameraDevice::configure_controls(std::string& error, lc::ControlList& controls) {
  const lc::ControlInfoMap& offered = camera_->controls();
  auto names = [&] {
    std::string s;
    for (const auto& [id, ci] : offered) detail::append_item(s, ", ", id->name());
    return s.empty() ? std::string("none") : s;
  };
  auto has = [&](const lc::ControlId& id) { return offered.find(&id) != offered.end(); };
  if (!params_.exposure_auto()) {
    if (!has(lc::controls::ExposureTime))
      return fail(error, -EINVAL, "exposure_us: camera " + camera_->id() + " has no ExposureTime control; its controls: " +
                                      names());
    if (has(lc::controls::AeEnable)) controls.set(lc::controls::AeEnable, false);
    controls.set(lc::controls::ExposureTime, static_cast<std::int32_t>(params_.exposure_us));
  } else {
    if (params_.max_exposure_us > 0)
      return fail(error, -EINVAL, "max_exposure_us: libcamera " + lc::CameraManager::version() +
                                      " has no control to limit automatic exposure; set exposure_us for a fixed "
                                      "exposure, or max_exposure_us = 0");
    if (has(lc::controls::AeEnable)) controls.set(lc::controls::AeEnable, true);
  }
  if (!params_.gain_auto()) {
    if (!has(lc::controls::AnalogueGain))
      return fail(error, -EINVAL, "gain: camera " + camera_->id() + " has no AnalogueGain control; its controls: " + names());
    controls.set(lc::controls::AnalogueGain, static_cast<float>(params_.gain));
  }
  if (params_.fps > 0.0) {
    if (!has(lc::controls::FrameDurationLimits)) {
      log_.log(LogLevel::warning, log_category::libcamera,
               "camera " + camera_->id() + " has no FrameDurationLimits control; fps is not enforced");
    } else {
      const std::int64_t d = std::llround(kUsPerS / params_.fps);
      const std::int64_t limits[2] = {d, d};
      controls.set(lc::controls::FrameDurationLimits, lc::Span<const std::int64_t, 2>(limits));
    }
    info_.fps = params_.fps;
  }
  info_.exposure_auto = params_.exposure_auto();
  info_.exposure_us = params_.exposure_us;
  info_.gain_auto = params_.gain_auto();
  info_.gain = params_.gain;
  return 0;
}

int CameraDevice::dequeue(FrameData& frame, std::chrono::nanoseconds timeout) noexcept {
  lc::Request* request = nullptr;
  {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [this] { return !completed_.empty() || disconnected_; })) return -ETIMEDOUT;
    if (disconnected_) return -ENODEV;
    request = completed_.front();
    completed_.erase(completed_.begin());  // at most buffers() entries: no allocation
  }
  const std::int64_t dequeue_ns = monotonic_now_ns();
  const auto slot = static_cast<std::uint32_t>(request->cookie());
  const lc::FrameBuffer* buffer = request->buffers().begin()->second;
  const lc::FrameMetadata& md = buffer->metadata();
  if (request->status() != lc::Request::RequestComplete || md.status != lc::FrameMetadata::FrameSuccess) {
    errored_.fetch_add(1);
    release(slot);
    return -EAGAIN;
  }
  const lc::ControlList& meta = request->metadata();
  const auto sensor_ts = meta.get(lc::controls::SensorTimestamp);
  const auto exposure = meta.get(lc::controls::ExposureTime);
  const StampEvent event = sensor_ts ? StampEvent::start_of_exposure : StampEvent::end_of_frame;
  // Without SensorTimestamp, the buffer's own timestamp (the V4L2 end-of-frame stamp).
  const std::int64_t stamp = sensor_ts ? *sensor_ts : static_cast<std::int64_t>(md.timestamp);
  const std::int64_t exposure_us = model_exposure_us(exposure ? std::optional<std::int64_t>(*exposure) : std::nullopt,
                                                     params_.exposure_us);
  if (!logged_first_) {
    logged_first_ = true;
    log_.log(sensor_ts && exposure ? LogLevel::info : LogLevel::warning, log_category::libcamera,
             info_.description + ": timestamps from " +
                 (sensor_ts ? std::string("SensorTimestamp (start of exposure)") : "the buffer (end of frame)") +
                 ", exposure " + (exposure ? "from ExposureTime metadata" : "not reported"));
  }
  frame.t_ns = exposure_midpoint_ns(event, stamp, exposure_us * 1000, std::int64_t{params_.readout_us} * 1000);
  frame.exposure_us = exposure_us;
  frame.sequence = md.sequence;
  frame.dequeue_ns = dequeue_ns;
  frame.luma = LumaView{maps_[slot].luma, info_.width_px, info_.height_px, stride_};
  frame.slot = slot;
  return 0;
}

void CameraDevice::release(std::uint32_t slot) noexcept {
  if (!started_ || slot >= requests_.size()) return;
  lc::Request* r = requests_[slot].get();
  r->reuse(lc::Request::ReuseBuffers);
  camera_->queueRequest(r);  // fails only when stopping or disconnected; dequeue() reports that
}

void CameraDevice::close() noexcept {
  if (camera_) {
    if (started_) camera_->stop();
    started_ = false;
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
  }
  requests_.clear();
  for (auto& m : maps_) ::munmap(m.base, m.length);
  maps_.clear();
  if (allocator_ && stream_) allocator_->free(stream_);
  allocator_.reset();
  config_.reset();
  stream_ = nullptr;
  if (camera_) camera_->release();
  camera_.reset();
  const std::lock_guard lock(mutex_);
  completed_.clear();
}

}  // namespace

std::unique_ptr<Device> make_device(const CaptureParams& params, const Logger& log) {
  return std::make_unique<CameraDevice>(params, log);
}

std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log) {
  require_valid(params);
  return make_threaded_source(make_device(params, log), log, source_options(params));
}

std::vector<CameraReport> list_cameras(const Logger& log) {
  Manager manager(log);
  std::vector<CameraReport> out;
  for (const auto& cam : manager.get().cameras()) {
    CameraReport r;
    r.id = cam->id();
    const auto& props = cam->properties();
    if (const auto m = props.get(lc::properties::Model)) r.model = *m;
    if (const auto loc = props.get(lc::properties::Location)) {
      r.location = *loc == lc::properties::CameraLocationFront  ? "front"
                   : *loc == lc::properties::CameraLocationBack ? "back"
                                                                : "external";
    }
    if (auto cfg = cam->generateConfiguration({lc::StreamRole::VideoRecording}); cfg && cfg->size() == 1) {
      const lc::StreamFormats f = cfg->at(0).formats();
      for (const auto& pf : f.pixelformats()) {
        const lc::SizeRange range = f.range(pf);
        r.formats.push_back(pf.toString() + " " + range.min.toString() + "–" + range.max.toString());
      }
    }
    for (const auto& [id, ci] : cam->controls()) r.controls.push_back(id->name() + " " + ci.toString());
    std::sort(r.controls.begin(), r.controls.end());
    out.push_back(std::move(r));
  }
  return out;
}

std::string version() { return lc::CameraManager::version(); }

}  // namespace tvp::capture::libcamera
