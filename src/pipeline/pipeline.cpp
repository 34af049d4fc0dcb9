#include "tvp/pipeline/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include "tvp/geometry/locate.hpp"
#include "tvp/geometry/uncertainty.hpp"

namespace tvp::pipeline {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
// Time constant of the held angle bias (Pipeline::angle_bias_rad_), s.
constexpr double kAngleBiasHoldS = 2.0;

std::int64_t ms_to_ns(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }
std::int64_t s_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

double elapsed_ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// How far a detection's correlation score falls below a clean target's: a shadow band
// over part of the target, a worn or dirty print or ground inside the disc lower it, and
// bias the angle (src/detector/README.md, part F).
double score_deficit(double score, double size_px) {
  return std::isfinite(score) ? std::max(0.0, detector::clean_score(size_px) - score) : 0.0;
}

}  // namespace

SmootherParams smoother_params(const SmoothingConfig& s) {
  SmootherParams p;
  p.mode = s.mode;
  p.step_h_m = s.step_h_m;
  p.step_v_m = s.step_v_m;
  p.step_yaw_rad = s.step_yaw_deg * kDegToRad;
  p.velocity_change_h_m_s = s.velocity_change_h_m_s;
  p.velocity_change_v_m_s = s.velocity_change_v_m_s;
  p.max_correction_h_m_s = s.max_correction_h_m_s;
  p.max_correction_v_m_s = s.max_correction_v_m_s;
  p.reset_after_loss_ns = s_to_ns(s.reset_after_loss_s);
  p.hold_ns = s_to_ns(s.hold_s);
  p.max_speed_m_s = s.max_speed_m_s;
  p.gate_margin_m = s.gate_margin_m;
  p.confirm_frames = s.confirm_frames;
  p.acquire_frames = s.acquire_frames;
  return p;
}

HeadingFilterParams heading_filter_params(const SmoothingConfig& s) {
  HeadingFilterParams p;
  p.fc_drift_rad = s.fc_yaw_drift_deg * kDegToRad;
  p.fc_scale_error = s.fc_yaw_scale_error;
  p.fc_noise_rad = s.fc_yaw_noise_deg * kDegToRad;
  p.max_correction_rad_s = s.max_yaw_correction_deg_s * kDegToRad;
  return p;
}

