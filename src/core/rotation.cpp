#include "tvp/core/rotation.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace tvp {

double wrap_pi(double angle_rad) noexcept {
  constexpr double kPi = std::numbers::pi;
  double a = std::remainder(angle_rad, 2.0 * kPi);  // [−π, π]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

Eigen::Matrix3d body_to_ned(double roll_rad, double pitch_rad, double yaw_rad) noexcept {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace tvp
