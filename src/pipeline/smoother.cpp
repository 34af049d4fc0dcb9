#include "tvp/pipeline/smoother.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {
namespace {

/// Velocity σ at a (re)start, m/s: unknown, so wide (a tethered UAV seldom flies faster);
/// the next few measurements estimate it.
constexpr double kInitialSpeedSigma_m_s = 5.0;
/// Smallest white σ used as a measurement noise, m: keeps the gains finite when a caller
/// gives 0 (the detector's noise at 0.3 m is ~0.2 mm).
constexpr double kMinWhiteSigma_m = 1e-4;

double white_variance(double sigma_m) {
  const double s = std::max(sigma_m, kMinWhiteSigma_m);
  return s * s;
}

}  // namespace

void SmootherParams::validate() const {
  auto positive = [](double v, const char* what) {
    if (!(v > 0.0) || !std::isfinite(v)) throw std::invalid_argument(std::string("smoother: ") + what + " must be > 0");
  };
  positive(step_h_m, "step_h_m");
  positive(step_v_m, "step_v_m");
  positive(step_yaw_rad, "step_yaw");
  positive(velocity_change_h_m_s, "velocity_change_h_m_s");
  positive(velocity_change_v_m_s, "velocity_change_v_m_s");
  positive(max_correction_h_m_s, "max_correction_h_m_s");
  positive(max_correction_v_m_s, "max_correction_v_m_s");
  positive(max_speed_m_s, "max_speed_m_s");
  if (!(gate_margin_m >= 0.0)) throw std::invalid_argument("smoother: gate_margin_m must be >= 0");
  if (reset_after_loss_ns < 0 || hold_ns < 0) throw std::invalid_argument("smoother: times must be >= 0");
  if (confirm_frames < 1 || acquire_frames < 1) throw std::invalid_argument("smoother: frame counts must be >= 1");
}

bool Smoother::consistent(std::int64_t t0_ns, const Eigen::Vector3d& a, std::int64_t t1_ns,
                          const Eigen::Vector3d& b) const noexcept {
  const double dt_s = std::abs(static_cast<double>(t1_ns - t0_ns)) * 1e-9;
  const double jump_m = (b.head<2>() - a.head<2>()).norm();
  return jump_m <= p_.max_speed_m_s * dt_s + p_.gate_margin_m;
}

SmoothedState Smoother::hold(std::int64_t t_ns) const noexcept {
  SmoothedState s;
  if (!(have_output_ && run_ >= p_.acquire_frames && t_ns - last_accepted_t_ns_ <= p_.hold_ns)) return s;
  s.kind = SmoothedState::Kind::held;
  s.ned_m = out_ned_m_;
  s.yaw_valid = out_yaw_valid_;
  s.yaw_rad = out_yaw_rad_;
  s.age_ns = t_ns - last_accepted_t_ns_;
  if (p_.mode == SmoothingMode::predict) {
    // Constant velocity: where the UAV is expected to be now.
    const double age_s = detail::seconds_between(out_t_ns_, t_ns);
    for (int a = 0; a < 3; ++a) s.velocity_ned_m_s[a] = axis_[a].v;
    s.ned_m += s.velocity_ned_m_s * age_s;
  }
  return s;
}

Smoother::Verdict Smoother::check(std::int64_t t_ns, const Eigen::Vector3d& raw_ned_m) noexcept {
  Verdict v = (!have_output_ || t_ns - last_accepted_t_ns_ > p_.reset_after_loss_ns) ? Verdict::restart
                                                                                     : Verdict::accept;
  if (v == Verdict::accept && !consistent(last_accepted_t_ns_, last_accepted_ned_m_, t_ns, raw_ned_m)) {
    // Faster than the UAV can fly: either a false detection, or the earlier lock was the
    // false one. A run of measurements that agree with each other decides for them.
    candidates_ = (candidates_ > 0 && consistent(last_candidate_t_ns_, last_candidate_ned_m_, t_ns, raw_ned_m))
                      ? candidates_ + 1
                      : 1;
    last_candidate_t_ns_ = t_ns;
    last_candidate_ned_m_ = raw_ned_m;
    if (candidates_ < p_.confirm_frames) return Verdict::reject;
    v = Verdict::reacquire;
  }
  candidates_ = 0;
  last_accepted_t_ns_ = t_ns;
  last_accepted_ned_m_ = raw_ned_m;
  return v;
}

