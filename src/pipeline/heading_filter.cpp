#include "tvp/pipeline/heading_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {

void HeadingFilterParams::validate() const {
  if (!(fc_drift_rad > 0.0) || !std::isfinite(fc_drift_rad))
    throw std::invalid_argument("heading filter: fc_yaw_drift must be > 0");
  if (!(fc_scale_error >= 0.0 && fc_scale_error <= 1.0))
    throw std::invalid_argument("heading filter: fc_yaw_scale_error must be in [0, 1]");
  if (!(fc_noise_rad >= 0.0) || !std::isfinite(fc_noise_rad))
    throw std::invalid_argument("heading filter: fc_yaw_noise must be >= 0");
  if (!(max_correction_rad_s > 0.0) || !std::isfinite(max_correction_rad_s))
    throw std::invalid_argument("heading filter: max_yaw_correction must be > 0");
}

double HeadingFilter::predicted_variance(std::int64_t t_ns, double fc_yaw_rad) const noexcept {
  const double dt_s = detail::seconds_between(t_ns_, t_ns);
  // The FC's error drifts as a random walk, and its yaw change carries a gyro-scale error
  // proportional to the angle turned since the last update (systematic within a sweep,
  // but corrected every frame, so per-step variance is what the gain needs).
  const double turned_rad = geometry::wrap_pi(fc_yaw_rad - fc_yaw_rad_);
  const double scale_rad = p_.fc_scale_error * turned_rad;
  return var_rad2_ + p_.fc_drift_rad * p_.fc_drift_rad * dt_s + scale_rad * scale_rad;
}

HeadingEstimate HeadingFilter::predict(std::int64_t t_ns, double fc_yaw_rad) const noexcept {
  HeadingEstimate e;
  if (!have_) return e;
  e.valid = true;
  e.yaw_rad = geometry::wrap_pi(fc_yaw_rad + offset_rad_);
  const double unconfirmed = refit_.unconfirmed(t_ns);
  e.sigma_rad = std::sqrt(predicted_variance(t_ns, fc_yaw_rad) + p_.fc_noise_rad * p_.fc_noise_rad +
                          unconfirmed * unconfirmed);
  return e;
}

HeadingEstimate HeadingFilter::update(std::int64_t t_ns, double fc_yaw_rad, double vision_yaw_rad,
                                      double vision_sigma_rad) noexcept {
  // The measurement of the offset is vision − FC: the vision angle's noise and the FC's
  // white noise at this instant.
  const double fc_var = p_.fc_noise_rad * p_.fc_noise_rad;
  const double r = vision_sigma_rad * vision_sigma_rad + fc_var;
  const double z = geometry::wrap_pi(vision_yaw_rad - fc_yaw_rad);
  HeadingEstimate e;
  e.valid = true;
  double resid = 0.0;
  if (!have_) {
    have_ = true;
    offset_rad_ = z;
    var_rad2_ = r;
    monitor_.reset();
    bias_.reset();
    refit_.reset();
  } else {
    const double dt_s = detail::seconds_between(t_ns_, t_ns);
    double var = predicted_variance(t_ns, fc_yaw_rad);
    const double nu = geometry::wrap_pi(z - offset_rad_);
    const double nis = nu * nu / (var + r);
    const bool mismatch = monitor_.observe(nis);
    if (mismatch) var *= detail::inflation_for(nu, var, r);
    // A steady lag (the FC's yaw error drifting faster than fc_drift_rad expects): the
    // mean innovation is the offset's error; the gain rises to it, σ keeps it below.
    // Innovations beyond 3 σ are outliers or jumps (MismatchMonitor's): not in the mean,
    // and a refit starts it again.
    detail::BiasMonitor::Result bias;
    if (mismatch) {
      bias_.reset();
    } else if (nis <= detail::MismatchMonitor::kLargeNis) {
      bias = bias_.observe(nu, var + r, dt_s);
      var = std::max(var, bias.mean * bias.mean);
    }
    const double k = var / (var + r);
    const double correction = k * nu;
    const double limit = detail::correction_limit(p_.max_correction_rad_s, dt_s, var);
    double scale = 1.0;
    if (!mismatch && std::abs(correction) > limit) {
      scale = limit / std::abs(correction);
      e.lag_rad = std::abs(correction) - limit;
    }
    // Joseph form for the (limited) gain: a withheld correction stays uncertain.
    const double k_used = scale * k;
    offset_rad_ = geometry::wrap_pi(offset_rad_ + k_used * nu);
    var_rad2_ = (1.0 - k_used) * (1.0 - k_used) * var + k_used * k_used * r;
    // An innovation beyond 3 σ: the vision angle or the prediction is wrong, and this
    // frame cannot tell which; σ covers the distance to the vision heading.
    resid = nis > detail::MismatchMonitor::kLargeNis ? std::abs(geometry::wrap_pi(z - offset_rad_)) : e.lag_rad;
    if (mismatch) refit_.refitted(t_ns, std::abs(k_used * nu));
    resid = std::max({resid, refit_.unconfirmed(t_ns), std::sqrt(bias.excess)});
  }
  t_ns_ = t_ns;
  fc_yaw_rad_ = fc_yaw_rad;
  e.yaw_rad = geometry::wrap_pi(fc_yaw_rad + offset_rad_);
  e.sigma_rad = std::sqrt(var_rad2_ + fc_var + resid * resid);
  return e;
}

void HeadingFilter::reset() noexcept {
  have_ = false;
  var_rad2_ = 0.0;
  monitor_.reset();
  bias_.reset();
  refit_.reset();
}

}  // namespace tvp::pipeline
