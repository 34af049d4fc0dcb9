#include "tvp/daemon/status.hpp"

#include <cstdio>

namespace tvp::daemon {

namespace {
constexpr std::uint8_t kMavAutopilotArdupilot = 3;  // MAV_AUTOPILOT_ARDUPILOTMEGA
constexpr std::uint8_t kMavAutopilotPx4 = 12;       // MAV_AUTOPILOT_PX4

std::string f1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
std::string f2(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}
}  // namespace

std::string autopilot_name(std::uint8_t a) {
  if (a == kMavAutopilotArdupilot) return "ArduPilot";
  if (a == kMavAutopilotPx4) return "PX4";
  return "autopilot " + std::to_string(a);
}

std::string status_line(const StatusSnapshot& s) {
  std::string out;
  if (!s.camera_ok) {
    out = "camera lost" + (s.camera_problem.empty() ? std::string() : " (" + s.camera_problem + ")") + ", no fix";
  } else {
    out = f1(s.fps) + " fps, ";
    if (s.detected)
      out += std::string(to_string(s.mode)) + " " + std::string(to_string(s.target)) + " target";
    else
      out += "no target (" + std::string(to_string(s.mode)) + ")";
    out += s.fix_valid ? ", fix σ " + f2(s.sigma_h_m) + " m" : ", no fix (" + std::string(to_string(s.fix_status)) + ")";
  }
  out += " | ";
  if (!s.fc_enabled) {
    out += "FC link off";
  } else if (s.fc_heartbeat && s.fc_attitude) {
    out += "FC up (" + autopilot_name(s.autopilot) + ", UTC from " + std::string(link::to_string(s.utc)) + ")";
  } else if (s.fc_heartbeat) {
    out += "FC telemetry stale (" + autopilot_name(s.autopilot) + ")";
  } else {
    out += s.fc_attitude ? "FC up, no heartbeat" : "FC down (no heartbeat)";
  }
  out += " | ";
  if (!s.recording_enabled) {
    out += "recording off";
  } else if (s.recording) {
    out += "recording part " + std::to_string(s.recording_part);
  } else {
    out += "recording stopped" + (s.recording_problem.empty() ? std::string() : " (" + s.recording_problem + ")");
  }
  if (s.recording_enabled && s.free_mb >= 0.0) out += ", " + std::to_string(static_cast<long long>(s.free_mb)) + " MB free";
  out += " | latency ";
  out += s.latency_count == 0 ? "-" : "p50 " + f1(s.latency_p50_ms) + " p99 " + f1(s.latency_p99_ms) + " max " +
                                         f1(s.latency_max_ms) + " ms";
  return out;
}

}  // namespace tvp::daemon
