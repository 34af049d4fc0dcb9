// The only translation unit that includes the mavgen-generated MAVLink headers: their
// helpers are `static inline` with per-file channel state, so keeping them here gives one
// copy and lets us pass our own per-instance mavlink_status_t everywhere.
#include "tvp/link/mavlink.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include <common/mavlink.h>

#include "tvp/core/rotation.hpp"

namespace tvp::link {

static_assert(kMavlinkMaxFrameBytes == MAVLINK_MAX_PACKET_LEN);
// stream_requester.cpp relies on these without including the generated headers
static_assert(MAV_CMD_SET_MESSAGE_INTERVAL == 511 && MAV_RESULT_ACCEPTED == 0 && MAV_RESULT_IN_PROGRESS == 5);
static_assert(static_cast<int>(StatusSeverity::error) == MAV_SEVERITY_ERROR &&
              static_cast<int>(StatusSeverity::warning) == MAV_SEVERITY_WARNING &&
              static_cast<int>(StatusSeverity::notice) == MAV_SEVERITY_NOTICE &&
              static_cast<int>(StatusSeverity::info) == MAV_SEVERITY_INFO);
static_assert(kStatusTextMaxChars == sizeof(mavlink_statustext_t::text));

namespace {

constexpr std::int64_t kNsPerUs = 1000;
constexpr std::int64_t kNsPerMs = 1'000'000;
// GPS epoch 1980-01-06 in Unix seconds.
constexpr std::int64_t kGpsEpochUnixS = 315'964'800;
constexpr std::int64_t kMsPerWeek = 604'800'000;
constexpr double kMinDop = 0.1;
constexpr double kMaxDop = 99.99;

std::int32_t deg_e7(double deg) noexcept { return static_cast<std::int32_t>(std::llround(deg * 1e7)); }

// cdeg heading for GPS_INPUT: 0 = "not available", so north is sent as 36000.
std::uint16_t yaw_cdeg(double yaw_rad) noexcept {
  double deg = std::fmod(yaw_rad * 180.0 / std::numbers::pi, 360.0);
  if (deg < 0.0) deg += 360.0;
  const long cd = std::lround(deg * 100.0);
  return static_cast<std::uint16_t>(cd <= 0 || cd >= 36000 ? 36000 : cd);
}

}  // namespace

void validate(const MavlinkConfig& c) { check_params(c); }

std::uint32_t message_id(FcStream stream) noexcept {
  switch (stream) {
    case FcStream::attitude: return MAVLINK_MSG_ID_ATTITUDE;
    case FcStream::attitude_quaternion: return MAVLINK_MSG_ID_ATTITUDE_QUATERNION;
    case FcStream::global_position_int: return MAVLINK_MSG_ID_GLOBAL_POSITION_INT;
    case FcStream::altitude: return MAVLINK_MSG_ID_ALTITUDE;
    case FcStream::vfr_hud: return MAVLINK_MSG_ID_VFR_HUD;
    case FcStream::scaled_pressure: return MAVLINK_MSG_ID_SCALED_PRESSURE;
    case FcStream::system_time: return MAVLINK_MSG_ID_SYSTEM_TIME;
    case FcStream::local_position_ned: return MAVLINK_MSG_ID_LOCAL_POSITION_NED;
  }
  return 0;
}

std::size_t max_frame_bytes(OutMessage message) noexcept {
  std::size_t payload = 0;
  switch (message) {
    case OutMessage::heartbeat: payload = MAVLINK_MSG_ID_HEARTBEAT_LEN; break;
    case OutMessage::gps_input: payload = MAVLINK_MSG_ID_GPS_INPUT_LEN; break;
    case OutMessage::vision_position_estimate: payload = MAVLINK_MSG_ID_VISION_POSITION_ESTIMATE_LEN; break;
    case OutMessage::set_gps_global_origin: payload = MAVLINK_MSG_ID_SET_GPS_GLOBAL_ORIGIN_LEN; break;
    case OutMessage::landing_target: payload = MAVLINK_MSG_ID_LANDING_TARGET_LEN; break;
    case OutMessage::timesync: payload = MAVLINK_MSG_ID_TIMESYNC_LEN; break;
    case OutMessage::command_long: payload = MAVLINK_MSG_ID_COMMAND_LONG_LEN; break;
    case OutMessage::statustext: payload = MAVLINK_MSG_ID_STATUSTEXT_LEN; break;
  }
  return payload + MAVLINK_NUM_NON_PAYLOAD_BYTES;
}

std::size_t max_frame_bytes(FcStream stream) noexcept {
  std::size_t payload = 0;
  switch (stream) {
    case FcStream::attitude: payload = MAVLINK_MSG_ID_ATTITUDE_LEN; break;
    case FcStream::attitude_quaternion: payload = MAVLINK_MSG_ID_ATTITUDE_QUATERNION_LEN; break;
    case FcStream::global_position_int: payload = MAVLINK_MSG_ID_GLOBAL_POSITION_INT_LEN; break;
    case FcStream::altitude: payload = MAVLINK_MSG_ID_ALTITUDE_LEN; break;
    case FcStream::vfr_hud: payload = MAVLINK_MSG_ID_VFR_HUD_LEN; break;
    case FcStream::scaled_pressure: payload = MAVLINK_MSG_ID_SCALED_PRESSURE_LEN; break;
    case FcStream::system_time: payload = MAVLINK_MSG_ID_SYSTEM_TIME_LEN; break;
    case FcStream::local_position_ned: payload = MAVLINK_MSG_ID_LOCAL_POSITION_NED_LEN; break;
  }
  return payload + MAVLINK_NUM_NON_PAYLOAD_BYTES;
}

// ---- encoder ---------------------------------------------------------------------------

struct MavlinkEncoder::State {
  mavlink_status_t status{};  // tx sequence number; zero flags = MAVLink 2 out
  mavlink_message_t msg{};
};

MavlinkEncoder::MavlinkEncoder(const MavlinkConfig& config)
    : config_(config), state_(std::make_unique<State>()), velocity_(config.velocity) {
  validate(config_);
}
MavlinkEncoder::~MavlinkEncoder() = default;

namespace {
std::size_t to_wire(const mavlink_message_t& msg, std::span<std::uint8_t> out) {
  return mavlink_msg_to_send_buffer(out.data(), &msg);
}
}  // namespace

#define TVP_ENCODE(name, value)                                                                        \
  do {                                                                                                  \
    if (out.size() < kMavlinkMaxFrameBytes) return 0;                                                   \
    mavlink_msg_##name##_encode_status(config_.system_id, config_.component_id, &state_->status,       \
                                       &state_->msg, &(value));                                         \
    return to_wire(state_->msg, out);                                                                   \
  } while (false)

