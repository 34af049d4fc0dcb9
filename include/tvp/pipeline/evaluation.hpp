#pragma once
// Accuracy of a run of fixes against a reference track (RTK or the renderer's truth):
// the statistics tvp-replay reports and the end-to-end tests check. Pure.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "tvp/core/fix.hpp"

namespace tvp::pipeline {

/// Statistics of absolute errors. Percentiles are nearest-rank (deterministic).
struct ErrorStats {
  std::size_t count = 0;
  double rms = 0.0, mean = 0.0, p50 = 0.0, p95 = 0.0, max = 0.0;
};
ErrorStats error_stats(std::vector<double> abs_errors);

struct ReferencePoint {
  std::int64_t t_ns = 0;
  Eigen::Vector3d uav_ned_m = Eigen::Vector3d::Zero();  ///< UAV relative to the target, NED
  std::optional<double> yaw_rad;
};

/// A reference track, linearly interpolated in time (yaw wrap-safe).
class ReferenceTrack {
 public:
  /// Points are sorted by time here. max_gap_ns: no reference between points further apart.
  explicit ReferenceTrack(std::vector<ReferencePoint> points, std::int64_t max_gap_ns = 1'000'000'000);
  std::optional<ReferencePoint> at(std::int64_t t_ns) const;
  bool empty() const noexcept { return pts_.empty(); }

 private:
  std::vector<ReferencePoint> pts_;
  std::int64_t max_gap_ns_;
};

struct ErrorSample {
  std::int64_t t_ns = 0;
  double height_m = 0.0;  ///< reference height above the target
  Eigen::Vector3d fix_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d ref_ned_m = Eigen::Vector3d::Zero();
  double horizontal_m = 0.0;   ///< |Δ north, Δ east|
  double vertical_m = 0.0;     ///< |Δ down|
  std::optional<double> heading_deg;  ///< |wrap(yaw_fix − yaw_ref)|
  double sigma_h_m = 0.0;
  double sigma_v_m = 0.0;
  double sigma_yaw_deg = 0.0;
};

struct HeightBand {
  double lo_m = 0.0, hi_m = 0.0;  ///< [lo, hi) of the reference height
  ErrorStats horizontal_m, vertical_m, heading_deg;
};

struct Evaluation {
  std::size_t fixes = 0;    ///< all frames
  std::size_t valid = 0;    ///< valid fixes
  std::size_t matched = 0;  ///< valid fixes with a reference at their time
  ErrorStats horizontal_m, vertical_m, heading_deg;
  /// Fraction of matched fixes whose horizontal error is within 3 σ_h·√2 (σ_h is per axis).
  double within_3sigma = 0.0;
  /// The same for the vertical error (3 σ_v) and, over fixes with a heading, the heading
  /// error (3 σ_yaw): how honest each σ is.
  double within_3sigma_v = 0.0, within_3sigma_yaw = 0.0;
  std::vector<HeightBand> bands;
  std::vector<ErrorSample> samples;  ///< one per matched fix, in time order
};

/// band_edges_m: ascending heights; bands are [e0, e1), [e1, e2), …, [e_last, ∞).
Evaluation evaluate(const std::vector<Fix>& fixes, const ReferenceTrack& reference,
                    const std::vector<double>& band_edges_m = {0.0, 5.0, 40.0, 150.0});

}  // namespace tvp::pipeline
