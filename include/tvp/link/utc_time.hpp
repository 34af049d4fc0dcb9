#pragma once
// The UTC time stamped on everything the flight controller (FC) is sent: NMEA time of day
// and date, GPS_INPUT GPS week and time of week.
//
// Why it must always be there and never go back (src/link/README.md, "Time"): PX4's NMEA
// driver (GPSDriverNMEA::handleMessage) takes a GGA/RMC position only when its UTC time of
// day is strictly later than the last one it took, so an empty or repeated time publishes
// nothing, and a time that steps back is dropped until it passes the old one again.
// ArduPilot's NMEA driver builds its GPS week from the RMC date (an empty date gives week
// 1042, 1999), and AP_GPS_MAV uses GPS_INPUT's week/ms for its transport-jitter correction
// only when the week is > 0.
//
// Sources, best first (UtcSource): a recording's own wall-clock time (replays only), the
// FC's SYSTEM_TIME (mapped to our clock with TimeSync), our system clock while the kernel
// says it is synchronised (NTP/PTP over the ground link; see kernel_clock.hpp), and a
// fixed fallback. UtcTimeline turns them into one time line that is always present and
// strictly increasing:
//  * a better source, or a newer reading, that is ahead of what was sent is taken at once
//    (a step forward is harmless to both FCs: PX4 accepts any later time, and ArduPilot's
//    jitter correction takes a smaller transport offset immediately);
//  * one that is behind is approached by running slow at max_slew_ppm (never a step
//    back). 500 ppm is the kernel's own slew bound for NTP (adjtimex MAXFREQ); it keeps
//    consecutive epochs (≥ 50 ms apart) far more than the NMEA resolution (10 ms) apart,
//    and keeps the extra transport delay ArduPilot's jitter correction sees while we slew
//    below a millisecond per two seconds. A source 1 s behind is reached after 2000 s;
//    until then the output is ahead of it by at most that second, shrinking.
// Pure: no clock is read here; readings and query times are passed in.

#include <cstdint>
#include <optional>
#include <string_view>

namespace tvp::link {

/// Where a UTC reading comes from; a higher value is a better source.
enum class UtcSource : std::uint8_t {
  fallback = 0,           ///< nothing known: UtcTimelineConfig::fallback_unix_ns + CLOCK_MONOTONIC
  system_clock = 1,       ///< CLOCK_REALTIME while the kernel reports it synchronised
  flight_controller = 2,  ///< the FC's SYSTEM_TIME.time_unix_usec, at its time_boot_ms mapped by TimeSync
  recording = 3,          ///< a replay: the utc_ns the recording carries for each frame
};
std::string_view to_string(UtcSource source) noexcept;

/// 2020-01-01T00:00:00Z: the fallback's UTC at CLOCK_MONOTONIC 0. Chosen in the past, so
/// that every real source arrives ahead of it (a step forward, never a slew of years), and
/// after 2009-02-13, the oldest date PX4's GPS drivers accept as a valid UTC (GPS_EPOCH_SECS).
inline constexpr std::int64_t kFallbackUtcUnixNs = 1'577'836'800'000'000'000;

struct UtcTimelineConfig {
  /// Largest rate at which the output runs slow to reach a source that is behind, ppm of
  /// elapsed time (see above). (0, 100000]: at 10 % the 20 Hz epochs are still 45 ms apart.
  double max_slew_ppm = 500.0;
  /// UTC at CLOCK_MONOTONIC 0 while no source is known, ns since 1970 (Unix time).
  std::int64_t fallback_unix_ns = kFallbackUtcUnixNs;
  /// The system clock counts as a source only while the kernel's maximum-error estimate
  /// (adjtimex maxerror, which NTP/PTP daemons keep small) is at most this, ns.
  std::int64_t system_clock_max_error_ns = 100'000'000;
};

/// Throws std::invalid_argument naming the key (outputs.utc_slew_ppm, …).
void validate(const UtcTimelineConfig& config);

/// What the kernel says about CLOCK_REALTIME (read by read_kernel_clock(), kernel_clock.hpp).
struct KernelClockReading {
  std::int64_t realtime_ns = 0;  ///< CLOCK_REALTIME, ns since 1970
  std::int64_t mono_ns = 0;      ///< CLOCK_MONOTONIC read right after it, ns
  bool synchronised = false;     ///< adjtimex: clock state not TIME_ERROR and STA_UNSYNC clear
  std::int64_t max_error_ns = 0; ///< adjtimex maxerror (µs in the kernel), ns
};

/// Not thread-safe; owned by the thread that produces the outputs (readings from the
/// MAVLink reader thread are handed over by value).
class UtcTimeline {
 public:
  explicit UtcTimeline(const UtcTimelineConfig& config = {});

  /// A reading: the instant mono_ns on our CLOCK_MONOTONIC was utc_ns (Unix time, ns).
  /// Readings from a worse source than the best one seen so far are ignored; the best
  /// source's newest reading is the target (a source that stops keeps its last offset:
  /// two crystals drift apart by ~50 ppm, 3 ms a minute). A reading before
  /// kFallbackUtcUnixNs is implausible (an FC or board without a set clock counts from
  /// 1970 or 1980) and is ignored. Returns whether the reading was used.
  bool offer(UtcSource source, std::int64_t utc_ns, std::int64_t mono_ns) noexcept;
  /// The system clock as a source: offered only while the kernel says it is synchronised
  /// with maxerror ≤ system_clock_max_error_ns. Returns whether it was used.
  bool offer(const KernelClockReading& reading) noexcept;

  /// The UTC to send for an event at mono_ns (a fix's exposure time). Strictly increases
  /// with mono_ns; the same mono_ns again gives the same value; an earlier mono_ns (a
  /// caller's bug) gives the last value again, never an earlier one.
  std::int64_t utc_ns(std::int64_t mono_ns) noexcept;

  /// Best source seen so far (fallback until a reading arrives).
  [[nodiscard]] UtcSource source() const noexcept { return source_; }
  /// How far the output is still ahead of the best source, ns (0 once converged).
  [[nodiscard]] std::int64_t ahead_ns() const noexcept { return offset_ns_ ? *offset_ns_ - target_offset_ns_ : 0; }

  struct Counters {
    std::uint64_t steps_forward = 0;  ///< target ahead of the output: taken at once
    std::uint64_t slews = 0;          ///< target behind the output: approached at max_slew_ppm
    std::uint64_t implausible = 0;    ///< readings before kFallbackUtcUnixNs, ignored
  };
  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }

 private:
  UtcTimelineConfig config_;
  UtcSource source_ = UtcSource::fallback;
  std::int64_t target_offset_ns_;          ///< utc − mono of the best source's newest reading
  std::optional<std::int64_t> offset_ns_;  ///< utc − mono the output uses (after the first query)
  std::int64_t last_mono_ns_ = 0;
  std::int64_t last_utc_ns_ = 0;
  bool slewing_ = false;
  Counters counters_;
};

}  // namespace tvp::link