void Smoother::start(const Measurement& m) noexcept {
  out_ned_m_ = m.ned_m;
  out_yaw_valid_ = m.yaw_valid;
  out_yaw_rad_ = geometry::wrap_pi(m.yaw_rad);
  const double v_var = kInitialSpeedSigma_m_s * kInitialSpeedSigma_m_s;
  axis_[0].start(m.ned_m.x(), white_variance(m.white_sigma_h_m), v_var);
  axis_[1].start(m.ned_m.y(), white_variance(m.white_sigma_h_m), v_var);
  axis_[2].start(m.ned_m.z(), white_variance(m.white_sigma_v_m), v_var);
  monitor_h_.reset();
  monitor_v_.reset();
  refit_h_.reset();
  refit_v_.reset();
  have_output_ = true;
  run_ = 1;
}

void Smoother::step_paper(const Measurement& m, SmoothedState& s) noexcept {
  // §3.4: move towards the measurement by at most one step (the N/E step as a vector,
  // so the direction of motion is kept).
  const Eigen::Vector2d d_ne = m.ned_m.head<2>() - out_ned_m_.head<2>();
  const double d_len = d_ne.norm();
  out_ned_m_.head<2>() += (d_len > p_.step_h_m) ? Eigen::Vector2d(d_ne * (p_.step_h_m / d_len)) : d_ne;
  out_ned_m_.z() += std::clamp(m.ned_m.z() - out_ned_m_.z(), -p_.step_v_m, p_.step_v_m);
  if (m.yaw_valid && out_yaw_valid_) {
    const double d_yaw = geometry::wrap_pi(m.yaw_rad - out_yaw_rad_);
    out_yaw_rad_ = geometry::wrap_pi(out_yaw_rad_ + std::clamp(d_yaw, -p_.step_yaw_rad, p_.step_yaw_rad));
  } else {
    out_yaw_valid_ = m.yaw_valid;
    out_yaw_rad_ = geometry::wrap_pi(m.yaw_rad);
  }
  (void)s;
}

void Smoother::step_predict(const Measurement& m, SmoothedState& s) noexcept {
  using detail::MismatchMonitor;
  const double dt = detail::seconds_between(out_t_ns_, m.t_ns);
  const double q_h = p_.velocity_change_h_m_s * p_.velocity_change_h_m_s;
  const double q_v = p_.velocity_change_v_m_s * p_.velocity_change_v_m_s;
  detail::CvAxis& n = axis_[0];
  detail::CvAxis& e = axis_[1];
  n.predict(dt, q_h);
  e.predict(dt, q_h);

  // Horizontal: both axes share the test of the model and the limit (a 2-D correction
  // whose direction is kept).
  const double r_h = white_variance(m.white_sigma_h_m);
  const Eigen::Vector2d nu(m.ned_m.x() - n.p, m.ned_m.y() - e.p);
  const double nis_h = std::max(nu.x() * nu.x() / n.innovation_variance(r_h), nu.y() * nu.y() / e.innovation_variance(r_h));
  const bool mismatch_h = monitor_h_.observe(nis_h);
  if (mismatch_h) {
    n.inflate_position(detail::inflation_for(nu.x(), n.pp, r_h));
    e.inflate_position(detail::inflation_for(nu.y(), e.pp, r_h));
  }
  const Eigen::Vector2d corr(n.position_gain(r_h) * nu.x(), e.position_gain(r_h) * nu.y());
  const double limit_h = detail::correction_limit(p_.max_correction_h_m_s, dt, std::max(n.pp, e.pp));
  double scale_h = 1.0, lag_h = 0.0;
  if (!mismatch_h && corr.norm() > limit_h) {
    scale_h = limit_h / corr.norm();
    lag_h = corr.norm() - limit_h;
  }
  n.correct(nu.x(), r_h, scale_h);
  e.correct(nu.y(), r_h, scale_h);
  // An innovation beyond 3 σ: either the measurement or the filter is wrong, and this
  // frame cannot tell which; σ covers the distance to the measurement.
  double resid_h =
      nis_h > MismatchMonitor::kLargeNis ? (m.ned_m.head<2>() - Eigen::Vector2d(n.p, e.p)).norm() : lag_h;
  // A refit follows what the model did not predict; until it is confirmed, σ covers the jump.
  if (mismatch_h) refit_h_.refitted(m.t_ns, corr.norm());
  resid_h = std::max(resid_h, refit_h_.unconfirmed(m.t_ns));

  double z = m.ned_m.z(), pp_v = 0.0, resid_v = 0.0, v_d = 0.0;
  if (!m.down_filtered) {
    detail::CvAxis& d = axis_[2];
    d.predict(dt, q_v);
    const double r_v = white_variance(m.white_sigma_v_m);
    const double nu_v = m.ned_m.z() - d.p;
    const double nis_v = nu_v * nu_v / d.innovation_variance(r_v);
    const bool mismatch_v = monitor_v_.observe(nis_v);
    if (mismatch_v) d.inflate_position(detail::inflation_for(nu_v, d.pp, r_v));
    const double corr_v = d.position_gain(r_v) * nu_v;
    const double limit_v = detail::correction_limit(p_.max_correction_v_m_s, dt, d.pp);
    double scale_v = 1.0;
    if (!mismatch_v && std::abs(corr_v) > limit_v) {
      scale_v = limit_v / std::abs(corr_v);
      resid_v = std::abs(corr_v) - limit_v;
    }
    d.correct(nu_v, r_v, scale_v);
    if (nis_v > MismatchMonitor::kLargeNis) resid_v = std::abs(m.ned_m.z() - d.p);
    if (mismatch_v) refit_v_.refitted(m.t_ns, std::abs(corr_v));
    resid_v = std::max(resid_v, refit_v_.unconfirmed(m.t_ns));
    z = d.p;
    pp_v = d.pp;
    v_d = d.v;
  } else {
    // Keep the down axis in step, so that a later frame without the height filter's
    // estimate (not expected) starts from here.
    axis_[2].start(m.ned_m.z(), white_variance(m.white_sigma_v_m), kInitialSpeedSigma_m_s * kInitialSpeedSigma_m_s);
  }
  out_ned_m_ = Eigen::Vector3d(n.p, e.p, z);
  // The heading comes filtered (HeadingFilter): passed through.
  out_yaw_valid_ = m.yaw_valid;
  out_yaw_rad_ = geometry::wrap_pi(m.yaw_rad);
  s.velocity_ned_m_s = Eigen::Vector3d(n.v, e.v, v_d);
  // A withheld correction is a bias in one known direction: it enters each axis' σ whole.
  s.sigma_h_m = std::sqrt(0.5 * (n.pp + e.pp) + resid_h * resid_h);
  s.sigma_v_m = std::sqrt(pp_v + resid_v * resid_v);
}

