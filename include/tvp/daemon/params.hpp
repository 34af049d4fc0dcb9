#pragma once
// The daemon's own sections of tvpd.toml (config/tvpd.toml documents every key): [daemon],
// [logging] and [recording]. Pure values with units in their names; each validate() checks
// one section as a whole and names the key that is wrong (the config reader adds the file
// and line). Header-only, so the config library needs no daemon code.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tvp::daemon {

/// A problem in one section: the key at fault and what is wrong with it.
struct ParamError {
  std::string key;
  std::string message;
};

/// Where a file source's frame times are put on our CLOCK_MONOTONIC ([daemon] file_clock).
/// A camera stamps its frames on CLOCK_MONOTONIC itself; a recording's frames are on the
/// recording's clock.
enum class FileClock : std::uint8_t {
  /// The first frame after each (re)open is "now": rehearsals without an FC, or with one
  /// that is not replaying the same recording.
  start,
  /// The recording's clock is the FC's clock, mapped by TIMESYNC like every FC time stamp:
  /// the FC simulator (tools/tvp-fc-sim) replaying the same recording then delivers the
  /// telemetry of each frame exactly as it was recorded.
  fc,
};
inline std::string_view to_string(FileClock c) noexcept { return c == FileClock::fc ? "fc" : "start"; }

/// [daemon]
struct DaemonParams {
  /// READY=1 is sent once the camera delivers frames and the FC link is up, or after this
  /// long with STATUS saying what is missing, s.
  double ready_timeout_s = 10.0;
  /// A frame waits at most this long past its exposure time (+ [telemetry] latency_ms) for
  /// the attitude sample after it, which slerp needs; then it is processed without (no fix),
  /// ms. tvp-replay's model of a recording without receive times uses it too. Above the
  /// attitude period (20 ms at 50 Hz) plus the serial transfer, below a frame interval.
  double telemetry_wait_ms = 30.0;
  /// The target lost for this long is reported to the FC (STATUSTEXT), s.
  double target_lost_s = 2.0;
  /// No attitude sample from the FC for this long: telemetry stale (STATUSTEXT, STATUS), ms.
  double telemetry_stale_ms = 500.0;
  /// Health changes (camera lost/back, target lost, telemetry stale, recording stopped) as
  /// MAVLink STATUSTEXT on the telemetry port.
  bool statustext = true;
  FileClock file_clock = FileClock::start;
};

inline std::optional<ParamError> validate(const DaemonParams& p) {
  if (!(p.ready_timeout_s > 0.0 && p.ready_timeout_s <= 600.0))
    return ParamError{"ready_timeout_s", "expected (0, 600] s"};
  if (!(p.telemetry_wait_ms >= 0.0 && p.telemetry_wait_ms <= 1000.0))
    return ParamError{"telemetry_wait_ms", "expected [0, 1000] ms"};
  if (!(p.target_lost_s > 0.0 && p.target_lost_s <= 3600.0)) return ParamError{"target_lost_s", "expected (0, 3600] s"};
  if (!(p.telemetry_stale_ms > 0.0 && p.telemetry_stale_ms <= 60000.0))
    return ParamError{"telemetry_stale_ms", "expected (0, 60000] ms"};
  return std::nullopt;
}

/// Severity of a log line; the sd-daemon priority it is written with (<7> … <3>).
enum class LogLevel : std::uint8_t { debug, info, notice, warning, error };
inline constexpr std::array<std::string_view, 5> kLogLevelNames = {"debug", "info", "notice", "warning", "error"};
inline std::string_view to_string(LogLevel l) noexcept { return kLogLevelNames[static_cast<std::size_t>(l)]; }
inline std::optional<LogLevel> log_level_from_string(std::string_view s) noexcept {
  for (std::size_t i = 0; i < kLogLevelNames.size(); ++i)
    if (kLogLevelNames[i] == s) return static_cast<LogLevel>(i);
  return std::nullopt;
}

/// Log categories, each with its own level ([logging]).
enum class LogCategory : std::uint8_t { daemon, capture, detector, fc, serial, recording };
inline constexpr std::array<std::string_view, 6> kLogCategoryNames = {"daemon", "capture", "detector",
                                                                      "fc",     "serial",  "recording"};
inline std::string_view to_string(LogCategory c) noexcept { return kLogCategoryNames[static_cast<std::size_t>(c)]; }

/// [logging]: level for every category, and per-category overrides (unset = level).
struct LoggingParams {
  LogLevel level = LogLevel::info;
  std::array<std::optional<LogLevel>, kLogCategoryNames.size()> category{};
  LogLevel level_of(LogCategory c) const noexcept { return category[static_cast<std::size_t>(c)].value_or(level); }
};

/// [recording], the daemon's keys (the format's are tvp/recording/params.hpp)
struct RecorderParams {
  bool enabled = false;
  /// Sessions are created under it (one directory each); relative to the config file.
  std::string directory = "/var/lib/tvp/recordings";
  /// A part is closed and the next one started once its video reaches this size, MB.
  double split_mb = 2048.0;
  /// Recording stops (positioning never does) while the file system has less free space
  /// than this, and resumes in a new part once there is again, MB.
  double min_free_mb = 1024.0;
  /// Frames waiting for the recorder thread; a frame that finds the queue full is dropped
  /// from the recording (counted, marked in frames.csv), never delayed. Each is one frame
  /// of memory (2 MB at 1920×1080).
  int queue_frames = 4;
};

inline std::optional<ParamError> validate(const RecorderParams& p) {
  if (p.enabled && p.directory.empty()) return ParamError{"directory", "must name a directory when enabled = true"};
  if (!(p.split_mb >= 1.0 && p.split_mb <= 1'000'000.0)) return ParamError{"split_mb", "expected [1, 1000000] MB"};
  if (!(p.min_free_mb >= 0.0 && p.min_free_mb <= 1'000'000.0))
    return ParamError{"min_free_mb", "expected [0, 1000000] MB"};
  if (p.queue_frames < 1 || p.queue_frames > 64) return ParamError{"queue_frames", "expected 1 to 64 frames"};
  return std::nullopt;
}

}  // namespace tvp::daemon