std::size_t MavlinkEncoder::heartbeat(bool active, std::span<std::uint8_t> out) {
  mavlink_heartbeat_t hb{};
  hb.type = MAV_TYPE_ONBOARD_CONTROLLER;
  hb.autopilot = MAV_AUTOPILOT_INVALID;
  hb.base_mode = 0;
  hb.custom_mode = 0;
  hb.system_status = active ? MAV_STATE_ACTIVE : MAV_STATE_STANDBY;
  TVP_ENCODE(heartbeat, hb);
}

std::size_t MavlinkEncoder::gps_input(const Fix& fix, std::int64_t utc_ns, std::span<std::uint8_t> out) {
  const bool valid = fix.valid && std::isfinite(fix.lat_deg) && std::isfinite(fix.lon_deg) && std::isfinite(fix.alt_m);
  const GroundVelocity vel = velocity_.update(fix);
  mavlink_gps_input_t g{};
  g.time_usec = static_cast<std::uint64_t>(std::max<std::int64_t>(0, fix.t_ns / kNsPerUs));
  g.gps_id = config_.gps_id;
  // GPS time = UTC + leap seconds, counted from 1980-01-06 (ms resolution, truncated like
  // a receiver's time of week).
  const std::int64_t gps_ms = utc_ns / kNsPerMs - kGpsEpochUnixS * 1000 + config_.gps_leap_seconds * 1000LL;
  if (gps_ms > 0) {
    g.time_week = static_cast<std::uint16_t>(gps_ms / kMsPerWeek);
    g.time_week_ms = static_cast<std::uint32_t>(gps_ms % kMsPerWeek);
  }
  // We never measure speed accuracy; velocity only if configured and available.
  std::uint16_t ignore = GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY;
  const bool send_vel = config_.send_velocity && valid && vel.valid;
  if (!send_vel) ignore |= GPS_INPUT_IGNORE_FLAG_VEL_HORIZ | GPS_INPUT_IGNORE_FLAG_VEL_VERT;
  if (valid) {
    g.fix_type = GPS_FIX_TYPE_3D_FIX;
    g.lat = deg_e7(fix.lat_deg);
    g.lon = deg_e7(fix.lon_deg);
    g.alt = static_cast<float>(fix.alt_m - config_.geoid_separation_m);
    g.hdop = static_cast<float>(std::clamp(std::numbers::sqrt2 * fix.sigma_h_m / config_.uere_m, kMinDop, kMaxDop));
    g.vdop = static_cast<float>(std::clamp(fix.sigma_v_m / config_.uere_m, kMinDop, kMaxDop));
    g.horiz_accuracy = static_cast<float>(fix.sigma_h_m);
    g.vert_accuracy = static_cast<float>(fix.sigma_v_m);
    g.satellites_visible = static_cast<std::uint8_t>(config_.satellites);
    g.yaw = fix.yaw_valid && std::isfinite(fix.yaw_rad) ? yaw_cdeg(fix.yaw_rad) : 0;
    if (send_vel) {
      g.vn = static_cast<float>(vel.ned_mps.x());
      g.ve = static_cast<float>(vel.ned_mps.y());
      g.vd = static_cast<float>(vel.ned_mps.z());
    }
  } else {
    g.fix_type = GPS_FIX_TYPE_NO_FIX;
    ignore |= GPS_INPUT_IGNORE_FLAG_ALT | GPS_INPUT_IGNORE_FLAG_HDOP | GPS_INPUT_IGNORE_FLAG_VDOP |
              GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY | GPS_INPUT_IGNORE_FLAG_VERTICAL_ACCURACY;
  }
  g.ignore_flags = ignore;
  TVP_ENCODE(gps_input, g);
}

