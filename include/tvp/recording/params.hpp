#pragma once
// [recording] — the format a recording's frames are written in (RecordingWriter). The
// daemon adds its own keys (enabled, directory, size split, free space) to the same
// section; these are the recording library's. validate() checks them as a whole and names
// the key at fault.

#include <optional>
#include <string>

#include "tvp/core/params.hpp"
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

inline constexpr Choice<RecordingMode> kRecordingModeChoices[] = {{"region", RecordingMode::regions},
                                                                  {"ffv1", RecordingMode::ffv1_mkv},
                                                                  {"h264", RecordingMode::h264_mkv},
                                                                  {"h265", RecordingMode::h265_mkv},
                                                                  {"png", RecordingMode::png_sequence}};

/// The keys of [recording] with their allowed values (tvp/core/params.hpp); the rules
/// between keys are validate()'s.
template <class V>
void visit_params(V& v, RecordingParams& r) {
  v.choice("mode", r.mode, kRecordingModeChoices);
  v.integer("bitrate_kbps", r.bitrate_kbps, IntRange{kMinBitrateKbps, kMaxBitrateKbps});
  v.number("keyframe_interval_s", r.keyframe_interval_s, between(kMinKeyframeIntervalS, kMaxKeyframeIntervalS));
  v.text("encoder", r.encoder);
}

/// Checks the parameters as a whole (ranges; an encoder name only for the lossy modes, and
/// one that names an encoder of the mode's codec); throws tvp::ParamError naming the
/// [recording] key at fault.
void validate(const RecordingParams& p);

}  // namespace tvp::recording
