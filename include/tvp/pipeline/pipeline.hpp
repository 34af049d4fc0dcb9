#pragma once
// The per-frame pipeline shared by the daemon (tvpd) and tvp-replay: one grey frame and
// its exposure time in, one Fix out. No I/O of its own; all buffers are allocated in the
// constructor, so process() does not touch the heap in steady state.
//
//   telemetry at the exposure time (slerp) → detector → heading from the target's angle
//   → height (vision and/or baro) → exact ray/plane locate → uncertainty → consistency
//   gate → heading filter (FC yaw change + vision heading), height filter (baro + vision,
//   baro bias) → locate again with the filtered heading and height → position smoothing
//   (§3.4 on the innovation of a constant-velocity Kalman filter) → WGS84.
// [smoothing] mode = "paper_step" with [height] mode = "vision_below" is the earlier
// pipeline exactly (the paper's per-frame step; vision below 40 m, baro above).

#include <cstdint>

#include <opencv2/core/mat.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/detector/detector.hpp"
#include "tvp/geometry/camera.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/pipeline/heading_filter.hpp"
#include "tvp/pipeline/height_filter.hpp"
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

/// The unsmoothed measurement of one frame (for diagnostics, plots and annotation): the
/// vision heading in the ray (with yaw_source = vision) and the measured height (vision
/// when the target gives one — below vision_below_m in that mode — else the baro).
struct RawMeasurement {
  bool available = false;
  FixStatus status = FixStatus::no_target;  ///< why not, when !available
  Eigen::Vector3d uav_ned_m = Eigen::Vector3d::Zero();
  bool yaw_valid = false;
  double yaw_rad = 0.0;
  double height_m = 0.0;
  HeightSource height_source = HeightSource::none;
  /// 1 σ of uav_ned_m. With a filter ([smoothing] mode = predict or [height] mode = fused)
  /// computed only for frames whose fix uses it (rejected, acquiring, nothing filtered);
  /// NaN otherwise (the fix's σ is the filtered one).
  double sigma_h_m = 0.0, sigma_v_m = 0.0;
  double sigma_yaw_rad = 0.0;  ///< of yaw_rad: the target angle's σ and the mount's yaw
  double sigma_angle_rad = 0.0;  ///< the target angle's σ alone (white: what the heading filter averages)
  double angle_bias_rad = 0.0;   ///< its systematic σ (a low correlation score; not averaged)
  bool vision_height = false;    ///< the target's size gave a height (vision_height_m)
  double vision_height_m = 0.0;
  double vision_sigma_m = 0.0;   ///< its white σ ([height] vision_noise_px)
  double vision_bias_m = 0.0;    ///< its systematic σ ([height] vision_bias_px)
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
  /// Locate (and σ) for a detection at the given attitude (yaw included) and height:
  /// false when the geometry fails. white_h_m: the horizontal σ of the pixel noise alone.
  struct Located {
    Eigen::Vector3d ned_m = Eigen::Vector3d::Zero();
    double sigma_h_m = 0.0, sigma_v_m = 0.0, white_h_m = 0.0;
  };
  enum class Sigmas : std::uint8_t { none, total, total_and_white };
  bool locate(const detector::Detection& det, const geometry::Attitude& a, double height_m, double sigma_height_m,
              double sigma_yaw_rad, Sigmas sigmas, Located& out) const;
  /// The raw measurement's σ, when a frame needs it after all (see measure()).
  void finish_raw_sigma(const detector::Detection& det);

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
  bool predict_;       ///< [smoothing] mode = predict
  bool fused_height_;  ///< [height] mode = fused
  HeadingFilter heading_;
  HeightFilter height_;
  /// The raw measurement's inputs for finish_raw_sigma().
  geometry::Attitude raw_att_;
  double raw_sigma_height_m_ = 0.0, raw_sigma_yaw_src_ = 0.0;
  bool raw_sigma_done_ = true;
  /// The last vision height's systematic σ and when (it stays in the filtered height, via
  /// the learned baro bias, for about [height] baro_bias_time_s).
  std::int64_t vision_bias_t_ns_ = 0;
  double vision_bias_m_ = 0.0;
  double angle_bias_rad_ = 0.0;     ///< held systematic σ of the vision heading (RawMeasurement::angle_bias_rad)
  std::int64_t angle_bias_t_ns_ = 0;  ///< when it was last updated
  bool have_vision_bias_ = false;
  FrameResult result_;
  /// Last fresh measurement (for the detector's height hint).
  bool have_last_ = false;
  std::int64_t last_t_ns_ = 0;
  double last_height_m_ = 0.0;
  double last_sigma_h_m_ = 0.0, last_sigma_v_m_ = 0.0, last_sigma_yaw_rad_ = 0.0;
  HeightSource last_source_ = HeightSource::none;
};

/// Smoother, filter and telemetry parameters from the configuration (units converted).
SmootherParams smoother_params(const SmoothingConfig& smoothing);
HeadingFilterParams heading_filter_params(const SmoothingConfig& smoothing);
HeightFilterParams height_filter_params(const SmoothingConfig& smoothing, const HeightConfig& height,
                                        const UncertaintyConfig& uncertainty);
TelemetryParams telemetry_params(const TelemetryConfig& telemetry, const HeightConfig& height);

}  // namespace tvp::pipeline
