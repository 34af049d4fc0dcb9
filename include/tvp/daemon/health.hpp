#pragma once
// The daemon's health as the FC's ground station and the journal see it: state changes,
// each reported once (STATUSTEXT and one log line), never per frame. Pure: times passed in.
//
//  * camera lost / back: the source reported a loss (or cannot be opened), and the first
//    frame after it;
//  * target lost for more than [daemon] target_lost_s / back (the fix itself is already
//    invalid after [smoothing] hold_s: that is the pipeline's);
//  * recording stopped (disk space, a write error) / resumed.
// FC telemetry stale/back is the FC session's (src/fc), which sees the telemetry.

#include <cstdint>
#include <string>
#include <vector>

#include "tvp/core/fix.hpp"
#include "tvp/daemon/params.hpp"
#include "tvp/link/mavlink.hpp"

namespace tvp::daemon {

struct HealthEvent {
  LogCategory category = LogCategory::daemon;
  LogLevel level = LogLevel::notice;
  link::StatusSeverity severity = link::StatusSeverity::notice;
  std::string log_text;     ///< the journal's line
  std::string status_text;  ///< STATUSTEXT, ≤ 50 characters
};

class HealthMonitor {
 public:
  explicit HealthMonitor(std::int64_t target_lost_ns) : target_lost_ns_(target_lost_ns) {}

  /// A frame was processed at now_ns: detected = the detector found the target.
  void on_frame(std::int64_t now_ns, bool detected, std::vector<HealthEvent>& out);
  /// The camera delivers again (true) or is lost (false, with the source's reason).
  void on_camera(bool delivering, std::int64_t now_ns, const std::string& reason, std::vector<HealthEvent>& out);
  /// The recorder records (true) or stopped (false, reason); only meaningful when enabled.
  void on_recording(bool recording, const std::string& reason, std::vector<HealthEvent>& out);

  void set_target_lost_ns(std::int64_t ns) noexcept { target_lost_ns_ = ns; }
  [[nodiscard]] bool camera_ok() const noexcept { return camera_ok_; }
  [[nodiscard]] bool target_lost_reported() const noexcept { return target_lost_reported_; }

 private:
  std::int64_t target_lost_ns_;
  bool camera_ok_ = false;
  bool camera_ever_ = false;
  std::int64_t camera_lost_ns_ = 0;
  bool have_target_ = false;
  std::int64_t target_since_lost_ns_ = -1;  // when the target was last seen (lost since)
  bool target_lost_reported_ = false;
  bool recording_ = true;
};

}  // namespace tvp::daemon
