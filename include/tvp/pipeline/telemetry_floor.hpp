#pragma once
// The telemetry-only floor of the horizontal error: what the telemetry's errors alone
// (attitude, baro) would give with a perfect detector. Each frame's exact target centre
// and arrow direction — projected from the renderer's true pose — go through the same
// steps as a detection: attitude and baro interpolated to the exposure time by the
// pipeline's TelemetryBuffer, heading from the target's angle with the telemetry's roll
// and pitch (yaw_source = vision) or the telemetry's yaw, the baro height, the exact
// locate. The pipeline cannot beat it by more than what smoothing averages out of the
// telemetry's white noise, and should not be far above it.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tvp/core/telemetry.hpp"
#include "tvp/geometry/attitude.hpp"
#include "tvp/pipeline/evaluation.hpp"
#include "tvp/pipeline/pipeline.hpp"

namespace tvp::pipeline {

/// The true pose at one frame's exposure time (renderer truth).
struct TruthPose {
  std::int64_t t_ns = 0;
  Eigen::Vector3d uav_ned_m = Eigen::Vector3d::Zero();
  geometry::Attitude attitude;
};

struct TelemetryFloor {
  std::size_t frames = 0;  ///< frames with the target's centre in the image and usable telemetry
  ErrorStats horizontal_m;
  std::vector<HeightBand> bands;  ///< horizontal_m only, same bands as evaluate()
};

TelemetryFloor telemetry_floor(const PipelineConfig& cfg, const std::vector<AttitudeSample>& attitude,
                               const std::vector<HeightSample>& height, const std::vector<TruthPose>& truth,
                               const std::vector<double>& band_edges_m = {0.0, 5.0, 40.0, 150.0});

}  // namespace tvp::pipeline
