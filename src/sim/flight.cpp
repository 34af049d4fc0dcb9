#include "tvp/sim/flight.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "tvp/geometry/locate.hpp"
#include "tvp/recording/csv.hpp"
#include "tvp/sim/random.hpp"

namespace tvp::sim {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kGravity_m_s2 = 9.81;

// A smooth, bounded random signal: Σ a_i·sin(2π t / T_i + φ_i) with Σ a_i = 1, so its
// value is in [−1, 1]; periods drawn in [period_min_s, period_max_s].
class Wander {
 public:
  Wander() = default;
  Wander(Rng& rng, double period_min_s, double period_max_s) {
    double sum = 0.0;
    for (auto& c : c_) {
      c.omega = 2.0 * M_PI / rng.uniform(period_min_s, period_max_s);
      c.phase = rng.uniform(0.0, 2.0 * M_PI);
      c.amp = rng.uniform(0.3, 1.0);
      sum += c.amp;
    }
    for (auto& c : c_) c.amp /= sum;
  }
  double value(double t) const noexcept {
    double v = 0.0;
    for (const auto& c : c_) v += c.amp * std::sin(c.omega * t + c.phase);
    return v;
  }
  double second_derivative(double t) const noexcept {
    double v = 0.0;
    for (const auto& c : c_) v -= c.amp * c.omega * c.omega * std::sin(c.omega * t + c.phase);
    return v;
  }

 private:
  struct Component {
    double omega = 0.0, phase = 0.0, amp = 0.0;
  };
  Component c_[3];
};

// The random part every scenario shares: horizontal drift and height wobble scaling
// with height (a tethered UAV holds position worse high up), the tilt a multicopter
// needs to produce the drift's acceleration, small attitude oscillations, slow yaw wander
// and optional rocking.
class Motion {
 public:
  Motion(const ScenarioSpec& spec, Rng& rng)
      : scale_(spec.drift_scale),
        rock_amp_rad_(spec.rock_amplitude_deg * kDeg),
        rock_omega_(2.0 * M_PI * spec.rock_hz),
        north_(rng, 25.0, 70.0),
        east_(rng, 25.0, 70.0),
        up_(rng, 10.0, 40.0),
        roll_(rng, 0.7, 3.0),
        pitch_(rng, 0.7, 3.0),
        yaw_(rng, 20.0, 60.0),
        rock_phase_(rng.uniform(0.0, 2.0 * M_PI)) {}

  // Adds the motion to a planned pose at height height_m (> 0).
  Pose apply(const Pose& planned, double height_m, double t) const noexcept {
    Pose p = planned;
    const double h = std::max(height_m, 0.0);
    // Drift amplitude: 2 cm + 1 % of the height horizontally, 1 cm + 0.3 % vertically
    // (2.2 m and 0.7 m at 220 m; 2 cm and 1 cm near the ground).
    const double a_h = scale_ * (0.02 + 0.01 * h);
    const double a_v = scale_ * (0.01 + 0.003 * h);
    p.uav_from_target_ned_m.x() += a_h * north_.value(t);
    p.uav_from_target_ned_m.y() += a_h * east_.value(t);
    p.uav_from_target_ned_m.z() += a_v * up_.value(t);
    const double acc_n = a_h * north_.second_derivative(t), acc_e = a_h * east_.second_derivative(t);
    const double yaw = p.attitude.yaw_rad + scale_ * 2.0 * kDeg * yaw_.value(t);
    // Tilt into the acceleration: forward acceleration needs nose down (negative pitch),
    // rightward acceleration needs right wing down (positive roll).
    const double acc_fwd = acc_n * std::cos(yaw) + acc_e * std::sin(yaw);
    const double acc_right = -acc_n * std::sin(yaw) + acc_e * std::cos(yaw);
    const double rock = rock_amp_rad_ * std::sin(rock_omega_ * t + rock_phase_);
    const double rock_p = rock_amp_rad_ * std::sin(rock_omega_ * t + rock_phase_ + 1.1);
    p.attitude.roll_rad += acc_right / kGravity_m_s2 + scale_ * 0.6 * kDeg * roll_.value(t) + rock;
    p.attitude.pitch_rad += -acc_fwd / kGravity_m_s2 + scale_ * 0.6 * kDeg * pitch_.value(t) + rock_p;
    p.attitude.yaw_rad = geometry::wrap_pi(yaw);
    return p;
  }

