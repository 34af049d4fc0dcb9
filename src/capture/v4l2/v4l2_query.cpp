// What a V4L2 node offers: formats, sizes, rates, controls (tvp-capture --list and the
// "it offers …" part of open errors).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <fcntl.h>
#include <unistd.h>

#include "tvp/capture/v4l2.hpp"
#include "../text.hpp"
#include "v4l2_common.hpp"

namespace tvp::capture::v4l2 {

using detail::xioctl;

namespace detail {

std::string fps_text(double fps) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", fps);
  std::string s = buf;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s;
}

std::string open_error_text(const std::string& path, int err) {
  switch (err) {
    case ENOENT: return path + ": no such device node (camera unplugged, or another /dev/video number?)";
    case EACCES: return path + ": permission denied (run as a member of the 'video' group)";
    case EBUSY: return path + ": device busy (another program is streaming from it)";
    case ENODEV:
    case ENXIO: return path + ": device gone (" + std::strerror(err) + ")";
    default: return path + ": cannot open (" + std::strerror(err) + ")";
  }
}

}  // namespace detail

namespace {

struct FourccName {
  std::uint32_t fourcc;
  PixelFormat format;
};
// Single-plane fourccs first: to_fourcc() returns the first match.
constexpr FourccName kFourccs[] = {
    {V4L2_PIX_FMT_GREY, PixelFormat::grey},    {V4L2_PIX_FMT_NV12, PixelFormat::nv12},
    {V4L2_PIX_FMT_NV16, PixelFormat::nv16},    {V4L2_PIX_FMT_YUV420, PixelFormat::yuv420},
    {V4L2_PIX_FMT_YUYV, PixelFormat::yuyv},    {V4L2_PIX_FMT_UYVY, PixelFormat::uyvy},
    {V4L2_PIX_FMT_NV12M, PixelFormat::nv12},   {V4L2_PIX_FMT_NV16M, PixelFormat::nv16},
    {V4L2_PIX_FMT_YUV420M, PixelFormat::yuv420},
};

std::string control_type(std::uint32_t t) {
  switch (t) {
    case V4L2_CTRL_TYPE_INTEGER: return "int";
    case V4L2_CTRL_TYPE_BOOLEAN: return "bool";
    case V4L2_CTRL_TYPE_MENU: return "menu";
    case V4L2_CTRL_TYPE_INTEGER_MENU: return "intmenu";
    case V4L2_CTRL_TYPE_BUTTON: return "button";
    case V4L2_CTRL_TYPE_INTEGER64: return "int64";
    case V4L2_CTRL_TYPE_STRING: return "string";
    case V4L2_CTRL_TYPE_BITMASK: return "bitmask";
    case V4L2_CTRL_TYPE_U8: return "u8";
    case V4L2_CTRL_TYPE_U16: return "u16";
    case V4L2_CTRL_TYPE_U32: return "u32";
    default: return "type " + std::to_string(t);
  }
}

void add_rates(int fd, std::uint32_t fourcc, int w, int h, SizeOffer& s) {
  v4l2_frmivalenum fi{};
  fi.pixel_format = fourcc;
  fi.width = static_cast<std::uint32_t>(w);
  fi.height = static_cast<std::uint32_t>(h);
  for (fi.index = 0; xioctl(fd, VIDIOC_ENUM_FRAMEINTERVALS, &fi) == 0; ++fi.index) {
    if (fi.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      s.fps.push_back(detail::interval_fps(fi.discrete));
    } else {
      // Stepwise/continuous: the shortest interval is the highest rate.
      s.fps.push_back(detail::interval_fps(fi.stepwise.min));
      s.fps.push_back(detail::interval_fps(fi.stepwise.max));
      break;
    }
  }
  std::sort(s.fps.begin(), s.fps.end(), std::greater<>());
}

std::vector<SizeOffer> sizes_of(int fd, std::uint32_t fourcc) {
  std::vector<SizeOffer> out;
  v4l2_frmsizeenum fs{};
  fs.pixel_format = fourcc;
  for (fs.index = 0; xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) == 0; ++fs.index) {
    SizeOffer s;
    if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
      s.min_width_px = s.max_width_px = static_cast<int>(fs.discrete.width);
      s.min_height_px = s.max_height_px = static_cast<int>(fs.discrete.height);
      s.step_width_px = s.step_height_px = 1;
    } else {
      s.min_width_px = static_cast<int>(fs.stepwise.min_width);
      s.max_width_px = static_cast<int>(fs.stepwise.max_width);
      s.step_width_px = static_cast<int>(fs.stepwise.step_width);
      s.min_height_px = static_cast<int>(fs.stepwise.min_height);
      s.max_height_px = static_cast<int>(fs.stepwise.max_height);
      s.step_height_px = static_cast<int>(fs.stepwise.step_height);
    }
    add_rates(fd, fourcc, s.max_width_px, s.max_height_px, s);
    out.push_back(std::move(s));
    if (fs.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;  // one range describes them all
  }
  return out;
}

