#include "tvp/link/time_sync.hpp"

#include <algorithm>
#include <cstdlib>

namespace tvp::link {

namespace {
// The FC's stamps of different messages are not strictly ordered (each message is stamped
// when its data was sampled), but a step back of more than this means its clock restarted.
constexpr std::int64_t kRebootStepBackNs = 1'000'000'000;
}  // namespace

TimeSync::TimeSync(const TimeSyncConfig& config) : config_(config) {}

void TimeSync::reset() {
  n_rt_ = 0;
  next_rt_ = 0;
  best_rtt_ns_ = 0;
  ow_min_cur_.reset();
  ow_min_prev_.reset();
  offset_ns_.reset();
  jump_count_ = 0;
  ++resets_;
}

bool TimeSync::is_jump(std::int64_t sample_offset_ns, std::int64_t fc_ns, bool one_way) {
  if (last_fc_ns_ && fc_ns < *last_fc_ns_ - kRebootStepBackNs) {
    last_fc_ns_ = fc_ns;
    return true;  // immediate: the FC rebooted
  }
  last_fc_ns_ = std::max(fc_ns, last_fc_ns_.value_or(fc_ns));
  // A one-way sample's offset is the true offset plus the message's latency, never less. A
  // sample far LATER than the estimate only says the message was delayed — a reader that
  // was descheduled for a while receives a whole burst of such — so for one-way samples
  // only a deviation towards earlier than the estimate can be a clock jump. Round trips
  // bound the offset from both sides and count either way.
  const std::int64_t deviation = offset_ns_ ? sample_offset_ns - *offset_ns_ : 0;
  const bool consistent = one_way ? deviation >= -config_.reset_threshold_ns
                                  : std::llabs(deviation) <= config_.reset_threshold_ns;
  if (!offset_ns_ || consistent) {
    jump_count_ = 0;
    return false;
  }
  if (++jump_count_ < config_.reset_after_samples) return false;
  return true;
}

void TimeSync::recompute() {
  if (n_rt_ > 0) {
    const auto best = std::min_element(rt_.begin(), rt_.begin() + static_cast<std::ptrdiff_t>(n_rt_),
                                       [](const RoundTrip& a, const RoundTrip& b) { return a.rtt_ns < b.rtt_ns; });
    offset_ns_ = best->offset_ns;
    best_rtt_ns_ = best->rtt_ns;
    return;
  }
  if (ow_min_cur_ || ow_min_prev_) {
    offset_ns_ = std::min(ow_min_cur_.value_or(*ow_min_prev_), ow_min_prev_.value_or(*ow_min_cur_));
  }
}

bool TimeSync::add_round_trip(std::int64_t ts1_mono_ns, std::int64_t fc_ns, std::int64_t rx_mono_ns) {
  const std::int64_t rtt = rx_mono_ns - ts1_mono_ns;
  if (rtt < 0 || rtt > config_.max_rtt_ns || fc_ns <= 0) return false;
  const std::int64_t offset = ts1_mono_ns + rtt / 2 - fc_ns;
  // A jumped sample is held back until the jump is confirmed, then the window restarts.
  if (is_jump(offset, fc_ns, false)) {
    reset();
  } else if (jump_count_ > 0) {
    return false;
  }
  rt_[next_rt_] = RoundTrip{offset, rtt};
  next_rt_ = (next_rt_ + 1) % kWindow;
  n_rt_ = std::min(n_rt_ + 1, kWindow);
  recompute();
  return true;
}

void TimeSync::add_one_way(std::int64_t fc_ns, std::int64_t rx_mono_ns) {
  const std::int64_t offset = rx_mono_ns - fc_ns;
  // Against a round-trip estimate, a one-way sample is only a check for reboots: its
  // latency bias must not count as a jump, so compare against a generous threshold.
  if (is_jump(offset, fc_ns, true)) {
    reset();
  } else if (jump_count_ > 0) {
    return;
  }
  const std::int64_t half = config_.one_way_window_ns / 2;
  if (!ow_min_cur_ && !ow_min_prev_) ow_window_start_ns_ = rx_mono_ns;
  if (rx_mono_ns - ow_window_start_ns_ >= half) {
    ow_min_prev_ = ow_min_cur_;
    ow_min_cur_.reset();
    ow_window_start_ns_ = rx_mono_ns;
  }
  ow_min_cur_ = std::min(offset, ow_min_cur_.value_or(offset));
  recompute();
}

std::optional<std::int64_t> TimeSync::to_mono_ns(std::int64_t fc_ns) const noexcept {
  if (!offset_ns_) return std::nullopt;
  return fc_ns + *offset_ns_;
}

}  // namespace tvp::link