 private:
  double scale_, rock_amp_rad_, rock_omega_;
  Wander north_, east_, up_, roll_, pitch_, yaw_;
  double rock_phase_;
};

// Yaw sweeps (ScenarioSpec::yaw_sweep_*): 0 → A, dwell, A → 0, dwell, … from the start time.
class YawSweeps {
 public:
  explicit YawSweeps(const ScenarioSpec& s)
      : amp_rad_(s.yaw_sweep_deg * kDeg),
        move_{std::abs(s.yaw_sweep_deg) * kDeg, s.yaw_rate_deg_s * kDeg, s.yaw_accel_deg_s2 * kDeg},
        dwell_s_(s.yaw_dwell_s),
        start_s_(s.yaw_sweep_start_s) {}
  bool enabled() const noexcept { return amp_rad_ != 0.0; }
  double offset_rad(double t) const noexcept {
    if (!enabled() || t <= start_s_) return 0.0;
    const double period = move_.duration_s() + dwell_s_;
    const double tau = t - start_s_;
    const double k = std::floor(tau / period);
    const double f = move_.at(tau - k * period) / move_.distance;
    const bool outward = std::fmod(k, 2.0) == 0.0;
    return amp_rad_ * (outward ? f : 1.0 - f);
  }

 private:
  double amp_rad_;
  TrapezoidMove move_;
  double dwell_s_, start_s_;
};

// The planned heading: the initial yaw plus the sweeps (nothing is added without sweeps,
// so flights without them keep their exact values).
double planned_yaw_rad(const ScenarioSpec& spec, const YawSweeps& sweeps, double t) noexcept {
  const double yaw = spec.yaw_deg * kDeg;
  return sweeps.enabled() ? yaw + sweeps.offset_rad(t) : yaw;
}

// A pose straight above the target at height h with the planned heading, plus the motion
// every scenario shares.
Pose vertical_pose(const ScenarioSpec& spec, const YawSweeps& sweeps, const Motion& motion, double h, double t) noexcept {
  Pose p;
  p.uav_from_target_ned_m = {0.0, 0.0, -h};
  p.attitude.yaw_rad = planned_yaw_rad(spec, sweeps, t);
  return motion.apply(p, h, t);
}

// What the scenario trajectories share: the spec, the random motion (drawn first from the
// scenario's generator, so every flight keeps its draws) and the yaw sweeps.
class ScenarioTrajectory : public Trajectory {
 public:
  double duration_s() const noexcept override { return spec_.duration_s; }

 protected:
  ScenarioTrajectory(const ScenarioSpec& spec, Rng& rng) : spec_(spec), motion_(spec, rng), sweeps_(spec) {}
  ScenarioSpec spec_;
  Motion motion_;
  YawSweeps sweeps_;
};

class HoverTrajectory final : public ScenarioTrajectory {
 public:
  HoverTrajectory(const ScenarioSpec& spec, Rng& rng, double excursion_m)
      : ScenarioTrajectory(spec, rng), excursion_m_(excursion_m), dir_(rng.uniform(0.0, 2.0 * M_PI)) {}
  Pose pose(double t) const override {
    Pose p;
    p.uav_from_target_ned_m = {0.0, 0.0, -spec_.height_m};
    p.attitude.yaw_rad = planned_yaw_rad(spec_, sweeps_, t);
    if (excursion_m_ > 0.0) {
      // Leave episode: out between 30 % and 45 % of the flight, away until 55 %, back by
      // 70 %; raised-cosine ramps keep the speed continuous.
      const double s = std::clamp(t / spec_.duration_s, 0.0, 1.0);
      const auto ramp = [](double x) { return 0.5 - 0.5 * std::cos(M_PI * std::clamp(x, 0.0, 1.0)); };
      const double f = s < 0.5 ? ramp((s - 0.30) / 0.15) : 1.0 - ramp((s - 0.55) / 0.15);
      p.uav_from_target_ned_m.x() += f * excursion_m_ * std::cos(dir_);
      p.uav_from_target_ned_m.y() += f * excursion_m_ * std::sin(dir_);
    }
    return motion_.apply(p, spec_.height_m, t);
  }

