// Peer test: our NMEA GPS emulation, written through our serial writer into one end of a pty
// pair, read by an unmodified gpsd on the other end (`-b`: gpsd never writes probe bytes into
// the line). gpsd's JSON (gpspipe -w) must report exactly what we sent.
// Exit code 77 (CTest SKIP) only when gpsd, gpspipe or socat is not installed.
#include <arpa/inet.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <iostream>
#include <map>
#include <netinet/in.h>
#include <numbers>
#include <poll.h>
#include <set>
#include <string>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "peer_process.hpp"
#include "tvp/link/nmea.hpp"
#include "tvp/serial/serial_writer.hpp"

namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

int free_tcp_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

std::string iso_time_ms(std::int64_t utc_ns) {
  const std::time_t secs = static_cast<std::time_t>(utc_ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(utc_ns / 1'000'000 % 1000));
  return buf;
}

struct Programs {
  std::string gpsd, gpspipe, socat;
};
Programs g_programs;

// Lines from gpspipe's stdout, non-blocking.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) { ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK); }
  template <typename F>
  void poll_lines(F&& on_line) {
    char buf[8192];
    for (;;) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      pending_.append(buf, static_cast<std::size_t>(n));
    }
    std::size_t nl;
    while ((nl = pending_.find('\n')) != std::string::npos) {
      on_line(pending_.substr(0, nl));
      pending_.erase(0, nl + 1);
    }
  }

 private:
  int fd_;
  std::string pending_;
};

