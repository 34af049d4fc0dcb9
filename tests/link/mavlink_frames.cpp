#include "mavlink_frames.hpp"

#include <cstring>

#include <common/mavlink.h>

namespace tvp::test {

struct FrameDecoder::State {
  mavlink_status_t status{};
  mavlink_message_t msg{};
};

FrameDecoder::FrameDecoder() : state_(new State) {}
FrameDecoder::~FrameDecoder() { delete state_; }

void FrameDecoder::feed(std::span<const std::uint8_t> bytes, FrameStream& out) {
  for (const std::uint8_t b : bytes) {
    const std::uint8_t r = mavlink_frame_char_buffer(&state_->msg, &state_->status, b, &state_->msg, &state_->status);
    if (r == MAVLINK_FRAMING_BAD_CRC) ++out.crc_errors;
    if (r != MAVLINK_FRAMING_OK) continue;
    const mavlink_message_t& m = state_->msg;
    SentFrame f;
    f.msgid = m.msgid;
    f.sysid = m.sysid;
    f.compid = m.compid;
    f.seq = m.seq;
    switch (m.msgid) {
      case MAVLINK_MSG_ID_COMMAND_LONG: {
        mavlink_command_long_t c;
        mavlink_msg_command_long_decode(&m, &c);
        f.command = c.command;
        f.param1 = c.param1;
        f.param2 = c.param2;
        break;
      }
      case MAVLINK_MSG_ID_STATUSTEXT: {
        mavlink_statustext_t t;
        mavlink_msg_statustext_decode(&m, &t);
        f.severity = t.severity;
        f.text.assign(t.text, strnlen(t.text, sizeof t.text));
        break;
      }
      case MAVLINK_MSG_ID_TIMESYNC: {
        mavlink_timesync_t t;
        mavlink_msg_timesync_decode(&m, &t);
        f.tc1 = t.tc1;
        f.ts1 = t.ts1;
        break;
      }
      case MAVLINK_MSG_ID_GPS_INPUT: {
        mavlink_gps_input_t g;
        mavlink_msg_gps_input_decode(&m, &g);
        f.fix_type = g.fix_type;
        f.lat_e7 = g.lat;
        f.lon_e7 = g.lon;
        f.time_usec = g.time_usec;
        break;
      }
      case MAVLINK_MSG_ID_HEARTBEAT: {
        mavlink_heartbeat_t h;
        mavlink_msg_heartbeat_decode(&m, &h);
        f.system_status = h.system_status;
        break;
      }
      default: break;
    }
    out.frames.push_back(std::move(f));
  }
}

FrameStream decode_frames(std::span<const std::uint8_t> bytes) {
  FrameStream out;
  FrameDecoder d;
  d.feed(bytes, out);
  return out;
}

}  // namespace tvp::test
