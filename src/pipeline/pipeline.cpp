#include "tvp/pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "tvp/geometry/locate.hpp"
#include "tvp/geometry/uncertainty.hpp"

namespace tvp::pipeline {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }
std::int64_t s_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

double elapsed_ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

SmootherParams smoother_params(const SmoothingConfig& s) {
  SmootherParams p;
  p.step_h_m = s.step_h_m;
  p.step_v_m = s.step_v_m;
  p.step_yaw_rad = s.step_yaw_deg * kDegToRad;
  p.reset_after_loss_ns = s_to_ns(s.reset_after_loss_s);
  p.hold_ns = s_to_ns(s.hold_s);
  p.max_speed_m_s = s.max_speed_m_s;
  p.gate_margin_m = s.gate_margin_m;
  p.confirm_frames = s.confirm_frames;
  p.acquire_frames = s.acquire_frames;
  return p;
}

TelemetryParams telemetry_params(const TelemetryConfig& telemetry, const HeightConfig& height) {
  TelemetryParams p;
  p.max_gap_ns = ms_to_ns(telemetry.max_gap_ms);
  p.latency_ns = ms_to_ns(telemetry.latency_ms);
  p.baro_stale_ns = ms_to_ns(height.baro_stale_ms);
  p.attitude_mode = telemetry.attitude_mode;
  return p;
}

Pipeline::Pipeline(const PipelineConfig& cfg)
    : cfg_(cfg),
      camera_(cfg.camera.intrinsics),
      mount_(cfg.mount.mount()),
      frame_(cfg.survey.origin()),
      target_heading_rad_(cfg.survey.heading_rad()),
      sources_(cfg.uncertainty.sources()),
      vision_yaw_(cfg.telemetry.yaw_source == YawSource::vision),
      telemetry_(telemetry_params(cfg.telemetry, cfg.height)),
      detector_(cfg.target, cfg.detector, camera_.width_px(), camera_.height_px()),
      smoother_(smoother_params(cfg.smoothing)) {}

void Pipeline::reset() {
  detector_.reset();
  smoother_.reset();
  telemetry_.clear();
  have_last_ = false;
}

void Pipeline::measure(const detector::Detection& det, const AttitudeAt& att, const HeightAt& baro) {
  RawMeasurement& raw = result_.raw;
  raw = RawMeasurement{};
  if (!det.found) {
    raw.status = det.frame_ok ? FixStatus::no_target : FixStatus::bad_frame;
    return;
  }
  if (att.status != FixStatus::ok) {
    raw.status = att.status;
    return;
  }
  geometry::Attitude a = att.attitude;
  // The target's angle gives the heading from roll and pitch alone (§3.2.6); with
  // yaw_source = vision it also replaces the compass in the ray rotation.
  raw.yaw_rad = geometry::heading_from_target(camera_, mount_, a, det.centre_px, det.angle_rad, target_heading_rad_);
  raw.yaw_valid = std::isfinite(raw.yaw_rad);
  raw.sigma_yaw_rad = std::hypot(cfg_.uncertainty.target_angle_deg_px / std::max(det.size_px, 1.0),
                                 cfg_.uncertainty.mount_deg) *
                      kDegToRad;
  if (vision_yaw_ && raw.yaw_valid) a.yaw_rad = raw.yaw_rad;

  // Height (§1.2): the barometer drifts by metres, the target's apparent size gives a
  // relative error of σ_size / size — better below ~40 m with the default target.
  std::optional<double> vision_h;
  if (det.size_px >= cfg_.height.vision_min_size_px) {
    vision_h = geometry::vision_height(camera_, mount_, a, det.centre_px, det.size_px,
                                       target::side_m(cfg_.target, det.target));
  }
  double sigma_height_m = 0.0;
  if (vision_h && std::isfinite(*vision_h) && *vision_h > 0.0 &&
      (*vision_h < cfg_.height.vision_below_m || !baro.fresh)) {
    raw.height_m = *vision_h;
    raw.height_source = HeightSource::vision;
    sigma_height_m = *vision_h * cfg_.uncertainty.size_px / det.size_px;
  } else if (baro.fresh && baro.height_m > 0.0) {
    raw.height_m = baro.height_m;
    raw.height_source = HeightSource::baro;
    sigma_height_m = cfg_.uncertainty.baro_floor_m + cfg_.uncertainty.baro_fraction * baro.height_m;
  } else {
    raw.status = FixStatus::no_height;
    return;
  }

  const geometry::LocateInput in{det.centre_px, a, raw.height_m};
  const auto loc = geometry::locate(camera_, mount_, in);
  if (!loc) {
    raw.status = FixStatus::geometry;
    return;
  }
  geometry::ErrorSources src = sources_;
  src.height_m = sigma_height_m;
  if (vision_yaw_ && raw.yaw_valid) src.yaw_rad = raw.sigma_yaw_rad;
  const auto sigma = geometry::propagate(camera_, mount_, in, src);
  if (!sigma || !loc->uav_from_target_ned_m.allFinite()) {
    raw.status = FixStatus::geometry;
    return;
  }
  raw.uav_ned_m = loc->uav_from_target_ned_m;
  raw.sigma_h_m = sigma->horizontal_m;
  raw.sigma_v_m = sigma->vertical_m;
  raw.available = true;
  raw.status = FixStatus::ok;
}