std::size_t MavlinkEncoder::vision_position_estimate(const Fix& fix, std::span<std::uint8_t> out) {
  if (!fix.valid || !fix.uav_ned_m.allFinite()) return 0;
  mavlink_vision_position_estimate_t v{};
  v.usec = static_cast<std::uint64_t>(std::max<std::int64_t>(0, fix.t_ns / kNsPerUs));
  v.x = static_cast<float>(fix.uav_ned_m.x());
  v.y = static_cast<float>(fix.uav_ned_m.y());
  v.z = static_cast<float>(fix.uav_ned_m.z());
  const bool yaw_ok = fix.yaw_valid && std::isfinite(fix.yaw_rad);
  v.roll = 0.0F;
  v.pitch = 0.0F;
  v.yaw = yaw_ok ? static_cast<float>(fix.yaw_rad) : 0.0F;
  // Upper triangle of the 6×6 (x, y, z, roll, pitch, yaw) covariance, row-major: the
  // diagonal sits at 0, 6, 11, 15, 18, 20. Axes are treated as uncorrelated.
  const auto unmeasured = static_cast<float>(config_.unmeasured_angle_variance_rad2);
  std::fill(std::begin(v.covariance), std::end(v.covariance), 0.0F);
  v.covariance[0] = static_cast<float>(fix.sigma_h_m * fix.sigma_h_m);
  v.covariance[6] = v.covariance[0];
  v.covariance[11] = static_cast<float>(fix.sigma_v_m * fix.sigma_v_m);
  v.covariance[15] = unmeasured;
  v.covariance[18] = unmeasured;
  v.covariance[20] = yaw_ok ? static_cast<float>(fix.sigma_yaw_rad * fix.sigma_yaw_rad) : unmeasured;
  v.reset_counter = 0;
  TVP_ENCODE(vision_position_estimate, v);
}

