#pragma once
// Output smoothing (paper §3.4): the output approaches each measurement by at most one
// step per frame (horizontal, vertical, heading separately), restarts at the measurement
// after a loss, holds the last output for a short time when a frame has no measurement,
// and rejects jumps faster than the UAV can fly. Pure, allocation-free.

#include <cstdint>

#include <Eigen/Core>

namespace tvp::pipeline {

struct SmootherParams {
  double step_h_m = 0.4;  ///< max horizontal output step per frame (length of the N/E step)
  double step_v_m = 0.4;  ///< max vertical output step per frame
  double step_yaw_rad = 3.0 * 3.14159265358979323846 / 180.0;  ///< wrap-safe at ±180°
  std::int64_t reset_after_loss_ns = 500'000'000;  ///< loss longer than this: restart at the measurement
  std::int64_t hold_ns = 200'000'000;  ///< keep the last output valid this long without a measurement
  double max_speed_m_s = 20.0;         ///< horizontal gate: jump > max_speed · Δt + margin is implausible
  double gate_margin_m = 2.0;
  int confirm_frames = 3;  ///< consecutive mutually consistent "implausible" measurements = re-acquisition
  /// After a (re)start the output becomes valid only at the acquire_frames-th consecutive
  /// consistent measurement: 1 = at once; 2–3 guard against a single false detection at
  /// the cost of as many frames of delay.
  int acquire_frames = 1;
};

struct Measurement {
  std::int64_t t_ns = 0;
  Eigen::Vector3d ned_m = Eigen::Vector3d::Zero();
  bool yaw_valid = false;
  double yaw_rad = 0.0;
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
  bool yaw_valid = false;
  double yaw_rad = 0.0;
  std::int64_t age_ns = 0;  ///< time since the measurement behind this output
  bool reset = false;       ///< the smoother restarted at this measurement
  bool valid() const noexcept { return kind == Kind::fresh || kind == Kind::held; }
};

class Smoother {
 public:
  explicit Smoother(const SmootherParams& params) : p_(params) {}

  /// One call per frame, in time order; m == nullptr when the frame gave no measurement.
  SmoothedState update(std::int64_t t_ns, const Measurement* m) noexcept;
  void reset() noexcept;
  const SmootherParams& params() const noexcept { return p_; }

 private:
  bool consistent(const Measurement& a, const Measurement& b) const noexcept;

  SmootherParams p_;
  bool have_output_ = false;
  Eigen::Vector3d out_ned_m_ = Eigen::Vector3d::Zero();
  bool out_yaw_valid_ = false;
  double out_yaw_rad_ = 0.0;
  Measurement last_accepted_;
  int run_ = 0;         ///< consecutive accepted measurements since the last (re)start
  int candidates_ = 0;  ///< consecutive consistent measurements that failed the gate
  Measurement last_candidate_;
};

}  // namespace tvp::pipeline
