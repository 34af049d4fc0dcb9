#pragma once
// The daemon's own sections of tvpd.toml (config/tvpd.toml documents every key): [daemon],
// [logging] and the daemon's keys of [recording] (the format's are the recording stage's,
// tvp/recording/params.hpp). Pure values with units in their names, each with its key list
// (visit_params, tvp/core/params.hpp) and one validate() that throws tvp::ParamError naming
// the key (the config reader adds the file and line). Header-only and free of hardware
// headers, so the config library needs no daemon code.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "tvp/core/params.hpp"

namespace tvp::daemon {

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
inline constexpr Choice<FileClock> kFileClockChoices[] = {{"start", FileClock::start}, {"fc", FileClock::fc}};
inline std::string_view to_string(FileClock c) noexcept { return choice_name(kFileClockChoices, c); }

/// Bounds of the [daemon] keys.
inline constexpr double kMaxReadyTimeoutS = 600.0;      ///< longer and systemd's start timeout is the limit anyway
inline constexpr double kMaxTelemetryWaitMs = 1000.0;   ///< a frame older than 1 s is no use to the FC
inline constexpr double kMaxTargetLostS = 3600.0;
inline constexpr double kMaxTelemetryStaleMs = 60000.0;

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

/// The keys of [daemon] with their allowed values.
template <class V>
void visit_params(V& v, DaemonParams& p) {
  v.number("ready_timeout_s", p.ready_timeout_s, Range{0.0, kMaxReadyTimeoutS, true, false});
  v.number("telemetry_wait_ms", p.telemetry_wait_ms, between(0.0, kMaxTelemetryWaitMs));
  v.number("target_lost_s", p.target_lost_s, Range{0.0, kMaxTargetLostS, true, false});
  v.number("telemetry_stale_ms", p.telemetry_stale_ms, Range{0.0, kMaxTelemetryStaleMs, true, false});
  v.boolean("statustext", p.statustext);
  v.choice("file_clock", p.file_clock, kFileClockChoices);
}
/// Throws tvp::ParamError naming the [daemon] key at fault.
inline void validate(const DaemonParams& p) { check_params(p); }

/// Severity of a log line; the sd-daemon priority it is written with (<7> … <3>).
enum class LogLevel : std::uint8_t { debug, info, notice, warning, error };
inline constexpr std::array<std::string_view, 5> kLogLevelNames = {"debug", "info", "notice", "warning", "error"};
inline std::string_view to_string(LogLevel l) noexcept { return kLogLevelNames[static_cast<std::size_t>(l)]; }
inline constexpr Choice<LogLevel> kLogLevelChoices[] = {{"debug", LogLevel::debug},
                                                        {"info", LogLevel::info},
                                                        {"notice", LogLevel::notice},
                                                        {"warning", LogLevel::warning},
                                                        {"error", LogLevel::error}};

/// Log categories, each with its own level ([logging]).
enum class LogCategory : std::uint8_t { daemon, capture, detector, fc, serial, recording };
inline constexpr std::array<std::string_view, 6> kLogCategoryNames = {"daemon", "capture", "detector",
                                                                      "fc",     "serial",  "recording"};
inline std::string_view to_string(LogCategory c) noexcept { return kLogCategoryNames[static_cast<std::size_t>(c)]; }

/// A category's level in [logging]: its own, or (inherit, spelled "") the general level.
enum class CategoryLevel : std::uint8_t { inherit, debug, info, notice, warning, error };
inline constexpr Choice<CategoryLevel> kCategoryLevelChoices[] = {{"", CategoryLevel::inherit},
                                                                  {"debug", CategoryLevel::debug},
                                                                  {"info", CategoryLevel::info},
                                                                  {"notice", CategoryLevel::notice},
                                                                  {"warning", CategoryLevel::warning},
                                                                  {"error", CategoryLevel::error}};

/// [logging]: level for every category, and per-category overrides (inherit = level).
/// category[0] (the daemon's own lines) is always `level`: it has no key of its own.
struct LoggingParams {
  LogLevel level = LogLevel::info;
  std::array<CategoryLevel, kLogCategoryNames.size()> category{};
  LogLevel level_of(LogCategory c) const noexcept {
    const CategoryLevel l = category[static_cast<std::size_t>(c)];
    return l == CategoryLevel::inherit ? level : static_cast<LogLevel>(static_cast<std::uint8_t>(l) - 1);
  }
};

/// The keys of [logging]: `level`, then one per category but the daemon's ("capture" …).
template <class V>
void visit_params(V& v, LoggingParams& p) {
  v.choice("level", p.level, kLogLevelChoices);
  for (std::size_t c = 1; c < kLogCategoryNames.size(); ++c) {
    // The names are literals: data() is NUL-terminated.
    v.choice(kLogCategoryNames[c].data(), p.category[c], kCategoryLevelChoices);
  }
}
/// Throws tvp::ParamError naming the [logging] key at fault.
inline void validate(const LoggingParams& p) { check_params(p); }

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

/// Bounds of the recorder's keys.
inline constexpr double kMinSplitMb = 1.0;
inline constexpr double kMaxSizeMb = 1'000'000.0;  ///< 1 TB: beyond any board's storage
inline constexpr int kMaxQueueFrames = 64;        ///< 128 MB at 1080p: more than the board can spare

/// The daemon's keys of [recording] (the section's other keys are recording::visit_params'),
/// with their allowed values; the rule between keys is validate()'s.
template <class V>
void visit_params(V& v, RecorderParams& p) {
  v.boolean("enabled", p.enabled);
  v.text("directory", p.directory);
  v.number("split_mb", p.split_mb, between(kMinSplitMb, kMaxSizeMb));
  v.number("min_free_mb", p.min_free_mb, between(0.0, kMaxSizeMb));
  v.integer("queue_frames", p.queue_frames, IntRange{1, kMaxQueueFrames});
}
/// Throws tvp::ParamError naming the [recording] key at fault.
inline void validate(const RecorderParams& p) {
  check_params(p);
  if (p.enabled && p.directory.empty()) {
    throw ParamError("directory", "must name a directory when enabled = true", {"enabled"});
  }
}

}  // namespace tvp::daemon
