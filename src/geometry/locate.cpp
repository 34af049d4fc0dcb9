#include "tvp/geometry/locate.hpp"

#include <cmath>

namespace tvp::geometry {

std::optional<Location> locate(const CameraModel& camera, const Mount& mount, const LocateInput& in,
                               double min_cos_incidence) noexcept {
  if (!(in.height_m > 0.0) || !std::isfinite(in.height_m)) return std::nullopt;
  const Eigen::Matrix3d R_nb = body_to_ned(in.attitude);
  const Eigen::Vector3d ray_ned = R_nb * mount.camera_to_body() * camera.unproject(in.target_px);
  // The ray must point down (NED z > 0) steeply enough that the intersection is
  // well conditioned; a grazing ray multiplies every angle error by 1/cos².
  if (!(ray_ned.z() >= min_cos_incidence)) return std::nullopt;
  const Eigen::Vector3d cam_from_uav = R_nb * mount.lever_arm_b_m;
  const double cam_height_m = in.height_m - cam_from_uav.z();
  if (!(cam_height_m > 0.0)) return std::nullopt;
  const double range_m = cam_height_m / ray_ned.z();
  Location loc;
  loc.target_from_uav_ned_m = cam_from_uav + range_m * ray_ned;
  loc.uav_from_target_ned_m = -loc.target_from_uav_ned_m;
  loc.range_m = range_m;
  loc.ray_ned = ray_ned;
  return loc;
}

std::optional<Eigen::Vector2d> project_ground_point(const CameraModel& camera, const Mount& mount,
                                                    const Attitude& attitude,
                                                    const Eigen::Vector3d& uav_from_target_ned_m,
                                                    const Eigen::Vector3d& point_ned_m) noexcept {
  const Eigen::Matrix3d R_nb = body_to_ned(attitude);
  const Eigen::Vector3d cam_ned = uav_from_target_ned_m + R_nb * mount.lever_arm_b_m;
  const Eigen::Vector3d p_cam = (R_nb * mount.camera_to_body()).transpose() * (point_ned_m - cam_ned);
  if (!(p_cam.z() > 0.0)) return std::nullopt;
  return camera.project(p_cam);
}

namespace {

// Ground-plane point (N, E) seen at a pixel from a camera 1 m above the plane with the
// given attitude and no lever arm: every ground geometry scales linearly with the
// camera's height, so directions and area ratios can be computed at unit height.
std::optional<Eigen::Vector2d> ground_at_unit_height(const CameraModel& camera, const Eigen::Matrix3d& R_nc,
                                                     const Eigen::Vector2d& px) noexcept {
  const Eigen::Vector3d ray = R_nc * camera.unproject(px);
  if (!(ray.z() > 1e-6)) return std::nullopt;
  return Eigen::Vector2d(ray.x() / ray.z(), ray.y() / ray.z());
}

}  // namespace

double heading_from_target(const CameraModel& camera, const Mount& mount, const Attitude& attitude,
                           const Eigen::Vector2d& target_px, double target_angle_rad,
                           double target_heading_rad) noexcept {
  // Map the arrow's image direction onto the ground with the FC's roll and pitch but
  // yaw = 0: the resulting ground direction is the arrow's heading relative to the
  // UAV's nose, so the UAV's yaw is the surveyed arrow heading minus it.
  Attitude level = attitude;
  level.yaw_rad = 0.0;
  const Eigen::Matrix3d R_nc = body_to_ned(level) * mount.camera_to_body();
  // A short step (2 px) keeps the direction local under lens distortion.
  constexpr double step_px = 2.0;
  const Eigen::Vector2d dir_px(std::sin(target_angle_rad), -std::cos(target_angle_rad));
  const auto g0 = ground_at_unit_height(camera, R_nc, target_px - step_px * dir_px);
  const auto g1 = ground_at_unit_height(camera, R_nc, target_px + step_px * dir_px);
  if (!g0 || !g1) return wrap_pi(target_heading_rad - target_angle_rad);
  const Eigen::Vector2d g = *g1 - *g0;
  const double arrow_rel_nose_rad = std::atan2(g.y(), g.x());
  return wrap_pi(target_heading_rad - arrow_rel_nose_rad);
}

std::optional<double> vision_height(const CameraModel& camera, const Mount& mount, const Attitude& attitude,
                                    const Eigen::Vector2d& target_px, double apparent_size_px,
                                    double target_size_m) noexcept {
  if (!(apparent_size_px > 0.0) || !(target_size_m > 0.0)) return std::nullopt;
  const Eigen::Matrix3d R_nb = body_to_ned(attitude);
  const Eigen::Matrix3d R_nc = R_nb * mount.camera_to_body();
  // Local image-to-ground Jacobian at unit camera height by central differences; the
  // ground area of one pixel there is |det J|, and it grows with the square of height.
  constexpr double d_px = 0.5;
  const auto gu0 = ground_at_unit_height(camera, R_nc, target_px - Eigen::Vector2d(d_px, 0));
  const auto gu1 = ground_at_unit_height(camera, R_nc, target_px + Eigen::Vector2d(d_px, 0));
  const auto gv0 = ground_at_unit_height(camera, R_nc, target_px - Eigen::Vector2d(0, d_px));
  const auto gv1 = ground_at_unit_height(camera, R_nc, target_px + Eigen::Vector2d(0, d_px));
  if (!gu0 || !gu1 || !gv0 || !gv1) return std::nullopt;
  Eigen::Matrix2d J;
  J.col(0) = (*gu1 - *gu0) / (2 * d_px);
  J.col(1) = (*gv1 - *gv0) / (2 * d_px);
  const double m2_per_px2_at_1m = std::abs(J.determinant());
  if (!(m2_per_px2_at_1m > 0.0)) return std::nullopt;
  // target area (m²) = apparent area (px²) · |det J| · h_c²  ⇒  h_c = S / (s_px · sqrt|det J|)
  const double cam_height_m = target_size_m / (apparent_size_px * std::sqrt(m2_per_px2_at_1m));
  return cam_height_m + (R_nb * mount.lever_arm_b_m).z();
}

Eigen::Vector3d paper_footprint_locate(const CameraModel& camera, const LocateInput& in) noexcept {
  // Eq. 7–10 as the paper intends them (with active rotations): ground footprint from
  // FOV and roll/pitch, pixel scale = footprint / resolution, depth = flight height H,
  // then rotation by the full attitude, which counts the tilt a second time.
  const auto& k = camera.intrinsics();
  const double fov_x = 2.0 * std::atan((k.width_px / 2.0) / k.fx_px);
  const double fov_y = 2.0 * std::atan((k.height_px / 2.0) / k.fy_px);
  const double H = in.height_m;
  const double roll = in.attitude.roll_rad, pitch = in.attitude.pitch_rad;
  const double width_m = (std::tan(fov_x / 2 + roll) + std::tan(fov_x / 2 - roll)) * H;   // eq. 7
  const double height_m = (std::tan(fov_y / 2 + pitch) + std::tan(fov_y / 2 - pitch)) * H;
  const double dx = width_m / k.width_px, dy = height_m / k.height_px;                     // eq. 8
  const Eigen::Vector3d cam((in.target_px.x() - k.width_px / 2.0) * dx, (in.target_px.y() - k.height_px / 2.0) * dy, H);
  const Eigen::Vector3d body = default_camera_to_body() * cam;                            // eq. 9
  const Eigen::Vector3d target_from_uav = body_to_ned(in.attitude) * body;                 // eq. 10
  return -target_from_uav;
}

}  // namespace tvp::geometry
