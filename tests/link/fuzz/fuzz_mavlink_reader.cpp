// libFuzzer target: arbitrary bytes into link::MavlinkReader, split into read() chunks whose
// sizes come from the input, so parser state carried across chunks is exercised too.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "tvp/link/mavlink.hpp"

namespace {

struct Sink : tvp::link::MavlinkSink {
  double acc = 0;  // touch every decoded value so sanitizers see any uninitialised read
  void on_attitude(const tvp::AttitudeSample& a, tvp::link::AttitudeSource) override {
    acc += a.roll_rad + a.pitch_rad + a.yaw_rad + static_cast<double>(a.t_ns);
  }
  void on_height(const tvp::HeightSample& h, tvp::link::FcHeightSource) override { acc += h.height_m; }
  void on_heartbeat(const tvp::link::FcHeartbeat& h) override { acc += h.custom_mode + h.autopilot; }
  void on_pressure(const tvp::link::FcPressure& p) override { acc += p.pressure_hpa + p.temperature_c; }
  void on_vfr_hud(const tvp::link::FcVfrHud& v) override { acc += v.alt_msl_m + v.heading_deg; }
  void on_system_time(const tvp::link::FcSystemTime& t) override { acc += static_cast<double>(t.unix_ns); }
  void on_local_position(const tvp::link::FcLocalPosition& l) override { acc += l.ned_m.sum() + l.ned_mps.sum(); }
  void on_command_ack(const tvp::link::FcCommandAck& c) override { acc += c.command + c.result; }
  void on_timesync_request(std::int64_t ts1) override { acc += static_cast<double>(ts1); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;
  tvp::link::MavlinkReader reader(tvp::link::MavlinkConfig{});
  Sink sink;
  std::int64_t rx_ns = 1'000'000'000;
  for (std::size_t pos = 1; pos < size; pos += chunk) {
    const std::size_t n = size - pos < chunk ? size - pos : chunk;
    reader.feed(std::span<const std::uint8_t>(data + pos, n), rx_ns, sink);
    rx_ns += 1'000'000;
  }
  const auto& st = reader.stats();
  if (st.frames_mavlink1 > st.frames) __builtin_trap();  // counters must stay consistent
  return 0;
}
