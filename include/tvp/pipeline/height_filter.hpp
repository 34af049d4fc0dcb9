#pragma once
// Height above the target from the barometer and the target's apparent size, at any
// height ([height] mode = "fused").
//
// Physics. The barometer's error is mostly a slow bias (weather, temperature, the
// downwash): metres at altitude, changing over tens of seconds, with a little white noise
// per sample. The target's apparent size gives the height with white noise
// h·σ_size/size (5 cm at 50 m for an 80-px target measured to 0.1 px) and a small
// systematic part. A per-frame σ-weighted mean would hand the baro's bias to every frame
// and forget it as soon as the target is lost. Instead this is a three-state Kalman
// filter: height h and its rate (constant-velocity model, white-noise acceleration, so it
// behaves the same at any frame rate), and the baro bias b: held where it was last seen
// (a baro drifts with the weather and the downwash, it does not return to zero), its
// variance growing back to the baro's own σ² over baro_bias_time_s as a first-order
// Gauss–Markov process' would. The baro measures h + b, vision measures h. While the
// target is seen, b is learned from their difference; when it is lost, the height is
// baro − b̂ with σ growing back to the baro's own over that time. Vision noise is averaged as far as the motion
// model allows, and a climb at 8 m/s is predicted, not lagged.
//
// The paper's §3.4 limit: the height correction per update is at most
// max_correction_m_s·Δt; what it withholds is reported as lag in σ. A model that no longer
// fits (a manoeuvre beyond velocity_change_m_s) inflates the covariance until it fits
// (detail::MismatchMonitor); the jump that refit made stays in σ until half a second of
// frames confirmed it (detail::RefitMemory). Pure, fixed-size Eigen, no heap.

#include <cstdint>

#include <Eigen/Core>

#include "tvp/pipeline/filter_parts.hpp"

namespace tvp::pipeline {

struct HeightFilterParams {
  /// σ of the vertical velocity change over one second (white-noise acceleration), m/s.
  double velocity_change_m_s = 1.0;
  /// Largest height correction rate away from the prediction, m/s.
  double max_correction_m_s = 3.0;
  /// Baro σ = baro_floor_m + baro_fraction · h ([uncertainty]).
  double baro_floor_m = 0.03;
  double baro_fraction = 0.045;
  /// Time over which the baro bias' σ grows back to the baro's σ once vision is gone, s,
  /// and the white part of the baro's σ per sample.
  double baro_bias_time_s = 30.0;
  double baro_white_fraction = 0.15;
  /// Throws std::invalid_argument naming the parameter when one is not usable.
  void validate() const;
  double baro_sigma_m(double height_m) const noexcept;
};

struct HeightEstimate {
  bool valid = false;
  double height_m = 0.0;      ///< above the target plane
  double rate_m_s = 0.0;      ///< climb rate (up positive)
  double sigma_m = 0.0;       ///< 1 σ of height_m, lag included
  double lag_m = 0.0;         ///< what the correction limit withheld this update (or, after an
                              ///< implausible vision height, the distance to it), in sigma_m
  double baro_bias_m = 0.0;   ///< estimated baro − true height
  double baro_bias_sigma_m = 0.0;
};

class HeightFilter {
 public:
  explicit HeightFilter(const HeightFilterParams& params) : p_(params) {}

  /// One frame at exposure time t (time order): the baro height when fresh, the vision
  /// height and its white σ when the target gave one (and the frame was accepted).
  /// Either may be null; with neither the state is only predicted.
  HeightEstimate update(std::int64_t t_ns, const double* baro_m, const double* vision_m,
                        double vision_sigma_m) noexcept;
  /// The height at t predicted from the last update (nothing changes).
  HeightEstimate predict(std::int64_t t_ns) const noexcept;
  void reset() noexcept;
  bool started() const noexcept { return have_; }

 private:
  using Vec3 = Eigen::Vector3d;
  using Mat3 = Eigen::Matrix3d;
  void propagate(double dt_s, Vec3& x, Mat3& P) const noexcept;
  HeightEstimate estimate(const Vec3& x, const Mat3& P, double lag_m) const noexcept;

  HeightFilterParams p_;
  bool have_ = false;
  std::int64_t t_ns_ = 0;
  Vec3 x_ = Vec3::Zero();  ///< h (m), rate (m/s), baro bias (m)
  Mat3 P_ = Mat3::Zero();
  detail::MismatchMonitor vision_monitor_, baro_monitor_;
  detail::RefitMemory refit_;
};

}  // namespace tvp::pipeline