 private:
  double excursion_m_, dir_;
};

class LandingTrajectory final : public ScenarioTrajectory {
 public:
  LandingTrajectory(const ScenarioSpec& spec, Rng& rng) : ScenarioTrajectory(spec, rng) {}
  // Descent rate proportional to height (fast high up, slow near the platform), reaching
  // end_height_m at the end: h = h1 + (h0 − h1)·(e^(−k s) − e^(−k)) / (1 − e^(−k)).
  double height(double t) const noexcept {
    constexpr double k = 5.0;
    const double s = std::clamp(t / spec_.duration_s, 0.0, 1.0);
    return spec_.end_height_m +
           (spec_.start_height_m - spec_.end_height_m) * (std::exp(-k * s) - std::exp(-k)) / (1.0 - std::exp(-k));
  }
  Pose pose(double t) const override { return vertical_pose(spec_, sweeps_, motion_, height(t), t); }
};

// Climb (or descent) from start_height_m to end_height_m and back, each a trapezoidal move.
class ClimbTrajectory final : public ScenarioTrajectory {
 public:
  static constexpr double kFirstMove = 0.15, kSecondMove = 0.55, kMoveShare = 0.35;
  ClimbTrajectory(const ScenarioSpec& spec, Rng& rng)
      : ScenarioTrajectory(spec, rng),
        move_{std::abs(spec.end_height_m - spec.start_height_m), spec.climb_rate_m_s, spec.climb_accel_m_s2},
        sign_(spec.end_height_m >= spec.start_height_m ? 1.0 : -1.0) {}
  double height(double t) const noexcept {
    const double out = move_.at(t - kFirstMove * spec_.duration_s);
    const double back = move_.at(t - kSecondMove * spec_.duration_s);
    return spec_.start_height_m + sign_ * (out - back);
  }
  Pose pose(double t) const override { return vertical_pose(spec_, sweeps_, motion_, height(t), t); }

 private:
  TrapezoidMove move_;
  double sign_;
};

// Border hand-off: out along a straight line until the small target nears the border,
// hold, back (ScenarioSpec::handoff_*).
class HandoffTrajectory final : public ScenarioTrajectory {
 public:
  static constexpr double kStart = 0.20;
  HandoffTrajectory(const ScenarioSpec& spec, Rng& rng, const Eigen::Vector2d& excursion_ne_m)
      : ScenarioTrajectory(spec, rng),
        dir_ne_(excursion_ne_m.normalized()),
        move_{excursion_ne_m.norm(), spec.handoff_speed_m_s, spec.handoff_accel_m_s2} {}
  double back_start_s() const noexcept { return kStart * spec_.duration_s + move_.duration_s() + spec_.handoff_hold_s; }
  double end_s() const noexcept { return back_start_s() + move_.duration_s(); }
  Pose pose(double t) const override {
    Pose p;
    const double d = move_.at(t - kStart * spec_.duration_s) - move_.at(t - back_start_s());
    p.uav_from_target_ned_m = {d * dir_ne_.x(), d * dir_ne_.y(), -spec_.height_m};
    p.attitude.yaw_rad = planned_yaw_rad(spec_, sweeps_, t);
    return motion_.apply(p, spec_.height_m, t);
  }