std::size_t MavlinkEncoder::set_gps_global_origin(const GeodeticPoint& origin, std::int64_t now_mono_ns,
                                                  std::span<std::uint8_t> out) {
  mavlink_set_gps_global_origin_t o{};
  o.target_system = config_.fc_system_id;
  o.latitude = deg_e7(origin.lat_deg);
  o.longitude = deg_e7(origin.lon_deg);
  o.altitude = static_cast<std::int32_t>(std::llround((origin.alt_m - config_.geoid_separation_m) * 1000.0));
  o.time_usec = static_cast<std::uint64_t>(std::max<std::int64_t>(0, now_mono_ns / kNsPerUs));
  TVP_ENCODE(set_gps_global_origin, o);
}

std::size_t MavlinkEncoder::landing_target(const Fix& fix, const AttitudeSample& att,
                                           const std::optional<Eigen::Vector3d>& uav_local_ned_m,
                                           std::span<std::uint8_t> out) {
  if (!fix.valid || !fix.uav_ned_m.allFinite()) return 0;
  mavlink_landing_target_t t{};
  t.time_usec = static_cast<std::uint64_t>(std::max<std::int64_t>(0, fix.t_ns / kNsPerUs));
  t.target_num = 0;
  t.type = LANDING_TARGET_TYPE_VISION_FIDUCIAL;
  t.q[0] = 1.0F;  // orientation not reported
  t.position_valid = 1;
  const Eigen::Vector3d target_from_uav_ned = -fix.uav_ned_m;
  if (config_.landing_target_mode == LandingTargetMode::px4_local_ned) {
    if (!uav_local_ned_m || !uav_local_ned_m->allFinite()) return 0;
    const Eigen::Vector3d target_local = *uav_local_ned_m + target_from_uav_ned;
    t.frame = MAV_FRAME_LOCAL_NED;
    t.x = static_cast<float>(target_local.x());
    t.y = static_cast<float>(target_local.y());
    t.z = static_cast<float>(target_local.z());
  } else {
    const Eigen::Vector3d b = body_to_ned(att.roll_rad, att.pitch_rad, att.yaw_rad).transpose() * target_from_uav_ned;
    const double distance = b.norm();
    if (!(distance > 0.0) || !(b.z() > 0.0)) return 0;  // target not below the UAV
    t.frame = MAV_FRAME_BODY_FRD;
    t.x = static_cast<float>(b.x());
    t.y = static_cast<float>(b.y());
    t.z = static_cast<float>(b.z());
    t.distance = static_cast<float>(distance);
    // Angles as ArduPilot's companion backend reads them when position_valid is not used:
    // line of sight = (−tan angle_y, tan angle_x, 1) in body FRD (image x = body right,
    // image y = body backwards for the default down-looking mount, docs/conventions.md).
    t.angle_x = static_cast<float>(std::atan2(b.y(), b.z()));
    t.angle_y = static_cast<float>(std::atan2(-b.x(), b.z()));
  }
  TVP_ENCODE(landing_target, t);
}

std::size_t MavlinkEncoder::timesync_request(std::int64_t now_mono_ns, std::span<std::uint8_t> out) {
  mavlink_timesync_t ts{};
  ts.tc1 = 0;
  ts.ts1 = now_mono_ns;
  TVP_ENCODE(timesync, ts);
}

