#pragma once
// tvp-replay's side of the run loop: a recording's telemetry reaches the loop as the daemon
// received it. A daemon recording carries the receive times (telemetry.csv rx_ns) and each
// frame's processing time (frames.csv proc_ns): the playback feeds exactly the samples
// received before each frame was processed, so the replay computes the daemon's fixes.
// Other recordings (tvp-sim, other equipment) have neither; the model (README, "The model"):
// a sample stamped s arrives at s − latency (the instant it describes, on the frame clock:
// the FC sends at once, the line takes no time); a frame is available at its own exposure
// time and is processed when RunLoop::ready() says so — covered, stale, or at its deadline.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "tvp/recording/files.hpp"
#include "tvp/runloop/run_loop.hpp"

namespace tvp::runloop {

class TelemetryPlayback {
 public:
  /// log: a recording's telemetry (with rx_ns when it has the column).
  TelemetryPlayback(const recording::TelemetryLog& log, const LoopParams& params);

  /// Whether every sample has its recorded receive time (else they are modelled); true for a
  /// log without samples.
  [[nodiscard]] bool recorded() const noexcept { return recorded_; }
  /// Feeds every sample received at or before now_ns, in receive order.
  void feed_until(RunLoop& loop, std::int64_t now_ns);
  /// Receive time of the next sample not yet fed.
  [[nodiscard]] std::optional<std::int64_t> next_rx_ns() const noexcept;
  [[nodiscard]] std::size_t fed() const noexcept { return next_; }
  [[nodiscard]] std::size_t rejected() const noexcept { return rejected_; }

 private:
  struct Item {
    std::int64_t rx_ns;
    bool attitude;
    std::size_t index;
  };
  const recording::TelemetryLog& log_;
  std::vector<Item> items_;  // in receive order
  std::size_t next_ = 0;
  std::size_t rejected_ = 0;
  bool recorded_ = false;
};

/// When the daemon would process the frame stamped t_ns that became available at
/// arrival_ns: the playback feeds the loop while the loop waits, until RunLoop::ready().
std::int64_t modelled_processing_time(RunLoop& loop, TelemetryPlayback& playback, std::int64_t t_ns,
                                      std::int64_t arrival_ns);

}  // namespace tvp::runloop
