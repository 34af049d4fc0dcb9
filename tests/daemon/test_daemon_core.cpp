// The daemon's pure parts and its non-blocking log: health changes reported once, the status
// line, latency percentiles, what a reload may change, what tvpd requires of a config.
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tvp/config/config.hpp"
#include "tvp/daemon/daemon.hpp"
#include "tvp/daemon/health.hpp"
#include "tvp/daemon/latency.hpp"
#include "tvp/daemon/log.hpp"
#include "tvp/daemon/status.hpp"

namespace tvp::daemon {
namespace {

using namespace std::chrono_literals;
constexpr std::int64_t kMs = 1'000'000;

TEST(Health, TargetLostIsReportedOnceAfterTheDelayAndItsReturnOnce) {
  HealthMonitor h(2000 * kMs);
  std::vector<HealthEvent> ev;
  for (int i = 0; i < 30; ++i) h.on_frame(i * 33 * kMs, true, ev);
  EXPECT_TRUE(ev.empty());
  std::int64_t t = 1000 * kMs;
  for (int i = 0; i < 60; ++i, t += 33 * kMs) h.on_frame(t, false, ev);  // 1.98 s
  EXPECT_TRUE(ev.empty()) << "not yet target_lost_s";
  for (int i = 0; i < 300; ++i, t += 33 * kMs) h.on_frame(t, false, ev);
  ASSERT_EQ(ev.size(), 1U) << "once, not per frame";
  EXPECT_EQ(ev[0].status_text, "tvp: target lost, no fix");
  EXPECT_EQ(ev[0].category, LogCategory::detector);
  EXPECT_LE(ev[0].status_text.size(), 50U);
  h.on_frame(t, true, ev);
  h.on_frame(t + 33 * kMs, true, ev);
  ASSERT_EQ(ev.size(), 2U);
  EXPECT_EQ(ev[1].status_text, "tvp: target back");
}

TEST(Health, CameraAndRecordingChangesOnce) {
  HealthMonitor h(2000 * kMs);
  std::vector<HealthEvent> ev;
  h.on_camera(true, 0, "", ev);
  EXPECT_TRUE(ev.empty()) << "the first frames are no news";
  h.on_camera(false, 10 * kMs, "ENODEV", ev);
  h.on_camera(false, 20 * kMs, "ENODEV", ev);
  h.on_camera(true, 1500 * kMs, "", ev);
  ASSERT_EQ(ev.size(), 2U);
  EXPECT_EQ(ev[0].status_text, "tvp: camera lost, no fix");
  EXPECT_NE(ev[0].log_text.find("ENODEV"), std::string::npos);
  EXPECT_EQ(ev[1].status_text, "tvp: camera back");
  EXPECT_NE(ev[1].log_text.find("1.5 s"), std::string::npos);
  h.on_recording(false, "free space below min_free_mb", ev);
  h.on_recording(false, "free space below min_free_mb", ev);
  h.on_recording(true, "part 1", ev);
  ASSERT_EQ(ev.size(), 4U);
  EXPECT_EQ(ev[2].status_text, "tvp: recording stopped");
  EXPECT_EQ(ev[3].status_text, "tvp: recording resumed");
}

TEST(Status, OneLineAFieldEngineerReads) {
  StatusSnapshot s;
  s.camera_ok = true;
  s.fps = 29.97;
  s.detected = true;
  s.mode = SearchMode::tracking;
  s.target = TargetKind::small;
  s.fix_valid = true;
  s.sigma_h_m = 0.0234;
  s.fc_heartbeat = s.fc_attitude = true;
  s.autopilot = 3;
  s.utc = link::UtcSource::flight_controller;
  s.recording_enabled = s.recording = true;
  s.recording_part = 2;
  s.free_mb = 14210.4;
  s.latency_count = 50;
  s.latency_p50_ms = 3.14;
  s.latency_p99_ms = 8.22;
  s.latency_max_ms = 12.0;
  EXPECT_EQ(status_line(s),
            "30.0 fps, tracking small target, fix σ 0.02 m | FC up (ArduPilot, UTC from flight_controller) | "
            "recording part 2, 14210 MB free | latency p50 3.1 p99 8.2 max 12.0 ms");
  StatusSnapshot d;
  d.camera_problem = "/dev/video0: No such device";
  d.recording_enabled = true;
  d.recording_problem = "free space 3 MB below min_free_mb";
  EXPECT_EQ(status_line(d),
            "camera lost (/dev/video0: No such device), no fix | FC down (no heartbeat) | recording stopped (free "
            "space 3 MB below min_free_mb) | latency -");
}

TEST(Latency, PercentilesFromTheHistogram) {
  LatencyHistogram h;
  EXPECT_EQ(h.percentile_ms(0.5), 0.0);
  for (int i = 1; i <= 1000; ++i) h.add(i * 10'000);  // 0.01 … 10 ms
  EXPECT_EQ(h.count(), 1000U);
  EXPECT_NEAR(h.percentile_ms(0.5), 5.0, 0.05);
  EXPECT_NEAR(h.percentile_ms(0.99), 9.9, 0.05);
  EXPECT_DOUBLE_EQ(h.max_ms(), 10.0);
  h.add(2'000'000'000);  // beyond the range: the max stays exact
  EXPECT_DOUBLE_EQ(h.max_ms(), 2000.0);
  h.reset();
  EXPECT_EQ(h.count(), 0U);
}

TEST(Reload, KeysThatNeedARestartKeepTheirRunningValues) {
  const std::string running = effective_toml(config::load_string(
      "[capture]\nsource = \"file\"\ndevice = \"/rec\"\n[outputs.nmea]\ndevice = \"/dev/ttyS1\"\n", "t", "/"));
  const std::string fresh = effective_toml(config::load_string(
      "[capture]\nsource = \"file\"\ndevice = \"/other\"\n[outputs.nmea]\ndevice = \"/dev/ttyS2\"\nrate_hz = 10\n"
      "[detector]\nmin_score = 0.9\n",
      "t", "/"));
  std::vector<std::string> kept;
  const std::string applied = apply_live(running, fresh, kept);
  const config::Config c = config::load_string(applied, "applied", "/");
  EXPECT_EQ(c.capture.device, "/rec");
  EXPECT_EQ(c.outputs.nmea_port.device, "/dev/ttyS1");
  EXPECT_DOUBLE_EQ(c.outputs.nmea_config.rate_hz, 10.0) << "a rate changes live";
  EXPECT_DOUBLE_EQ(c.detector.min_score, 0.9) << "the detector changes live";
  ASSERT_EQ(kept.size(), 2U);
  EXPECT_EQ(kept[0], "[capture]");
  EXPECT_EQ(kept[1], "[outputs.nmea] device");
}

TEST(DaemonConfig, EnabledOutputsNeedTheirDevices) {
  const auto p = daemon_config_problem(config::defaults());
  ASSERT_TRUE(p);
  EXPECT_NE(p->find("[outputs.nmea] device"), std::string::npos);
  config::Config c = config::defaults();
  c.outputs.nmea_port.device = "/dev/ttyS1";
  c.outputs.mavlink_port.device = "/dev/ttyS1";
  EXPECT_NE(daemon_config_problem(c)->find("two ports"), std::string::npos);
  c.outputs.mavlink_port.device = "/dev/ttyS2";
  EXPECT_FALSE(daemon_config_problem(c));
}

// The log never blocks its callers: with the output blocked (a pipe nobody reads), writes
// return at once and the overflow is counted; once the output drains, the count is written.
TEST(Log, ABlockedOutputNeverBlocksTheWriters) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ::fcntl(fds[1], F_SETPIPE_SZ, 4096);
  LoggingParams lp;
  {
    Log log(lp, fds[1]);
    const auto t0 = std::chrono::steady_clock::now();
    const std::string line(200, 'x');
    for (int i = 0; i < 5000; ++i) log.write(LogCategory::fc, LogLevel::warning, line);
    // Blocking would never return (nobody reads the pipe yet); the bound is loose enough
    // for emulation (qemu-user) on a loaded machine: this is not a speed test.
    EXPECT_LT(std::chrono::steady_clock::now() - t0, 5000ms) << "5000 writes against a blocked output";
    EXPECT_GT(log.dropped(), 0U);
    EXPECT_FALSE(log.enabled(LogCategory::fc, LogLevel::debug));
    // Drain the pipe: the writer catches up and reports the drops.
    std::string out;
    std::thread reader([&] {
      char b[65536];
      for (ssize_t n; (n = ::read(fds[0], b, sizeof b)) > 0;) out.append(b, static_cast<std::size_t>(n));
    });
    EXPECT_TRUE(log.flush(5000ms));
    log.write(LogCategory::serial, LogLevel::error, "after");
    EXPECT_TRUE(log.flush(5000ms));
    ::close(fds[1]);
    reader.join();
    EXPECT_NE(out.find("<4>fc: xxxx"), std::string::npos);
    EXPECT_NE(out.find("log line(s) dropped"), std::string::npos);
    EXPECT_NE(out.find("<3>serial: after\n"), std::string::npos);
  }
  ::close(fds[0]);
}

}  // namespace
}  // namespace tvp::daemon
