#pragma once
// Heading: the flight controller's yaw change blended with the heading measured from the
// target's angle (a complementary filter, written as a one-state Kalman filter).
//
// The FC's yaw is integrated from its gyros: its change between two exposure times is
// precise (a gyro-scale error of ~1 % of the angle turned, plus a slow drift), while its
// absolute value may be degrees off (compass). The target's angle gives the absolute
// heading with white noise (σ ≈ target_angle_deg_px / size_px: 0.6° for a 19-px target).
// So the state is the FC yaw's error, offset = heading − FC yaw: the heading is predicted
// by the FC's yaw change — a 200°/s yaw is followed without lag — and each vision
// heading corrects the offset with the gain their variances give (K = P / (P + R)),
// so the vision noise is averaged over the time the FC error takes to drift (seconds).
//
// The paper's §3.4 limit becomes a limit on the correction: the output may turn away
// from the FC-predicted heading by at most max_correction_rad_s·Δt per update, so one
// false angle cannot throw it; what the limit withholds is reported as lag in σ. A model
// that no longer fits (an FC yaw reset, a miscalibrated gyro) shows as consistently large
// innovations and inflates the variance until it fits (detail::MismatchMonitor); the jump
// that refit made stays in σ until half a second of frames confirmed it (detail::RefitMemory).
// Wrap-safe at ±180° (the offset is small; headings are wrapped once). Pure, no heap.

#include <cstdint>

#include "tvp/pipeline/filter_parts.hpp"

namespace tvp::pipeline {

struct HeadingFilterParams {
  /// σ of the change of the FC yaw's error over one second (a random walk: √t·this over
  /// t seconds), rad.
  double fc_drift_rad = 0.05 * 3.14159265358979323846 / 180.0;
  /// Error of the FC's yaw change per radian turned (gyro scale factor), fraction.
  double fc_scale_error = 0.01;
  /// White noise of the FC's yaw at one instant, rad (not accumulated: the offset
  /// absorbs it).
  double fc_noise_rad = 0.02 * 3.14159265358979323846 / 180.0;
  /// Largest rate at which a correction may turn the output away from the FC-predicted
  /// heading, rad/s.
  double max_correction_rad_s = 10.0 * 3.14159265358979323846 / 180.0;
  /// Throws std::invalid_argument naming the parameter when one is not usable.
  void validate() const;
};

struct HeadingEstimate {
  bool valid = false;
  double yaw_rad = 0.0;    ///< (−π, π]
  double sigma_rad = 0.0;  ///< 1 σ, the lag the correction limit withheld included
  double lag_rad = 0.0;    ///< what the correction limit withheld this update (0 when it did not bind)
};

class HeadingFilter {
 public:
  explicit HeadingFilter(const HeadingFilterParams& params) : p_(params) {}

  /// The heading at t from the FC yaw at t and the offset so far (nothing is changed);
  /// invalid before the first vision heading.
  HeadingEstimate predict(std::int64_t t_ns, double fc_yaw_rad) const noexcept;
  /// One vision heading (and the white σ of its angle) at exposure time t, with the FC's
  /// yaw at the same time. Calls must come in time order.
  HeadingEstimate update(std::int64_t t_ns, double fc_yaw_rad, double vision_yaw_rad, double vision_sigma_rad) noexcept;
  void reset() noexcept;
  bool started() const noexcept { return have_; }

 private:
  double predicted_variance(std::int64_t t_ns, double fc_yaw_rad) const noexcept;

  HeadingFilterParams p_;
  bool have_ = false;
  std::int64_t t_ns_ = 0;     ///< time of the last update
  double fc_yaw_rad_ = 0.0;   ///< FC yaw then
  double offset_rad_ = 0.0;   ///< heading − FC yaw
  double var_rad2_ = 0.0;     ///< of offset_rad_
  detail::MismatchMonitor monitor_;
  detail::BiasMonitor bias_;
  detail::RefitMemory refit_;
};

}  // namespace tvp::pipeline
