#pragma once
// Attitude and camera mount rotations (docs/conventions.md).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "tvp/core/params.hpp"
#include "tvp/core/rotation.hpp"

namespace tvp::geometry {

/// ZYX Tait–Bryan attitude of body FRD relative to NED, radians.
struct Attitude {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

/// R_nb = Rz(yaw) · Ry(pitch) · Rx(roll), active rotations: v_ned = R_nb · v_body
/// (tvp::body_to_ned of the three angles).
inline Eigen::Matrix3d body_to_ned(const Attitude& att) noexcept {
  return tvp::body_to_ned(att.roll_rad, att.pitch_rad, att.yaw_rad);
}

/// Inverse of body_to_ned for a proper rotation; yaw in (−π, π].
Attitude attitude_from_rotation(const Eigen::Matrix3d& R_nb) noexcept;

/// Wraps an angle to (−π, π]: tvp::wrap_pi (tvp/core/rotation.hpp), also spelled
/// geometry::wrap_pi for this stage's callers.
using tvp::wrap_pi;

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

/// [mount] as configured, degrees and metres: the misalignment of the camera relative to
/// the default mount (ZYX angles in body axes) and its lever arm (body FRD).
struct MountConfig {
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;
  double lever_arm_x_m = 0.0, lever_arm_y_m = 0.0, lever_arm_z_m = 0.0;

  /// The Mount it describes (degrees converted once, here).
  Mount mount() const noexcept;
};

/// The [mount] keys and their allowed values. A misalignment beyond a few degrees means
/// the default mount is wrong, not misaligned; a lever arm beyond 10 m is a typo.
template <class V>
void visit_params(V& v, MountConfig& m) {
  const Range small_angle = between(-45.0, 45.0);
  const Range arm = between(-10.0, 10.0);
  v.number("roll_deg", m.roll_deg, small_angle);
  v.number("pitch_deg", m.pitch_deg, small_angle);
  v.number("yaw_deg", m.yaw_deg, between(-180.0, 180.0));
  v.number("lever_arm_x_m", m.lever_arm_x_m, arm);
  v.number("lever_arm_y_m", m.lever_arm_y_m, arm);
  v.number("lever_arm_z_m", m.lever_arm_z_m, arm);
}

/// Throws tvp::ParamError naming the [mount] key.
void validate(const MountConfig& config);

/// The default camera-to-body rotation without misalignment.
Eigen::Matrix3d default_camera_to_body() noexcept;

}  // namespace tvp::geometry
