#pragma once
// Output smoothing of the position (paper §3.4: limit how far the output may move per
// update, so that one bad measurement cannot throw it), the consistency gate and the hold.
//
// mode predict (default): a constant-velocity Kalman filter per axis (north, east, and
// down unless the height filter already filtered it). Why a Kalman filter and not a
// constant-velocity model with fixed gains (alpha-beta): the measurement's white noise
// spans three orders of magnitude over a flight (sub-millimetre at 1 m, decimetres at
// 320 m) and changes with the target's size, tilt and the big/small switch; the Kalman
// gain follows each frame's own σ and the time since the last measurement, and its
// covariance is the prediction error that σ must include. Its process noise is a
// white-noise acceleration of spectral density velocity_change² (m²/s³), whose discrete
// form is exact for any Δt, so the behaviour does not change with the frame rate. The
// paper's step limit is applied to the innovation: the output may move away from its
// prediction by at most max_correction·Δt (m/s × s), the direction of a horizontal
// correction kept; what the limit withholds is reported as lag. A model that no longer
// fits (a manoeuvre beyond velocity_change) inflates the covariance until it does
// (detail::MismatchMonitor), the jump it made staying in σ until half a second of frames
// confirmed it (detail::RefitMemory). Only the white part of a measurement's σ (the detector's
// pixel noise) is averaged; the caller adds the correlated part (attitude bias, mount,
// height) to the fix's σ.
//
// mode paper_step: the paper's plain per-frame step limit (step_h_m, step_v_m,
// step_yaw_deg), for comparison; identical to the earlier smoother.
//
// Both modes: a horizontal jump faster than max_speed_m_s (+ gate_margin_m) from the last
// accepted measurement is implausible until confirm_frames consecutive measurements agree
// (a re-acquisition); after a loss longer than reset_after_loss_ns the output restarts at
// the measurement; a frame without measurement holds (predict: extrapolates) the last
// output for hold_ns. Pure, allocation-free.

#include <cstdint>

#include <Eigen/Core>

#include "tvp/pipeline/filter_parts.hpp"

namespace tvp::pipeline {

enum class SmoothingMode : std::uint8_t { predict = 0, paper_step = 1 };

struct SmootherParams {
  SmoothingMode mode = SmoothingMode::predict;
  double step_h_m = 0.4;  ///< paper_step: max horizontal output step per frame (length of the N/E step)
  double step_v_m = 0.4;  ///< paper_step: max vertical output step per frame
  double step_yaw_rad = 3.0 * 3.14159265358979323846 / 180.0;  ///< paper_step; wrap-safe at ±180°
  /// predict: σ of the velocity change over one second, horizontal (each axis) and vertical, m/s.
  double velocity_change_h_m_s = 2.0;
  double velocity_change_v_m_s = 1.0;
  /// predict: largest rate of a correction away from the prediction, m/s.
  double max_correction_h_m_s = 5.0;
  double max_correction_v_m_s = 3.0;
  std::int64_t reset_after_loss_ns = 500'000'000;  ///< loss longer than this: restart at the measurement
  std::int64_t hold_ns = 200'000'000;  ///< keep the last output valid this long without a measurement
  double max_speed_m_s = 20.0;         ///< horizontal gate: jump > max_speed · Δt + margin is implausible
  double gate_margin_m = 2.0;
  int confirm_frames = 3;  ///< consecutive mutually consistent "implausible" measurements = re-acquisition
  /// After a (re)start the output becomes valid only at the acquire_frames-th consecutive
  /// consistent measurement: 1 = at once; 2–3 guard against a single false detection at
  /// the cost of as many frames of delay.
  int acquire_frames = 1;
  /// Throws std::invalid_argument naming the parameter when one is not usable.
  void validate() const;
};

struct Measurement {
  std::int64_t t_ns = 0;
  Eigen::Vector3d ned_m = Eigen::Vector3d::Zero();
  bool yaw_valid = false;
  double yaw_rad = 0.0;
  /// predict: white (frame-to-frame independent) 1-σ noise of north/east (each) and down.
  double white_sigma_h_m = 0.0;
  double white_sigma_v_m = 0.0;
  /// predict: down_m is already a filtered estimate (the height filter): passed through.
  bool down_filtered = false;
};

struct SmoothedState {
  enum class Kind : std::uint8_t {
    none,         ///< no measurement and nothing to hold (or held too long): not valid
    fresh,        ///< this frame's measurement, smoothed
    held,         ///< no measurement this frame, last output held (valid, age_ns > 0)
    implausible,  ///< this frame's measurement failed the gate: not valid
    acquiring,    ///< accepted, but fewer than acquire_frames since the (re)start: not valid
  };
  Kind kind = Kind::none;
  Eigen::Vector3d ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ned_m_s = Eigen::Vector3d::Zero();  ///< predict: the filter's velocity
  bool yaw_valid = false;
  double yaw_rad = 0.0;
  /// fresh: the smoother's own 1 σ per horizontal axis and vertically — predict: the
  /// filter's error (prediction included) and the withheld correction; paper_step: the
  /// distance still to go to the measurement (a lag, entering whole); and the heading lag.
  double sigma_h_m = 0.0, sigma_v_m = 0.0, lag_yaw_rad = 0.0;
  std::int64_t age_ns = 0;  ///< time since the measurement behind this output
  bool reset = false;       ///< the smoother restarted at this measurement
  bool reacquired = false;  ///< ... because measurements that failed the gate agreed (the old lock was wrong)
  bool valid() const noexcept { return kind == Kind::fresh || kind == Kind::held; }
};

class Smoother {
 public:
  explicit Smoother(const SmootherParams& params) : p_(params) {}

