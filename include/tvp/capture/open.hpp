#pragma once
// One entry point for programs (tvpd, tvp-capture): the backend CaptureParams::source
// names, or a clear error when this build does not have it.

#include <memory>

#include "tvp/capture/frame_source.hpp"
#include "tvp/capture/log.hpp"

namespace tvp::capture {

/// Validates the parameters and opens the source. Throws CaptureError: "capture: <key>:
/// <problem>" for inconsistent parameters, else the backend's one-line reason.
std::unique_ptr<FrameSource> open_source(const CaptureParams& params, const Logger& log);

/// Whether this build includes a backend (libcamera is optional: CMake TVP_LIBCAMERA).
bool backend_available(SourceKind kind) noexcept;

}  // namespace tvp::capture
