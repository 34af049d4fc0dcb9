#include "tvp/pipeline/height_filter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tvp::pipeline {
namespace {

/// Climb-rate σ at the first measurement, m/s: a tethered UAV is usually hovering or
/// climbing slowly when it acquires the target; the first frames estimate the rest.
constexpr double kInitialRateSigma_m_s = 3.0;

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Row3 = Eigen::RowVector3d;

/// One scalar measurement z = H·x + noise(r) with the Kalman gain scaled by gain_scale
/// (the correction limit): the state correction (not applied) and the covariance after it
/// (Joseph form: right for any gain, and stays symmetric and positive).
Vec3 scalar_update(const Row3& H, double z, double r, const Vec3& x, Mat3& P, double gain_scale = 1.0) noexcept {
  const double s = (H * P * H.transpose())(0, 0) + r;
  const Vec3 K = gain_scale * P * H.transpose() / s;
  const double nu = z - (H * x)(0, 0);
  const Mat3 IKH = Mat3::Identity() - K * H;
  P = IKH * P * IKH.transpose() + K * r * K.transpose();
  return K * nu;
}

}  // namespace

void HeightFilterParams::validate() const {
  if (!(velocity_change_m_s > 0.0) || !std::isfinite(velocity_change_m_s))
    throw std::invalid_argument("height filter: velocity_change_v must be > 0");
  if (!(max_correction_m_s > 0.0) || !std::isfinite(max_correction_m_s))
    throw std::invalid_argument("height filter: max_correction_v must be > 0");
  if (!(baro_floor_m >= 0.0 && baro_fraction >= 0.0 && baro_floor_m + baro_fraction > 0.0))
    throw std::invalid_argument("height filter: the baro σ (baro_floor_m, baro_fraction) must be > 0");
  if (!(baro_bias_time_s > 0.0) || !std::isfinite(baro_bias_time_s))
    throw std::invalid_argument("height filter: baro_bias_time_s must be > 0");
  if (!(baro_white_fraction > 0.0 && baro_white_fraction <= 1.0))
    throw std::invalid_argument("height filter: baro_white_fraction must be in (0, 1]");
}

double HeightFilterParams::baro_sigma_m(double height_m) const noexcept {
  return baro_floor_m + baro_fraction * std::max(height_m, 0.0);
}

void HeightFilter::propagate(double dt, Vec3& x, Mat3& P) const noexcept {
  if (!(dt > 0.0)) return;
  const double sb = p_.baro_sigma_m(x(0));
  const double phi = std::exp(-dt / p_.baro_bias_time_s);
  const double q = p_.velocity_change_m_s * p_.velocity_change_m_s;
  Mat3 F = Mat3::Identity();
  F(0, 1) = dt;
  Mat3 Q = Mat3::Zero();
  Q(0, 0) = q * dt * dt * dt / 3.0;
  Q(0, 1) = Q(1, 0) = q * dt * dt / 2.0;
  Q(1, 1) = q * dt;
  // The bias is held where it was last seen (a baro drifts, it does not return to zero),
  // while its variance grows back to the baro's own σ² over the correlation time, as a
  // Gauss–Markov process' would: a random walk whose diffusion slows near that bound.
  Q(2, 2) = std::max(sb * sb - P(2, 2), 0.0) * (1.0 - phi * phi);
  x = F * x;
  P = F * P * F.transpose() + Q;
}

HeightEstimate HeightFilter::estimate(const Vec3& x, const Mat3& P, double lag_m) const noexcept {
  HeightEstimate e;
  e.valid = have_;
  e.height_m = x(0);
  e.rate_m_s = x(1);
  e.lag_m = lag_m;
  e.sigma_m = std::sqrt(std::max(P(0, 0), 0.0) + lag_m * lag_m);
  e.baro_bias_m = x(2);
  e.baro_bias_sigma_m = std::sqrt(std::max(P(2, 2), 0.0));
  return e;
}

HeightEstimate HeightFilter::predict(std::int64_t t_ns) const noexcept {
  Vec3 x = x_;
  Mat3 P = P_;
  if (have_) propagate(detail::seconds_between(t_ns_, t_ns), x, P);
  return estimate(x, P, refit_.unconfirmed(t_ns));
}

