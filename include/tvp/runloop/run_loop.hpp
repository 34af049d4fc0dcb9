#pragma once
// The one run loop of tvpd and tvp-replay (src/runloop/README.md): telemetry samples are fed
// to the pipeline as they arrive, a frame waits until the telemetry covers its exposure time
// (bounded by a deadline), then it is processed. The daemon drives it with the real clock and
// blocking waits (src/daemon); tvp-replay with the times a daemon recording carries, or with
// the model of them (playback.hpp). Pure: no clock is read and nothing blocks here; times
// are passed in (CLOCK_MONOTONIC ns).
//
// What makes a daemon's session replayable byte for byte: every sample gets a receive time
// rx_ns no earlier than just after the previous frame's processing time (feed()), and a frame
// is processed at proc_ns after every sample it saw was fed. So "the samples with rx_ns ≤
// proc_ns" are exactly the ones the pipeline had for that frame; the recording stores both
// times (telemetry.csv rx_ns, frames.csv proc_ns) and the replay feeds the same set.
// Samples are fed as telemetry.csv reads them back (recording::as_recorded), so the replay's
// inputs are bit-identical too.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "tvp/config/config.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/pipeline/pipeline.hpp"

namespace tvp::runloop {

struct LoopParams {
  /// [telemetry] latency_ms: the attitude for a frame stamped t is the one at t + latency.
  std::int64_t latency_ns = 0;
  /// [telemetry] max_gap_ms: bracketing samples further apart give no fix.
  std::int64_t max_gap_ns = 100'000'000;
  /// [daemon] telemetry_wait_ms: how long past t + latency a frame waits for the sample after it.
  std::int64_t wait_ns = 30'000'000;
};
LoopParams loop_params(const config::Config& cfg);

/// Why a frame may be processed now.
enum class Release : std::uint8_t {
  wait,      ///< not yet: the sample after its exposure time may still come
  covered,   ///< an attitude sample at or after t + latency has arrived (slerp can bracket)
  deadline,  ///< t + latency + wait has passed without one
  stale,     ///< waiting cannot help: no attitude yet, or the newest is more than max_gap
             ///< before t + latency, so any later sample would leave a gap (no fix either way)
};
const char* to_string(Release r) noexcept;

/// One sample as the loop fed it: its value as recorded and its receive time.
struct FedSample {
  bool attitude = true;  ///< else a height
  AttitudeSample att;
  HeightSample hgt;
  std::int64_t rx_ns = 0;
};

class RunLoop {
 public:
  /// Samples kept to give a replacement pipeline the same telemetry (replace_pipeline()):
  /// 8 s of 50 Hz attitude and 10 Hz heights, more than TelemetryBuffer keeps per stream.
  static constexpr std::size_t kHistorySamples = 512;

  RunLoop(pipeline::Pipeline& pipeline, const LoopParams& params);

  /// A sample arrived at rx_ns. It is fed to the pipeline at once, as telemetry.csv reads it
  /// back, with the receive time max(rx_ns, last processing time + 1). Returns what was fed,
  /// or nullopt when the pipeline rejected it as implausible (not recorded either: a
  /// recording holds only values its reader accepts).
  std::optional<FedSample> feed(const AttitudeSample& sample, std::int64_t rx_ns);
  std::optional<FedSample> feed(const HeightSample& sample, std::int64_t rx_ns);

  /// Whether the frame stamped t_ns may be processed at now_ns.
  [[nodiscard]] Release ready(std::int64_t t_ns, std::int64_t now_ns) const noexcept;
  /// When waiting for frame t_ns ends at the latest.
  [[nodiscard]] std::int64_t deadline_ns(std::int64_t t_ns) const noexcept {
    return t_ns + params_.latency_ns + params_.wait_ns;
  }

  /// Processes a frame (frames in time order). proc_ns: when it entered the pipeline, after
  /// every sample fed so far; made strictly later than the previous frame's if it is not.
  const pipeline::FrameResult& process(const cv::Mat& grey, std::int64_t t_ns, std::int64_t proc_ns);
  [[nodiscard]] std::int64_t last_proc_ns() const noexcept { return last_proc_ns_; }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_; }

  /// Continues with another pipeline (a reloaded configuration): the samples of the last
  /// kHistorySamples are fed to it, so it has the telemetry the old one had; its detector and
  /// smoother start afresh. Returns those samples (a recorder writes them at the start of the
  /// new part, so that the part replays as the daemon ran).
  std::vector<FedSample> replace_pipeline(pipeline::Pipeline& pipeline, const LoopParams& params);

  [[nodiscard]] pipeline::Pipeline& pipeline() noexcept { return *pipeline_; }
  [[nodiscard]] const LoopParams& params() const noexcept { return params_; }

 private:
  std::optional<FedSample> accept(FedSample s);

  pipeline::Pipeline* pipeline_;
  LoopParams params_;
  std::int64_t last_proc_ns_ = 0;
  std::uint64_t frames_ = 0;
  std::optional<std::int64_t> newest_attitude_ns_;
  std::vector<FedSample> history_;  // ring of kHistorySamples
  std::size_t history_next_ = 0;
};

}  // namespace tvp::runloop
