// tvpd: the on-board daemon. Camera → run loop → flight controller, with recording, under
// systemd (src/daemon/README.md).
//
//   tvpd [--config FILE] [--set section.key=value …] [--check-config] [--version] [--help]
//
// Refuses to start on an invalid configuration, naming the file, line and key (exit 1).
// --check-config prints the effective configuration (every key, defaults filled in) and
// exits 0, or the error and exits 1. SIGTERM/SIGINT stop it (exit 0), SIGHUP reloads.

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "tvp/daemon/daemon.hpp"

int main(int argc, char** argv) {
  CLI::App app{"tvpd: the tvp on-board daemon (camera -> pipeline -> flight controller, with recording)."};
  std::string config = TVP_DEFAULT_CONFIG;
  std::vector<std::string> sets;
  bool check = false, version = false;
  app.add_option("--config", config, "configuration file")->capture_default_str();
  app.add_option("--set", sets, "override a key, e.g. --set outputs.nmea.rate_hz=10 (repeatable)");
  app.add_flag("--check-config", check, "print the effective configuration (defaults filled in) and exit 0, or 1");
  app.add_flag("--version", version, "print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (version) {
    std::printf("tvpd %s\n", TVP_VERSION);
    return 0;
  }
  // Errors are ours to report; OpenCV's backend chatter would only bury them.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  tvp::daemon::DaemonOptions options;
  options.config_path = config;
  try {
    for (const auto& s : sets) options.overrides.push_back(tvp::config::Override::parse(s));
    if (check) {
      const tvp::daemon::LoadedConfig l = tvp::daemon::load_daemon_config(options);
      std::cout << l.effective_toml;
      return 0;
    }
    return tvp::daemon::run_daemon(options);
  } catch (const tvp::config::ConfigError& e) {
    // sd-daemon prefix: journald files it as an error.
    std::fprintf(stderr, "<3>tvpd: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "<3>tvpd: %s\n", e.what());
    return 1;
  }
}
