#pragma once
// The file backend: frames from a recording directory (conventions.md: video.mkv or
// frames/*.png plus frames.csv), or from a plain video file or image-sequence directory,
// through the same interface as a camera. t_ns is the recording's frames.csv time (a plain
// video or sequence: index / fps). Paced
// realtime, frames come at their recorded intervals from a capture thread and the newest
// wins, as with a camera; paced fast, next() decodes on the consumer's thread and every frame
// is delivered. Decoding uses tvp::recording (OpenCV), which is why this is its own target.

#include <memory>

#include "tvp/capture/device.hpp"

namespace tvp::capture::file {

/// The Device (nothing is read until open()).
std::unique_ptr<Device> make_device(const CaptureParams& params, const Logger& log);

/// realtime: threaded source; fast: direct source. Throws CaptureError naming the file.
std::unique_ptr<FrameSource> open(const CaptureParams& params, const Logger& log);

}  // namespace tvp::capture::file