HeightFilterParams height_filter_params(const SmoothingConfig& smoothing, const HeightConfig& height,
                                        const UncertaintyConfig& uncertainty) {
  HeightFilterParams p;
  p.velocity_change_m_s = smoothing.velocity_change_v_m_s;
  p.max_correction_m_s = smoothing.max_correction_v_m_s;
  p.baro_floor_m = uncertainty.baro_floor_m;
  p.baro_fraction = uncertainty.baro_fraction;
  p.baro_bias_time_s = height.baro_bias_time_s;
  p.baro_white_fraction = height.baro_white_fraction;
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

namespace {

template <class Params>
Params validated(Params p) {
  p.validate();
  return p;
}

}  // namespace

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
      smoother_(validated(smoother_params(cfg.smoothing))),
      predict_(cfg.smoothing.mode == SmoothingMode::predict),
      fused_height_(cfg.height.mode == HeightMode::fused),
      heading_(validated(heading_filter_params(cfg.smoothing))),
      height_(validated(height_filter_params(cfg.smoothing, cfg.height, cfg.uncertainty))) {}

void Pipeline::reset() {
  detector_.reset();
  smoother_.reset();
  heading_.reset();
  height_.reset();
  telemetry_.clear();
  have_last_ = false;
  have_vision_bias_ = false;
  angle_bias_rad_ = 0.0;
}

bool Pipeline::locate(const detector::Detection& det, const geometry::Attitude& a, double height_m,
                      double sigma_height_m, double sigma_yaw_rad, Sigmas sigmas, Located& out) const {
  const geometry::LocateInput in{det.centre_px, a, height_m};
  const auto loc = geometry::locate(camera_, mount_, in);
  if (!loc || !loc->uav_from_target_ned_m.allFinite()) return false;
  out.ned_m = loc->uav_from_target_ned_m;
  if (sigmas == Sigmas::none) return true;
  geometry::ErrorSources src = sources_;
  src.height_m = sigma_height_m;
  src.yaw_rad = sigma_yaw_rad;
  const auto sigma = geometry::propagate(camera_, mount_, in, src);
  if (!sigma) return false;
  out.sigma_h_m = sigma->horizontal_m;
  out.sigma_v_m = sigma->vertical_m;
  out.white_h_m = 0.0;
  if (sigmas == Sigmas::total_and_white) {
    // The detector's pixel noise is the part of σ that changes from frame to frame and
    // averages out; the rest (attitude bias, mount, the filtered height and heading) does not.
    geometry::ErrorSources white;
    white.pixel_px = sources_.pixel_px;
    const auto w = geometry::propagate(camera_, mount_, in, white);
    if (!w) return false;
    out.white_h_m = w->horizontal_m;
  }
  return true;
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
  const double size_px = std::max(det.size_px, 1.0);
  raw.sigma_angle_rad = cfg_.uncertainty.target_angle_deg_px / size_px * kDegToRad;
  raw.angle_bias_rad = cfg_.uncertainty.target_angle_score_deg_px * score_deficit(det.score, size_px) / size_px * kDegToRad;
  raw.sigma_yaw_rad =
      std::hypot(raw.sigma_angle_rad, raw.angle_bias_rad, cfg_.uncertainty.mount_deg * kDegToRad);
  if (vision_yaw_ && raw.yaw_valid) a.yaw_rad = raw.yaw_rad;

  // Height (§1.2): the barometer drifts by metres, the target's apparent size gives a
  // relative error of σ_size / size.
  std::optional<double> vision_h;
  if (det.size_px >= cfg_.height.vision_min_size_px) {
    vision_h = geometry::vision_height(camera_, mount_, a, det.centre_px, det.size_px,
                                       target::side_m(cfg_.target, det.target));
  }
  if (vision_h && std::isfinite(*vision_h) && *vision_h > 0.0) {
    raw.vision_height = true;
    raw.vision_height_m = *vision_h;
    raw.vision_sigma_m = *vision_h * cfg_.height.vision_noise_px / det.size_px;
    raw.vision_bias_m = *vision_h * cfg_.height.vision_bias_px / det.size_px;
  }
  double sigma_height_m = 0.0;
  // The measured height: vision whenever the target gives one (mode fused; the filter
  // combines it with the baro later), below vision_below_m in mode vision_below (§1.2),
  // or when the baro is stale; else the baro.
  const bool use_vision = raw.vision_height && (fused_height_ || *vision_h < cfg_.height.vision_below_m || !baro.fresh);
  if (use_vision) {
    raw.height_m = *vision_h;
    raw.height_source = HeightSource::vision;
    sigma_height_m = fused_height_ ? std::hypot(raw.vision_sigma_m, raw.vision_bias_m)
                                   : *vision_h * cfg_.uncertainty.size_px / det.size_px;
  } else if (baro.fresh && baro.height_m > 0.0) {
    raw.height_m = baro.height_m;
    raw.height_source = HeightSource::baro;
    sigma_height_m = cfg_.uncertainty.baro_floor_m + cfg_.uncertainty.baro_fraction * baro.height_m;
  } else {
    raw.status = FixStatus::no_height;
    return;
  }

  // With a filter the raw position only feeds the gate: its σ is needed only if the frame
  // is not finished with the filtered values (rejected, still acquiring), so it waits.
  raw_att_ = a;
  raw_sigma_height_m_ = sigma_height_m;
  raw_sigma_yaw_src_ = (vision_yaw_ && raw.yaw_valid) ? raw.sigma_yaw_rad : sources_.yaw_rad;
  raw_sigma_done_ = !(predict_ || fused_height_);
  Located loc;
  if (!locate(det, a, raw.height_m, sigma_height_m, raw_sigma_yaw_src_, raw_sigma_done_ ? Sigmas::total : Sigmas::none,
              loc)) {
    raw.status = FixStatus::geometry;
    return;
  }
  raw.uav_ned_m = loc.ned_m;
  // Not computed yet reads as NaN, never as a confident 0 (finish_raw_sigma() fills it in).
  raw.sigma_h_m = raw_sigma_done_ ? loc.sigma_h_m : std::numeric_limits<double>::quiet_NaN();
  raw.sigma_v_m = raw_sigma_done_ ? loc.sigma_v_m : std::numeric_limits<double>::quiet_NaN();
  raw.available = true;
  raw.status = FixStatus::ok;
}

void Pipeline::finish_raw_sigma(const detector::Detection& det) {
  if (raw_sigma_done_ || !result_.raw.available) return;
  raw_sigma_done_ = true;
  Located loc;
  if (locate(det, raw_att_, result_.raw.height_m, raw_sigma_height_m_, raw_sigma_yaw_src_, Sigmas::total, loc)) {
    result_.raw.sigma_h_m = loc.sigma_h_m;
    result_.raw.sigma_v_m = loc.sigma_v_m;
  } else {
    // The propagation failed where the position did not: the σ is unknown, so unbounded.
    result_.raw.sigma_h_m = std::numeric_limits<double>::infinity();
    result_.raw.sigma_v_m = std::numeric_limits<double>::infinity();
  }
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
  const RawMeasurement& raw = r.raw;

  // The consistency gate decides on the raw position whether this frame's target is the
  // one being followed; only then may the heading and height filters learn from it.
  Smoother::Verdict verdict = Smoother::Verdict::reject;
  if (raw.available) verdict = smoother_.check(t_ns, raw.uav_ned_m);
  const bool accepted = raw.available && verdict != Smoother::Verdict::reject;
  if (verdict == Smoother::Verdict::reacquire) {
    // The earlier lock was a false one: what the filters learned from it is void.
    heading_.reset();
    height_.reset();
    have_vision_bias_ = false;
  }

  // Height filter: every frame, with the fresh baro and an accepted vision height.
  HeightEstimate hest;
  if (fused_height_) {
    const double* baro_m = (baro.fresh && baro.height_m > 0.0) ? &baro.height_m : nullptr;
    const double* vision_m = (accepted && raw.vision_height) ? &raw.vision_height_m : nullptr;
    hest = height_.update(t_ns, baro_m, vision_m, raw.vision_sigma_m);
    if (vision_m != nullptr) {
      have_vision_bias_ = true;
      vision_bias_t_ns_ = t_ns;
      vision_bias_m_ = raw.vision_bias_m;
    }
    if (have_vision_bias_ && t_ns - vision_bias_t_ns_ > s_to_ns(cfg_.height.baro_bias_time_s)) have_vision_bias_ = false;
  }
  // Heading filter: the FC's yaw change between the exposure times, corrected by the
  // vision heading of accepted frames.
  HeadingEstimate hd;
  if (predict_ && r.attitude_ok) {
    hd = (accepted && raw.yaw_valid)
             ? heading_.update(t_ns, att.attitude.yaw_rad, raw.yaw_rad, std::hypot(raw.sigma_angle_rad, raw.angle_bias_rad))
             : heading_.predict(t_ns, att.attitude.yaw_rad);
  }
  if (accepted && raw.yaw_valid) {
    // The bias is a property of the scene (a band lies over the target for as long as
    // the UAV hovers), its estimate from one frame's score is noisy: held at its peak,
    // decaying with kAngleBiasHoldS, so that one good score does not clear it.
    const double decay =
        angle_bias_rad_ > 0.0 ? std::exp(-static_cast<double>(t_ns - angle_bias_t_ns_) * 1e-9 / kAngleBiasHoldS) : 0.0;
    angle_bias_rad_ = std::max(raw.angle_bias_rad, angle_bias_rad_ * decay);
    angle_bias_t_ns_ = t_ns;
  }
  // The filter averages the angle's white noise, not its bias: that stays in the σ.
  // σ of the heading that no filtering reduces: the mount's yaw and the angle's bias.
  const double yaw_floor_rad = std::hypot(cfg_.uncertainty.mount_deg * kDegToRad, predict_ ? angle_bias_rad_ : 0.0);
  const double vision_bias_now_m = have_vision_bias_ ? vision_bias_m_ : 0.0;

  // The finished measurement: with the filtered heading in the ray (yaw_source = vision)
  // and the filtered height, so that their noise does not reach the position.
  Measurement m;
  double sigma_h_total_m = raw.sigma_h_m, sigma_v_total_m = raw.sigma_v_m, sigma_yaw_m_rad = raw.sigma_yaw_rad;
  bool measured = accepted;
  if (accepted) {
    m.t_ns = t_ns;
    m.ned_m = raw.uav_ned_m;
    m.yaw_valid = raw.yaw_valid;
    m.yaw_rad = raw.yaw_rad;
    const bool filtered_yaw = predict_ && hd.valid;
    const bool filtered_height = fused_height_ && hest.valid && hest.height_m > 0.0;
    if (filtered_yaw) {
      m.yaw_valid = true;
      m.yaw_rad = hd.yaw_rad;
      sigma_yaw_m_rad = std::hypot(hd.sigma_rad, yaw_floor_rad);
    }
    if (filtered_yaw || filtered_height || predict_) {
      geometry::Attitude a = att.attitude;
      double sigma_yaw_src = sources_.yaw_rad;
      if (vision_yaw_ && m.yaw_valid) {
        a.yaw_rad = m.yaw_rad;
        sigma_yaw_src = sigma_yaw_m_rad;
      }
      const double h = filtered_height ? hest.height_m : raw.height_m;
      double sigma_height_m = 0.0;
      if (filtered_height) {
        sigma_height_m = std::hypot(hest.sigma_m, vision_bias_now_m);
      } else if (raw.height_source == HeightSource::vision) {
        sigma_height_m = fused_height_ ? std::hypot(raw.vision_sigma_m, raw.vision_bias_m)
                                       : raw.height_m * cfg_.uncertainty.size_px / det.size_px;
      } else {
        sigma_height_m = cfg_.uncertainty.baro_floor_m + cfg_.uncertainty.baro_fraction * raw.height_m;
      }
      Located loc;
      if (locate(det, a, h, sigma_height_m, sigma_yaw_src, predict_ ? Sigmas::total_and_white : Sigmas::total, loc)) {
        m.ned_m = loc.ned_m;
        sigma_h_total_m = loc.sigma_h_m;
        sigma_v_total_m = loc.sigma_v_m;
        m.white_sigma_h_m = loc.white_h_m;
        m.down_filtered = filtered_height;
        if (!filtered_height) {
          // vision_below in mode predict: vision is white noise, the baro mostly a bias.
          m.white_sigma_v_m = raw.height_source == HeightSource::vision
                                  ? sigma_height_m
                                  : cfg_.height.baro_white_fraction * sigma_height_m;
        }
      } else {
        measured = false;  // the filtered values put the ray off the plane: no measurement
      }
    } else {
      // Nothing filtered this frame (paper_step with the height filter not started yet):
      // the raw measurement is the measurement, with its σ.
      finish_raw_sigma(det);
      sigma_h_total_m = raw.sigma_h_m;
      sigma_v_total_m = raw.sigma_v_m;
      if (!std::isfinite(sigma_h_total_m) || !std::isfinite(sigma_v_total_m)) measured = false;
    }
  }
  // Frames that are not finished with the filtered values report the raw σ.
  if (!measured) finish_raw_sigma(det);
  const auto t3 = clock::now();

  SmoothedState s;
  if (measured) {
    s = smoother_.update(t_ns, m, verdict);
  } else if (raw.available && verdict == Smoother::Verdict::reject) {
    s = smoother_.update(t_ns, m, verdict);
  } else {
    s = smoother_.update(t_ns, nullptr);
  }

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
      if (predict_) {
        // The filter averaged the white part of the measurement's σ (its own σ includes
        // the prediction error and any withheld correction); the correlated part
        // (attitude bias, mount, filtered height and heading) is the measurement's.
        const double corr_h2 = std::max(0.0, sigma_h_total_m * sigma_h_total_m - m.white_sigma_h_m * m.white_sigma_h_m);
        f.sigma_h_m = std::sqrt(corr_h2 + s.sigma_h_m * s.sigma_h_m);
        if (m.down_filtered) {
          f.sigma_v_m = sigma_v_total_m;  // the height filter's σ, propagated
        } else {
          const double corr_v2 =
              std::max(0.0, sigma_v_total_m * sigma_v_total_m - m.white_sigma_v_m * m.white_sigma_v_m);
          f.sigma_v_m = std::sqrt(corr_v2 + s.sigma_v_m * s.sigma_v_m);
        }
        f.sigma_yaw_rad = sigma_yaw_m_rad;
      } else {
        // While the step limit holds the output back, the distance still to go is an
        // error. It is a bias in one known direction, not noise spread over two axes: it
        // enters the per-axis σ whole, so that |error| stays within ~σ_h even when a fast
        // flight makes the output lag by metres (σ_h then tells the FC how far behind the
        // fix is).
        f.sigma_h_m = std::hypot(sigma_h_total_m, s.sigma_h_m);
        f.sigma_v_m = std::hypot(sigma_v_total_m, s.sigma_v_m);
        f.sigma_yaw_rad = std::hypot(sigma_yaw_m_rad, s.lag_yaw_rad);
      }
      f.height_source = raw.height_source;
      // The detector's hint is the measured height, not the filtered output: in a fast
      // descent a lagging hint would make the detector's size check reject the
      // (correctly) growing target.
      have_last_ = true;
      last_t_ns_ = t_ns;
      last_height_m_ = raw.height_m;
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
      if (hd.valid) {
        // The heading goes on with the FC's yaw change.
        s.yaw_valid = true;
        s.yaw_rad = hd.yaw_rad;
        f.sigma_yaw_rad = std::hypot(hd.sigma_rad, yaw_floor_rad);
      }
      f.height_source = last_source_;
      f.target = TargetKind::none;
      break;
    }
    case SmoothedState::Kind::implausible:
    case SmoothedState::Kind::acquiring:  // not yet confirmed: a consistency gate too
      finish_raw_sigma(det);
      f.valid = false;
      f.status = FixStatus::implausible;
      f.uav_ned_m = raw.uav_ned_m;
      f.sigma_h_m = raw.sigma_h_m;
      f.sigma_v_m = raw.sigma_v_m;
      f.sigma_yaw_rad = raw.sigma_yaw_rad;
      f.height_source = raw.height_source;
      break;
    case SmoothedState::Kind::none:
      f.valid = false;
      f.status = raw.status;
      break;
  }
  f.yaw_valid = f.valid ? s.yaw_valid : raw.yaw_valid;
  f.yaw_rad = f.valid ? s.yaw_rad : raw.yaw_rad;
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
