#include "tvp/daemon/health.hpp"

#include <cstdio>

namespace tvp::daemon {

namespace {
std::string seconds(std::int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f s", static_cast<double>(ns) * 1e-9);
  return b;
}
}  // namespace

void HealthMonitor::on_frame(std::int64_t now_ns, bool detected, std::vector<HealthEvent>& out) {
  if (detected) {
    if (target_lost_reported_)
      out.push_back({LogCategory::detector, LogLevel::notice, link::StatusSeverity::notice,
                     "target back after " + seconds(now_ns - target_since_lost_ns_), "tvp: target back"});
    target_lost_reported_ = false;
    have_target_ = true;
    target_since_lost_ns_ = now_ns;
    return;
  }
  if (target_since_lost_ns_ < 0) target_since_lost_ns_ = now_ns;  // never seen: lost since the start
  if (!target_lost_reported_ && now_ns - target_since_lost_ns_ >= target_lost_ns_) {
    target_lost_reported_ = true;
    out.push_back({LogCategory::detector, LogLevel::warning, link::StatusSeverity::warning,
                   std::string(have_target_ ? "target lost for " : "no target seen for ") +
                       seconds(now_ns - target_since_lost_ns_) + ": no fix until it is seen again",
                   have_target_ ? "tvp: target lost, no fix" : "tvp: no target in view, no fix"});
  }
}

void HealthMonitor::on_camera(bool delivering, std::int64_t now_ns, const std::string& reason,
                              std::vector<HealthEvent>& out) {
  if (delivering == camera_ok_) return;
  camera_ok_ = delivering;
  if (delivering) {
    if (camera_ever_)
      out.push_back({LogCategory::capture, LogLevel::notice, link::StatusSeverity::notice,
                     "camera back after " + seconds(now_ns - camera_lost_ns_), "tvp: camera back"});
    camera_ever_ = true;
    return;
  }
  camera_lost_ns_ = now_ns;
  out.push_back({LogCategory::capture, LogLevel::error, link::StatusSeverity::error,
                 "camera lost (" + reason + "): no fix until frames return", "tvp: camera lost, no fix"});
}

void HealthMonitor::on_recording(bool recording, const std::string& reason, std::vector<HealthEvent>& out) {
  if (recording == recording_) return;
  recording_ = recording;
  if (recording)
    out.push_back({LogCategory::recording, LogLevel::notice, link::StatusSeverity::notice, "recording resumed: " + reason,
                   "tvp: recording resumed"});
  else
    out.push_back({LogCategory::recording, LogLevel::warning, link::StatusSeverity::warning,
                   "recording stopped: " + reason + " (positioning continues)", "tvp: recording stopped"});
}

}  // namespace tvp::daemon
