#pragma once
// The configuration file (config/tvpd.toml documents every key, its unit and default).
// One file serves the daemon, tvp-replay and tvp-sim. Parsing is strict: unknown sections
// or keys, wrong types and out-of-range values are errors whose message names the file,
// the line and the key, e.g.
//   tvpd.toml:12: [smoothing] step_h_m: expected a number >= 0, got "abc"
// Every section is a stage's own parameter struct, in the units of its keys, with the
// stage's key list and validate() (tvp/core/params.hpp); this library only maps the TOML
// onto them (toml_section.hpp) and puts the file, line and key in front of the stage's
// message. Each stage converts its units once, when it is built.

#include <string>
#include <vector>

#include "tvp/capture/params.hpp"
#include "tvp/config/config_error.hpp"
#include "tvp/daemon/params.hpp"
#include "tvp/output/fix_outputs.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/recording/params.hpp"

namespace tvp::config {

/// A whole configuration: the pipeline's sections ([camera] [mount] [target] [survey]
/// [detector] [telemetry] [height] [smoothing] [uncertainty]), the flight-controller
/// outputs, the frame source and the recording format. camera.intrinsics and camera.resolved_calibration_path are filled by the
/// loader; detector.fx_px is the camera's (eq. 6 compares sizes with heights through it).
struct Config : pipeline::PipelineConfig {
  std::string path;  ///< the file it came from ("" when built from defaults)
  /// [outputs], [outputs.nmea], [outputs.mavlink]: what the flight controller is sent.
  output::OutputsConfig outputs;
  /// [capture]: the frame source. width_px/height_px are always filled in (from [camera]
  /// when the section leaves them 0) and agree with [camera]; a relative file-source
  /// device is resolved against the config file's folder.
  capture::CaptureParams capture;
  /// [daemon], [logging]: the on-board daemon tvpd (tvp/daemon/params.hpp).
  daemon::DaemonParams daemon;
  daemon::LoggingParams logging;
  /// [recording]: one section, two stages' keys. `recording`: the format the frames are
  /// written in (tvp/recording/params.hpp); `recorder`: the daemon's own keys (enabled,
  /// directory, split, free space, queue; tvp/daemon/params.hpp). A relative directory is
  /// resolved against the config file's folder.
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

/// Every top-level section name, in file order ("camera" … "recording"): to_toml of all
/// of them is the whole effective configuration (`tvpd --check-config`).
std::vector<std::string> section_names();

/// The named sections ("camera", "outputs", …; top-level names, in this order) as TOML,
/// every key of each, separated by blank lines; load_string of the text gives back the
/// same values. Throws ConfigError for a name that is not a section.
std::string to_toml(const Config& cfg, const std::vector<std::string>& sections);

}  // namespace tvp::config
