#pragma once
// The flight-controller session (src/fc/README.md): everything tvpd says to and hears from
// the FC, on one thread. It owns
//  * the MAVLink reader of the telemetry port and, through it, the TIMESYNC offset (our
//    requests every timesync_period; the FC's requests answered at once);
//  * the UTC time line (link::UtcTimeline): the FC's SYSTEM_TIME, the system clock while the
//    kernel says it is synchronised, else the fallback;
//  * the stream requests (SET_MESSAGE_INTERVAL for ATTITUDE 50 Hz, GLOBAL_POSITION_INT and
//    ALTITUDE 10 Hz, SYSTEM_TIME 1 Hz; ATTITUDE_QUATERNION when ATTITUDE is refused), sent
//    one at a time until acknowledged and sent again while the FC does not deliver them;
//  * the outputs (output::FixOutputs: NMEA on the GPS port, MAVLink on the telemetry port),
//    bound to their ports at construction, and the origin sent again after an FC reboot;
//  * the FC's side of the health: attitude stale and back, as STATUSTEXT like the daemon's
//    other health changes.
// Pure: bytes in (on_bytes), bytes out (Port), time passed in; no clock, no I/O, no threads.
// Every method from one thread (the daemon's I/O thread). The telemetry it decodes leaves
// through TelemetrySink, which must not block (the daemon's is a bounded queue).

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/link/mavlink.hpp"
#include "tvp/link/stream_requester.hpp"
#include "tvp/link/utc_time.hpp"
#include "tvp/output/fix_outputs.hpp"

namespace tvp::fc {

/// One serial line's transmit side; tag travels with the bytes (the daemon measures the
/// latency from a fix's exposure time to the moment its bytes reach the kernel).
class Port {
 public:
  virtual ~Port() = default;
  virtual void send(std::span<const std::uint8_t> bytes, std::int64_t tag) = 0;
};

/// Decoded telemetry for the pipeline; rx_ns: when the bytes were read (CLOCK_MONOTONIC).
class TelemetrySink {
 public:
  virtual ~TelemetrySink() = default;
  virtual void attitude(const AttitudeSample& sample, std::int64_t rx_ns) = 0;
  virtual void height(const HeightSample& sample, std::int64_t rx_ns) = 0;
};

/// Where the session's own events go (one line each: reboot, streams, stale telemetry).
class EventSink {
 public:
  enum class Level : std::uint8_t { info, notice, warning };
  virtual ~EventSink() = default;
  virtual void event(Level level, std::string_view text) = 0;
};

struct SessionConfig {
  output::OutputsConfig outputs;
  GeodeticPoint origin;  ///< the target's surveyed point (SET_GPS_GLOBAL_ORIGIN)
  /// No attitude for this long: stale ([daemon] telemetry_stale_ms), ns.
  std::int64_t telemetry_stale_ns = 500'000'000;
  /// Health changes as STATUSTEXT ([daemon] statustext).
  bool statustext = true;
  /// Our TIMESYNC requests: 2 Hz, within the line budget (output::kTimesyncFramesPerS).
  std::int64_t timesync_period_ns = 500'000'000;
  /// No HEARTBEAT from the FC for this long: the link is down (MAVLink's 3 missed beats).
  std::int64_t heartbeat_timeout_ns = 3'000'000'000;
  /// A requested stream is checked over this window; one delivering less than half its
  /// requested rate (after the grace period since it was requested) is asked for again.
  std::int64_t delivery_window_ns = 2'000'000'000;
  std::int64_t delivery_grace_ns = 3'000'000'000;
};

struct StreamStatus {
  link::FcStream stream;
  double requested_hz = 0.0;
  double measured_hz = 0.0;  ///< over the last delivery window
  link::StreamRequester::State state = link::StreamRequester::State::pending;
  std::uint64_t re_requests = 0;
};

struct SessionState {
  bool heartbeat = false;      ///< an FC HEARTBEAT within heartbeat_timeout
  bool attitude_fresh = false; ///< an attitude sample within telemetry_stale
  bool time_synced = false;    ///< TIMESYNC round trip (or one-way) offset known
  std::int64_t offset_ns = 0;  ///< t_mono = t_fc + offset
  std::int64_t offset_uncertainty_ns = 0;
  link::UtcSource utc_source = link::UtcSource::fallback;
  std::uint8_t autopilot = 0;  ///< MAV_AUTOPILOT of the FC's HEARTBEAT (3 ArduPilot, 12 PX4)
  int reboots = 0;
  std::uint64_t attitude_samples = 0, height_samples = 0;
  std::uint64_t fixes = 0, nmea_epochs = 0, mavlink_frames = 0, statustexts = 0;
  std::vector<StreamStatus> streams;
  /// The FC link is usable: HEARTBEAT and fresh attitude.
  [[nodiscard]] bool link_up() const noexcept { return heartbeat && attitude_fresh; }
};

/// A fix for the outputs, with the FC attitude at its exposure time (LANDING_TARGET).
struct FixEvent {
  Fix fix;
  AttitudeSample attitude_at_fix;
  /// The bytes are tagged with the fix's exposure time for the latency measurement; false
  /// for the no-fix epochs sent while no frame arrives (they have no exposure).
  bool measure_latency = true;
};

class FcSession {
 public:
  /// nmea / mavlink: the ports (null when the stream is disabled). Throws
  /// std::invalid_argument for outputs settings FixOutputs refuses.
  FcSession(const SessionConfig& config, Port* nmea, Port* mavlink, TelemetrySink& telemetry, EventSink* events);
  ~FcSession();
  FcSession(const FcSession&) = delete;
  FcSession& operator=(const FcSession&) = delete;