 private:
  Eigen::Vector2d dir_ne_;
  TrapezoidMove move_;
};

// Where the UAV must be (NED north/east from the target) for the target's centre to sit
// in image direction dir_deg at the farthest point where the small target's circumscribed
// circle keeps margin_px from the border: level camera, the spec's initial yaw.
Eigen::Vector2d handoff_excursion(const ScenarioSpec& spec, const geometry::CameraModel& camera) {
  const auto& K = camera.intrinsics();
  const double small_px = K.fx_px * spec.small_target_size_m / spec.height_m;
  const double keep_px = spec.handoff_margin_px + small_px * std::numbers::sqrt2 / 2.0;
  const double th = spec.handoff_dir_deg * kDeg;
  const Eigen::Vector2d d(std::sin(th), -std::cos(th));  // (u, v) image direction
  double s_px = std::numeric_limits<double>::infinity();
  const double room[2][2] = {{K.cx_px - keep_px, K.width_px - 1 - K.cx_px - keep_px},
                             {K.cy_px - keep_px, K.height_px - 1 - K.cy_px - keep_px}};
  for (int a = 0; a < 2; ++a) {
    if (std::abs(d[a]) < 1e-12) continue;
    s_px = std::min(s_px, (d[a] > 0 ? room[a][1] : room[a][0]) / std::abs(d[a]));
  }
  if (!(s_px > 0.0)) throw std::invalid_argument("handoff: the small target does not fit in the image at this height");
  // Target in body axes: image right = body right (u = cx + fx·y/h), image up = body
  // forward (v = cy − fy·x/h); the UAV is the opposite offset, rotated into NED by the yaw.
  const Eigen::Vector2d target_body(s_px * std::cos(th) * spec.height_m / K.fy_px,
                                    s_px * std::sin(th) * spec.height_m / K.fx_px);
  const double yaw = spec.yaw_deg * kDeg;
  const Eigen::Vector2d target_ne(std::cos(yaw) * target_body.x() - std::sin(yaw) * target_body.y(),
                                  std::sin(yaw) * target_body.x() + std::cos(yaw) * target_body.y());
  return -target_ne;
}

struct Keyframe {
  double t_s;
  Pose pose;
};

class KeyframeTrajectory final : public Trajectory {
 public:
  explicit KeyframeTrajectory(std::vector<Keyframe> k) : k_(std::move(k)) {}
  Pose pose(double t) const override {
    if (t <= k_.front().t_s) return k_.front().pose;
    if (t >= k_.back().t_s) return k_.back().pose;
    const auto it = std::upper_bound(k_.begin(), k_.end(), t, [](double x, const Keyframe& f) { return x < f.t_s; });
    const Keyframe& b = *it;
    const Keyframe& a = *(it - 1);
    const double w = (t - a.t_s) / (b.t_s - a.t_s);
    Pose p;
    p.uav_from_target_ned_m = a.pose.uav_from_target_ned_m + w * (b.pose.uav_from_target_ned_m - a.pose.uav_from_target_ned_m);
    p.attitude.roll_rad = a.pose.attitude.roll_rad + w * (b.pose.attitude.roll_rad - a.pose.attitude.roll_rad);
    p.attitude.pitch_rad = a.pose.attitude.pitch_rad + w * (b.pose.attitude.pitch_rad - a.pose.attitude.pitch_rad);
    const double dyaw = geometry::wrap_pi(b.pose.attitude.yaw_rad - a.pose.attitude.yaw_rad);
    p.attitude.yaw_rad = geometry::wrap_pi(a.pose.attitude.yaw_rad + w * dyaw);
    return p;
  }
  double duration_s() const noexcept override { return k_.back().t_s; }

 private:
  std::vector<Keyframe> k_;
};

}  // namespace

double TrapezoidMove::duration_s() const noexcept {
  const double t_acc = speed / accel;
  if (accel * t_acc * t_acc >= distance) return 2.0 * std::sqrt(distance / accel);  // triangle
  return 2.0 * t_acc + (distance - accel * t_acc * t_acc) / speed;
}

double TrapezoidMove::at(double t) const noexcept {
  if (t <= 0.0) return 0.0;
  const double total = duration_s();
  if (t >= total) return distance;
  const double t_acc = std::min(speed / accel, 0.5 * total);
  if (t < t_acc) return 0.5 * accel * t * t;
  if (t > total - t_acc) return distance - 0.5 * accel * (total - t) * (total - t);
  return 0.5 * accel * t_acc * t_acc + accel * t_acc * (t - t_acc);
}

std::optional<ScenarioKind> scenario_from_string(std::string_view s) noexcept {
  for (auto k : {ScenarioKind::hover, ScenarioKind::landing, ScenarioKind::leave, ScenarioKind::no_target,
                 ScenarioKind::keyframes, ScenarioKind::climb, ScenarioKind::handoff})
    if (to_string(k) == s) return k;
  if (s == "no_target") return ScenarioKind::no_target;
  return std::nullopt;
}

std::string_view to_string(ScenarioKind k) noexcept {
  switch (k) {
    case ScenarioKind::hover: return "hover";
    case ScenarioKind::landing: return "landing";
    case ScenarioKind::leave: return "leave";
    case ScenarioKind::no_target: return "no-target";
    case ScenarioKind::keyframes: return "keyframes";
    case ScenarioKind::climb: return "climb";
    case ScenarioKind::handoff: return "handoff";
  }
  return "?";
}

