#pragma once
// What tvp-replay reports after a run: the summary (JSON and a readable table), the
// accuracy against a reference, and the PNG plots.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/pipeline/evaluation.hpp"
#include "tvp/pipeline/telemetry_floor.hpp"

namespace tvp::replay {

/// Per-frame facts collected during the run (besides the fix itself).
struct FrameFacts {
  bool detected = false;
  SearchMode mode = SearchMode::full;
  TargetKind detected_target = TargetKind::none;
  /// Time the pipeline waited for its next frame: decoding runs ahead on its own thread, so
  /// this is the hand-off plus whatever decoding could not hide.
  double decode_ms = 0, detect_ms = 0, binarise_ms = 0, segment_ms = 0, match_ms = 0;
  double telemetry_ms = 0, geometry_ms = 0, output_ms = 0, beyond_detector_ms = 0, total_ms = 0;
  /// Processing time − exposure time: how long the run loop held the frame for its
  /// telemetry (recorded by the daemon, or modelled), ms.
  double wait_ms = 0;
};

struct RunInfo {
  std::string recording, video, config, reference;
  std::string decoder;  ///< what decoded the frames (FrameSource::decoder_description)
  int width_px = 0, height_px = 0;
  double wall_s = 0.0;  ///< the whole frame loop, decoding included
  double hold_s = 0.0;  ///< [smoothing] hold_s, for the visibility analysis
  /// How telemetry reached the run loop: "recorded" (a daemon recording's rx_ns/proc_ns) or
  /// "model" (each sample at its time − latency, frames at their exposure time).
  std::string telemetry_feed;
  /// Daemon recordings: frames whose recorded processing time the loop did not accept as
  /// ready with the recorded samples (0 unless the recording is inconsistent).
  std::size_t inconsistent_frames = 0;
  /// Daemon recordings: frames the daemon processed but did not record (unrecorded_before):
  /// after the first, the replay's fixes can differ from the daemon's.
  std::int64_t unrecorded_frames = 0;
};

/// Whether the target was in view at each frame, from a renderer truth file.
struct Visibility {
  std::vector<std::int64_t> t_ns;
  std::vector<bool> visible;        ///< the target's centre is inside the image
  std::vector<bool> fully_visible;  ///< the whole big target is (at any rotation)
};

/// floor: the telemetry-only floor (renderer truth only), reported beside the accuracy.
nlohmann::json make_summary(const RunInfo& info, const std::vector<Fix>& fixes, const std::vector<FrameFacts>& facts,
                            const std::optional<pipeline::Evaluation>& eval, const std::optional<Visibility>& vis,
                            const std::optional<pipeline::TelemetryFloor>& floor = std::nullopt);

/// The readable table printed on stdout.
std::string summary_table(const nlohmann::json& summary);

/// Writes the plots into dir; returns the file names written.
std::vector<std::string> write_plots(const std::string& dir, const std::vector<Fix>& fixes,
                                     const std::optional<pipeline::Evaluation>& eval,
                                     const pipeline::ReferenceTrack* reference);

}  // namespace tvp::replay
