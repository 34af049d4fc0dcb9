#pragma once
// Exposure time → bytes handed to the serial port, per fix that sent bytes: p50/p99/max
// without storing the samples (a fixed histogram, no allocation after construction). Pure.

#include <cstdint>
#include <vector>

namespace tvp::daemon {

class LatencyHistogram {
 public:
  /// 50 µs bins up to 500 ms; later samples count in the last bin (max is kept exactly).
  static constexpr std::int64_t kBinNs = 50'000;
  static constexpr std::size_t kBins = 10'000;

  LatencyHistogram() : bins_(kBins, 0) {}
  void add(std::int64_t latency_ns) noexcept;
  void reset() noexcept;
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  /// p in [0, 1]; the upper edge of the bin holding it, ms (0 without samples).
  [[nodiscard]] double percentile_ms(double p) const noexcept;
  [[nodiscard]] double max_ms() const noexcept { return static_cast<double>(max_ns_) * 1e-6; }
  [[nodiscard]] double min_ms() const noexcept { return count_ ? static_cast<double>(min_ns_) * 1e-6 : 0.0; }

 private:
  std::vector<std::uint32_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  std::int64_t min_ns_ = 0;
};

}  // namespace tvp::daemon
