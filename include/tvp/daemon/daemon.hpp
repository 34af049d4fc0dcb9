#pragma once
// tvpd, the on-board daemon: camera → run loop → flight controller, with recording, under
// systemd (src/daemon/README.md: threads, signals, systemd, recording, logging).

#include <optional>
#include <string>
#include <vector>

#include "tvp/config/config.hpp"

namespace tvp::daemon {

struct DaemonOptions {
  std::string config_path;
  std::vector<config::Override> overrides;
};

/// The effective configuration as TOML: every section and key (config::to_toml of
/// config::section_names()), the values cfg holds (the file's and --set's, defaults for the
/// rest), under a comment naming where it came from. Loaded again it gives the same values.
std::string effective_toml(const config::Config& cfg);

/// The configuration tvpd runs with: the file (and --set) loaded and checked, then its
/// effective text (every key, effective_toml) loaded again, so that what runs is
/// exactly what a recording's config.toml says. Throws config::ConfigError naming file, line
/// and key, also for what only the daemon needs (a device for every enabled output).
struct LoadedConfig {
  config::Config config;
  std::string effective_toml;
};
LoadedConfig load_daemon_config(const DaemonOptions& options);

/// What the daemon needs beyond what the config reader checks: the serial devices of the
/// enabled outputs. Names the section and key; nullopt when fine.
std::optional<std::string> daemon_config_problem(const config::Config& cfg);

/// A reloaded configuration as far as it can take effect without a restart: new_toml with
/// the keys that need a restart (camera and capture, the serial ports and ids, the survey
/// point, the recording directory, …) taken from running_toml. not_applied lists those that
/// differed ("[capture] device").
std::string apply_live(const std::string& running_toml, const std::string& new_toml,
                       std::vector<std::string>& not_applied);

/// Runs until SIGTERM or SIGINT (exit code 0); SIGHUP reloads. Throws config::ConfigError
/// when the configuration is invalid (nothing was started then).
int run_daemon(const DaemonOptions& options);

}  // namespace tvp::daemon
