#pragma once
// The per-frame pipeline shared by the daemon (tvpd) and tvp-replay: one grey frame and
// its exposure time in, one Fix out. No I/O of its own; all buffers are allocated in the
// constructor, so process() does not touch the heap in steady state.
//
//   telemetry at the exposure time (slerp) → detector → heading from the target's angle
//   → height (baro above [height] vision_below_m, vision below it or when the baro is
//   stale) → exact ray/plane locate → uncertainty → smoothing (§3.4) → WGS84.

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/detector/detector.hpp"
#include "tvp/geometry/camera.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/pipeline/params.hpp"
#include "tvp/pipeline/smoother.hpp"
#include "tvp/pipeline/telemetry_buffer.hpp"

namespace tvp::pipeline {

/// What the pipeline is built from: one parameter struct per configuration section it
/// uses (tvp::config::Config reads them from a file and adds the outputs). camera.intrinsics
/// must be resolved (CameraModel::from_config); detector.fx_px should be the camera's.
struct PipelineConfig {
  geometry::CameraConfig camera;
  geometry::MountConfig mount;
  target::TargetSpec target;
  geometry::SurveyConfig survey;
  detector::DetectorParams detector;
  TelemetryConfig telemetry;
  HeightConfig height;
  SmoothingConfig smoothing;
  UncertaintyConfig uncertainty;
};

/// Wall-clock cost of each stage of one frame, milliseconds.
struct FrameTimings {
  double telemetry_ms = 0.0;  ///< buffer queries (slerp)
  double detect_ms = 0.0;     ///< the detector (its own breakdown is in Detection::timings)
  double geometry_ms = 0.0;   ///< heading, height, locate, uncertainty
  double output_ms = 0.0;     ///< smoothing, WGS84, filling the Fix
  double total_ms = 0.0;
  /// Everything but the detector: the pipeline's own cost.
  double beyond_detector_ms() const noexcept { return total_ms - detect_ms; }
};

/// The unsmoothed measurement of one frame (for diagnostics, plots and annotation).
struct RawMeasurement {
  bool available = false;
  FixStatus status = FixStatus::no_target;  ///< why not, when !available
  Eigen::Vector3d uav_ned_m = Eigen::Vector3d::Zero();
  bool yaw_valid = false;
  double yaw_rad = 0.0;
  double height_m = 0.0;
  HeightSource height_source = HeightSource::none;
  double sigma_h_m = 0.0, sigma_v_m = 0.0;
  double sigma_yaw_rad = 0.0;  ///< of yaw_rad: the target angle's σ and the mount's yaw
};

struct FrameResult {
  Fix fix;
  RawMeasurement raw;
  const detector::Detection* detection = nullptr;  ///< valid until the next process()
  geometry::Attitude attitude;                      ///< telemetry attitude at the exposure time
  bool attitude_ok = false;
  FrameTimings timings;
};

class Pipeline {
 public:
  /// Throws std::invalid_argument when the configuration cannot be used (e.g. a
  /// detector parameter the detector rejects).
  explicit Pipeline(const PipelineConfig& cfg);

  /// False when the sample is implausible and was dropped (TelemetryBuffer::push).
  bool push(const AttitudeSample& sample) { return telemetry_.push(sample); }
  bool push(const HeightSample& sample) { return telemetry_.push(sample); }

  /// grey: CV_8UC1 frame of the configured size (check accepts() where frames enter);
  /// t_ns: its exposure midpoint. Frames in time order. Never throws: every problem of a
  /// frame (wrong size, no target, telemetry missing, …) is an invalid Fix with its
  /// FixStatus. The reference stays valid until the next call.
  const FrameResult& process(const cv::Mat& grey, std::int64_t t_ns);
  bool accepts(const cv::Mat& grey) const noexcept { return detector_.accepts(grey); }

  /// Forget the lock, the smoother and the telemetry.
  void reset();

  const TelemetryBuffer& telemetry() const noexcept { return telemetry_; }
  const geometry::CameraModel& camera() const noexcept { return camera_; }
  const PipelineConfig& config() const noexcept { return cfg_; }

 private:
  void measure(const detector::Detection& det, const AttitudeAt& att, const HeightAt& baro);

  PipelineConfig cfg_;
  geometry::CameraModel camera_;
  geometry::Mount mount_;
  geometry::LocalFrame frame_;
  double target_heading_rad_;
  geometry::ErrorSources sources_;
  bool vision_yaw_;
  TelemetryBuffer telemetry_;
  detector::Detector detector_;
  Smoother smoother_;
  FrameResult result_;
  /// Last fresh measurement (for the detector's height hint).
  bool have_last_ = false;
  std::int64_t last_t_ns_ = 0;
  double last_height_m_ = 0.0;
  double last_sigma_h_m_ = 0.0, last_sigma_v_m_ = 0.0, last_sigma_yaw_rad_ = 0.0;
  HeightSource last_source_ = HeightSource::none;
};

/// Smoother and telemetry parameters from the configuration (units converted).
SmootherParams smoother_params(const SmoothingConfig& smoothing);
TelemetryParams telemetry_params(const TelemetryConfig& telemetry, const HeightConfig& height);

}  // namespace tvp::pipeline
