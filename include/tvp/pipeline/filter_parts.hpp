#pragma once
// Small pieces shared by the heading, height and position filters (pipeline-internal;
// public only because the filters hold them by value).

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace tvp::pipeline::detail {

/// Seconds between two monotonic times (0 when t1 <= t0).
inline double seconds_between(std::int64_t t0_ns, std::int64_t t1_ns) noexcept {
  return t1_ns > t0_ns ? static_cast<double>(t1_ns - t0_ns) * 1e-9 : 0.0;
}

/// Detects that a filter's model no longer fits: kMismatchRun consecutive innovations
/// beyond 3 σ of their predicted spread (ν²/S > kLargeNis). A fitting model does that by
/// chance about once in 10⁵ updates (0.27 %²), and one outlier (a false angle, a glitch)
/// never does; a manoeuvre or an FC yaw reset that the model does not predict does it
/// within a couple of frames. Then the filter inflates its covariance until the
/// innovation fits (covariance matching) and lifts its correction limit for that update:
/// measurements that agree with each other and not with the model win (as the
/// consistency gate's confirm_frames do), and its σ says how far off it was, instead of
/// lagging behind with a confident σ.
class MismatchMonitor {
 public:
  static constexpr double kLargeNis = 9.0;
  static constexpr int kMismatchRun = 2;

  /// Adds one innovation (ν²/S with the predicted S); true when the model no longer fits.
  bool observe(double nis) noexcept {
    run_ = nis > kLargeNis ? run_ + 1 : 0;
    return run_ >= kMismatchRun;
  }
  void reset() noexcept { run_ = 0; }

 private:
  int run_ = 0;
};

/// Detects a slow model error that no single innovation shows: a drift of the FC's yaw
/// error faster than the random walk the filter expects (a compass pulled by the tether's
/// current, a gyro bias) makes the filter lag by a steady amount that stays well inside
/// each innovation's spread at altitude (0.3°/s at 220 m: ~0.9° behind, σ 0.1°, every
/// innovation < 1 σ). The innovation's expectation is the filter's error, so their mean
/// over kWindow_s (exponentially weighted, normalised for its start) estimates it; a
/// fitting model's innovations are white, which gives that mean's spread. The mean's square
/// beyond that spread goes into σ (on a fitting model it is ~0); beyond kSigmas of the
/// spread the mean is taken as the filter's error and its gain rises to it (covariance
/// matching on the mean, as MismatchMonitor does on one innovation).
class BiasMonitor {
 public:
  static constexpr double kWindow_s = 2.0;
  static constexpr double kSigmas = 3.0;
  /// At least this share of a full window behind the mean before it counts (~1.4 s).
  static constexpr double kMinWeight = 0.5;

  struct Result {
    double mean = 0.0;    ///< the mean innovation when significant (beyond kSigmas), else 0
    double excess = 0.0;  ///< mean² less its spread under a fitting model (≥ 0): the error², unbiased
  };
  /// Adds innovation nu (predicted variance s) dt_s after the last update (the caller
  /// leaves out outliers, whose spread is not s).
  Result observe(double nu, double s, double dt_s) noexcept {
    const double w = 1.0 - std::exp(-std::max(dt_s, 0.0) / kWindow_s);
    sum_ = (1.0 - w) * sum_ + w * nu;
    var_ = (1.0 - w) * (1.0 - w) * var_ + w * w * s;
    weight_ = (1.0 - w) * weight_ + w;
    Result r;
    if (weight_ < kMinWeight) return r;
    const double mean = sum_ / weight_, var_mean = var_ / (weight_ * weight_);
    r.excess = std::max(0.0, mean * mean - var_mean);
    if (mean * mean > kSigmas * kSigmas * var_mean) r.mean = mean;
    return r;
  }
  void reset() noexcept { sum_ = var_ = weight_ = 0.0; }

 private:
  double sum_ = 0.0, var_ = 0.0, weight_ = 0.0;
};

/// What a refit (MismatchMonitor) moved the output by, kept in σ while it is unconfirmed.
/// Two frames that agree with each other but not with the model may be a real change the
/// model did not predict (an FC yaw reset, a manoeuvre) or a detector error that lasted
/// two frames (a false angle, a wrong size): the filter follows them, since it cannot tell,
/// but says so — for kHold_s after the last refit its σ covers the jump, so that a jump
/// never shows as a confident fix straight away.
class RefitMemory {
 public:
  /// Seconds of measurements that must follow a refit before its jump leaves σ: longer
  /// than any detector glitch seen in the replays (one to three frames) at 15–30 fps, and
  /// short against the FC's need for a settled heading after a yaw reset.
  static constexpr double kHold_s = 0.5;

  /// A refit at t that moved the output by jump. A smaller one while an earlier jump is
  /// still unconfirmed (a manoeuvre refits on every frame) does not prolong the earlier.
  void refitted(std::int64_t t_ns, double jump) noexcept {
    if (jump < unconfirmed(t_ns)) return;
    jump_ = jump;
    t_ns_ = t_ns;
    have_ = true;
  }
  /// The jump still unconfirmed at t (0 once kHold_s has passed).
  double unconfirmed(std::int64_t t_ns) const noexcept {
    if (!have_ || t_ns < t_ns_ || seconds_between(t_ns_, t_ns) > kHold_s) return 0.0;
    return jump_;
  }
  void reset() noexcept { have_ = false; }

 private:
  bool have_ = false;
  std::int64_t t_ns_ = 0;
  double jump_ = 0.0;
};

/// The correction limit (paper §3.4 on the innovation): the output may move away from
/// its prediction by at most the larger of rate·Δt (a physical rate: the UAV cannot do
/// more than the model predicts by that much) and kLimitSigma times the prediction's own
/// σ (a correction the prediction's uncertainty expects is no bad measurement — after a
/// start or a loss that is most of them).
constexpr double kLimitSigma = 3.0;
inline double correction_limit(double rate, double dt_s, double predicted_variance) noexcept {
  return std::max(rate * dt_s, kLimitSigma * std::sqrt(std::max(predicted_variance, 0.0)));
}

/// Covariance matching: the factor by which a predicted variance hph must grow so that the
/// innovation nu fits it (S = λ·hph + r = ν²); at least 1.
inline double inflation_for(double nu, double hph, double r) noexcept {
  return hph > 0.0 ? std::max(1.0, (nu * nu - r) / hph) : 1.0;
}

/// One axis of a constant-velocity Kalman filter (position p, velocity v) with
/// continuous white-noise acceleration of spectral density q, m²/s³ (over t seconds the
/// velocity changes by σ = √(q·t)): the discrete process noise for any Δt is
/// q·[Δt³/3, Δt²/2; Δt²/2, Δt], so the filter behaves the same at any frame rate.
struct CvAxis {
  double p = 0.0, v = 0.0;
  double pp = 0.0, pv = 0.0, vv = 0.0;  ///< covariance

  void start(double z, double r, double v_var) noexcept {
    p = z;
    v = 0.0;
    pp = r;
    pv = 0.0;
    vv = v_var;
  }
  void predict(double dt, double q) noexcept {
    p += v * dt;
    pp += dt * (2.0 * pv + dt * vv) + q * dt * dt * dt / 3.0;
    pv += dt * vv + q * dt * dt / 2.0;
    vv += q * dt;
  }
  /// A model mismatch is taken as an unpredicted position change: only the position's
  /// variance grows (growing the velocity's alike would read a jump as a huge speed).
  void inflate_position(double f) noexcept { pp *= f; }
  double innovation_variance(double r) const noexcept { return pp + r; }
  double position_gain(double r) const noexcept { return pp / (pp + r); }
  /// Applies innovation nu with the Kalman gains of a measurement of variance r scaled by
  /// gain_scale in [0, 1] (the correction limit); the Joseph form gives the covariance of
  /// that (then sub-optimal) gain, so a withheld correction stays uncertain.
  void correct(double nu, double r, double gain_scale = 1.0) noexcept {
    const double s = pp + r;
    const double kp = gain_scale * pp / s, kv = gain_scale * pv / s;
    p += kp * nu;
    v += kv * nu;
    const double a = 1.0 - kp;
    const double npp = a * a * pp + kp * kp * r;
    const double npv = a * (pv - kv * pp) + kp * kv * r;
    const double nvv = vv - 2.0 * kv * pv + kv * kv * (pp + r);
    pp = npp;
    pv = npv;
    vv = nvv;
  }
};

}  // namespace tvp::pipeline::detail