HeightEstimate HeightFilter::update(std::int64_t t_ns, const double* baro_m, const double* vision_m,
                                    double vision_sigma_m) noexcept {
  const Row3 H_vision(1.0, 0.0, 0.0), H_baro(1.0, 0.0, 1.0);
  const double r_vision = vision_sigma_m * vision_sigma_m;
  auto r_baro = [&](double h) {
    const double w = p_.baro_white_fraction * p_.baro_sigma_m(h);
    return w * w;
  };
  if (!have_) {
    if (vision_m == nullptr && baro_m == nullptr) return estimate(x_, P_, 0.0);
    if (vision_m != nullptr) {
      // Height from vision; the bias keeps its prior until the baro update below.
      const double sb = p_.baro_sigma_m(*vision_m);
      x_ = Vec3(*vision_m, 0.0, 0.0);
      P_ = Vec3(r_vision, kInitialRateSigma_m_s * kInitialRateSigma_m_s, sb * sb).asDiagonal();
      if (baro_m != nullptr) x_ += scalar_update(H_baro, *baro_m, r_baro(x_(0)), x_, P_);
    } else {
      // Baro only: h = baro − b with the bias at its prior (0, σb).
      const double sb = p_.baro_sigma_m(*baro_m);
      x_ = Vec3(*baro_m, 0.0, 0.0);
      P_.setZero();
      P_(0, 0) = sb * sb + r_baro(*baro_m);
      P_(0, 2) = P_(2, 0) = -sb * sb;
      P_(2, 2) = sb * sb;
      P_(1, 1) = kInitialRateSigma_m_s * kInitialRateSigma_m_s;
    }
    have_ = true;
    t_ns_ = t_ns;
    vision_monitor_.reset();
    baro_monitor_.reset();
    refit_.reset();
    return estimate(x_, P_, 0.0);
  }

  const double dt = detail::seconds_between(t_ns_, t_ns);
  propagate(dt, x_, P_);
  t_ns_ = t_ns;
  const Vec3 x_pred = x_;
  // Model checks on the predicted state, decided once. Vision first: a climb the model
  // did not predict shows in its innovation and goes into the height, not the baro bias.
  // A mismatch is taken as an unpredicted height change (or bias change): only that
  // variance grows.
  Mat3 P_pred = P_;
  bool mismatch = false;
  double nis_vision = 0.0;
  if (vision_m != nullptr) {
    const double nu = *vision_m - x_pred(0);
    nis_vision = nu * nu / (P_pred(0, 0) + r_vision);
    if (vision_monitor_.observe(nis_vision)) {
      mismatch = true;
      P_pred(0, 0) *= detail::inflation_for(nu, P_pred(0, 0), r_vision);
    }
  }
  const double r_b = r_baro(x_pred(0));
  if (baro_m != nullptr) {
    const double nu = *baro_m - x_pred(0) - x_pred(2);
    const double hph = P_pred(0, 0) + 2.0 * P_pred(0, 2) + P_pred(2, 2);
    if (baro_monitor_.observe(nu * nu / (hph + r_b))) {
      // With vision the height is known: a baro that no longer fits has a moving bias.
      // Without vision it is a manoeuvre.
      if (vision_m != nullptr) {
        P_pred(2, 2) *= detail::inflation_for(nu, P_pred(2, 2), r_b + P_pred(0, 0) + 2.0 * P_pred(0, 2));
      } else {
        mismatch = true;
        P_pred(0, 0) *= detail::inflation_for(nu, P_pred(0, 0), r_b + 2.0 * P_pred(0, 2) + P_pred(2, 2));
      }
    }
  }
  auto run = [&](double gain_scale) {
    x_ = x_pred;
    P_ = P_pred;
    if (vision_m != nullptr) x_ += scalar_update(H_vision, *vision_m, r_vision, x_, P_, gain_scale);
    if (baro_m != nullptr) x_ += scalar_update(H_baro, *baro_m, r_b, x_, P_, gain_scale);
  };
  run(1.0);
  // §3.4 on the innovation: the height may move away from its prediction by at most
  // max_correction_m_s·Δt (unless the model was found not to fit); the gains are scaled
  // down alike, and the covariance of those gains keeps what was withheld uncertain.
  double lag_m = 0.0;
  const double limit = detail::correction_limit(p_.max_correction_m_s, dt, P_pred(0, 0));
  const double moved = std::abs(x_(0) - x_pred(0));
  if (!mismatch && moved > limit) {
    lag_m = moved - limit;
    // The second update's gain depends on the first: one more pass puts the move on the limit.
    const double scale = limit / moved;
    run(scale);
    const double moved_scaled = std::abs(x_(0) - x_pred(0));
    if (moved_scaled > limit) run(scale * limit / moved_scaled);
  }
  // A vision height beyond 3 σ: it or the filter is wrong, and this frame cannot tell
  // which; σ covers the distance to it.
  if (nis_vision > detail::MismatchMonitor::kLargeNis) lag_m = std::max(lag_m, std::abs(*vision_m - x_(0)));
  // A refit follows what the model did not predict; until it is confirmed, σ covers the jump.
  if (mismatch) refit_.refitted(t_ns, std::abs(x_(0) - x_pred(0)));
  lag_m = std::max(lag_m, refit_.unconfirmed(t_ns));
  return estimate(x_, P_, lag_m);
}

void HeightFilter::reset() noexcept {
  have_ = false;
  x_.setZero();
  P_.setZero();
  vision_monitor_.reset();
  baro_monitor_.reset();
  refit_.reset();
}

}  // namespace tvp::pipeline
