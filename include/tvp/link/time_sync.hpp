#pragma once
// Flight-controller clock ↔ our CLOCK_MONOTONIC (docs/conventions.md: one monotonic clock).
//
// The FC stamps its messages with time since its boot (time_boot_ms, time_usec, TIMESYNC
// tc1 in ns). We estimate offset_ns = t_mono − t_fc from two kinds of samples:
//  * TIMESYNC round trips (MAVLink TIMESYNC protocol): we send ts1 = our send time, the FC
//    answers tc1 = its time on reception; with our receive time t_rx the FC's stamp lies
//    half-way: offset = (ts1 + t_rx)/2 − tc1, error ≤ ±RTT/2. The estimate is the sample
//    with the smallest RTT in a sliding window (the least-delayed exchange is the most
//    accurate; averaging would keep the serial queueing delays in).
//  * One-way stamps of ordinary messages: offset ≥ t_rx − t_fc, the latency is ≥ 0, so the
//    minimum over a window approaches the truth from above. Used only while no TIMESYNC
//    reply has been seen (e.g. an FC that does not answer TIMESYNC).
// A reboot of the FC (its clock jumps back) or a consistent jump of the offset beyond
// `reset_threshold_ns` resets the window.
// Not thread-safe; owned by whoever reads the FC's byte stream.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace tvp::link {

struct TimeSyncConfig {
  /// Round trips slower than this are discarded (their ±RTT/2 bound is useless), ns.
  std::int64_t max_rtt_ns = 50'000'000;
  /// A new sample this far from the estimate counts as a jump (FC reboot or clock step), ns.
  std::int64_t reset_threshold_ns = 200'000'000;
  /// Consecutive jumped samples that trigger a reset (one outlier must not reset).
  int reset_after_samples = 3;
  /// One-way samples older than this are forgotten, ns; the minimum is taken over this window.
  std::int64_t one_way_window_ns = 10'000'000'000;
};

class TimeSync {
 public:
  /// TIMESYNC samples kept. Short on purpose: the two crystals drift apart by up to ~50 ppm,
  /// so at 1–2 Hz requests a 16-sample window bounds the drift of the chosen sample to <1 ms.
  static constexpr std::size_t kWindow = 16;

  explicit TimeSync(const TimeSyncConfig& config = {});

  /// TIMESYNC reply: ts1_mono_ns = our stamp echoed back, fc_ns = FC's tc1, rx_mono_ns = now.
  /// Returns false if the sample was rejected (RTT negative or too long).
  bool add_round_trip(std::int64_t ts1_mono_ns, std::int64_t fc_ns, std::int64_t rx_mono_ns);
  /// Any FC-stamped message received at rx_mono_ns.
  void add_one_way(std::int64_t fc_ns, std::int64_t rx_mono_ns);

  [[nodiscard]] bool synced() const noexcept { return offset_ns_.has_value(); }
  /// True once at least one TIMESYNC round trip is in the estimate.
  [[nodiscard]] bool round_trip_synced() const noexcept { return n_rt_ > 0; }
  /// offset such that t_mono = t_fc + offset, ns.
  [[nodiscard]] std::optional<std::int64_t> offset_ns() const noexcept { return offset_ns_; }
  /// Bound on the estimate's error (RTT/2 of the chosen sample), ns; 0 when not round-trip synced.
  [[nodiscard]] std::int64_t uncertainty_ns() const noexcept { return best_rtt_ns_ / 2; }
  [[nodiscard]] std::optional<std::int64_t> to_mono_ns(std::int64_t fc_ns) const noexcept;
  [[nodiscard]] int resets() const noexcept { return resets_; }

 private:
  struct RoundTrip {
    std::int64_t offset_ns;
    std::int64_t rtt_ns;
  };
  void reset();
  void recompute();
  bool is_jump(std::int64_t sample_offset_ns, std::int64_t fc_ns, bool one_way);

  TimeSyncConfig config_;
  std::array<RoundTrip, kWindow> rt_{};
  std::size_t n_rt_ = 0;
  std::size_t next_rt_ = 0;
  std::int64_t best_rtt_ns_ = 0;
  // one-way minimum over the current and previous window halves (cheap sliding minimum)
  std::optional<std::int64_t> ow_min_cur_, ow_min_prev_;
  std::int64_t ow_window_start_ns_ = 0;
  std::optional<std::int64_t> offset_ns_;
  std::optional<std::int64_t> last_fc_ns_;
  int jump_count_ = 0;
  int resets_ = 0;
};

}  // namespace tvp::link
