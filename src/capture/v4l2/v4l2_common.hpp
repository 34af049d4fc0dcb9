#pragma once
// Helpers shared by the V4L2 backend's files (not installed).

#include <cerrno>
#include <cstdint>
#include <string>

#include <linux/videodev2.h>
#include <sys/ioctl.h>

namespace tvp::capture::v4l2::detail {

/// ioctl retried on EINTR; 0 or -errno.
inline int xioctl(int fd, unsigned long request, void* arg) noexcept {
  int r;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r < 0 ? -errno : 0;
}

/// Capabilities of the node itself (device_caps when the driver reports them).
inline std::uint32_t node_caps(const v4l2_capability& cap) noexcept {
  return (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
}

inline std::string cstr(const std::uint8_t* s, std::size_t n) {
  std::size_t len = 0;
  while (len < n && s[len] != 0) ++len;
  return std::string(reinterpret_cast<const char*>(s), len);
}

/// Rate of a frame interval, Hz (0 for a zero interval).
inline double interval_fps(const v4l2_fract& f) noexcept {
  return f.numerator == 0 ? 0.0 : static_cast<double>(f.denominator) / f.numerator;
}

/// "12.5", "30", "29.97".
std::string fps_text(double fps);

/// Opening failed: a reason a field engineer can act on.
std::string open_error_text(const std::string& path, int err);

}  // namespace tvp::capture::v4l2::detail