std::size_t MavlinkEncoder::timesync_reply(std::int64_t fc_ts1, std::int64_t now_mono_ns, std::span<std::uint8_t> out) {
  mavlink_timesync_t ts{};
  ts.tc1 = now_mono_ns;
  ts.ts1 = fc_ts1;
  TVP_ENCODE(timesync, ts);
}

std::size_t MavlinkEncoder::set_message_interval(FcStream stream, double rate_hz, std::span<std::uint8_t> out) {
  mavlink_command_long_t c{};
  c.target_system = config_.fc_system_id;
  c.target_component = config_.fc_component_id;
  c.command = MAV_CMD_SET_MESSAGE_INTERVAL;
  c.confirmation = 0;
  c.param1 = static_cast<float>(message_id(stream));
  c.param2 = rate_hz > 0.0 ? static_cast<float>(std::round(1e6 / rate_hz)) : -1.0F;  // µs; −1 = off
  TVP_ENCODE(command_long, c);
}

std::size_t MavlinkEncoder::statustext(StatusSeverity severity, std::string_view text, std::span<std::uint8_t> out) {
  mavlink_statustext_t t{};
  t.severity = static_cast<std::uint8_t>(severity);
  // Not NUL-terminated when it fills the field (MAVLink's definition); longer text is cut.
  std::memcpy(t.text, text.data(), std::min(text.size(), sizeof t.text));
  TVP_ENCODE(statustext, t);
}

#undef TVP_ENCODE

// ---- reader ----------------------------------------------------------------------------

struct MavlinkReader::State {
  mavlink_message_t rx{};       // frame being assembled
  mavlink_status_t status{};    // parser state
  mavlink_message_t msg{};      // last complete frame
  mavlink_status_t r_status{};  // copy the parser reports back
  // Bytes of the current candidate frame, from its start marker on; re-scanned on failure.
  std::array<std::uint8_t, 2 * MAVLINK_MAX_PACKET_LEN> pending{};
  std::size_t n_pending = 0;
  // Bytes still to parse (ring). Pending + queued never exceed one frame + 1 byte.
  std::array<std::uint8_t, 2 * MAVLINK_MAX_PACKET_LEN> queue{};
  std::size_t q_head = 0, q_size = 0;

  void push_back(std::uint8_t c) {
    queue[(q_head + q_size) % queue.size()] = c;
    ++q_size;
  }
  void push_front(std::uint8_t c) {
    q_head = (q_head + queue.size() - 1) % queue.size();
    queue[q_head] = c;
    ++q_size;
  }
  std::uint8_t pop_front() {
    const std::uint8_t c = queue[q_head];
    q_head = (q_head + 1) % queue.size();
    --q_size;
    return c;
  }
};

namespace {
// A second filter besides the CRC: the payload length must fit the message id. MAVLink 1
// frames carry exactly the base fields; MAVLink 2 truncates trailing zero bytes, so any
// length from 1 up to the full length with extensions is legal. (MAVLINK_CHECK_MESSAGE_LENGTH
// in the generated headers would reject truncated MAVLink 2 frames, so it is not used.)
bool length_plausible(const mavlink_message_t& m, const mavlink_status_t& st) {
  const mavlink_msg_entry_t* e = mavlink_get_msg_entry(m.msgid);
  if (e == nullptr) return true;  // unknown id: the CRC (without crc_extra) is all we have
  if ((st.flags & MAVLINK_STATUS_FLAG_IN_MAVLINK1) != 0) return m.len == e->min_msg_len;
  return m.len >= 1 && m.len <= e->max_msg_len;
}
}  // namespace

MavlinkReader::MavlinkReader(const MavlinkConfig& config)
    : config_(config), state_(std::make_unique<State>()), sync_(config.time_sync) {}
MavlinkReader::~MavlinkReader() = default;

void MavlinkReader::feed(std::span<const std::uint8_t> bytes, std::int64_t rx_mono_ns, MavlinkSink& sink) {
  State& s = *state_;
  for (std::uint8_t c : bytes) {
    s.push_back(c);
    while (s.q_size > 0) process_byte(s.pop_front(), rx_mono_ns, sink);
  }
}