std::vector<ControlOffer> controls_of(int fd) {
  std::vector<ControlOffer> out;
  v4l2_query_ext_ctrl q{};
  q.id = V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  while (xioctl(fd, VIDIOC_QUERY_EXT_CTRL, &q) == 0) {
    const std::uint32_t id = q.id;
    if (q.type != V4L2_CTRL_TYPE_CTRL_CLASS && (q.flags & V4L2_CTRL_FLAG_DISABLED) == 0) {
      ControlOffer c;
      c.id = id;
      c.name = q.name;
      c.type = control_type(q.type);
      c.minimum = q.minimum;
      c.maximum = q.maximum;
      c.step = static_cast<std::int64_t>(q.step);
      c.default_value = q.default_value;
      c.inactive = (q.flags & V4L2_CTRL_FLAG_INACTIVE) != 0;
      c.read_only = (q.flags & V4L2_CTRL_FLAG_READ_ONLY) != 0;
      const bool scalar = q.type == V4L2_CTRL_TYPE_INTEGER || q.type == V4L2_CTRL_TYPE_BOOLEAN ||
                          q.type == V4L2_CTRL_TYPE_MENU || q.type == V4L2_CTRL_TYPE_INTEGER_MENU ||
                          q.type == V4L2_CTRL_TYPE_INTEGER64 || q.type == V4L2_CTRL_TYPE_BITMASK;
      if (scalar && (q.flags & V4L2_CTRL_FLAG_WRITE_ONLY) == 0 && q.elems == 1) {
        v4l2_ext_control ec{};
        ec.id = id;
        v4l2_ext_controls ecs{};
        ecs.which = V4L2_CTRL_WHICH_CUR_VAL;
        ecs.count = 1;
        ecs.controls = &ec;
        if (xioctl(fd, VIDIOC_G_EXT_CTRLS, &ecs) == 0)
          c.value = q.type == V4L2_CTRL_TYPE_INTEGER64 ? ec.value64 : ec.value;
      }
      if (q.type == V4L2_CTRL_TYPE_MENU || q.type == V4L2_CTRL_TYPE_INTEGER_MENU) {
        for (std::int64_t i = q.minimum; i <= q.maximum; ++i) {
          v4l2_querymenu m{};
          m.id = id;
          m.index = static_cast<std::uint32_t>(i);
          if (xioctl(fd, VIDIOC_QUERYMENU, &m) != 0) continue;
          c.menu.push_back(std::to_string(i) + ": " +
                           (q.type == V4L2_CTRL_TYPE_MENU ? std::string(reinterpret_cast<const char*>(m.name))
                                                          : std::to_string(m.value)));
        }
      }
      out.push_back(std::move(c));
    }
    q = v4l2_query_ext_ctrl{};
    q.id = id | V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND;
  }
  return out;
}

