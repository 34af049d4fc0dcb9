#include "tvp/geometry/attitude.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace tvp::geometry {

Attitude attitude_from_rotation(const Eigen::Matrix3d& R) noexcept {
  Attitude a;
  a.pitch_rad = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  a.roll_rad = std::atan2(R(2, 1), R(2, 2));
  a.yaw_rad = wrap_pi(std::atan2(R(1, 0), R(0, 0)));
  return a;
}

Eigen::Matrix3d default_camera_to_body() noexcept {
  // Columns are the camera axes in body FRD: x_c → +y_b, y_c → −x_b, z_c → +z_b.
  Eigen::Matrix3d R;
  R << 0, -1, 0,
       1, 0, 0,
       0, 0, 1;
  return R;
}

Eigen::Matrix3d Mount::camera_to_body() const noexcept {
  return body_to_ned(misalignment) * default_camera_to_body();
}

Mount MountConfig::mount() const noexcept {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  Mount m;
  m.misalignment.roll_rad = roll_deg * kDegToRad;
  m.misalignment.pitch_rad = pitch_deg * kDegToRad;
  m.misalignment.yaw_rad = yaw_deg * kDegToRad;
  m.lever_arm_b_m = Eigen::Vector3d(lever_arm_x_m, lever_arm_y_m, lever_arm_z_m);
  return m;
}

void validate(const MountConfig& config) { check_params(config); }

}  // namespace tvp::geometry
