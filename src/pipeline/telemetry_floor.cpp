#include "tvp/pipeline/telemetry_floor.hpp"

#include <cmath>
#include <limits>

#include "tvp/geometry/locate.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/pipeline/telemetry_buffer.hpp"

namespace tvp::pipeline {

TelemetryFloor telemetry_floor(const PipelineConfig& cfg, const std::vector<AttitudeSample>& attitude,
                               const std::vector<HeightSample>& height, const std::vector<TruthPose>& truth,
                               const std::vector<double>& band_edges_m) {
  const geometry::CameraModel camera(cfg.camera.intrinsics);
  const geometry::Mount mount = cfg.mount.mount();
  const double target_heading_rad = cfg.survey.heading_rad();
  const bool vision_yaw = cfg.telemetry.yaw_source == YawSource::vision;
  // The whole flight's samples at once (the pipeline keeps a rolling window).
  TelemetryBuffer tel(telemetry_params(cfg.telemetry, cfg.height), std::max(attitude.size(), height.size()) + 2);
  for (const AttitudeSample& s : attitude) tel.push(s);
  for (const HeightSample& s : height) tel.push(s);

  // A point on the arrow, 1 % of the big target's side from its centre: its image
  // direction is the target's angle (small enough to stay local under distortion).
  const double arrow_m = 0.01 * cfg.target.big_size_m;
  const Eigen::Vector3d arrow_ned(arrow_m * std::cos(target_heading_rad), arrow_m * std::sin(target_heading_rad), 0.0);

  TelemetryFloor out;
  std::vector<double> h;
  std::vector<std::pair<double, double>> by_height;  // (true height, error)
  for (const TruthPose& p : truth) {
    const auto c = geometry::project_ground_point(camera, mount, p.attitude, p.uav_ned_m, Eigen::Vector3d::Zero());
    const auto a = geometry::project_ground_point(camera, mount, p.attitude, p.uav_ned_m, arrow_ned);
    if (!c || !a || !camera.in_image(*c)) continue;
    const AttitudeAt att = tel.attitude_at(p.t_ns);
    const HeightAt baro = tel.height_at(p.t_ns);
    if (att.status != FixStatus::ok || !baro.fresh || !(baro.height_m > 0.0)) continue;
    // The detector's angle convention: the arrow's image direction from image up (−v)
    // towards image right (+u).
    const Eigen::Vector2d d = *a - *c;
    const double angle_rad = std::atan2(d.x(), -d.y());
    geometry::Attitude tel_att = att.attitude;
    if (vision_yaw) {
      tel_att.yaw_rad = geometry::heading_from_target(camera, mount, tel_att, *c, angle_rad, target_heading_rad);
    }
    const auto loc = geometry::locate(camera, mount, geometry::LocateInput{*c, tel_att, baro.height_m});
    if (!loc) continue;
    const double e = (loc->uav_from_target_ned_m.head<2>() - p.uav_ned_m.head<2>()).norm();
    h.push_back(e);
    by_height.emplace_back(-p.uav_ned_m.z(), e);
  }
  out.frames = h.size();
  out.horizontal_m = error_stats(h);
  for (std::size_t i = 0; i < band_edges_m.size(); ++i) {
    HeightBand b;
    b.lo_m = band_edges_m[i];
    b.hi_m = i + 1 < band_edges_m.size() ? band_edges_m[i + 1] : std::numeric_limits<double>::infinity();
    std::vector<double> bh;
    for (const auto& [height_m, e] : by_height)
      if (height_m >= b.lo_m && height_m < b.hi_m) bh.push_back(e);
    b.horizontal_m = error_stats(bh);
    out.bands.push_back(b);
  }
  return out;
}

}  // namespace tvp::pipeline
