#pragma once
// [recording] — the format a recording's frames are written in (RecordingWriter). The
// daemon adds its own keys (enabled, directory, size split, free space) to the same
// section; these are the recording library's. validate() checks them as a whole and names
// the key at fault.

#include <optional>
#include <string>

#include "tvp/recording/frames.hpp"

namespace tvp::recording {

/// Bounds of the keys (units in the names).
inline constexpr int kMinBitrateKbps = 100;           ///< below this a 1080p frame is mush
inline constexpr int kMaxBitrateKbps = 200'000;       ///< beyond any sensible H.264/H.265 stream
inline constexpr double kMinKeyframeIntervalS = 0.1;  ///< a few frames at 30 fps
inline constexpr double kMaxKeyframeIntervalS = 60.0; ///< longer makes a damaged file unreadable for a minute

struct RecordingParams {
  /// region (default): lossless search region of every frame + a full frame every
  /// keyframe_interval_s; replays exactly what the detector saw (src/recording/README.md
  /// has the figures this choice was made from). ffv1: lossless full frames. h264/h265:
  /// lossy full frames. png: lossless image per frame (tests).
  RecordingMode mode = RecordingMode::regions;
  int bitrate_kbps = 8000;           ///< h264/h265 target bitrate, kbit/s
  double keyframe_interval_s = 1.0;  ///< h264/h265 GOP; region mode: full-frame interval, s
  /// auto | software | an FFmpeg encoder name (h264/h265 only): auto takes a hardware
  /// encoder (V4L2 M2M or a vendor one) when it opens, else libx264/libx265.
  std::string encoder = "auto";

  EncoderOptions encoder_options() const;
};

struct ParamError {
  std::string key;      ///< the [recording] key at fault
  std::string message;  ///< what is wrong, e.g. "bitrate_kbps 50: expected 100 … 200000"
};

/// Checks the parameters as a whole (ranges; an encoder name only for the lossy modes, and
/// one that names an encoder of the mode's codec).
std::optional<ParamError> validate(const RecordingParams& p);

}  // namespace tvp::recording
