#pragma once
// Flights for the renderer: continuous pose trajectories (scenarios), frame timestamps,
// flight-controller telemetry with the paper's error model (§4), auto-exposure gain and
// the exact truth of each frame.
//
// Time: a flight's own time t_s starts at 0; on the monotonic clock it is
// t_ns = t0_ns + t_s·1e9 (TimingSpec::t0_ns).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tvp/geometry/camera.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/sim/renderer.hpp"

namespace tvp::sim {

/// A continuous flight: the UAV's pose at any time. Outside [0, duration] the planned
/// path holds its end points; the small random motion keeps going (telemetry starts
/// before the first frame and ends after the last).
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual Pose pose(double t_s) const = 0;
  virtual double duration_s() const noexcept = 0;
};

enum class ScenarioKind : std::uint8_t {
  hover,      ///< hold a height (optionally rocking) with slow drift
  landing,    ///< descend from start_height_m to end_height_m
  leave,      ///< hover, then fly far enough sideways that the target leaves the image, and back
  no_target,  ///< hover over a scene without the target
  keyframes,  ///< a path from a keyframe CSV, linearly interpolated
  climb,      ///< hover, climb or descend to end_height_m at climb_rate_m_s, hover, back to start_height_m
  handoff,    ///< hover low and drift so that the big target leaves the image while the small one stays in it
};
std::optional<ScenarioKind> scenario_from_string(std::string_view s) noexcept;
std::string_view to_string(ScenarioKind k) noexcept;

struct ScenarioSpec {
  ScenarioKind kind = ScenarioKind::hover;
  double duration_s = 10.0;
  double height_m = 220.0;  ///< hover, leave, no_target: UAV centre of mass above the target
  double start_height_m = 60.0, end_height_m = 0.3;  ///< landing
  double yaw_deg = 30.0;                              ///< initial heading
  /// Extra rocking in roll and pitch (a gusty tether): amplitude and frequency.
  double rock_amplitude_deg = 0.0, rock_hz = 0.5;
  /// Scale of the slow random drift of position and attitude (0 = none, 1 = default).
  double drift_scale = 1.0;
  std::string keyframes_path;  ///< keyframes: CSV t_s,north_m,east_m,down_m,roll_deg,pitch_deg,yaw_deg
  std::uint64_t seed = 1;

  /// Yaw sweeps added to hover, landing, leave, climb and handoff (0 = none): from
  /// yaw_sweep_start_s on, the planned yaw swings by yaw_sweep_deg (signed: the first sweep's
  /// direction) and back again, over and over, with yaw_dwell_s between sweeps; each sweep
  /// accelerates at yaw_accel_deg_s2 up to yaw_rate_deg_s and brakes the same way (a
  /// trapezoidal rate profile, as a multicopter's yaw controller with rate and acceleration
  /// limits flies it; ArduPilot's defaults are ~200°/s and ~270°/s²).
  double yaw_sweep_deg = 0.0;
  double yaw_rate_deg_s = 90.0;
  double yaw_accel_deg_s2 = 270.0;
  double yaw_dwell_s = 1.0;
  double yaw_sweep_start_s = 1.0;

  /// climb: from start_height_m to end_height_m (up or down) at climb_rate_m_s with
  /// climb_accel_m_s2, starting at 15 % of the flight; back to start_height_m from 55 %.
  /// Each move must fit into 35 % of the flight (else make_trajectory throws).
  double climb_rate_m_s = 4.0;
  double climb_accel_m_s2 = 2.0;

  /// handoff: hover at height_m; from 20 % of the flight the UAV flies horizontally at
  /// handoff_speed_m_s (accelerating at handoff_accel_m_s2) so that the target moves
  /// towards the image border in the image direction handoff_dir_deg (0 = image up, 90 =
  /// image right, as the detector's target angle), until the small target's circumscribed
  /// circle is handoff_margin_px from that border (the big target is then cut by the border
  /// or out of the image); it stays handoff_hold_s and comes back the same way. The path is
  /// planned for a level camera; the drift, tilt and wander of every scenario come on top,
  /// so the margin must cover them (or use drift_scale 0).
  double handoff_speed_m_s = 1.0;
  double handoff_accel_m_s2 = 1.0;
  double handoff_dir_deg = 90.0;
  double handoff_margin_px = 24.0;
  double handoff_hold_s = 2.0;
  /// The small target's printed side, metres (handoff: how close to the border it may go).
  double small_target_size_m = 0.16;
};

/// A rest-to-rest move over distance (> 0) with a trapezoidal speed profile: accelerate at
/// accel up to speed, cruise, brake at accel (a triangle when the distance is too short to
/// reach the speed).
struct TrapezoidMove {
  double distance = 0.0, speed = 1.0, accel = 1.0;
  double duration_s() const noexcept;
  /// Distance covered t_s after the start, clamped to [0, distance].
  double at(double t_s) const noexcept;
};