void MavlinkReader::process_byte(std::uint8_t c, std::int64_t rx_ns, MavlinkSink& sink) {
  State& s = *state_;
  const std::uint8_t r = mavlink_frame_char_buffer(&s.rx, &s.status, c, &s.msg, &s.r_status);
  if (r == MAVLINK_FRAMING_OK && length_plausible(s.msg, s.r_status)) {
    s.n_pending = 0;
    dispatch(rx_ns, sink);
    return;
  }
  const bool idle = s.status.parse_state <= MAVLINK_PARSE_STATE_IDLE;
  const bool failed = r != MAVLINK_FRAMING_INCOMPLETE || (idle && s.n_pending > 0);
  if (!failed) {
    if (idle) {
      ++stats_.garbage_bytes;
    } else if (s.n_pending < s.pending.size()) {
      s.pending[s.n_pending++] = c;
    }
    return;
  }
  // The candidate starting at pending[0] is not a frame. Its start marker was garbage; any
  // of the following bytes (including this one) may begin a real frame: scan them again.
  ++stats_.crc_errors;
  ++stats_.garbage_bytes;
  s.status = mavlink_status_t{};
  s.push_front(c);
  for (std::size_t i = s.n_pending; i-- > 1;) s.push_front(s.pending[i]);
  s.n_pending = 0;
}

std::int64_t MavlinkReader::map_fc_ns(std::int64_t fc_ns, std::int64_t rx_ns) {
  sync_.add_one_way(fc_ns, rx_ns);
  return sync_.to_mono_ns(fc_ns).value_or(rx_ns);
}

void MavlinkReader::dispatch(std::int64_t rx_ns, MavlinkSink& sink) {
  const int resets_before = sync_.resets();
  dispatch_message(rx_ns, sink);
  if (sync_.resets() != resets_before) sink.on_fc_reboot();
}