  /// Bytes read from the telemetry port at rx_ns.
  void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t rx_ns);
  /// Timers: TIMESYNC requests, stream requests, delivery and staleness checks. Call at
  /// least every 100 ms (the daemon's timerfd), and after on_bytes.
  void tick(std::int64_t now_ns);
  /// The kernel's view of the system clock (link::read_kernel_clock), about once a second.
  void offer_kernel_clock(const link::KernelClockReading& reading);

  /// Sends what the outputs are due for this fix; returns the UTC it was stamped with.
  std::int64_t on_fix(const FixEvent& event);
  /// A health change for the ground station (STATUSTEXT, when enabled).
  void status_text(link::StatusSeverity severity, std::string_view text);
  /// A reloaded configuration: new output rates (ports, origin and ids cannot change live).
  void reconfigure(const output::OutputsConfig& outputs);

  [[nodiscard]] const SessionState& state() const noexcept { return state_; }
  /// The FC-clock offset (t_mono = t_fc + offset) when known.
  [[nodiscard]] std::optional<std::int64_t> fc_offset_ns() const noexcept;

 private:
  struct Reader;  // the MavlinkSink of the reader
  friend struct Reader;
  /// Arrival times of one stream, for the delivery check.
  struct Delivery {
    link::FcStream stream;
    std::vector<std::int64_t> arrivals;  // ring
    std::size_t next = 0, count = 0;
    std::int64_t requested_ns = -1;  // when the current grace period started
    std::uint64_t re_requests = 0;   // in the current shortfall
  };

  void send_mavlink(std::size_t n, std::int64_t tag);
  void event(EventSink::Level level, const std::string& text);
  Delivery* delivery(link::FcStream stream);
  void note_arrival(link::FcStream stream, std::int64_t rx_ns);
  double measured_hz(link::FcStream stream, std::int64_t now_ns);
  void check_requester(link::StreamRequester& r, std::int64_t now_ns);
  void check_delivery(std::int64_t now_ns);
  void check_staleness(std::int64_t now_ns);
  void handle_attitude(const AttitudeSample& s, link::AttitudeSource source);
  void handle_height(const HeightSample& s, link::FcHeightSource source);

  SessionConfig config_;
  Port* nmea_;
  Port* mavlink_;
  TelemetrySink& telemetry_;
  EventSink* events_;
  std::unique_ptr<Reader> sink_;
  link::MavlinkReader reader_;
  std::unique_ptr<output::FixOutputs> outputs_;
  link::UtcTimeline utc_;
  link::StreamRequester requester_;
  std::optional<link::StreamRequester> fallback_;  // ATTITUDE_QUATERNION when ATTITUDE is refused
  std::array<std::uint8_t, link::kMavlinkMaxFrameBytes> frame_{};

  std::int64_t rx_ns_ = 0;  // of the bytes being fed
  std::int64_t next_timesync_ns_ = 0;
  std::int64_t last_heartbeat_ns_ = -1;
  std::int64_t last_attitude_rx_ns_ = -1;
  std::int64_t last_attitude_msg_ns_[2] = {-1, -1};  // by AttitudeSource
  std::int64_t last_height_msg_ns_[2] = {-1, -1};    // by FcHeightSource
  std::optional<link::FcHeightSource> height_source_;
  std::optional<link::FcLocalPosition> local_;
  bool stale_reported_ = false;
  bool ever_attitude_ = false;
  std::vector<Delivery> deliveries_;
  SessionState state_;
};

}  // namespace tvp::fc