  /// One call per frame, in time order; m == nullptr when the frame gave no measurement.
  SmoothedState update(std::int64_t t_ns, const Measurement* m) noexcept;

  /// The consistency gate alone, for a caller that must know the verdict before it
  /// finishes the measurement (the heading and height filters learn only from accepted
  /// frames): the horizontal position it will pass to update() may then differ from
  /// raw_ned_m by what those filters change (centimetres against the gate's metres).
  enum class Verdict : std::uint8_t { accept, restart, reacquire, reject };
  Verdict check(std::int64_t t_ns, const Eigen::Vector3d& raw_ned_m) noexcept;
  /// Completes a frame after check(): m is the finished measurement of that frame.
  SmoothedState update(std::int64_t t_ns, const Measurement& m, Verdict verdict) noexcept;

  void reset() noexcept;
  const SmootherParams& params() const noexcept { return p_; }

 private:
  bool consistent(std::int64_t t0_ns, const Eigen::Vector3d& a, std::int64_t t1_ns,
                  const Eigen::Vector3d& b) const noexcept;
  SmoothedState hold(std::int64_t t_ns) const noexcept;
  void start(const Measurement& m) noexcept;
  void step_paper(const Measurement& m, SmoothedState& s) noexcept;
  void step_predict(const Measurement& m, SmoothedState& s) noexcept;

  SmootherParams p_;
  bool have_output_ = false;
  std::int64_t out_t_ns_ = 0;  ///< time of the last update
  Eigen::Vector3d out_ned_m_ = Eigen::Vector3d::Zero();
  bool out_yaw_valid_ = false;
  double out_yaw_rad_ = 0.0;
  detail::CvAxis axis_[3];  ///< predict: north, east, down
  detail::MismatchMonitor monitor_h_, monitor_v_;
  detail::RefitMemory refit_h_, refit_v_;
  std::int64_t last_accepted_t_ns_ = 0;
  Eigen::Vector3d last_accepted_ned_m_ = Eigen::Vector3d::Zero();  ///< raw, for the gate
  int run_ = 0;         ///< consecutive accepted measurements since the last (re)start
  int candidates_ = 0;  ///< consecutive consistent measurements that failed the gate
  std::int64_t last_candidate_t_ns_ = 0;
  Eigen::Vector3d last_candidate_ned_m_ = Eigen::Vector3d::Zero();
};

}  // namespace tvp::pipeline
