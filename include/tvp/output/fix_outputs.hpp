#pragma once
// What the flight controller receives for each fix: NMEA epochs on the GPS port and
// MAVLink frames on the telemetry port, each message at its configured rate. The daemon
// pushes these bytes to its serial writers; tvp-replay writes the very same bytes to files,
// so a replay shows exactly what the FC would have been sent. Pure: no I/O of its own.

#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include <Eigen/Core>

#include "tvp/core/fix.hpp"
#include "tvp/core/telemetry.hpp"
#include "tvp/link/mavlink.hpp"
#include "tvp/link/nmea.hpp"
#include "tvp/link/rate_gate.hpp"

namespace tvp::output {

/// `[outputs]`: which streams are produced. Each stream's own settings live in
/// `[outputs.nmea]` and `[outputs.mavlink]` (link::NmeaConfig, link::MavlinkConfig).
struct OutputsConfig {
  bool nmea = true;     ///< NMEA 0183 GPS emulation (GPS port)
  bool mavlink = true;  ///< MAVLink 2 (telemetry port)
  link::NmeaConfig nmea_config;
  link::MavlinkConfig mavlink_config;
};

/// [outputs.nmea] and [outputs.mavlink]: "enabled" and each stream's own keys.
template <class V>
void visit_params(V& v, OutputsConfig& o) {
  v.section("nmea", [&](auto& n) {
    n.boolean("enabled", o.nmea);
    link::visit_params(n, o.nmea_config);
  });
  v.section("mavlink", [&](auto& m) {
    m.boolean("enabled", o.mavlink);
    link::visit_params(m, o.mavlink_config);
  });
}

/// Throws tvp::ParamError naming the key ("nmea.rate_hz", "mavlink.system_id").
void validate(const OutputsConfig& config);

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
  /// Throws tvp::ParamError (naming the nmea.* / mavlink.* key) for invalid settings.
  FixOutputs(const OutputsConfig& config, const GeodeticPoint& origin);

  /// One fix per frame, valid or not. attitude_at_fix: the FC attitude at the fix's exposure
  /// time (LANDING_TARGET in body axes); utc_ns: UTC of the exposure time if the FC told us
  /// (NMEA time fields, GPS week/ms); uav_local_ned_m: the FC's local position of the UAV at
  /// that time (PX4 LANDING_TARGET). A sink may be null when its stream is not wanted.
  void on_fix(const Fix& fix, const AttitudeSample& attitude_at_fix, std::optional<std::int64_t> utc_ns,
              const std::optional<Eigen::Vector3d>& uav_local_ned_m, ByteSink* nmea, ByteSink* mavlink);

  /// Call after an FC reboot: the global origin must be sent again.
  void resend_origin() noexcept { origin_sent_ = false; }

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
