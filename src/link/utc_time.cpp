#include "tvp/link/utc_time.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace tvp::link {

namespace {
constexpr double kPpm = 1e-6;
// Above this the output could advance less than the NMEA resolution (10 ms) between two
// 20 Hz epochs (50 ms): 50 ms × (1 − 0.1) = 45 ms.
constexpr double kMaxSlewPpm = 100'000.0;
}  // namespace

std::string_view to_string(UtcSource source) noexcept {
  switch (source) {
    case UtcSource::fallback: return "fallback";
    case UtcSource::system_clock: return "system_clock";
    case UtcSource::flight_controller: return "flight_controller";
    case UtcSource::recording: return "recording";
  }
  return "?";
}

void validate(const UtcTimelineConfig& c) {
  if (!(c.max_slew_ppm > 0.0 && c.max_slew_ppm <= kMaxSlewPpm))
    throw std::invalid_argument("outputs.utc_slew_ppm: must be in (0, 100000] ppm, got " + std::to_string(c.max_slew_ppm));
  if (c.fallback_unix_ns < 0) throw std::invalid_argument("outputs.utc fallback: must be after 1970");
  if (c.system_clock_max_error_ns <= 0)
    throw std::invalid_argument("outputs.utc_system_clock_max_error_ms: must be > 0");
}

UtcTimeline::UtcTimeline(const UtcTimelineConfig& config)
    : config_((validate(config), config)), target_offset_ns_(config.fallback_unix_ns) {}

bool UtcTimeline::offer(UtcSource source, std::int64_t utc_ns, std::int64_t mono_ns) noexcept {
  if (utc_ns < kFallbackUtcUnixNs) {
    ++counters_.implausible;
    return false;
  }
  if (source < source_) return false;
  source_ = source;
  target_offset_ns_ = utc_ns - mono_ns;
  return true;
}

bool UtcTimeline::offer(const KernelClockReading& r) noexcept {
  if (!r.synchronised || r.max_error_ns > config_.system_clock_max_error_ns) return false;
  return offer(UtcSource::system_clock, r.realtime_ns, r.mono_ns);
}

std::int64_t UtcTimeline::utc_ns(std::int64_t mono_ns) noexcept {
  if (!offset_ns_) {
    offset_ns_ = target_offset_ns_;
    last_mono_ns_ = mono_ns;
    last_utc_ns_ = mono_ns + *offset_ns_;
    return last_utc_ns_;
  }
  if (mono_ns <= last_mono_ns_) return last_utc_ns_;
  const std::int64_t dt_ns = mono_ns - last_mono_ns_;
  std::int64_t off = *offset_ns_;
  if (target_offset_ns_ >= off) {
    if (target_offset_ns_ > off) ++counters_.steps_forward;
    off = target_offset_ns_;
    slewing_ = false;
  } else {
    if (!slewing_) ++counters_.slews;
    const auto max_step_ns = static_cast<std::int64_t>(static_cast<double>(dt_ns) * config_.max_slew_ppm * kPpm);
    off = std::max(target_offset_ns_, off - max_step_ns);
    slewing_ = off != target_offset_ns_;
  }
  // dt − max_step > 0 because the slew is < 100 %; the guard only protects the invariant.
  const std::int64_t utc = std::max(mono_ns + off, last_utc_ns_ + 1);
  offset_ns_ = utc - mono_ns;
  last_mono_ns_ = mono_ns;
  last_utc_ns_ = utc;
  return utc;
}

}  // namespace tvp::link
