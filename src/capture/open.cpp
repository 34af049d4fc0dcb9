#include "tvp/capture/open.hpp"

#if TVP_CAPTURE_HAVE_V4L2
#include "tvp/capture/v4l2.hpp"
#endif
#if TVP_CAPTURE_HAVE_LIBCAMERA
#include "tvp/capture/libcamera.hpp"
#endif
#if TVP_CAPTURE_HAVE_FILE
#include "tvp/capture/file.hpp"
#endif

#ifndef TVP_CAPTURE_HAVE_V4L2
#define TVP_CAPTURE_HAVE_V4L2 0
#endif
#ifndef TVP_CAPTURE_HAVE_LIBCAMERA
#define TVP_CAPTURE_HAVE_LIBCAMERA 0
#endif
#ifndef TVP_CAPTURE_HAVE_FILE
#define TVP_CAPTURE_HAVE_FILE 0
#endif

namespace tvp::capture {

bool backend_available(SourceKind kind) noexcept {
  switch (kind) {
    case SourceKind::v4l2: return TVP_CAPTURE_HAVE_V4L2 != 0;
    case SourceKind::libcamera: return TVP_CAPTURE_HAVE_LIBCAMERA != 0;
    case SourceKind::file: return TVP_CAPTURE_HAVE_FILE != 0;
  }
  return false;
}

std::unique_ptr<FrameSource> open_source(const CaptureParams& params, const Logger& log) {
  require_valid(params);
  switch (params.source) {
#if TVP_CAPTURE_HAVE_V4L2
    case SourceKind::v4l2: return v4l2::open(params, log);
#endif
#if TVP_CAPTURE_HAVE_LIBCAMERA
    case SourceKind::libcamera: return libcamera::open(params, log);
#endif
#if TVP_CAPTURE_HAVE_FILE
    case SourceKind::file: return file::open(params, log);
#endif
    default: break;
  }
  throw CaptureError("capture: source: \"" + std::string(to_string(params.source)) +
                     "\" is not built into this program (for libcamera: install libcamera-dev and configure with "
                     "-DTVP_LIBCAMERA=ON)");
}

}  // namespace tvp::capture