std::unique_ptr<Trajectory> load_keyframes(const std::string& path) {
  const recording::CsvTable t = recording::CsvTable::read_file(path);
  const std::size_t ct = t.require_column("t_s"), cn = t.require_column("north_m"), ce = t.require_column("east_m"),
                    cd = t.require_column("down_m"), cr = t.require_column("roll_deg"),
                    cp = t.require_column("pitch_deg"), cy = t.require_column("yaw_deg");
  if (t.rows() == 0) throw recording::CsvError(path + ": no keyframes (header only)");
  std::vector<Keyframe> k;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    Keyframe f;
    f.t_s = t.get_double(r, ct);
    if (!k.empty() && f.t_s <= k.back().t_s) t.fail(r, ct, "t_s not after the previous keyframe's");
    f.pose.uav_from_target_ned_m = {t.get_double(r, cn), t.get_double(r, ce), t.get_double(r, cd)};
    if (!(f.pose.uav_from_target_ned_m.z() < 0.0)) t.fail(r, cd, "down_m must be negative (the UAV above the target)");
    f.pose.attitude = {t.get_double(r, cr) * kDeg, t.get_double(r, cp) * kDeg, t.get_double(r, cy) * kDeg};
    k.push_back(f);
  }
  return std::make_unique<KeyframeTrajectory>(std::move(k));
}

std::unique_ptr<Trajectory> make_trajectory(const ScenarioSpec& spec, const geometry::CameraModel& camera) {
  if (spec.kind == ScenarioKind::keyframes) return load_keyframes(spec.keyframes_path);
  if (!(spec.duration_s > 0.0)) throw std::invalid_argument("scenario: duration must be > 0 s");
  if (spec.yaw_sweep_deg != 0.0 &&
      !(spec.yaw_rate_deg_s > 0.0 && spec.yaw_accel_deg_s2 > 0.0 && spec.yaw_dwell_s >= 0.0 &&
        std::isfinite(spec.yaw_sweep_deg)))
    throw std::invalid_argument("yaw sweeps: need yaw rate > 0, yaw acceleration > 0 and dwell >= 0");
  Rng rng(Rng::derive(spec.seed, 10));
  switch (spec.kind) {
    case ScenarioKind::climb: {
      if (!(spec.start_height_m > 0.0 && spec.end_height_m > 0.0 && spec.start_height_m != spec.end_height_m))
        throw std::invalid_argument("climb: need start and end heights > 0 that differ");
      if (!(spec.climb_rate_m_s > 0.0 && spec.climb_accel_m_s2 > 0.0))
        throw std::invalid_argument("climb: need climb rate > 0 and climb acceleration > 0");
      auto traj = std::make_unique<ClimbTrajectory>(spec, rng);
      const TrapezoidMove move{std::abs(spec.end_height_m - spec.start_height_m), spec.climb_rate_m_s,
                               spec.climb_accel_m_s2};
      if (move.duration_s() > ClimbTrajectory::kMoveShare * spec.duration_s) {
        throw std::invalid_argument("climb: each move takes " + std::to_string(move.duration_s()) +
                                    " s, more than 35 % of the flight: need a duration of at least " +
                                    std::to_string(move.duration_s() / ClimbTrajectory::kMoveShare) + " s");
      }
      return traj;
    }
    case ScenarioKind::handoff: {
      if (!(spec.height_m > 0.0)) throw std::invalid_argument("scenario: height must be > 0 m");
      if (!(spec.handoff_speed_m_s > 0.0 && spec.handoff_accel_m_s2 > 0.0 && spec.handoff_hold_s >= 0.0 &&
            spec.handoff_margin_px >= 0.0 && spec.small_target_size_m > 0.0))
        throw std::invalid_argument("handoff: need speed > 0, acceleration > 0, hold >= 0, margin >= 0");
      auto traj = std::make_unique<HandoffTrajectory>(spec, rng, handoff_excursion(spec, camera));
      if (traj->end_s() > spec.duration_s) {
        throw std::invalid_argument("handoff: out, hold and back end at " + std::to_string(traj->end_s()) +
                                    " s, after the flight's end: give a longer duration");
      }
      return traj;
    }
    case ScenarioKind::landing:
      if (!(spec.start_height_m > spec.end_height_m && spec.end_height_m > 0.0))
        throw std::invalid_argument("landing: need start height > end height > 0");
      return std::make_unique<LandingTrajectory>(spec, rng);
    case ScenarioKind::leave: {
      if (!(spec.height_m > 0.0)) throw std::invalid_argument("scenario: height must be > 0 m");
      // 1.6 × the half diagonal of the ground footprint: out of view at any yaw and tilt
      // the drift produces.
      const auto& K = camera.intrinsics();
      const double half_diag = std::hypot(0.5 * K.width_px / K.fx_px, 0.5 * K.height_px / K.fy_px);
      return std::make_unique<HoverTrajectory>(spec, rng, 1.6 * half_diag * spec.height_m);
    }
    case ScenarioKind::hover:
    case ScenarioKind::no_target:
    case ScenarioKind::keyframes:
      if (!(spec.height_m > 0.0)) throw std::invalid_argument("scenario: height must be > 0 m");
      return std::make_unique<HoverTrajectory>(spec, rng, 0.0);
  }
  return nullptr;
}

