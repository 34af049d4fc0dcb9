#pragma once
// Ground velocity for the GPS emulation, differentiated from consecutive fixes.
// The camera measures position only; a GPS also reports velocity (NMEA RMC/VTG speed and
// course, GPS_INPUT vn/ve/vd) and FCs expect it. The difference quotient of two fixes has
// noise ≈ √2·σ/Δt, so it is low-pass filtered with time constant tau_s; consumers that
// fuse it should be given its large uncertainty (or told to ignore it, see README).

#include <cstdint>

#include <Eigen/Core>

#include "tvp/core/fix.hpp"

namespace tvp::link {

struct VelocityConfig {
  double tau_s = 1.0;          ///< low-pass time constant, s (0 = raw differences)
  double max_gap_s = 1.0;      ///< fixes further apart than this restart the estimate, s
};

struct GroundVelocity {
  bool valid = false;
  Eigen::Vector3d ned_mps = Eigen::Vector3d::Zero();  ///< NED velocity, m/s
};

class VelocityEstimator {
 public:
  explicit VelocityEstimator(const VelocityConfig& config = {}) : config_(config) {}
  /// Feed every fix (valid or not); returns the estimate at that fix.
  GroundVelocity update(const Fix& fix) noexcept {
    if (!fix.valid) {
      have_last_ = false;
      velocity_ = {};
      return velocity_;
    }
    const double dt_s = have_last_ ? static_cast<double>(fix.t_ns - last_t_ns_) * 1e-9 : -1.0;
    if (dt_s > 0.0 && dt_s <= config_.max_gap_s) {
      const Eigen::Vector3d raw = (fix.uav_ned_m - last_ned_m_) / dt_s;
      if (!velocity_.valid || config_.tau_s <= 0.0) {
        velocity_.ned_mps = raw;
      } else {
        const double alpha = dt_s / (config_.tau_s + dt_s);
        velocity_.ned_mps += alpha * (raw - velocity_.ned_mps);
      }
      velocity_.valid = true;
    } else if (dt_s != 0.0) {
      velocity_ = {};
    }
    have_last_ = true;
    last_t_ns_ = fix.t_ns;
    last_ned_m_ = fix.uav_ned_m;
    return velocity_;
  }

 private:
  VelocityConfig config_;
  bool have_last_ = false;
  std::int64_t last_t_ns_ = 0;
  Eigen::Vector3d last_ned_m_ = Eigen::Vector3d::Zero();
  GroundVelocity velocity_;
};

}  // namespace tvp::link
