#pragma once
// Attitude and camera mount rotations (conventions.md).

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tvp::geometry {

/// ZYX Tait–Bryan attitude of body FRD relative to NED, radians.
struct Attitude {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

/// R_nb = Rz(yaw) · Ry(pitch) · Rx(roll), active rotations: v_ned = R_nb · v_body.
Eigen::Matrix3d body_to_ned(const Attitude& att) noexcept;

/// Inverse of body_to_ned for a proper rotation; yaw in (−π, π].
Attitude attitude_from_rotation(const Eigen::Matrix3d& R_nb) noexcept;

/// Wraps an angle to (−π, π].
double wrap_pi(double angle_rad) noexcept;

/// How the camera sits on the body.
struct Mount {
  /// Small misalignment of the camera relative to the default mount, as ZYX angles
  /// applied in body axes after the default rotation, radians.
  Attitude misalignment;
  /// Camera optical centre in body FRD axes relative to the centre of mass, metres.
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();

  /// Camera-to-body rotation: v_body = R_bc · v_cam. The default (paper §3.3.2, eq. 9's
  /// fixed −π/2 about z) maps x_b = −y_c, y_b = x_c, z_b = z_c; the misalignment
  /// rotation is applied on the body side: R_bc = R(misalignment) · R_default.
  Eigen::Matrix3d camera_to_body() const noexcept;
};

/// The default camera-to-body rotation without misalignment.
Eigen::Matrix3d default_camera_to_body() noexcept;

}  // namespace tvp::geometry