void MavlinkReader::dispatch_message(std::int64_t rx_ns, MavlinkSink& sink) {
  const mavlink_message_t& m = state_->msg;
  ++stats_.frames;
  const bool v1 = (state_->r_status.flags & MAVLINK_STATUS_FLAG_IN_MAVLINK1) != 0;
  if (v1) ++stats_.frames_mavlink1;
  sink.on_frame(m.msgid, m.sysid, m.compid);
  if (m.sysid != config_.fc_system_id || m.compid != config_.fc_component_id) {
    ++stats_.foreign;
    return;
  }
  switch (m.msgid) {
    case MAVLINK_MSG_ID_HEARTBEAT: {
      mavlink_heartbeat_t p;
      mavlink_msg_heartbeat_decode(&m, &p);
      sink.on_heartbeat(FcHeartbeat{m.sysid, m.compid, p.autopilot, p.type, p.base_mode, p.custom_mode,
                                    p.system_status, v1});
      break;
    }
    case MAVLINK_MSG_ID_ATTITUDE: {
      mavlink_attitude_t p;
      mavlink_msg_attitude_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      sink.on_attitude(AttitudeSample{t, p.roll, p.pitch, p.yaw}, AttitudeSource::attitude);
      break;
    }
    case MAVLINK_MSG_ID_ATTITUDE_QUATERNION: {
      mavlink_attitude_quaternion_t p;
      mavlink_msg_attitude_quaternion_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      // q1..q4 = w, x, y, z of the body-to-NED rotation; ZYX Tait–Bryan angles (docs/conventions.md)
      const double w = p.q1, x = p.q2, y = p.q3, z = p.q4;
      const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
      const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
      const double yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
      sink.on_attitude(AttitudeSample{t, roll, pitch, yaw}, AttitudeSource::attitude_quaternion);
      break;
    }
    case MAVLINK_MSG_ID_GLOBAL_POSITION_INT: {
      mavlink_global_position_int_t p;
      mavlink_msg_global_position_int_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      sink.on_height(HeightSample{t, p.relative_alt * 1e-3}, FcHeightSource::global_position_int_relative_alt);
      break;
    }
    case MAVLINK_MSG_ID_ALTITUDE: {
      mavlink_altitude_t p;
      mavlink_msg_altitude_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_usec) * kNsPerUs, rx_ns);
      if (std::isfinite(p.altitude_relative))
        sink.on_height(HeightSample{t, p.altitude_relative}, FcHeightSource::altitude_relative);
      break;
    }
    case MAVLINK_MSG_ID_VFR_HUD: {
      mavlink_vfr_hud_t p;
      mavlink_msg_vfr_hud_decode(&m, &p);
      sink.on_vfr_hud(FcVfrHud{rx_ns, p.alt, p.groundspeed, p.climb, p.heading});
      break;
    }
    case MAVLINK_MSG_ID_SCALED_PRESSURE: {
      mavlink_scaled_pressure_t p;
      mavlink_msg_scaled_pressure_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      sink.on_pressure(FcPressure{t, p.press_abs, p.temperature * 0.01});
      break;
    }
    case MAVLINK_MSG_ID_SYSTEM_TIME: {
      mavlink_system_time_t p;
      mavlink_msg_system_time_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      if (p.time_unix_usec != 0)  // 0 = the FC has no UTC yet
        sink.on_system_time(FcSystemTime{static_cast<std::int64_t>(p.time_unix_usec) * kNsPerUs, t});
      break;
    }
    case MAVLINK_MSG_ID_LOCAL_POSITION_NED: {
      mavlink_local_position_ned_t p;
      mavlink_msg_local_position_ned_decode(&m, &p);
      const std::int64_t t = map_fc_ns(static_cast<std::int64_t>(p.time_boot_ms) * kNsPerMs, rx_ns);
      sink.on_local_position(FcLocalPosition{t, Eigen::Vector3d(p.x, p.y, p.z), Eigen::Vector3d(p.vx, p.vy, p.vz)});
      break;
    }
    case MAVLINK_MSG_ID_TIMESYNC: {
      mavlink_timesync_t p;
      mavlink_msg_timesync_decode(&m, &p);
      if (p.tc1 == 0) {
        sink.on_timesync_request(p.ts1);
      } else if (!sync_.add_round_trip(p.ts1, p.tc1, rx_ns)) {
        ++stats_.timesync_rejected;
      }
      break;
    }
    case MAVLINK_MSG_ID_COMMAND_ACK: {
      mavlink_command_ack_t p;
      mavlink_msg_command_ack_decode(&m, &p);
      sink.on_command_ack(FcCommandAck{p.command, p.result});
      break;
    }
    default:
      break;
  }
}

// ---- FC emulator -----------------------------------------------------------------------

struct FcEmulator::State {
  mavlink_status_t status{};
  mavlink_message_t msg{};
};

FcEmulator::FcEmulator(std::uint8_t system_id, std::uint8_t component_id)
    : system_id_(system_id), component_id_(component_id), state_(std::make_unique<State>()) {}
FcEmulator::~FcEmulator() = default;

void FcEmulator::set_mavlink1(bool on) noexcept {
  if (on) {
    state_->status.flags |= MAVLINK_STATUS_FLAG_OUT_MAVLINK1;
  } else {
    state_->status.flags &= static_cast<std::uint8_t>(~MAVLINK_STATUS_FLAG_OUT_MAVLINK1);
  }
}

#define TVP_FC_ENCODE(name, value)                                                                          \
  do {                                                                                                       \
    if (out.size() < kMavlinkMaxFrameBytes) return 0;                                                        \
    mavlink_msg_##name##_encode_status(system_id_, component_id_, &state_->status, &state_->msg, &(value)); \
    return to_wire(state_->msg, out);                                                                        \
  } while (false)

