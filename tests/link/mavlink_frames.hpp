#pragma once
// What a ground station or FC sees of the frames we send, for tests of the FC session and the
// daemon: every frame of a byte stream with its id and the fields the tests look at
// (decoded with the mavgen-generated headers, as the FC would; CRC errors counted).

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace tvp::test {

struct SentFrame {
  std::uint32_t msgid = 0;
  std::uint8_t sysid = 0, compid = 0, seq = 0;
  // COMMAND_LONG
  std::uint16_t command = 0;
  float param1 = 0.0F, param2 = 0.0F;
  // STATUSTEXT
  std::uint8_t severity = 0;
  std::string text;
  // TIMESYNC
  std::int64_t tc1 = 0, ts1 = 0;
  // GPS_INPUT
  std::uint8_t fix_type = 0;
  std::int32_t lat_e7 = 0, lon_e7 = 0;
  std::uint64_t time_usec = 0;
  // HEARTBEAT
  std::uint8_t system_status = 0;
};

struct FrameStream {
  std::vector<SentFrame> frames;
  std::size_t crc_errors = 0;
};

/// MAVLink ids used in the tests (common.xml).
inline constexpr std::uint32_t kMsgHeartbeat = 0, kMsgCommandLong = 76, kMsgTimesync = 111, kMsgGpsInput = 232,
                               kMsgStatustext = 253, kMsgSetGpsGlobalOrigin = 48;

/// Decodes a whole stream (a parser that keeps its state across calls: FrameDecoder).
FrameStream decode_frames(std::span<const std::uint8_t> bytes);

class FrameDecoder {
 public:
  FrameDecoder();
  ~FrameDecoder();
  FrameDecoder(const FrameDecoder&) = delete;
  FrameDecoder& operator=(const FrameDecoder&) = delete;
  void feed(std::span<const std::uint8_t> bytes, FrameStream& out);

 private:
  struct State;
  State* state_;
};

}  // namespace tvp::test
