#pragma once
// Output-rate limiter: each FC output (NMEA epoch, GPS_INPUT, …) has its own rate, lower than
// or equal to the camera's frame rate. Frames arrive jittery, so the gate keeps a phase: it
// fires on the first frame at or after each 1/rate tick rather than "≥ period since last".

#include <cstdint>
#include <stdexcept>
#include <string>

namespace tvp::link {

class RateGate {
 public:
  /// rate_hz > 0. A rate above the frame rate simply passes every frame.
  explicit RateGate(double rate_hz) {
    if (!(rate_hz > 0.0)) throw std::invalid_argument("rate_hz must be > 0, got " + std::to_string(rate_hz));
    period_ns_ = static_cast<std::int64_t>(1e9 / rate_hz);
  }
  /// True if a message stamped t_ns (monotonic) should be sent now.
  bool due(std::int64_t t_ns) noexcept {
    if (!started_ || t_ns < next_ns_ - period_ns_) {  // first call, or time went backwards
      started_ = true;
      next_ns_ = t_ns + period_ns_;
      return true;
    }
    if (t_ns < next_ns_) return false;
    next_ns_ += period_ns_;
    if (next_ns_ <= t_ns) next_ns_ = t_ns + period_ns_;  // after a gap: do not burst
    return true;
  }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  std::int64_t period_ns_ = 0;
  std::int64_t next_ns_ = 0;
  bool started_ = false;
};

}  // namespace tvp::link
