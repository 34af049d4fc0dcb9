#pragma once
// The one line a field engineer reads in `systemctl status tvpd` (sd_notify STATUS=), built
// from a snapshot of the daemon's state. Pure.
//
//   30.0 fps, tracking small target, fix σ 0.02 m | FC up (ArduPilot, UTC from FC) |
//   recording part 2, 14210 MB free | latency p50 3.1 p99 8.2 max 12.0 ms

#include <cstdint>
#include <string>

#include "tvp/core/fix.hpp"
#include "tvp/link/utc_time.hpp"

namespace tvp::daemon {

struct StatusSnapshot {
  // camera and pipeline
  bool camera_ok = false;
  std::string camera_problem;  ///< why not, when !camera_ok
  double fps = 0.0;            ///< frames processed per second, recent
  bool detected = false;
  SearchMode mode = SearchMode::full;
  TargetKind target = TargetKind::none;
  bool fix_valid = false;
  FixStatus fix_status = FixStatus::no_target;
  double sigma_h_m = 0.0;
  // flight controller
  bool fc_enabled = true;
  bool fc_heartbeat = false;
  bool fc_attitude = false;
  std::uint8_t autopilot = 0;
  link::UtcSource utc = link::UtcSource::fallback;
  // recording
  bool recording_enabled = false;
  bool recording = false;
  std::string recording_problem;
  int recording_part = 0;
  double free_mb = -1.0;  ///< < 0 unknown
  // latency, exposure → serial, recent window
  std::uint64_t latency_count = 0;
  double latency_p50_ms = 0.0, latency_p99_ms = 0.0, latency_max_ms = 0.0;
};

std::string status_line(const StatusSnapshot& s);
/// "ArduPilot", "PX4", or "autopilot N".
std::string autopilot_name(std::uint8_t mav_autopilot);

}  // namespace tvp::daemon
