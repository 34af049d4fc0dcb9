#include "tvp/output/fix_outputs.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "tvp/link/stream_requester.hpp"

namespace tvp::output {

namespace {
// A disabled message still needs a gate object; its rate is never used.
double gate_rate(bool enabled, double rate_hz) { return enabled ? rate_hz : 1.0; }

// The FC's own HEARTBEAT on the telemetry port, Hz (MAVLink's heartbeat rate).
constexpr double kFcHeartbeatHz = 1.0;

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0, double d = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c, d);
  return buf;
}
}  // namespace

LineLoads line_loads(const OutputsConfig& c) {
  LineLoads l;
  const double line_bytes_per_s = static_cast<double>(c.nmea_port.baud) / kSerialBitsPerByte;
  l.nmea_epoch_bytes = static_cast<double>(link::NmeaEncoder::worst_case_epoch_bytes(c.nmea_config));
  l.nmea_bytes_per_s = l.nmea_epoch_bytes * c.nmea_config.rate_hz;
  l.nmea_fix_window_s =
      static_cast<double>(link::NmeaEncoder::worst_case_fix_window_bytes(c.nmea_config)) / line_bytes_per_s;

  using link::OutMessage;
  const link::MavlinkConfig& m = c.mavlink_config;
  double tx = kTimesyncFramesPerS * static_cast<double>(link::max_frame_bytes(OutMessage::timesync));
  if (m.heartbeat) tx += m.heartbeat_rate_hz * static_cast<double>(link::max_frame_bytes(OutMessage::heartbeat));
  if (m.gps_input) tx += m.gps_input_rate_hz * static_cast<double>(link::max_frame_bytes(OutMessage::gps_input));
  if (m.vision_position)
    tx += m.vision_position_rate_hz * static_cast<double>(link::max_frame_bytes(OutMessage::vision_position_estimate));
  if (m.landing_target)
    tx += m.landing_target_rate_hz * static_cast<double>(link::max_frame_bytes(OutMessage::landing_target));
  l.mavlink_tx_bytes_per_s = tx;
  double rx = kTimesyncFramesPerS * static_cast<double>(link::max_frame_bytes(OutMessage::timesync)) +
              kFcHeartbeatHz * static_cast<double>(link::max_frame_bytes(OutMessage::heartbeat));
  for (const link::StreamRequest& r : link::default_stream_requests())
    rx += r.rate_hz * static_cast<double>(link::max_frame_bytes(r.stream));
  l.mavlink_rx_bytes_per_s = rx;
  return l;
}

std::optional<OutputsProblem> check_lines(const OutputsConfig& c) {
  const LineLoads l = line_loads(c);
  if (c.nmea) {
    const std::string s = "outputs.nmea";
    if (!serial::baud_supported(c.nmea_port.baud))
      return OutputsProblem{s, "baud", std::to_string(c.nmea_port.baud) + " is not a standard rate (4800, 9600, 19200, "
                                                                         "38400, 57600, 115200, 230400, …)"};
    const double capacity = static_cast<double>(c.nmea_port.baud) / kSerialBitsPerByte;
    if (l.nmea_bytes_per_s > kMaxLineLoad * capacity)
      return OutputsProblem{
          s, "rate_hz",
          fmt("an epoch is up to %.0f bytes; at rate_hz = %g that is %.0f bytes/s, more than 80 %% of the %.0f bytes/s "
              "the line carries",
              l.nmea_epoch_bytes, c.nmea_config.rate_hz, l.nmea_bytes_per_s, capacity) +
              " at baud = " + std::to_string(c.nmea_port.baud) +
              ": raise baud, lower rate_hz or switch off sentences (zda, gst, gsa, vtg)"};
    if (l.nmea_fix_window_s > kArduPilotNmeaWindowS)
      return OutputsProblem{s, "baud",
                            fmt("%.0f ms on the line from the first of VTG/GGA/RMC to RMC, more than the 150 ms in "
                                "which ArduPilot needs GGA, RMC and VTG of one fix",
                                l.nmea_fix_window_s * 1e3) +
                                " at baud = " + std::to_string(c.nmea_port.baud) + ": raise baud or set vtg = false"};
  }
  if (c.mavlink) {
    const std::string s = "outputs.mavlink";
    if (!serial::baud_supported(c.mavlink_port.baud))
      return OutputsProblem{s, "baud", std::to_string(c.mavlink_port.baud) + " is not a standard rate (57600, 115200, "
                                                                             "230400, 460800, 921600, …)"};
    const double capacity = static_cast<double>(c.mavlink_port.baud) / kSerialBitsPerByte;
    if (l.mavlink_tx_bytes_per_s > kMaxLineLoad * capacity)
      return OutputsProblem{s, "baud",
                            fmt("our messages need up to %.0f bytes/s (heartbeat_rate_hz, gps_input_rate_hz, "
                                "vision_position_rate_hz, landing_target_rate_hz of the enabled ones, and TIMESYNC), "
                                "more than 80 %% of the %.0f bytes/s",
                                l.mavlink_tx_bytes_per_s, capacity) +
                                " at baud = " + std::to_string(c.mavlink_port.baud) + ": raise baud or lower the rates"};
    if (l.mavlink_rx_bytes_per_s > kMaxLineLoad * capacity)
      return OutputsProblem{s, "baud",
                            fmt("the telemetry we ask the FC for (attitude 50 Hz, heights, SYSTEM_TIME) needs up to "
                                "%.0f bytes/s, more than 80 %% of the %.0f bytes/s",
                                l.mavlink_rx_bytes_per_s, capacity) +
                                " at baud = " + std::to_string(c.mavlink_port.baud) + ": raise baud"};
  }
  return std::nullopt;
}

