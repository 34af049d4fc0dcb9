#include "tvp/runloop/playback.hpp"

#include <algorithm>

namespace tvp::runloop {

TelemetryPlayback::TelemetryPlayback(const recording::TelemetryLog& log, const LoopParams& params) : log_(log) {
  // Every sample has its receive time (vacuously true without samples: a daemon that had no
  // FC link recorded none).
  recorded_ = log.attitude_rx_ns.size() == log.attitude.size() && log.height_rx_ns.size() == log.height.size();
  items_.reserve(log.attitude.size() + log.height.size());
  for (std::size_t i = 0; i < log.attitude.size(); ++i)
    items_.push_back({recorded_ ? log.attitude_rx_ns[i] : log.attitude[i].t_ns - params.latency_ns, true, i});
  for (std::size_t i = 0; i < log.height.size(); ++i)
    items_.push_back({recorded_ ? log.height_rx_ns[i] : log.height[i].t_ns - params.latency_ns, false, i});
  // Receive order; equal times keep each stream's own order (the daemon fed them so).
  std::stable_sort(items_.begin(), items_.end(), [](const Item& a, const Item& b) { return a.rx_ns < b.rx_ns; });
}

void TelemetryPlayback::feed_until(RunLoop& loop, std::int64_t now_ns) {
  for (; next_ < items_.size() && items_[next_].rx_ns <= now_ns; ++next_) {
    const Item& it = items_[next_];
    const bool ok = it.attitude ? loop.feed(log_.attitude[it.index], it.rx_ns).has_value()
                                : loop.feed(log_.height[it.index], it.rx_ns).has_value();
    rejected_ += ok ? 0 : 1;
  }
}

std::optional<std::int64_t> TelemetryPlayback::next_rx_ns() const noexcept {
  if (next_ >= items_.size()) return std::nullopt;
  return items_[next_].rx_ns;
}

std::int64_t modelled_processing_time(RunLoop& loop, TelemetryPlayback& playback, std::int64_t t_ns,
                                      std::int64_t arrival_ns) {
  // The loop is busy until it finished the previous frame (processing itself takes no time here).
  std::int64_t now = std::max(arrival_ns, loop.last_proc_ns() + 1);
  playback.feed_until(loop, now);
  while (loop.ready(t_ns, now) == Release::wait) {
    const std::int64_t deadline = loop.deadline_ns(t_ns);
    const std::optional<std::int64_t> next = playback.next_rx_ns();
    now = next && *next < deadline ? std::max(*next, now) : deadline;
    playback.feed_until(loop, now);
  }
  return now;
}

}  // namespace tvp::runloop
