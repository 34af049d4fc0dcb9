#pragma once
// The pipeline's configuration sections: [telemetry], [height], [smoothing] and
// [uncertainty], in the units of their keys (ms, s, deg: the unit is in the name). The
// pipeline converts them once, when it is built (telemetry_params, smoother_params in
// pipeline.hpp; UncertaintyConfig::sources). Each has its key list (visit_params, see
// tvp/core/params.hpp) and a validate() that throws tvp::ParamError naming the key.

#include "tvp/core/params.hpp"
#include "tvp/geometry/uncertainty.hpp"
#include "tvp/pipeline/smoother.hpp"
#include "tvp/pipeline/telemetry_buffer.hpp"

namespace tvp::pipeline {

/// Which yaw feeds the camera-ray rotation.
enum class YawSource : std::uint8_t {
  vision = 0,     ///< the heading measured from the target's angle (independent of the compass)
  telemetry = 1,  ///< the flight controller's yaw
};
inline constexpr Choice<YawSource> kYawSources[] = {{"vision", YawSource::vision},
                                                    {"telemetry", YawSource::telemetry}};
inline constexpr Choice<AttitudeMode> kAttitudeModes[] = {{"interpolate", AttitudeMode::interpolate},
                                                          {"latest", AttitudeMode::latest}};

/// [telemetry]: aligning flight-controller samples with the frames' exposure times.
struct TelemetryConfig {
  /// Attitude samples bracketing an exposure time further apart than this give no fix.
  double max_gap_ms = 100.0;
  /// Camera clock minus flight-controller clock after mapping: the attitude used for a
  /// frame stamped t is the one at t + latency_ms. Measure on the hardware.
  double latency_ms = 0.0;
  YawSource yaw_source = YawSource::vision;
  /// interpolate (slerp to the exposure time) or latest (newest sample before it; only to
  /// measure what interpolation gains).
  AttitudeMode attitude_mode = AttitudeMode::interpolate;
};

template <class V>
void visit_params(V& v, TelemetryConfig& t) {
  v.number("max_gap_ms", t.max_gap_ms, above(0.0));
  v.number("latency_ms", t.latency_ms, between(-1000.0, 1000.0));
  v.choice("yaw_source", t.yaw_source, kYawSources);
  v.choice("attitude_mode", t.attitude_mode, kAttitudeModes);
}

/// [height] mode.
enum class HeightMode : std::uint8_t {
  fused = 0,         ///< a filter over baro and vision at any height (HeightFilter)
  vision_below = 1,  ///< the paper's §1.2 rule: vision below vision_below_m, baro above
};
inline constexpr Choice<HeightMode> kHeightModes[] = {{"fused", HeightMode::fused},
                                                      {"vision_below", HeightMode::vision_below}};
inline constexpr Choice<SmoothingMode> kSmoothingModes[] = {{"predict", SmoothingMode::predict},
                                                            {"paper_step", SmoothingMode::paper_step}};

/// [height]: barometer and vision (the target's apparent size).
struct HeightConfig {
  /// fused: a filter over baro and vision at any height, estimating the baro's slow bias
  /// while the target is seen and keeping it when it is lost. vision_below: the paper's
  /// §1.2 rule, vision below vision_below_m, baro above (for comparison).
  HeightMode mode = HeightMode::fused;
  /// mode vision_below: vision height below this height, m.
  double vision_below_m = 40.0;
  /// The target must appear at least this large for its size to give the height, px.
  double vision_min_size_px = 24.0;
  /// A baro sample older than this at the exposure time is stale, ms.
  double baro_stale_ms = 500.0;
  /// mode fused: correlation time of the baro's slow error (a first-order Gauss–Markov
  /// bias whose σ is [uncertainty] baro_floor_m + baro_fraction · h), s.
  double baro_bias_time_s = 30.0;
  /// The part of that σ that is white noise per sample, fraction.
  double baro_white_fraction = 0.15;
  /// mode fused: white noise of the target's apparent size, px (vision height σ =
  /// h · vision_noise_px / size; mode vision_below uses [uncertainty] size_px).
  double vision_noise_px = 0.15;
  /// mode fused: systematic error of the apparent size that filtering cannot average out,
  /// px: adds h · vision_bias_px / size to the height's σ.
  double vision_bias_px = 0.1;
};

template <class V>
void visit_params(V& v, HeightConfig& h) {
  v.choice("mode", h.mode, kHeightModes);
  v.number("vision_below_m", h.vision_below_m, at_least(0.0));
  v.number("vision_min_size_px", h.vision_min_size_px, above(0.0));
  v.number("baro_stale_ms", h.baro_stale_ms, above(0.0));
  v.number("baro_bias_time_s", h.baro_bias_time_s, above(0.0));
  v.number("baro_white_fraction", h.baro_white_fraction, Range{0.0, 1.0, true, false});
  v.number("vision_noise_px", h.vision_noise_px, above(0.0));
  v.number("vision_bias_px", h.vision_bias_px, at_least(0.0));
}

/// [smoothing]: limit how far the output may move per update (paper §3.4) — in mode
/// predict applied to the innovation after a prediction (heading by the FC's yaw change,
/// position by a constant-velocity Kalman filter), limits in physical rates; in mode
/// paper_step as the paper's plain per-frame step (for comparison).
struct SmoothingConfig {
  SmoothingMode mode = SmoothingMode::predict;
  /// mode paper_step: largest output step per frame, m, m, deg.
  double step_h_m = 0.4;
  double step_v_m = 0.4;
  double step_yaw_deg = 3.0;
  /// mode predict: σ of the UAV's velocity change over one second (white-noise
  /// acceleration), horizontal and vertical, m/s.
  double velocity_change_h_m_s = 2.0;
  double velocity_change_v_m_s = 1.0;
  /// mode predict: the output may move away from its prediction by at most this speed, m/s.
  double max_correction_h_m_s = 5.0;
  double max_correction_v_m_s = 3.0;
  /// mode predict, heading: σ of the change of the FC yaw's error over one second (a
  /// random walk), deg; relative error of the FC's yaw change (gyro scale factor); white
  /// noise of the FC's yaw at one instant, deg; largest correction rate, deg/s.
  double fc_yaw_drift_deg = 0.05;
  double fc_yaw_scale_error = 0.01;
  double fc_yaw_noise_deg = 0.02;
  double max_yaw_correction_deg_s = 10.0;
  /// A target lost longer than this restarts the smoother at the next measurement.
  double reset_after_loss_s = 0.5;
  /// The last output stays valid this long after the target is lost (then invalid).
  double hold_s = 0.2;
  /// Consistency gate: a measured horizontal jump beyond max_speed_m_s · Δt + gate_margin_m
  /// from the last accepted measurement is implausible (not valid) ...
  double max_speed_m_s = 20.0;
  double gate_margin_m = 2.0;
  /// ... until this many consecutive measurements agree with each other: then it is a
  /// re-acquisition and the smoother restarts there.
  int confirm_frames = 3;
  /// After a (re)acquisition the fix becomes valid at the acquire_frames-th consistent
  /// measurement (1 = at once; 2–3 guard against a single false detection).
  int acquire_frames = 1;
};

template <class V>
void visit_params(V& v, SmoothingConfig& m) {
  v.choice("mode", m.mode, kSmoothingModes);
  v.number("step_h_m", m.step_h_m, above(0.0));
  v.number("step_v_m", m.step_v_m, above(0.0));
  v.number("step_yaw_deg", m.step_yaw_deg, Range{0.0, 180.0, true, false});
  v.number("velocity_change_h_m_s", m.velocity_change_h_m_s, above(0.0));
  v.number("velocity_change_v_m_s", m.velocity_change_v_m_s, above(0.0));
  v.number("max_correction_h_m_s", m.max_correction_h_m_s, above(0.0));
  v.number("max_correction_v_m_s", m.max_correction_v_m_s, above(0.0));
  v.number("fc_yaw_drift_deg", m.fc_yaw_drift_deg, above(0.0));
  v.number("fc_yaw_scale_error", m.fc_yaw_scale_error, between(0.0, 1.0));
  v.number("fc_yaw_noise_deg", m.fc_yaw_noise_deg, at_least(0.0));
  v.number("max_yaw_correction_deg_s", m.max_yaw_correction_deg_s, above(0.0));
  v.number("reset_after_loss_s", m.reset_after_loss_s, at_least(0.0));
  v.number("hold_s", m.hold_s, at_least(0.0));
  v.number("max_speed_m_s", m.max_speed_m_s, above(0.0));
  v.number("gate_margin_m", m.gate_margin_m, at_least(0.0));
  v.integer("confirm_frames", m.confirm_frames, IntRange{1, 1000});
  v.integer("acquire_frames", m.acquire_frames, IntRange{1, 1000});
}

/// [uncertainty]: 1-σ error sources propagated into each fix (paper §4).
struct UncertaintyConfig {
  double attitude_deg = 0.2;
  double yaw_deg = 0.5;
  double mount_deg = 0.1;
  double pixel_px = 1.0;
  /// Barometric height σ = baro_floor_m + baro_fraction · height.
  double baro_floor_m = 0.03;
  double baro_fraction = 0.045;
  /// σ of the detector's apparent size, for the vision height σ = h · σ_size / size.
  double size_px = 1.0;
  /// σ of the detector's target angle times the target's apparent side, deg·px: the
  /// heading's σ is target_angle_deg_px / size_px (the edges' noise averages out over a
  /// larger target), combined with mount_deg for the camera's yaw misalignment.
  double target_angle_deg_px = 12.0;
  /// Systematic part of the target angle's error, deg·px per unit of correlation-score
  /// deficit (how far the score falls below detector::clean_score). A shadow band over
  /// part of a small target (a mast, the tether) still biases the angle by up to ~50
  /// deg·px / size after the detector's clipped pose refinement, and lowers the score
  /// (`eval_detector --band-frames`, src/detector/README.md); the band is fixed over a
  /// hover, so the heading filter cannot average it out: it stays in the output's σ.
  double target_angle_score_deg_px = 2000.0;

  /// The geometric sources in radians and pixels (height_m is set per fix by the pipeline).
  geometry::ErrorSources sources() const noexcept;
};

template <class V>
void visit_params(V& v, UncertaintyConfig& u) {
  v.number("attitude_deg", u.attitude_deg, at_least(0.0));
  v.number("yaw_deg", u.yaw_deg, at_least(0.0));
  v.number("mount_deg", u.mount_deg, at_least(0.0));
  v.number("pixel_px", u.pixel_px, at_least(0.0));
  v.number("baro_floor_m", u.baro_floor_m, at_least(0.0));
  v.number("baro_fraction", u.baro_fraction, at_least(0.0));
  v.number("size_px", u.size_px, at_least(0.0));
  v.number("target_angle_deg_px", u.target_angle_deg_px, at_least(0.0));
  v.number("target_angle_score_deg_px", u.target_angle_score_deg_px, at_least(0.0));
}

/// Each throws tvp::ParamError naming the key of its section.
void validate(const TelemetryConfig& config);
void validate(const HeightConfig& config);
void validate(const SmoothingConfig& config);
void validate(const UncertaintyConfig& config);

}  // namespace tvp::pipeline