std::size_t FcEmulator::heartbeat(std::uint8_t autopilot, std::span<std::uint8_t> out) {
  mavlink_heartbeat_t p{};
  p.type = MAV_TYPE_QUADROTOR;
  p.autopilot = autopilot;
  p.system_status = MAV_STATE_ACTIVE;
  TVP_FC_ENCODE(heartbeat, p);
}

std::size_t FcEmulator::attitude(std::uint32_t time_boot_ms, double roll, double pitch, double yaw,
                                 std::span<std::uint8_t> out) {
  mavlink_attitude_t p{};
  p.time_boot_ms = time_boot_ms;
  p.roll = static_cast<float>(roll);
  p.pitch = static_cast<float>(pitch);
  p.yaw = static_cast<float>(yaw);
  TVP_FC_ENCODE(attitude, p);
}

std::size_t FcEmulator::attitude_quaternion(std::uint32_t time_boot_ms, const std::array<double, 4>& q,
                                            std::span<std::uint8_t> out) {
  mavlink_attitude_quaternion_t p{};
  p.time_boot_ms = time_boot_ms;
  p.q1 = static_cast<float>(q[0]);
  p.q2 = static_cast<float>(q[1]);
  p.q3 = static_cast<float>(q[2]);
  p.q4 = static_cast<float>(q[3]);
  TVP_FC_ENCODE(attitude_quaternion, p);
}

std::size_t FcEmulator::global_position_int(std::uint32_t time_boot_ms, double lat_deg, double lon_deg,
                                            double alt_msl_m, double relative_alt_m, std::span<std::uint8_t> out) {
  mavlink_global_position_int_t p{};
  p.time_boot_ms = time_boot_ms;
  p.lat = deg_e7(lat_deg);
  p.lon = deg_e7(lon_deg);
  p.alt = static_cast<std::int32_t>(std::llround(alt_msl_m * 1000.0));
  p.relative_alt = static_cast<std::int32_t>(std::llround(relative_alt_m * 1000.0));
  p.hdg = UINT16_MAX;
  TVP_FC_ENCODE(global_position_int, p);
}

std::size_t FcEmulator::altitude(std::uint64_t time_usec, double altitude_relative_m, std::span<std::uint8_t> out) {
  mavlink_altitude_t p{};
  p.time_usec = time_usec;
  p.altitude_relative = static_cast<float>(altitude_relative_m);
  TVP_FC_ENCODE(altitude, p);
}

std::size_t FcEmulator::system_time(std::uint64_t time_unix_usec, std::uint32_t time_boot_ms,
                                    std::span<std::uint8_t> out) {
  mavlink_system_time_t p{};
  p.time_unix_usec = time_unix_usec;
  p.time_boot_ms = time_boot_ms;
  TVP_FC_ENCODE(system_time, p);
}

std::size_t FcEmulator::command_ack(std::uint16_t command, std::uint8_t result, std::span<std::uint8_t> out) {
  mavlink_command_ack_t p{};
  p.command = command;
  p.result = result;
  TVP_FC_ENCODE(command_ack, p);
}

std::size_t FcEmulator::timesync(std::int64_t tc1, std::int64_t ts1, std::span<std::uint8_t> out) {
  mavlink_timesync_t p{};
  p.tc1 = tc1;
  p.ts1 = ts1;
  TVP_FC_ENCODE(timesync, p);
}

std::size_t FcEmulator::scaled_pressure(std::uint32_t time_boot_ms, double press_abs_hpa, double temperature_c,
                                        std::span<std::uint8_t> out) {
  mavlink_scaled_pressure_t p{};
  p.time_boot_ms = time_boot_ms;
  p.press_abs = static_cast<float>(press_abs_hpa);
  p.temperature = static_cast<std::int16_t>(std::lround(temperature_c * 100.0));
  TVP_FC_ENCODE(scaled_pressure, p);
}

#undef TVP_FC_ENCODE

}  // namespace tvp::link
