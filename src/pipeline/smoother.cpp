#include "tvp/pipeline/smoother.hpp"

#include <algorithm>
#include <cmath>

#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {

bool Smoother::consistent(const Measurement& a, const Measurement& b) const noexcept {
  const double dt_s = std::abs(static_cast<double>(b.t_ns - a.t_ns)) * 1e-9;
  const double jump_m = (b.ned_m.head<2>() - a.ned_m.head<2>()).norm();
  return jump_m <= p_.max_speed_m_s * dt_s + p_.gate_margin_m;
}

SmoothedState Smoother::update(std::int64_t t_ns, const Measurement* m) noexcept {
  SmoothedState s;
  if (m == nullptr) {
    if (have_output_ && run_ >= p_.acquire_frames && t_ns - last_accepted_.t_ns <= p_.hold_ns) {
      s.kind = SmoothedState::Kind::held;
      s.ned_m = out_ned_m_;
      s.yaw_valid = out_yaw_valid_;
      s.yaw_rad = out_yaw_rad_;
      s.age_ns = t_ns - last_accepted_.t_ns;
    }
    return s;
  }

  bool restart = !have_output_ || (t_ns - last_accepted_.t_ns > p_.reset_after_loss_ns);
  if (!restart && !consistent(last_accepted_, *m)) {
    // Faster than the UAV can fly: either a false detection, or the earlier lock was the
    // false one. A run of measurements that agree with each other decides for them.
    candidates_ = (candidates_ > 0 && consistent(last_candidate_, *m)) ? candidates_ + 1 : 1;
    last_candidate_ = *m;
    if (candidates_ < p_.confirm_frames) {
      s.kind = SmoothedState::Kind::implausible;
      s.ned_m = out_ned_m_;
      s.yaw_valid = out_yaw_valid_;
      s.yaw_rad = out_yaw_rad_;
      s.age_ns = t_ns - last_accepted_.t_ns;
      return s;
    }
    restart = true;
  }
  candidates_ = 0;

  if (restart) {
    out_ned_m_ = m->ned_m;
    out_yaw_valid_ = m->yaw_valid;
    out_yaw_rad_ = geometry::wrap_pi(m->yaw_rad);
    have_output_ = true;
    run_ = 1;
    s.reset = true;
  } else {
    ++run_;
    // §3.4: move towards the measurement by at most one step (the N/E step as a vector,
    // so the direction of motion is kept).
    const Eigen::Vector2d d_ne = m->ned_m.head<2>() - out_ned_m_.head<2>();
    const double d_len = d_ne.norm();
    out_ned_m_.head<2>() += (d_len > p_.step_h_m) ? Eigen::Vector2d(d_ne * (p_.step_h_m / d_len)) : d_ne;
    out_ned_m_.z() += std::clamp(m->ned_m.z() - out_ned_m_.z(), -p_.step_v_m, p_.step_v_m);
    if (m->yaw_valid && out_yaw_valid_) {
      const double d_yaw = geometry::wrap_pi(m->yaw_rad - out_yaw_rad_);
      out_yaw_rad_ = geometry::wrap_pi(out_yaw_rad_ + std::clamp(d_yaw, -p_.step_yaw_rad, p_.step_yaw_rad));
    } else {
      out_yaw_valid_ = m->yaw_valid;
      out_yaw_rad_ = geometry::wrap_pi(m->yaw_rad);
    }
  }
  last_accepted_ = *m;

  s.kind = run_ >= p_.acquire_frames ? SmoothedState::Kind::fresh : SmoothedState::Kind::acquiring;
  s.ned_m = out_ned_m_;
  s.yaw_valid = out_yaw_valid_;
  s.yaw_rad = out_yaw_rad_;
  s.age_ns = 0;
  return s;
}

void Smoother::reset() noexcept {
  have_output_ = false;
  run_ = 0;
  out_yaw_valid_ = false;
  candidates_ = 0;
}

}  // namespace tvp::pipeline
