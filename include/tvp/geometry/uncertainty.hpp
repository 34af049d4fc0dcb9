#pragma once
// First-order propagation of the paper's error sources (§4) into a per-fix uncertainty.

#include <Eigen/Core>

#include "tvp/geometry/locate.hpp"

namespace tvp::geometry {

/// 1-σ input errors. Angles in radians, pixels in pixels, metres in metres.
struct ErrorSources {
  double attitude_rad = 0.0;  ///< roll and pitch each (and yaw, see yaw_rad)
  double yaw_rad = 0.0;       ///< heading error of the flight controller
  double height_m = 0.0;      ///< height above the target
  double pixel_px = 0.0;      ///< target centre, each image axis
  double mount_rad = 0.0;     ///< camera misalignment, each axis
};

struct PositionSigma {
  double horizontal_m = 0.0;  ///< sqrt((σ_N² + σ_E²) / 2): per-axis horizontal 1-σ
  double vertical_m = 0.0;
  Eigen::Matrix3d covariance_ned_m2 = Eigen::Matrix3d::Zero();
};

/// Propagates the sources through locate() by its numerical Jacobian (central
/// differences). Returns nullopt when locate() fails at the operating point.
std::optional<PositionSigma> propagate(const CameraModel& camera, const Mount& mount,
                                       const LocateInput& in, const ErrorSources& sources) noexcept;

}  // namespace tvp::geometry
