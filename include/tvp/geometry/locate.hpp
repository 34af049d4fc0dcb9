#pragma once
// Target location by exact intersection of the camera ray with the target plane,
// replacing the paper's footprint approximation (§3.3.2 eq. 7–10, see docs/method.md).

#include <optional>

#include <Eigen/Core>

#include "tvp/geometry/attitude.hpp"
#include "tvp/geometry/camera.hpp"

namespace tvp::geometry {

struct LocateInput {
  Eigen::Vector2d target_px;  ///< target centre, distorted pixel coordinates
  Attitude attitude;          ///< body → NED at the frame's exposure time
  double height_m = 0.0;      ///< UAV centre of mass above the target plane (> 0)
};

struct Location {
  /// Target centre relative to the UAV centre of mass, NED, metres.
  Eigen::Vector3d target_from_uav_ned_m;
  /// UAV centre of mass relative to the target centre, NED, metres (z = −height).
  Eigen::Vector3d uav_from_target_ned_m;
  /// Distance along the ray from the optical centre to the target plane, metres.
  double range_m = 0.0;
  /// Unit ray from the camera to the target, NED.
  Eigen::Vector3d ray_ned;
};

/// Intersects the undistorted ray through target_px with the plane z = 0 of the target
/// NED frame, the camera being at −height + (R_nb · T).z (lever arm T included).
/// Returns nullopt when the ray does not reach the plane in front of the camera
/// (pointing at or above the horizon, grazing below min_cos_incidence) or height <= 0.
std::optional<Location> locate(const CameraModel& camera, const Mount& mount,
                               const LocateInput& in, double min_cos_incidence = 0.05) noexcept;

/// The inverse: where a target-plane point (NED relative to the target) appears in the
/// image for a UAV at uav_from_target_ned_m. nullopt if behind the camera.
std::optional<Eigen::Vector2d> project_ground_point(const CameraModel& camera, const Mount& mount,
                                                    const Attitude& attitude,
                                                    const Eigen::Vector3d& uav_from_target_ned_m,
                                                    const Eigen::Vector3d& point_ned_m) noexcept;

/// UAV yaw from the target's angle in the image (paper §3.2.6: the angle of the best
/// template). target_angle_rad is the direction of the target's printed "up" arrow in the
/// image, measured from image up (−v) towards image right (+u); target_heading_rad is the
/// surveyed NED heading of that arrow. The image direction is mapped through the mount and
/// the measured roll/pitch onto the ground plane, so tilt does not bias the heading.
double heading_from_target(const CameraModel& camera, const Mount& mount, const Attitude& attitude,
                           const Eigen::Vector2d& target_px, double target_angle_rad,
                           double target_heading_rad) noexcept;

/// Height of the UAV above the target plane from the target's apparent size (pinhole).
/// apparent_size_px is the target's side length in pixels as the detector measured it
/// (square root of its area in pixels), target_size_m its printed side length.
/// The tilt is accounted for by the ray's incidence on the plane and the local image scale.
std::optional<double> vision_height(const CameraModel& camera, const Mount& mount,
                                    const Attitude& attitude, const Eigen::Vector2d& target_px,
                                    double apparent_size_px, double target_size_m) noexcept;

/// The paper's footprint method (eq. 7–10), kept only to quantify its error in tests
/// and in tvp-budget. Returns the UAV position relative to the target, NED.
Eigen::Vector3d paper_footprint_locate(const CameraModel& camera, const LocateInput& in) noexcept;

}  // namespace tvp::geometry
