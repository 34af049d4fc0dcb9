#pragma once
// The configuration file (config/tvpd.toml documents every key, its unit and default).
// One file serves the daemon, tvp-replay and tvp-sim. Parsing is strict: unknown sections
// or keys, wrong types and out-of-range values are errors whose message names the file,
// the line and the key, e.g.
//   tvpd.toml:12: [smoothing] step_h_m: expected a number >= 0, got "abc"
// Values are kept in the file's units (degrees, milliseconds) in the *Config structs;
// the to_*() helpers convert them into the code's units (radians, nanoseconds).

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "tvp/capture/params.hpp"
#include "tvp/daemon/params.hpp"
#include "tvp/recording/params.hpp"
#include "tvp/detector/detector.hpp"
#include "tvp/geometry/attitude.hpp"
#include "tvp/geometry/camera.hpp"
#include "tvp/geometry/geodesy.hpp"
#include "tvp/geometry/uncertainty.hpp"
#include "tvp/output/fix_outputs.hpp"
#include "tvp/target/target.hpp"

namespace tvp::config {

/// Thrown for every configuration problem; what() is one line a field engineer can act on.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// [camera]: either an OpenCV calibration file or resolution + field of view (+ distortion).
struct CameraConfig {
  std::string calibration_file;  ///< as written in the file ("" = use fov_*); see resolved_calibration_path
  std::string resolved_calibration_path;  ///< calibration_file relative to the config file's folder
  int width_px = 1920;
  int height_px = 1080;
  double fov_x_deg = 70.0;
  double fov_y_deg = 0.0;  ///< 0 = square pixels
  geometry::Distortion distortion;
  /// The resolved intrinsics (from the calibration file or from the fov keys).
  geometry::Intrinsics intrinsics;
};

/// [mount]
struct MountConfig {
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;
  double lever_arm_x_m = 0.0, lever_arm_y_m = 0.0, lever_arm_z_m = 0.0;
};

/// [survey]: the big target's centre and the NED heading of its "up" arrow.
struct SurveyConfig {
  double lat_deg = 0.0, lon_deg = 0.0, alt_m = 0.0;
  double heading_deg = 0.0;
};

/// [telemetry]: aligning flight-controller samples with the frames' exposure times.
struct TelemetryConfig {
  /// Attitude samples bracketing an exposure time further apart than this give no fix.
  double max_gap_ms = 100.0;
  /// Camera clock minus flight-controller clock after mapping: the attitude used for a
  /// frame stamped t is the one at t + latency_ms. Measure on the hardware.
  double latency_ms = 0.0;
  /// Which yaw feeds the camera-ray rotation: "telemetry" (flight controller) or
  /// "vision" (the heading measured from the target's angle, independent of the compass).
  std::string yaw_source = "vision";
  /// "interpolate" (slerp to the exposure time) or "latest" (newest sample before it;
  /// only to measure what interpolation gains).
  std::string attitude_mode = "interpolate";
};

/// [height]: barometer or vision (paper §1.2: vision below ~40 m).
struct HeightConfig {
  double vision_below_m = 40.0;
  /// The target must appear at least this large for its size to give the height.
  double vision_min_size_px = 24.0;
  /// A baro sample older than this at the exposure time is stale.
  double baro_stale_ms = 500.0;
};

/// [smoothing] (§3.4): the output approaches each measurement by at most one step per frame.
struct SmoothingConfig {
  double step_h_m = 0.4;
  double step_v_m = 0.4;
  double step_yaw_deg = 3.0;
  /// A target lost longer than this restarts the smoother at the next measurement.
  double reset_after_loss_s = 0.5;
  /// The last output stays valid this long after the target is lost (then invalid).
  double hold_s = 0.2;
  /// Consistency gate: a measured horizontal jump beyond max_speed_m_s · Δt + gate_margin_m
  /// from the last accepted measurement is implausible (not valid) ...
  double max_speed_m_s = 20.0;
  double gate_margin_m = 2.0;
  /// ... until this many consecutive measurements agree with each other: then it is a
  /// re-acquisition and the smoother restarts there.
  int confirm_frames = 3;
  /// After a (re)acquisition the fix becomes valid at the acquire_frames-th consistent
  /// measurement (1 = at once; 2–3 guard against a single false detection).
  int acquire_frames = 1;
};

/// [uncertainty]: 1-σ error sources propagated into each fix (paper §4).
struct UncertaintyConfig {
  double attitude_deg = 0.2;
  double yaw_deg = 0.5;
  double mount_deg = 0.1;
  double pixel_px = 1.0;
  /// Barometric height σ = baro_floor_m + baro_fraction · height.
  double baro_floor_m = 0.03;
  double baro_fraction = 0.045;
  /// σ of the detector's apparent size, for the vision height σ = h · σ_size / size.
  double size_px = 1.0;
  /// σ of the detector's target angle times the target's apparent side, deg·px: the
  /// heading's σ is target_angle_deg_px / size_px (the edges' noise averages out over a
  /// larger target), combined with mount_deg for the camera's yaw misalignment.
  double target_angle_deg_px = 12.0;
};

struct Config {
  std::string path;  ///< the file it came from ("" when built from defaults)
  CameraConfig camera;
  MountConfig mount;
  target::TargetSpec target;
  SurveyConfig survey;
  detector::DetectorParams detector;
  TelemetryConfig telemetry;
  HeightConfig height;
  SmoothingConfig smoothing;
  UncertaintyConfig uncertainty;
  /// [outputs], [outputs.nmea], [outputs.mavlink]: what the flight controller is sent.
  output::OutputsConfig outputs;
  /// [capture]: the frame source. width_px/height_px are always filled in (from [camera]
  /// when the section leaves them 0) and agree with [camera]; a relative file-source
  /// device is resolved against the config file's folder.
  capture::CaptureParams capture;
  /// [daemon], [logging]: the on-board daemon (tvpd).
  daemon::DaemonParams daemon;
  daemon::LoggingParams logging;
  /// [recording]: the format the daemon records its frames in (tvp/recording/params.hpp)
  /// and, in `recorder`, the daemon's own keys of the same section (enabled, directory,
  /// split, free space; tvp/daemon/params.hpp). A relative directory is resolved against
  /// the config file's folder.
  recording::RecordingParams recording;
  daemon::RecorderParams recorder;
};

/// One `--set section.key=value` override; value is parsed as a TOML value
/// (numbers, true/false, "quoted strings"; a bare word is taken as a string). The section
/// may be nested: `--set outputs.nmea.rate_hz=10` is section "outputs.nmea", key "rate_hz".
struct Override {
  std::string section;
  std::string key;
  std::string value;
  /// Parses "section.key=value"; throws ConfigError naming the text.
  static Override parse(const std::string& text);
};

/// Reads and validates a file (throws ConfigError naming file, line and key).
Config load_file(const std::string& path, const std::vector<Override>& overrides = {});
/// Same for text already in memory; name is used in messages, base_dir resolves
/// relative paths (the calibration file).
Config load_string(const std::string& text, const std::string& name, const std::string& base_dir,
                   const std::vector<Override>& overrides = {});
/// All defaults (the values tvpd.toml documents).
Config defaults();

/// The effective configuration as TOML: every section and key of the documented default
/// file (config/tvpd.toml, built in), with each value the file `text` (and the overrides)
/// sets in its place. Parsed again with the same base_dir it gives the same Config as
/// load_string(text, …); `tvpd --check-config` prints it and a recording stores it as its
/// config.toml. Throws ConfigError like load_string for a file that does not load.
std::string effective_toml(const std::string& text, const std::string& name, const std::string& base_dir,
                           const std::vector<Override>& overrides = {});
/// The built-in copy of config/tvpd.toml.
std::string_view default_toml() noexcept;

geometry::CameraModel to_camera(const Config& cfg);
geometry::Mount to_mount(const Config& cfg);
geometry::GeodeticPoint to_survey_point(const Config& cfg);
double survey_heading_rad(const Config& cfg);
geometry::ErrorSources to_error_sources(const Config& cfg);
/// The FC's global origin for VISION_POSITION_ESTIMATE: the survey point.
link::GeoPoint to_origin(const Config& cfg);

}  // namespace tvp::config