const FrameResult& Pipeline::process(const cv::Mat& grey, std::int64_t t_ns) {
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  FrameResult& r = result_;

  const AttitudeAt att = telemetry_.attitude_at(t_ns);
  const HeightAt baro = telemetry_.height_at(t_ns);
  r.attitude = att.attitude;
  r.attitude_ok = att.status == FixStatus::ok;
  const auto t1 = clock::now();

  // The detector's big/small choice (eq. 6) needs the current height: the last fix while
  // it is recent, else the barometer.
  double hint_m = -1.0;
  if (have_last_ && t_ns - last_t_ns_ <= smoother_.params().reset_after_loss_ns) {
    hint_m = last_height_m_;
  } else if (baro.fresh) {
    hint_m = baro.height_m;
  }
  const detector::Detection& det = detector_.detect(grey, hint_m);
  r.detection = &det;
  const auto t2 = clock::now();

  measure(det, att, baro);
  const auto t3 = clock::now();

  Measurement m;
  if (r.raw.available) {
    m.t_ns = t_ns;
    m.ned_m = r.raw.uav_ned_m;
    m.yaw_valid = r.raw.yaw_valid;
    m.yaw_rad = r.raw.yaw_rad;
  }
  const SmoothedState s = smoother_.update(t_ns, r.raw.available ? &m : nullptr);

  Fix& f = r.fix;
  f = Fix{};
  f.t_ns = t_ns;
  f.target = det.found ? det.target : TargetKind::none;
  f.mode = det.mode;
  f.score = det.score;
  switch (s.kind) {
    case SmoothedState::Kind::fresh: {
      f.valid = true;
      f.status = FixStatus::ok;
      f.uav_ned_m = s.ned_m;
      // While the step limit holds the output back, the distance still to go is an error.
      // It is a bias in one known direction, not noise spread over two axes: it enters the
      // per-axis σ whole, so that |error| stays within ~σ_h even when a fast flight makes
      // the output lag by metres (σ_h then tells the FC how far behind the fix is).
      const double lag_h_m = (s.ned_m.head<2>() - r.raw.uav_ned_m.head<2>()).norm();
      const double lag_v_m = std::abs(s.ned_m.z() - r.raw.uav_ned_m.z());
      f.sigma_h_m = std::hypot(r.raw.sigma_h_m, lag_h_m);
      f.sigma_v_m = std::hypot(r.raw.sigma_v_m, lag_v_m);
      const double lag_yaw_rad =
          s.yaw_valid && r.raw.yaw_valid ? std::abs(geometry::wrap_pi(s.yaw_rad - r.raw.yaw_rad)) : 0.0;
      f.sigma_yaw_rad = std::hypot(r.raw.sigma_yaw_rad, lag_yaw_rad);
      f.height_source = r.raw.height_source;
      // The detector's hint is the measured height, not the step-limited output: in a
      // fast descent the output lags, and a lagging hint would make the detector's size
      // check reject the (correctly) growing target.
      have_last_ = true;
      last_t_ns_ = t_ns;
      last_height_m_ = r.raw.height_m;
      last_sigma_h_m_ = f.sigma_h_m;
      last_sigma_v_m_ = f.sigma_v_m;
      last_sigma_yaw_rad_ = f.sigma_yaw_rad;
      last_source_ = f.height_source;
      break;
    }
    case SmoothedState::Kind::held: {
      // A held output is only as good as the distance the UAV may have flown since.
      const double age_s = static_cast<double>(s.age_ns) * 1e-9;
      f.valid = true;
      f.status = FixStatus::ok;
      f.uav_ned_m = s.ned_m;
      f.sigma_h_m = last_sigma_h_m_ + cfg_.smoothing.max_speed_m_s * age_s;
      f.sigma_v_m = last_sigma_v_m_ + cfg_.smoothing.max_speed_m_s * age_s;
      f.sigma_yaw_rad = last_sigma_yaw_rad_;
      f.height_source = last_source_;
      f.target = TargetKind::none;
      break;
    }
    case SmoothedState::Kind::implausible:
    case SmoothedState::Kind::acquiring:  // not yet confirmed: a consistency gate too
      f.valid = false;
      f.status = FixStatus::implausible;
      f.uav_ned_m = r.raw.uav_ned_m;
      f.sigma_h_m = r.raw.sigma_h_m;
      f.sigma_v_m = r.raw.sigma_v_m;
      f.sigma_yaw_rad = r.raw.sigma_yaw_rad;
      f.height_source = r.raw.height_source;
      break;
    case SmoothedState::Kind::none:
      f.valid = false;
      f.status = r.raw.status;
      break;
  }
  f.yaw_valid = f.valid ? s.yaw_valid : r.raw.yaw_valid;
  f.yaw_rad = f.valid ? s.yaw_rad : r.raw.yaw_rad;
  f.height_m = -f.uav_ned_m.z();
  const geometry::GeodeticPoint g = frame_.to_geodetic(f.uav_ned_m);
  f.lat_deg = g.lat_deg;
  f.lon_deg = g.lon_deg;
  f.alt_m = g.alt_m;
  const auto t4 = clock::now();

  r.timings.telemetry_ms = elapsed_ms(t0, t1);
  r.timings.detect_ms = elapsed_ms(t1, t2);
  r.timings.geometry_ms = elapsed_ms(t2, t3);
  r.timings.output_ms = elapsed_ms(t3, t4);
  r.timings.total_ms = elapsed_ms(t0, t4);
  return r;
}

}  // namespace tvp::pipeline