/// Builds the scenario's trajectory. camera is needed by `leave` and `handoff` (how far is
/// out of view).
/// Throws std::runtime_error naming the keyframe file (line, column) when it is invalid.
std::unique_ptr<Trajectory> make_trajectory(const ScenarioSpec& spec, const geometry::CameraModel& camera);

/// Keyframes CSV (strictly increasing t_s, at least one row). Yaw is interpolated along
/// the shorter way round.
std::unique_ptr<Trajectory> load_keyframes(const std::string& path);

struct TimingSpec {
  double fps = 30.0;
  std::int64_t t0_ns = 1'000'000'000;  ///< monotonic time of the flight's t_s = 0
  double frame_jitter_ms = 0.2;        ///< σ of the exposure-midpoint jitter (clipped at 3σ)
  double exposure_ms = 4.0;            ///< for the motion blur
  double attitude_hz = 50.0;
  double baro_hz = 20.0;
  /// Telemetry starts this long before the first frame and ends this long after the last.
  double telemetry_margin_s = 0.5;
  /// The flight controller's samples arrive stamped this much later than the instant they
  /// describe (a transport/mapping delay the pipeline's [telemetry] latency_ms must undo).
  double telemetry_latency_ms = 0.0;
  /// Intervals of flight time [start_s, start_s + duration_s) with no attitude samples (a
  /// serial link dropout), for testing the telemetry-gap handling.
  struct Gap {
    double start_s, duration_s;
  };
  std::vector<Gap> attitude_gaps;
  /// Probability that a frame is lost (the camera drops it; frames.csv skips its slot).
  double frame_drop_probability = 0.0;
};

/// Exposure midpoints of the floor(duration·fps) frame slots that are not dropped, strictly
/// increasing.
std::vector<std::int64_t> frame_times_ns(const TimingSpec& timing, double duration_s, std::uint64_t seed);

/// The paper's flight-controller errors (§4 tables 1–5: attitude ±0.2°, barometer ±10 m at
/// 220–320 m and ±0.03 m at 1 m), modelled as hard bounds:
///   attitude, each axis: a constant bias uniform in ±attitude_bias_max_deg, plus a slow
///   wander (sum of sinusoids, periods 7–40 s) of amplitude attitude_wander_deg, plus white
///   noise uniform in ±attitude_white_deg; the defaults sum to the ±0.2° bound.
///   barometer: error = bound(h)·(0.8·slow(t) + 0.2·white), slow(t) ∈ [−1, 1] a sum of
///   sinusoids (periods 20–120 s), white uniform in [−1, 1], and bound(h) linear from
///   baro_bound_1m_m at 1 m to baro_bound_high_m at 220 m, held beyond either end.
struct TelemetryNoise {
  bool enabled = true;  ///< false: exact telemetry (--noise-model none)
  double attitude_bias_max_deg = 0.15;
  double attitude_wander_deg = 0.03;
  double attitude_white_deg = 0.02;
  double baro_bound_1m_m = 0.03;
  double baro_bound_high_m = 10.0;
  double baro_high_m = 220.0;
  double baro_white_fraction = 0.2;
  /// The FC's yaw error growing at this rate, deg/s, from the first sample (a compass
  /// pulled by the tether's current, a gyro bias the FC's estimator does not see); on top
  /// of the above, and also with enabled false. 0 = none.
  double yaw_drift_deg_s = 0.0;
};
double baro_error_bound_m(const TelemetryNoise& noise, double height_m) noexcept;

/// Attitude at attitude_hz and barometric height (UAV centre of mass above the target
/// platform) at baro_hz, each stream with its own random phase, so neither is
/// synchronised with the frames; from first_frame_ns − margin to last_frame_ns + margin.
recording::TelemetryLog make_telemetry(const Trajectory& trajectory, const TimingSpec& timing,
                                       const TelemetryNoise& noise, std::int64_t first_frame_ns,
                                       std::int64_t last_frame_ns, std::uint64_t seed);

/// Auto-exposure: steps by 0.8–1.25× every 4–12 s, settling over 0.3 s, on top of a slow
/// ±8 % light change (clouds); 1 everywhere when disabled.
class GainSchedule {
 public:
  GainSchedule(double duration_s, bool enabled, std::uint64_t seed);
  double gain(double t_s) const noexcept;

 private:
  struct Step {
    double t_s, factor;
  };
  std::vector<Step> steps_;
  double cloud_phase_ = 0.0;
  bool enabled_ = false;
};

/// The exact truth of a frame: pose, WGS84 position, and the target's projection.
recording::TruthRow truth_row(std::int64_t t_ns, const Pose& pose, const geometry::CameraModel& camera,
                              const geometry::Mount& mount, const geometry::LocalFrame& frame,
                              const TargetPlacement& target);

}  // namespace tvp::sim