std::vector<std::int64_t> frame_times_ns(const TimingSpec& timing, double duration_s, std::uint64_t seed) {
  if (!(timing.fps > 0.0)) throw std::invalid_argument("timing: fps must be > 0");
  Rng rng(Rng::derive(seed, 20));
  const auto n = static_cast<std::int64_t>(std::floor(duration_s * timing.fps + 1e-9));
  const double period_ns = 1e9 / timing.fps;
  const double jitter_ns = timing.frame_jitter_ms * 1e6;
  std::vector<std::int64_t> t;
  t.reserve(static_cast<std::size_t>(std::max<std::int64_t>(n, 0)));
  for (std::int64_t k = 0; k < n; ++k) {
    const double j = std::clamp(rng.normal(), -3.0, 3.0) * jitter_ns;
    // Draw only when drops are asked for, so flights without them keep their timing.
    const bool dropped = timing.frame_drop_probability > 0.0 && rng.uniform() < timing.frame_drop_probability;
    if (dropped) continue;
    std::int64_t tk = timing.t0_ns + static_cast<std::int64_t>(std::llround((k + 0.5) * period_ns + j));
    if (!t.empty() && tk <= t.back()) tk = t.back() + 1;  // only if jitter ≥ period/6
    t.push_back(tk);
  }
  return t;
}

double baro_error_bound_m(const TelemetryNoise& n, double h) noexcept {
  const double s = std::clamp((h - 1.0) / (n.baro_high_m - 1.0), 0.0, 1.0);
  return n.baro_bound_1m_m + s * (n.baro_bound_high_m - n.baro_bound_1m_m);
}

recording::TelemetryLog make_telemetry(const Trajectory& trajectory, const TimingSpec& timing,
                                       const TelemetryNoise& noise, std::int64_t first_frame_ns,
                                       std::int64_t last_frame_ns, std::uint64_t seed) {
  Rng rng(Rng::derive(seed, 30));
  const std::int64_t begin = first_frame_ns - static_cast<std::int64_t>(timing.telemetry_margin_s * 1e9);
  const std::int64_t end = last_frame_ns + static_cast<std::int64_t>(timing.telemetry_margin_s * 1e9);
  const auto to_s = [&](std::int64_t t_ns) { return static_cast<double>(t_ns - timing.t0_ns) * 1e-9; };

  double bias[3];
  Wander wander[3];
  for (int a = 0; a < 3; ++a) {
    bias[a] = rng.uniform(-1.0, 1.0) * noise.attitude_bias_max_deg * kDeg;
    wander[a] = Wander(rng, 7.0, 40.0);
  }
  const Wander baro_slow(rng, 20.0, 120.0);
  // Independent phases: neither stream is aligned with the frames or with the other.
  const double att_period_ns = 1e9 / timing.attitude_hz, baro_period_ns = 1e9 / timing.baro_hz;
  const double att_phase_ns = rng.uniform(0.0, att_period_ns), baro_phase_ns = rng.uniform(0.0, baro_period_ns);

  recording::TelemetryLog log;
  const auto latency_ns = static_cast<std::int64_t>(std::llround(timing.telemetry_latency_ms * 1e6));
  const auto in_gap = [&](double ts) {
    for (const auto& g : timing.attitude_gaps)
      if (ts >= g.start_s && ts < g.start_s + g.duration_s) return true;
    return false;
  };
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t t = begin + static_cast<std::int64_t>(std::llround(att_phase_ns + k * att_period_ns));
    if (t > end) break;
    // t is the instant described; the sample is stamped latency later.
    const double ts = to_s(t);
    if (in_gap(ts)) continue;
    const Pose p = trajectory.pose(ts);
    double e[3] = {0.0, 0.0, 0.0};
    if (noise.enabled)
      for (int a = 0; a < 3; ++a)
        e[a] = bias[a] + noise.attitude_wander_deg * kDeg * wander[a].value(ts) +
               rng.uniform(-1.0, 1.0) * noise.attitude_white_deg * kDeg;
    e[2] += noise.yaw_drift_deg_s * kDeg * static_cast<double>(t - begin) * 1e-9;
    log.attitude.push_back({t + latency_ns, p.attitude.roll_rad + e[0], p.attitude.pitch_rad + e[1],
                            geometry::wrap_pi(p.attitude.yaw_rad + e[2])});
  }
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t t = begin + static_cast<std::int64_t>(std::llround(baro_phase_ns + k * baro_period_ns));
    if (t > end) break;
    const double ts = to_s(t);
    const double h = -trajectory.pose(ts).uav_from_target_ned_m.z();
    double e = 0.0;
    if (noise.enabled) {
      const double w = noise.baro_white_fraction;
      e = baro_error_bound_m(noise, h) * ((1.0 - w) * baro_slow.value(ts) + w * rng.uniform(-1.0, 1.0));
    }
    log.height.push_back({t + latency_ns, h + e});
  }
  return log;
}

