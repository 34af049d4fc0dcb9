#pragma once
// What the flight controller receives for each fix: NMEA epochs on the GPS port and
// MAVLink frames on the telemetry port, each message at its configured rate. The daemon
// pushes these bytes to its serial writers; tvp-replay writes the very same bytes to files,
// so a replay shows exactly what the FC would have been sent. Pure: no I/O of its own.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <Eigen/Core>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/link/mavlink.hpp"
#include "tvp/link/nmea.hpp"
#include "tvp/link/rate_gate.hpp"
#include "tvp/link/utc_time.hpp"
#include "tvp/serial/serial_port.hpp"

namespace tvp::output {

/// `[outputs]`: which streams are produced, the lines they go out on, and the UTC time
/// line they are stamped with. Each stream's own settings live in `[outputs.nmea]` and
/// `[outputs.mavlink]` (link::NmeaConfig, link::MavlinkConfig).
struct OutputsConfig {
  bool nmea = true;     ///< NMEA 0183 GPS emulation (GPS port)
  bool mavlink = true;  ///< MAVLink 2 (telemetry port)
  link::NmeaConfig nmea_config;
  link::MavlinkConfig mavlink_config;
  /// `[outputs.nmea] device/baud/rtscts`: the FC's GPS port (only our TX is wired).
  serial::SerialConfig nmea_port{"", 115200, false};
  /// `[outputs.mavlink] device/baud/rtscts`: the FC's telemetry port, both directions on one device.
  serial::SerialConfig mavlink_port{"", 921600, false};
  /// `[outputs] utc_*`: how the time stamped on the outputs is chosen and converges.
  link::UtcTimelineConfig utc;
};

/// Largest utc_slew_ppm: at 10 % the 20 Hz epochs are still 45 ms apart (link/utc_time.hpp).
inline constexpr double kMaxUtcSlewPpm = 100'000.0;

/// [outputs] utc_* keys, then [outputs.nmea] and [outputs.mavlink]: "enabled", each
/// stream's own keys and its serial line (device, baud, rtscts).
template <class V>
void visit_params(V& v, OutputsConfig& o) {
  v.number("utc_slew_ppm", o.utc.max_slew_ppm, Range{0.0, kMaxUtcSlewPpm, true, false});
  v.duration_ms("utc_system_clock_max_error_ms", o.utc.system_clock_max_error_ns, above(0.0));
  v.section("nmea", [&](auto& n) {
    n.boolean("enabled", o.nmea);
    link::visit_params(n, o.nmea_config);
    serial::visit_params(n, o.nmea_port);
  });
  v.section("mavlink", [&](auto& m) {
    m.boolean("enabled", o.mavlink);
    link::visit_params(m, o.mavlink_config);
    serial::visit_params(m, o.mavlink_port);
  });
}

/// Throws tvp::ParamError naming the key ("nmea.rate_hz", "mavlink.baud"), including
/// everything check_lines() finds.
void validate(const OutputsConfig& config);

/// A configuration the FC would silently drop, with the keys to change.
struct OutputsProblem {
  std::string section;  ///< "outputs.nmea", "outputs.mavlink"
  std::string key;      ///< the key whose line the message points at
  std::string message;  ///< names every key involved and what to do
};

/// Line budgets of a serial line: 8N1 = 10 bits per byte; a line loaded beyond 80 % has no
/// room for the jitter of the frame times and queues (the writer then drops whole epochs).
inline constexpr double kSerialBitsPerByte = 10.0;
inline constexpr double kMaxLineLoad = 0.8;
/// ArduPilot (AP_GPS_NMEA::_have_new_message) needs GGA, RMC and VTG of one epoch within
/// 150 ms of each other; on a slow line the epoch itself takes longer than that.
inline constexpr double kArduPilotNmeaWindowS = 0.150;
/// TIMESYNC frames per second on the telemetry port we budget for: our requests (the daemon
/// sends them at 2 Hz) and as many answers to the FC's requests.
inline constexpr double kTimesyncFramesPerS = 4.0;

/// The worst-case bytes per second each direction of each line carries, from the encoders'
/// worst-case sizes and the configured rates.
struct LineLoads {
  double nmea_epoch_bytes = 0.0;        ///< NmeaEncoder::worst_case_epoch_bytes
  double nmea_bytes_per_s = 0.0;
  double nmea_fix_window_s = 0.0;       ///< line time of ArduPilot's GGA…RMC window
  double mavlink_tx_bytes_per_s = 0.0;  ///< us → FC: our messages at their rates + TIMESYNC
  double mavlink_rx_bytes_per_s = 0.0;  ///< FC → us: the streams we request (+ its HEARTBEAT)
};
LineLoads line_loads(const OutputsConfig& config);
/// The first problem found (serial rates, NMEA budget, ArduPilot's 150 ms window, MAVLink
/// budget in both directions), or nullopt. Disabled streams are not checked.
std::optional<OutputsProblem> check_lines(const OutputsConfig& config);

/// Receives one complete message (an NMEA epoch or one MAVLink frame).
class ByteSink {
 public:
  virtual ~ByteSink() = default;
  virtual void write(std::span<const std::uint8_t> bytes) = 0;
};

/// Not thread-safe: call from the thread that produces fixes.
class FixOutputs {
 public:
  /// origin: the target's surveyed point, sent once as SET_GPS_GLOBAL_ORIGIN when
  /// VISION_POSITION_ESTIMATE is enabled (the FC's local frame then is the target's).
  /// Throws tvp::ParamError (naming the nmea.* / mavlink.* key) for invalid settings,
  /// including everything check_lines() finds.
  FixOutputs(const OutputsConfig& config, const GeodeticPoint& origin);

  /// One fix per frame, valid or not. attitude_at_fix: the FC attitude at the fix's exposure
  /// time (LANDING_TARGET in body axes); utc_ns: UTC of the exposure time from the time line
  /// (link::UtcTimeline::utc_ns(fix.t_ns)): NMEA time and date, GPS_INPUT week/ms;
  /// uav_local_ned_m: the FC's local position of the UAV at that time (PX4 LANDING_TARGET).
  /// A sink may be null when its stream is not wanted.
  void on_fix(const Fix& fix, const AttitudeSample& attitude_at_fix, std::int64_t utc_ns,
              const std::optional<Eigen::Vector3d>& uav_local_ned_m, ByteSink* nmea, ByteSink* mavlink);

  /// Call after an FC reboot: the global origin must be sent again.
  void resend_origin() noexcept { origin_sent_ = false; }

  /// The MAVLink encoder these outputs use. Whoever else sends on the same port (TIMESYNC,
  /// stream requests, STATUSTEXT: the daemon's FC session) encodes with it too, so the FC
  /// sees one sequence of frame numbers from us (it counts gaps as lost frames).
  link::MavlinkEncoder& mavlink_encoder() noexcept { return mavlink_; }

  struct Counters {
    std::uint64_t nmea_epochs = 0;
    std::uint64_t mavlink_frames = 0;
  };
  const Counters& counters() const noexcept { return counters_; }

 private:
  void emit_mavlink(std::size_t n, ByteSink* sink);

  OutputsConfig config_;
  GeodeticPoint origin_;
  link::NmeaEncoder nmea_;
  link::MavlinkEncoder mavlink_;
  link::RateGate nmea_gate_;
  link::RateGate heartbeat_gate_;
  link::RateGate gps_input_gate_;
  link::RateGate vision_gate_;
  link::RateGate landing_gate_;
  bool origin_sent_ = false;
  std::array<std::uint8_t, link::kMavlinkMaxFrameBytes> frame_{};
  Counters counters_;
};

}  // namespace tvp::output
