#include "tvp/recording/params.hpp"

#include <cmath>

namespace tvp::recording {

EncoderOptions RecordingParams::encoder_options() const {
  EncoderOptions o;
  o.bitrate_kbps = bitrate_kbps;
  o.keyframe_interval_s = keyframe_interval_s;
  o.encoder = encoder;
  return o;
}

void validate(const RecordingParams& p) {
  if (p.bitrate_kbps < kMinBitrateKbps || p.bitrate_kbps > kMaxBitrateKbps)
    throw tvp::ParamError{"bitrate_kbps", "bitrate_kbps " + std::to_string(p.bitrate_kbps) + ": expected " +
                                          std::to_string(kMinBitrateKbps) + " … " + std::to_string(kMaxBitrateKbps)};
  if (!std::isfinite(p.keyframe_interval_s) || p.keyframe_interval_s < kMinKeyframeIntervalS ||
      p.keyframe_interval_s > kMaxKeyframeIntervalS)
    throw tvp::ParamError{"keyframe_interval_s", "keyframe_interval_s " + std::to_string(p.keyframe_interval_s) +
                                                 ": expected 0.1 … 60"};
  if (p.encoder.empty()) throw tvp::ParamError{"encoder", "encoder: expected auto, software or an FFmpeg encoder name"};
  const bool lossy = p.mode == RecordingMode::h264_mkv || p.mode == RecordingMode::h265_mkv;
  if (!lossy && p.encoder != "auto")
    throw tvp::ParamError{"encoder", std::string("encoder \"") + p.encoder + "\": only the h264 and h265 modes choose an "
                                 "encoder; mode " + to_string(p.mode) + " has one (leave encoder = \"auto\")"};
  if (lossy && p.encoder != "auto" && p.encoder != "software") {
    // A name is checked against this FFmpeg when the writer opens (a board's FFmpeg differs
    // from the one that wrote the config); here only that it belongs to the mode's codec.
    const bool h264_name = p.encoder.find("264") != std::string::npos;
    const bool h265_name = p.encoder.find("265") != std::string::npos || p.encoder.find("hevc") != std::string::npos;
    if ((p.mode == RecordingMode::h264_mkv && h265_name) || (p.mode == RecordingMode::h265_mkv && h264_name))
      throw tvp::ParamError{"encoder", "encoder \"" + p.encoder + "\" is not an encoder for mode " + to_string(p.mode)};
  }
}

}  // namespace tvp::recording
