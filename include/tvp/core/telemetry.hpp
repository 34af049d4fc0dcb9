#pragma once
// Flight-controller telemetry samples, already mapped onto our monotonic clock.

#include <cstdint>

namespace tvp {

/// Attitude of the body (FRD) relative to NED as ZYX Tait–Bryan angles (docs/conventions.md).
struct AttitudeSample {
  std::int64_t t_ns = 0;  ///< CLOCK_MONOTONIC time the attitude is valid at
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

/// Barometric height of the UAV above its take-off point (the target platform).
struct HeightSample {
  std::int64_t t_ns = 0;
  double height_m = 0.0;
};

}  // namespace tvp
