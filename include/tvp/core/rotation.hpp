#pragma once
// Angles and the attitude rotation shared by every stage (conventions: docs/conventions.md).

#include <Eigen/Core>

namespace tvp {

/// Wraps an angle to (−π, π] (exactly: std::remainder, no repeated subtraction).
double wrap_pi(double angle_rad) noexcept;

/// R_nb = Rz(yaw) · Ry(pitch) · Rx(roll), ZYX Tait–Bryan angles of body FRD relative to
/// NED, active rotations: v_ned = R_nb · v_body.
Eigen::Matrix3d body_to_ned(double roll_rad, double pitch_rad, double yaw_rad) noexcept;

}  // namespace tvp