GainSchedule::GainSchedule(double duration_s, bool enabled, std::uint64_t seed) : enabled_(enabled) {
  Rng rng(Rng::derive(seed, 40));
  cloud_phase_ = rng.uniform(0.0, 2.0 * M_PI);
  for (double t = rng.uniform(4.0, 12.0); t < duration_s; t += rng.uniform(4.0, 12.0))
    steps_.push_back({t, rng.uniform(0.8, 1.25)});
}

double GainSchedule::gain(double t_s) const noexcept {
  if (!enabled_) return 1.0;
  constexpr double kSettle_s = 0.3;  // auto-exposure convergence time
  double g = 1.0;
  for (const Step& s : steps_) {
    if (t_s <= s.t_s) break;
    const double f = std::min(1.0, (t_s - s.t_s) / kSettle_s);
    g *= 1.0 + f * (s.factor - 1.0);
  }
  g *= 1.0 + 0.08 * std::sin(2.0 * M_PI * t_s / 45.0 + cloud_phase_);
  return std::clamp(g, 0.5, 1.6);
}

recording::TruthRow truth_row(std::int64_t t_ns, const Pose& pose, const geometry::CameraModel& camera,
                              const geometry::Mount& mount, const geometry::LocalFrame& frame,
                              const TargetPlacement& target) {
  recording::TruthRow r;
  r.t_ns = t_ns;
  r.uav_ned_m = pose.uav_from_target_ned_m;
  r.yaw_rad = pose.attitude.yaw_rad;
  r.geodetic = frame.to_geodetic(pose.uav_from_target_ned_m);
  r.roll_rad = pose.attitude.roll_rad;
  r.pitch_rad = pose.attitude.pitch_rad;
  r.target_visible = false;
  if (target.kind == TargetPlacement::Kind::none) return r;
  const auto px = geometry::project_ground_point(camera, mount, pose.attitude, pose.uav_from_target_ned_m,
                                                 Eigen::Vector3d::Zero());
  if (!px) return r;
  r.target_px = *px;
  r.target_visible = camera.in_image(*px);
  // Apparent side: square root of the projected outline's area (64 points per side, so
  // the lens distortion's bending of the edges is included).
  const auto outline = outline_ne(target);
  constexpr int kPerSide = 64;
  double area2 = 0.0;
  Eigen::Vector2d first, prev;
  for (std::size_t k = 0; k < outline.size(); ++k) {
    const Eigen::Vector2d a = outline[k], b = outline[(k + 1) % outline.size()];
    for (int i = 0; i < kPerSide; ++i) {
      const Eigen::Vector2d g = a + (b - a) * (static_cast<double>(i) / kPerSide);
      const auto q = geometry::project_ground_point(camera, mount, pose.attitude, pose.uav_from_target_ned_m,
                                                    Eigen::Vector3d(g.x(), g.y(), 0.0));
      if (!q) return r;
      if (k == 0 && i == 0)
        first = *q;
      else
        area2 += prev.x() * q->y() - q->x() * prev.y();
      prev = *q;
    }
  }
  area2 += prev.x() * first.y() - first.x() * prev.y();
  r.target_size_px = std::sqrt(0.5 * std::abs(area2));
  return r;
}

}  // namespace tvp::sim
