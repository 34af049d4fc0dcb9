// Our side of the pymavlink peer test (pymavlink_peer.py drives it): opens the serial device
// given on the command line with serial::SerialWriter, decodes what the emulated FC sends
// with link::MavlinkReader, answers its TIMESYNC requests, runs our own TIMESYNC exchange,
// and sends every output message built from the fix given on the command line.
// Prints one JSON object per line on stdout (decoded events, then a summary).
//
// usage: tvp_link_mavlink_peer DEVICE SECONDS t_ns lat lon alt north east down yaw_deg
//        sigma_h sigma_v sigma_yaw_deg utc_ns roll_deg pitch_deg att_yaw_deg
//        local_north local_east local_down origin_lat origin_lon origin_alt geoid_sep
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <array>
#include <mutex>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "tvp/link/mavlink.hpp"
#include "tvp/serial/serial_writer.hpp"

namespace {

std::int64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
double deg(double d) { return d * std::numbers::pi / 180.0; }

struct Printer : tvp::link::MavlinkSink {
  std::mutex* out_mutex = nullptr;
  std::vector<std::int64_t> pending_requests;
  void line(const std::string& s) {
    std::lock_guard lock(*out_mutex);
    std::cout << s << '\n' << std::flush;
  }
  void on_attitude(const tvp::AttitudeSample& a, tvp::link::AttitudeSource) override {
    char b[256];
    std::snprintf(b, sizeof b, R"({"event":"attitude","t_ns":%lld,"roll":%.9g,"pitch":%.9g,"yaw":%.9g})",
                  static_cast<long long>(a.t_ns), a.roll_rad, a.pitch_rad, a.yaw_rad);
    line(b);
  }
  void on_height(const tvp::HeightSample& h, tvp::link::FcHeightSource) override {
    char b[160];
    std::snprintf(b, sizeof b, R"({"event":"height","t_ns":%lld,"height_m":%.6f})", static_cast<long long>(h.t_ns),
                  h.height_m);
    line(b);
  }
  void on_system_time(const tvp::link::FcSystemTime& t) override {
    char b[160];
    std::snprintf(b, sizeof b, R"({"event":"system_time","unix_ns":%lld,"t_ns":%lld})",
                  static_cast<long long>(t.unix_ns), static_cast<long long>(t.t_ns));
    line(b);
  }
  void on_timesync_request(std::int64_t ts1) override { pending_requests.push_back(ts1); }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 25) {
    std::cerr << "usage: see the comment at the top of mavlink_peer_main.cpp (got " << argc - 1 << " args)\n";
    return 2;
  }
  auto num = [&](int i) { return std::strtod(argv[i], nullptr); };
  auto inum = [&](int i) { return std::strtoll(argv[i], nullptr, 10); };
  const std::string device = argv[1];
  const double seconds = num(2);
  tvp::Fix fix;
  fix.t_ns = inum(3);
  fix.valid = true;
  fix.status = tvp::FixStatus::ok;
  fix.lat_deg = num(4);
  fix.lon_deg = num(5);
  fix.alt_m = num(6);
  fix.uav_ned_m = Eigen::Vector3d(num(7), num(8), num(9));
  fix.yaw_valid = true;
  fix.yaw_rad = deg(num(10));
  fix.sigma_h_m = num(11);
  fix.sigma_v_m = num(12);
  fix.sigma_yaw_rad = deg(num(13));
  const std::int64_t utc_ns = inum(14);
  const tvp::AttitudeSample att{fix.t_ns, deg(num(15)), deg(num(16)), deg(num(17))};
  const Eigen::Vector3d local(num(18), num(19), num(20));
  const tvp::GeodeticPoint origin{num(21), num(22), num(23)};

  tvp::link::MavlinkConfig cfg;
  cfg.geoid_separation_m = num(24);
  cfg.vision_position = true;
  cfg.landing_target = true;
  tvp::link::MavlinkConfig px4_cfg = cfg;
  px4_cfg.landing_target_mode = tvp::link::LandingTargetMode::px4_local_ned;
  tvp::link::MavlinkEncoder enc(cfg);
  tvp::link::MavlinkEncoder enc_px4(px4_cfg);
  tvp::link::MavlinkReader reader(cfg);

  std::mutex out_mutex;
  Printer printer;
  printer.out_mutex = &out_mutex;
  tvp::serial::SerialWriterConfig wcfg;
  wcfg.port = tvp::serial::SerialConfig{device, 115200, false};
  wcfg.queue_messages = 64;
  wcfg.max_message_bytes = tvp::link::kMavlinkMaxFrameBytes;
  tvp::serial::SerialWriter writer(wcfg);
  // Bytes are stamped by the writer's I/O thread when it read them; the parser runs here.
  std::array<std::uint8_t, 1024> rx{};
  auto receive = [&] {
    std::int64_t rx_ns = 0;
    for (std::size_t n; (n = writer.read(rx, rx_ns)) > 0;) reader.feed({rx.data(), n}, rx_ns, printer);
    for (const std::string& l : writer.take_log()) std::cerr << l << '\n';
  };
  for (int i = 0; i < 300 && !writer.stats().connected; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!writer.stats().connected) return 3;

  std::array<std::uint8_t, tvp::link::kMavlinkMaxFrameBytes> buf{};
  auto send = [&](std::size_t n) {
    if (n == 0) {
      std::cerr << "encoder produced no frame\n";
      std::exit(4);
    }
    writer.push(std::span<const std::uint8_t>(buf.data(), n));
  };
  send(enc.set_gps_global_origin(origin, mono_ns(), buf));
  send(enc.set_message_interval(tvp::link::FcStream::attitude, 50.0, buf));
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int tick = 0;
  while (std::chrono::steady_clock::now() < end) {
    receive();
    std::vector<std::int64_t> todo;
    todo.swap(printer.pending_requests);
    for (std::int64_t ts1 : todo) send(enc.timesync_reply(ts1, mono_ns(), buf));
    if (tick % 5 == 0) send(enc.timesync_request(mono_ns(), buf));  // 20 Hz
    if (tick % 20 == 0) {
      send(enc.heartbeat(true, buf));
      send(enc.gps_input(fix, utc_ns, buf));
      tvp::Fix north = fix;  // heading due north must read 36000 (0 means "no yaw")
      north.yaw_rad = -1e-7;
      send(enc.gps_input(north, utc_ns, buf));
      tvp::Fix lost = fix;
      lost.valid = false;
      lost.status = tvp::FixStatus::no_target;
      send(enc.gps_input(lost, utc_ns, buf));
      send(enc.vision_position_estimate(fix, buf));
      send(enc.landing_target(fix, att, std::nullopt, buf));
      send(enc_px4.landing_target(fix, att, local, buf));
    }
    ++tick;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  writer.flush(std::chrono::milliseconds(500));
  receive();
  const auto& sync = reader.time_sync();
  const auto& st = reader.stats();
  char b[512];
  std::snprintf(b, sizeof b,
                R"({"event":"summary","offset_ns":%lld,"round_trip_synced":%s,"uncertainty_ns":%lld,"frames":%llu,"crc_errors":%llu,"sent":%llu,"dropped":%llu})",
                static_cast<long long>(sync.offset_ns().value_or(0)), sync.round_trip_synced() ? "true" : "false",
                static_cast<long long>(sync.uncertainty_ns()), static_cast<unsigned long long>(st.frames),
                static_cast<unsigned long long>(st.crc_errors),
                static_cast<unsigned long long>(writer.stats().messages_sent),
                static_cast<unsigned long long>(writer.stats().messages_dropped));
  printer.line(b);
  return 0;
}