SmoothedState Smoother::update(std::int64_t t_ns, const Measurement* m) noexcept {
  if (m == nullptr) return hold(t_ns);
  return update(t_ns, *m, check(t_ns, m->ned_m));
}

SmoothedState Smoother::update(std::int64_t t_ns, const Measurement& m, Verdict verdict) noexcept {
  SmoothedState s;
  if (verdict == Verdict::reject) {
    s.kind = SmoothedState::Kind::implausible;
    s.ned_m = out_ned_m_;
    s.yaw_valid = out_yaw_valid_;
    s.yaw_rad = out_yaw_rad_;
    s.age_ns = t_ns - last_accepted_t_ns_;
    return s;
  }
  if (verdict == Verdict::restart || verdict == Verdict::reacquire) {
    start(m);
    s.reset = true;
    s.reacquired = verdict == Verdict::reacquire;
    s.sigma_h_m = m.white_sigma_h_m;
    s.sigma_v_m = m.down_filtered ? 0.0 : m.white_sigma_v_m;
  } else {
    ++run_;
    if (p_.mode == SmoothingMode::paper_step) {
      step_paper(m, s);
    } else {
      step_predict(m, s);
    }
  }
  out_t_ns_ = t_ns;

  s.kind = run_ >= p_.acquire_frames ? SmoothedState::Kind::fresh : SmoothedState::Kind::acquiring;
  s.ned_m = out_ned_m_;
  s.yaw_valid = out_yaw_valid_;
  s.yaw_rad = out_yaw_rad_;
  s.age_ns = 0;
  if (p_.mode == SmoothingMode::paper_step) {
    // While the step limit holds the output back, the distance still to go is the error.
    s.sigma_h_m = (out_ned_m_.head<2>() - m.ned_m.head<2>()).norm();
    s.sigma_v_m = std::abs(out_ned_m_.z() - m.ned_m.z());
    s.lag_yaw_rad =
        out_yaw_valid_ && m.yaw_valid ? std::abs(geometry::wrap_pi(out_yaw_rad_ - m.yaw_rad)) : 0.0;
  }
  return s;
}

void Smoother::reset() noexcept {
  have_output_ = false;
  run_ = 0;
  out_yaw_valid_ = false;
  candidates_ = 0;
}

}  // namespace tvp::pipeline
