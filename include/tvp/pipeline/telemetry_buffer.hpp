#pragma once
// Time-stamped flight-controller samples and their value at a frame's exposure time.
// At 220 m a 1° attitude error moves the fix 3.8 m, and a 20 ms lag while the UAV rocks
// at 30°/s is 0.6° (docs/method.md): the attitude must be interpolated to the exposure
// time, not taken from the latest sample. Pure: no clock, no I/O; fixed capacity, no
// allocation after construction.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {

/// How the attitude for a frame is chosen.
enum class AttitudeMode : std::uint8_t {
  interpolate = 0,  ///< slerp between the samples bracketing the exposure time
  latest = 1,       ///< newest sample at or before the exposure time (a naive system; for comparison)
};

struct TelemetryParams {
  /// Bracketing attitude samples further apart than this: no fix (telemetry_gap).
  std::int64_t max_gap_ns = 100'000'000;
  /// The attitude for a frame stamped t is read at t + latency_ns (camera vs FC clock offset).
  std::int64_t latency_ns = 0;
  /// A baro value whose nearest sample is further than this from the exposure time is stale.
  std::int64_t baro_stale_ns = 500'000'000;
  AttitudeMode attitude_mode = AttitudeMode::interpolate;
};

struct AttitudeAt {
  FixStatus status = FixStatus::telemetry_missing;  ///< ok, telemetry_missing or telemetry_gap
  geometry::Attitude attitude;
};

struct HeightAt {
  bool available = false;  ///< any sample at all
  bool fresh = false;      ///< nearest sample within baro_stale_ns
  double height_m = 0.0;   ///< linear between bracketing samples, else the nearest sample's
};

class TelemetryBuffer {
 public:
  /// capacity: samples kept per kind; the oldest are dropped first. At 200 Hz, 1024
  /// samples are 5 s, far more than any frame latency.
  explicit TelemetryBuffer(const TelemetryParams& params, std::size_t capacity = 1024);

  /// Samples may arrive out of order; a sample with the time of an existing one replaces it.
  /// A sample outside the physical range (non-finite, |roll| > π, |pitch| > π/2, |yaw| > 2π,
  /// a height outside [kMinHeightM, kMaxHeightM]) is a corrupt message, not a measurement:
  /// it is dropped and counted (rejected_count), returns false, and never reaches a fix.
  bool push(const AttitudeSample& sample);
  bool push(const HeightSample& sample);
  /// Barometric heights beyond these (metres above the take-off platform) are corrupt.
  static constexpr double kMinHeightM = -1000.0;
  static constexpr double kMaxHeightM = 20000.0;
  std::uint64_t rejected_count() const noexcept { return rejected_; }
  void clear() noexcept;

  AttitudeAt attitude_at(std::int64_t frame_t_ns) const noexcept;
  /// Whether a sample at or after frame_t_ns + latency has arrived, i.e. attitude_at()
  /// can interpolate. A live caller holds a frame until this is true or max_gap has
  /// passed (then the frame gets telemetry_missing / telemetry_gap).
  bool covers(std::int64_t frame_t_ns) const noexcept {
    return !att_.empty() && att_.back().t_ns >= frame_t_ns + params_.latency_ns;
  }
  HeightAt height_at(std::int64_t frame_t_ns) const noexcept;

  std::size_t attitude_count() const noexcept { return att_.size(); }
  std::size_t height_count() const noexcept { return hgt_.size(); }
  const TelemetryParams& params() const noexcept { return params_; }

 private:
  struct Att {
    std::int64_t t_ns;
    Eigen::Quaterniond q_nb;
    geometry::Attitude att;
  };
  TelemetryParams params_;
  std::size_t capacity_;
  std::vector<Att> att_;  // sorted by t_ns
  std::vector<HeightSample> hgt_;
  std::uint64_t rejected_ = 0;
};

}  // namespace tvp::pipeline
