#include "tvp/output/fix_outputs.hpp"

namespace tvp::output {

namespace {
// A disabled message still needs a gate object; its rate is never used.
double gate_rate(bool enabled, double rate_hz) { return enabled ? rate_hz : 1.0; }
}  // namespace

void validate(const OutputsConfig& config) {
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

void FixOutputs::on_fix(const Fix& fix, const AttitudeSample& attitude_at_fix, std::optional<std::int64_t> utc_ns,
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
