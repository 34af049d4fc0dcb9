#include "tvp/geometry/uncertainty.hpp"

#include <cmath>

namespace tvp::geometry {

namespace {

// Parameters perturbed, in order: roll, pitch, yaw (rad), height (m), u, v (px),
// mount roll, pitch, yaw (rad).
constexpr int kParams = 9;

std::optional<Eigen::Vector3d> evaluate(const CameraModel& camera, const Mount& mount, const LocateInput& in,
                                        const Eigen::Matrix<double, kParams, 1>& delta) noexcept {
  LocateInput p = in;
  p.attitude.roll_rad += delta[0];
  p.attitude.pitch_rad += delta[1];
  p.attitude.yaw_rad += delta[2];
  p.height_m += delta[3];
  p.target_px.x() += delta[4];
  p.target_px.y() += delta[5];
  Mount m = mount;
  m.misalignment.roll_rad += delta[6];
  m.misalignment.pitch_rad += delta[7];
  m.misalignment.yaw_rad += delta[8];
  const auto loc = locate(camera, m, p, 0.0);
  if (!loc) return std::nullopt;
  return loc->uav_from_target_ned_m;
}

}  // namespace

std::optional<PositionSigma> propagate(const CameraModel& camera, const Mount& mount, const LocateInput& in,
                                       const ErrorSources& s) noexcept {
  // Step sizes small against the curvature of locate() yet far above rounding:
  // 1e-6 rad, 1e-4 m, 1e-3 px give Jacobian errors below 1e-6 relative.
  const double steps[kParams] = {1e-6, 1e-6, 1e-6, 1e-4 * std::max(1.0, in.height_m * 1e-2), 1e-3, 1e-3,
                                 1e-6, 1e-6, 1e-6};
  const double sigmas[kParams] = {s.attitude_rad, s.attitude_rad, s.yaw_rad, s.height_m, s.pixel_px, s.pixel_px,
                                  s.mount_rad,    s.mount_rad,    s.mount_rad};
  Eigen::Matrix<double, 3, kParams> J;
  for (int i = 0; i < kParams; ++i) {
    Eigen::Matrix<double, kParams, 1> d = Eigen::Matrix<double, kParams, 1>::Zero();
    d[i] = steps[i];
    const auto plus = evaluate(camera, mount, in, d);
    const auto minus = evaluate(camera, mount, in, -d);
    if (!plus || !minus) return std::nullopt;
    J.col(i) = (*plus - *minus) / (2.0 * steps[i]);
  }
  Eigen::Matrix<double, kParams, 1> var;
  for (int i = 0; i < kParams; ++i) var[i] = sigmas[i] * sigmas[i];
  PositionSigma out;
  out.covariance_ned_m2 = J * var.asDiagonal() * J.transpose();
  out.horizontal_m = std::sqrt((out.covariance_ned_m2(0, 0) + out.covariance_ned_m2(1, 1)) / 2.0);
  out.vertical_m = std::sqrt(out.covariance_ned_m2(2, 2));
  return out;
}

}  // namespace tvp::geometry
