#pragma once
// systemd's notification protocol (sd_notify(3)) through libsystemd: READY=1, STATUS=…,
// WATCHDOG=1, STOPPING=1. Without systemd (no NOTIFY_SOCKET), or in a build without
// libsystemd, every call does nothing: the daemon runs the same.

#include <chrono>
#include <optional>
#include <string_view>

namespace tvp::daemon {

class Notifier {
 public:
  Notifier();
  /// NOTIFY_SOCKET is set (started by systemd with Type=notify, or by a test).
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// WatchdogSec of the unit (WATCHDOG_USEC for this pid), when enabled.
  [[nodiscard]] std::optional<std::chrono::microseconds> watchdog() const noexcept { return watchdog_; }
  /// Whether this build can notify at all (linked with libsystemd).
  static bool supported() noexcept;
  /// Sends newline-separated assignments, e.g. "READY=1\nSTATUS=…". False if it failed.
  bool send(std::string_view state) const;

 private:
  bool active_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace tvp::daemon