void validate(const OutputsConfig& config) {
  check_params(config);
  try {
    link::validate(config.nmea_config);
  } catch (const ParamError& e) {
    throw e.within("nmea");
  }
  try {
    link::validate(config.mavlink_config);
  } catch (const ParamError& e) {
    throw e.within("mavlink");
  }
  for (const auto& [name, port] : {std::pair{"nmea", &config.nmea_port}, std::pair{"mavlink", &config.mavlink_port}}) {
    if (!serial::baud_supported(port->baud))
      throw ParamError(std::string(name) + ".baud", std::to_string(port->baud) +
                                                        " is not a standard rate (9600, 57600, 115200, 230400, "
                                                        "460800, 921600, …)");
  }
  link::validate(config.utc);  // its keys' ranges are the ones checked above
  // The line budgets and ArduPilot's 150 ms window, from the encoders' worst-case sizes.
  if (auto p = check_lines(config)) {
    throw ParamError(p->section.substr(std::string_view("outputs.").size()) + "." + p->key, p->message);
  }
}

FixOutputs::FixOutputs(const OutputsConfig& config, const GeodeticPoint& origin)
    : config_((validate(config), config)),
      origin_(origin),
      nmea_(config.nmea_config),
      mavlink_(config.mavlink_config),
      nmea_gate_(config.nmea_config.rate_hz),
      heartbeat_gate_(gate_rate(config.mavlink_config.heartbeat, config.mavlink_config.heartbeat_rate_hz)),
      gps_input_gate_(gate_rate(config.mavlink_config.gps_input, config.mavlink_config.gps_input_rate_hz)),
      vision_gate_(gate_rate(config.mavlink_config.vision_position, config.mavlink_config.vision_position_rate_hz)),
      landing_gate_(gate_rate(config.mavlink_config.landing_target, config.mavlink_config.landing_target_rate_hz)) {}

void FixOutputs::emit_mavlink(std::size_t n, ByteSink* sink) {
  if (n == 0) return;  // nothing valid to send (e.g. VISION_POSITION_ESTIMATE of an invalid fix)
  sink->write(std::span<const std::uint8_t>(frame_.data(), n));
  ++counters_.mavlink_frames;
}

void FixOutputs::on_fix(const Fix& fix, const AttitudeSample& attitude_at_fix, std::int64_t utc_ns,
                        const std::optional<Eigen::Vector3d>& uav_local_ned_m, ByteSink* nmea, ByteSink* mavlink) {
  if (config_.nmea && nmea && nmea_gate_.due(fix.t_ns)) {
    const std::string_view epoch = nmea_.encode(fix, utc_ns);
    nmea->write(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(epoch.data()), epoch.size()));
    ++counters_.nmea_epochs;
  }
  if (!config_.mavlink || !mavlink) return;
  const link::MavlinkConfig& m = config_.mavlink_config;
  if (m.heartbeat && heartbeat_gate_.due(fix.t_ns)) emit_mavlink(mavlink_.heartbeat(fix.valid, frame_), mavlink);
  if (m.vision_position && !origin_sent_) {
    emit_mavlink(mavlink_.set_gps_global_origin(origin_, fix.t_ns, frame_), mavlink);
    origin_sent_ = true;
  }
  if (m.gps_input && gps_input_gate_.due(fix.t_ns)) emit_mavlink(mavlink_.gps_input(fix, utc_ns, frame_), mavlink);
  if (m.vision_position && vision_gate_.due(fix.t_ns))
    emit_mavlink(mavlink_.vision_position_estimate(fix, frame_), mavlink);
  if (m.landing_target && landing_gate_.due(fix.t_ns))
    emit_mavlink(mavlink_.landing_target(fix, attitude_at_fix, uav_local_ned_m, frame_), mavlink);
}

}  // namespace tvp::output