/// "1280x720 @12.5" with the highest rate; stepwise "16x16–1920x1080 step 2x2 @30".
std::string size_text(const SizeOffer& s) {
  std::string t = std::to_string(s.max_width_px) + "x" + std::to_string(s.max_height_px);
  if (!s.discrete())
    t = std::to_string(s.min_width_px) + "x" + std::to_string(s.min_height_px) + "–" + t + " step " +
        std::to_string(s.step_width_px) + "x" + std::to_string(s.step_height_px);
  if (!s.fps.empty()) t += " @" + detail::fps_text(s.fps.front());
  return t;
}

/// Unreadable formats named in full up to this many, else counted.
constexpr std::size_t kOthersNamed = 6;

}  // namespace

std::optional<PixelFormat> from_fourcc(std::uint32_t fourcc) noexcept {
  for (const auto& f : kFourccs)
    if (f.fourcc == fourcc) return f.format;
  return std::nullopt;
}

std::uint32_t to_fourcc(PixelFormat format) noexcept {
  for (const auto& f : kFourccs)
    if (f.format == format) return f.fourcc;
  return 0;
}

std::string fourcc_text(std::uint32_t fourcc) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

StampEvent stamp_event(std::uint32_t flags) noexcept {
  if ((flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) return StampEvent::dequeue;
  return (flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE ? StampEvent::start_of_exposure
                                                                                  : StampEvent::end_of_frame;
}

NodeReport describe(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw CaptureError(detail::open_error_text(path, errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};

  NodeReport r;
  r.path = path;
  v4l2_capability cap{};
  if (const int e = xioctl(fd, VIDIOC_QUERYCAP, &cap); e != 0)
    throw CaptureError(path + ": not a V4L2 device (VIDIOC_QUERYCAP: " + std::strerror(-e) + ")");
  r.driver = detail::cstr(cap.driver, sizeof cap.driver);
  r.card = detail::cstr(cap.card, sizeof cap.card);
  r.bus_info = detail::cstr(cap.bus_info, sizeof cap.bus_info);
  r.device_caps = detail::node_caps(cap);
  const bool single = (r.device_caps & V4L2_CAP_VIDEO_CAPTURE) != 0;
  r.multiplanar = !single && (r.device_caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0;
  r.video_capture = (single || r.multiplanar) && (r.device_caps & V4L2_CAP_STREAMING) != 0;
  if (!r.video_capture) return r;

  v4l2_input in{};
  for (in.index = 0; xioctl(fd, VIDIOC_ENUMINPUT, &in) == 0; ++in.index)
    r.inputs.push_back(std::to_string(in.index) + ": " + reinterpret_cast<const char*>(in.name));

  const std::uint32_t type = r.multiplanar ? V4L2_BUF_TYPE_VIDEO_CAPTURE_MPLANE : V4L2_BUF_TYPE_VIDEO_CAPTURE;
  v4l2_fmtdesc d{};
  d.type = type;
  for (d.index = 0; xioctl(fd, VIDIOC_ENUM_FMT, &d) == 0; ++d.index) {
    FormatOffer f;
    f.fourcc = d.pixelformat;
    f.description = reinterpret_cast<const char*>(d.description);
    f.format = from_fourcc(d.pixelformat);
    f.sizes = sizes_of(fd, d.pixelformat);
    r.formats.push_back(std::move(f));
  }
  r.controls = controls_of(fd);

  v4l2_format fmt{};
  fmt.type = type;
  if (xioctl(fd, VIDIOC_G_FMT, &fmt) == 0) {
    const std::uint32_t fc = r.multiplanar ? fmt.fmt.pix_mp.pixelformat : fmt.fmt.pix.pixelformat;
    const std::uint32_t w = r.multiplanar ? fmt.fmt.pix_mp.width : fmt.fmt.pix.width;
    const std::uint32_t h = r.multiplanar ? fmt.fmt.pix_mp.height : fmt.fmt.pix.height;
    r.current = fourcc_text(fc) + " " + std::to_string(w) + "x" + std::to_string(h);
    v4l2_streamparm sp{};
    sp.type = type;
    if (xioctl(fd, VIDIOC_G_PARM, &sp) == 0 && sp.parm.capture.timeperframe.numerator != 0)
      r.current += " @" + detail::fps_text(detail::interval_fps(sp.parm.capture.timeperframe));
  }
  return r;
}

std::vector<std::string> list_nodes() {
  std::vector<std::pair<int, std::string>> nodes;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string name = e.path().filename().string();
    const std::string digits = name.size() > 5 && name.compare(0, 5, "video") == 0 ? name.substr(5) : "";
    if (!digits.empty() && digits.size() < 6 && std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      nodes.emplace_back(std::stoi(digits), e.path().string());
  }
  std::sort(nodes.begin(), nodes.end());
  std::vector<std::string> out;
  for (auto& n : nodes) out.push_back(std::move(n.second));
  return out;
}

std::vector<std::string> stable_links(const std::string& node) {
  std::vector<std::string> out;
  std::error_code ec;
  const auto target = std::filesystem::canonical(node, ec);
  if (ec) return out;
  for (const char* dir : {"/dev/v4l/by-id", "/dev/v4l/by-path"}) {
    std::error_code ec2;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec2)) {
      std::error_code ec3;
      if (std::filesystem::canonical(e.path(), ec3) == target && !ec3) out.push_back(e.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string offer_summary(const NodeReport& r) {
  // Formats with the same sizes and rates are listed together (drivers often offer every
  // format at every size): "GREY, NV12: 640x480 @30, 1280x720 @12.5; YUYV: …".
  std::vector<std::pair<std::string, std::string>> groups;  // sizes → fourccs
  std::vector<std::string> others;
  for (const auto& f : r.formats) {
    const std::string name = fourcc_text(f.fourcc);
    if (!f.format) {
      if (std::find(others.begin(), others.end(), name) == others.end()) others.push_back(name);
      continue;
    }
    std::string sizes;
    for (const auto& sz : f.sizes) capture::detail::append_item(sizes, ", ", size_text(sz));
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& x) { return x.first == sizes; });
    if (g == groups.end()) {
      groups.emplace_back(sizes, name);
    } else {
      capture::detail::append_item(g->second, ", ", name);
    }
  }
  std::string text;
  for (const auto& [sizes, names] : groups) capture::detail::append_item(text, "; ", names + " " + sizes);
  if (text.empty()) text = "no format tvp reads (GREY, NV12, NV16, YU12, YUYV, UYVY)";
  if (!others.empty()) {
    std::string list;
    for (std::size_t i = 0; i < others.size() && i < kOthersNamed; ++i) capture::detail::append_item(list, ", ", others[i]);
    if (others.size() > kOthersNamed) list += ", …";
    text += "; and " + std::to_string(others.size()) + " format(s) tvp does not read (" + list + ")";
  }
  return text;
}

std::string rates_at(const NodeReport& r, std::uint32_t fourcc, int width_px, int height_px) {
  for (const auto& f : r.formats) {
    if (f.fourcc != fourcc) continue;
    for (const auto& s : f.sizes) {
      const bool fits = width_px >= s.min_width_px && width_px <= s.max_width_px && height_px >= s.min_height_px &&
                        height_px <= s.max_height_px;
      if (!fits || s.fps.empty()) continue;
      // For a stepwise size these are the rates at its largest size (sizes_of()).
      std::string t;
      for (double fps : s.fps) capture::detail::append_item(t, ", ", detail::fps_text(fps));
      t = "@" + t;
      return t;
    }
  }
  return {};
}

}  // namespace tvp::capture::v4l2