TEST(GpsdPeer, ReportsOurPositionAltitudeTrackHeadingAndNoFix) {
  char tmpl[] = "/tmp/tvp-gpsd-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const fs::path dir = tmpl;
  const fs::path ours = dir / "ours", theirs = dir / "gps";

  tvp::test::Child socat({g_programs.socat, "pty,raw,echo=0,link=" + ours.string(),
                          "pty,raw,echo=0,link=" + theirs.string()});
  ASSERT_TRUE(socat.started());
  for (int i = 0; i < 200 && !(fs::exists(ours) && fs::exists(theirs)); ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(fs::exists(ours) && fs::exists(theirs)) << "socat did not create the pty pair";

  const std::string port = std::to_string(free_tcp_port());
  tvp::test::Child gpsd({g_programs.gpsd, "-N", "-n", "-b", "-S", port, "-F", (dir / "sock").string(), "-P",
                         (dir / "pid").string(), theirs.string()});
  ASSERT_TRUE(gpsd.started());
  std::this_thread::sleep_for(300ms);  // let gpsd open the device and listen
  ASSERT_TRUE(gpsd.running()) << "gpsd exited at start";

  int pipe_fds[2];
  ASSERT_EQ(::pipe(pipe_fds), 0);
  tvp::test::Child gpspipe({g_programs.gpspipe, "-w", "localhost:" + port}, pipe_fds[1]);
  ::close(pipe_fds[1]);
  ASSERT_TRUE(gpspipe.started());
  LineReader lines(pipe_fds[0]);

  tvp::serial::SerialWriterConfig wcfg;
  wcfg.port = tvp::serial::SerialConfig{ours.string(), 115200, false};
  tvp::serial::SerialWriter writer(wcfg);
  for (int i = 0; i < 200 && !writer.stats().connected; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_TRUE(writer.stats().connected);

  tvp::link::NmeaEncoder enc(tvp::link::NmeaConfig{});
  constexpr double kLat0 = 47.3977419, kLon0 = 8.5455938, kAlt = 535.123;
  constexpr double kSpeed = 2.0, kCourseDeg = 30.0, kYawDeg = 123.45;
  constexpr double kEarthR = 6378137.0;
  constexpr std::int64_t kUtc0 = 1'797'154'215'000'000'000;  // 2026-12-13 09:30:15 UTC
  constexpr int kValidEpochs = 50, kInvalidEpochs = 15;
  constexpr std::int64_t kEpochNs = 50'000'000;  // 20 Hz, the fastest NMEA rate we offer

  struct Sent {
    double lat, lon, alt;
  };
  std::map<std::string, Sent> sent;  // by ISO time
  int tpv_matched = 0, tpv_with_track = 0, att_seen = 0, mode1_seen = 0, mode3_seen = 0;
  double worst_dlat = 0, worst_dlon = 0, worst_dalt = 0, worst_dtrack = 0, worst_dheading = 0;
  bool invalid_phase = false;
  std::set<std::string> tpv_times;
  int cycles_seen = 0;
  constexpr int kGpsdLearningCycles = 3;

  auto handle = [&](const std::string& line) {
    // gpsd 3.22 (Debian 12) writes ATT objects that are not valid JSON (`,,` and a missing
    // comma before "heading"), so the heading is taken textually from ATT lines.
    if (line.find("\"class\":\"ATT\"") != std::string::npos) {
      const std::size_t h = line.find("\"heading\":");
      if (h == std::string::npos) return;
      ++att_seen;
      const double dh = std::abs(std::strtod(line.c_str() + h + 10, nullptr) - kYawDeg);
      worst_dheading = std::max(worst_dheading, dh);
      EXPECT_LE(dh, 0.01) << line;
      return;
    }
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (std::getenv("TVP_GPSD_DUMP")) std::printf("%s\n", line.c_str());
    if (j.is_discarded() || !j.contains("class")) return;
    if (j["class"] == "TPV") {
      const int mode = j.value("mode", 0);
      if (mode == 3) ++mode3_seen;
      if (mode == 1 && invalid_phase) ++mode1_seen;
      if (mode != 3 || !j.contains("time")) return;
      // gpsd learns which sentence ends a cycle from the first cycles it sees; until then it
      // reports after every sentence, e.g. after ZDA with the new time and the previous
      // position. From the fourth cycle on every TPV must be exact.
      if (tpv_times.insert(j["time"].get<std::string>()).second) ++cycles_seen;
      if (cycles_seen <= kGpsdLearningCycles) return;
      const auto it = sent.find(j["time"].get<std::string>());
      if (it == sent.end()) return;
      ++tpv_matched;
      const double dlat = std::abs(j.value("lat", 0.0) - it->second.lat);
      const double dlon = std::abs(j.value("lon", 0.0) - it->second.lon);
      const double dalt = std::abs(j.value("altHAE", -1e9) - it->second.alt);
      worst_dlat = std::max(worst_dlat, dlat);
      worst_dlon = std::max(worst_dlon, dlon);
      worst_dalt = std::max(worst_dalt, dalt);
      EXPECT_LE(dlat, 1e-7) << line;
      EXPECT_LE(dlon, 1e-7) << line;
      EXPECT_LE(dalt, 0.01) << line;
      if (j.contains("track")) {
        ++tpv_with_track;
        const double dt = std::abs(j["track"].get<double>() - kCourseDeg);
        worst_dtrack = std::max(worst_dtrack, dt);
        EXPECT_LE(dt, 0.1) << line;
      }
    }
  };

  for (int k = 0; k < kValidEpochs + kInvalidEpochs; ++k) {
    invalid_phase = k >= kValidEpochs;
    tvp::Fix f;
    f.t_ns = 1'000'000'000 + k * kEpochNs;
    const double dist = kSpeed * static_cast<double>(k * kEpochNs) * 1e-9;
    f.uav_ned_m = Eigen::Vector3d(dist * std::cos(kCourseDeg * std::numbers::pi / 180),
                                  dist * std::sin(kCourseDeg * std::numbers::pi / 180), -30.0);
    // a few millimetres of sub-1e-7° detail to prove the 6-decimal minutes carry through
    f.lat_deg = kLat0 + f.uav_ned_m.x() / kEarthR * 180 / std::numbers::pi + 3.3e-9 * k;
    f.lon_deg = kLon0 + f.uav_ned_m.y() / (kEarthR * std::cos(kLat0 * std::numbers::pi / 180)) * 180 / std::numbers::pi;
    f.alt_m = kAlt + 0.001 * k;
    f.valid = !invalid_phase;
    f.status = f.valid ? tvp::FixStatus::ok : tvp::FixStatus::no_target;
    f.yaw_valid = true;
    f.yaw_rad = kYawDeg * std::numbers::pi / 180;
    f.sigma_h_m = 0.4;
    f.sigma_v_m = 0.8;
    const std::int64_t utc = kUtc0 + k * kEpochNs;
    if (f.valid) sent[iso_time_ms(utc)] = Sent{f.lat_deg, f.lon_deg, f.alt_m};
    const std::string_view epoch = enc.encode(f, utc);
    ASSERT_TRUE(writer.push({reinterpret_cast<const std::uint8_t*>(epoch.data()), epoch.size()}));
    std::this_thread::sleep_for(std::chrono::nanoseconds(kEpochNs));
    lines.poll_lines(handle);
  }
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(50ms);
    lines.poll_lines(handle);
  }
  ::close(pipe_fds[0]);

  std::printf("gpsd TPV matched %d (with track %d), ATT %d, mode-1 TPV after invalid fixes %d; worst |Δlat| %.2e° "
              "|Δlon| %.2e° |ΔaltHAE| %.4f m |Δtrack| %.3f° |Δheading| %.3f°\n",
              tpv_matched, tpv_with_track, att_seen, mode1_seen, worst_dlat, worst_dlon, worst_dalt, worst_dtrack,
              worst_dheading);
  // gpsd needs a couple of epochs to recognise the device and learn the cycle
  EXPECT_GE(tpv_matched, 20);
  EXPECT_GE(tpv_with_track, 20);
  EXPECT_GE(att_seen, 20);
  EXPECT_GE(mode1_seen, 1);
  EXPECT_EQ(writer.stats().messages_dropped, 0U);
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  for (auto [name, slot] : {std::pair{"gpsd", &g_programs.gpsd}, {"gpspipe", &g_programs.gpspipe}, {"socat", &g_programs.socat}}) {
    const auto p = tvp::test::find_program(name);
    if (!p) {
      std::printf("SKIPPED: %s not installed (Debian: apt-get install gpsd gpsd-clients socat)\n", name);
      return 77;
    }
    *slot = *p;
  }
  return RUN_ALL_TESTS();
}
