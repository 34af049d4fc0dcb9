#include "tvp/daemon/latency.hpp"

#include <algorithm>
#include <cmath>

namespace tvp::daemon {

void LatencyHistogram::add(std::int64_t ns) noexcept {
  const std::int64_t v = std::max<std::int64_t>(ns, 0);
  const auto bin = static_cast<std::size_t>(std::min<std::int64_t>(v / kBinNs, static_cast<std::int64_t>(kBins) - 1));
  ++bins_[bin];
  min_ns_ = count_ == 0 ? v : std::min(min_ns_, v);
  max_ns_ = count_ == 0 ? v : std::max(max_ns_, v);
  ++count_;
}

void LatencyHistogram::reset() noexcept {
  std::fill(bins_.begin(), bins_.end(), 0U);
  count_ = 0;
  max_ns_ = min_ns_ = 0;
}

double LatencyHistogram::percentile_ms(double p) const noexcept {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(p, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= std::max<std::uint64_t>(rank, 1))
      return std::min(static_cast<double>((static_cast<std::int64_t>(i) + 1) * kBinNs), static_cast<double>(max_ns_)) * 1e-6;
  }
  return max_ms();
}

}  // namespace tvp::daemon
