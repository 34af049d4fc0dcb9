// The FC session against the FC emulator's frames, time passed in: what it requests and
// re-requests, what it answers, what it hands the pipeline, and the health it reports.
#include "tvp/fc/session.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mavlink_frames.hpp"

namespace tvp::fc {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::uint16_t kSetMessageInterval = 511;
constexpr std::uint32_t kAttitudeId = 30, kAttitudeQuaternionId = 31, kGlobalPositionIntId = 33;

struct CapturePort : Port {
  std::vector<std::uint8_t> bytes;
  std::vector<std::int64_t> tags;
  void send(std::span<const std::uint8_t> b, std::int64_t tag) override {
    bytes.insert(bytes.end(), b.begin(), b.end());
    tags.push_back(tag);
  }
  test::FrameStream frames() const { return test::decode_frames(bytes); }
  void clear() {
    bytes.clear();
    tags.clear();
  }
};

struct Telemetry : TelemetrySink {
  std::vector<std::pair<AttitudeSample, std::int64_t>> att;
  std::vector<std::pair<HeightSample, std::int64_t>> hgt;
  void attitude(const AttitudeSample& s, std::int64_t rx) override { att.emplace_back(s, rx); }
  void height(const HeightSample& s, std::int64_t rx) override { hgt.emplace_back(s, rx); }
};

struct Events : EventSink {
  std::vector<std::string> lines;
  void event(Level, std::string_view t) override { lines.emplace_back(t); }
  int count(const std::string& what) const {
    return static_cast<int>(std::count_if(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(what) != std::string::npos; }));
  }
};

std::vector<test::SentFrame> of_id(const test::FrameStream& s, std::uint32_t id) {
  std::vector<test::SentFrame> out;
  for (const auto& f : s.frames)
    if (f.msgid == id) out.push_back(f);
  return out;
}

/// The FC: its own boot clock (t_fc = t_mono − boot_offset) and an emulator for its frames.
struct Fc {
  link::FcEmulator emu{1, 1};
  std::array<std::uint8_t, link::kMavlinkMaxFrameBytes> buf{};
  std::int64_t boot_offset_ns = 5'000 * kMs;  // booted 5 s after our clock's zero
  std::vector<std::uint8_t> frame(std::size_t n) { return {buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n)}; }
  std::uint32_t ms(std::int64_t mono) const { return static_cast<std::uint32_t>((mono - boot_offset_ns) / kMs); }
  std::vector<std::uint8_t> heartbeat() { return frame(emu.heartbeat(3, buf)); }
  std::vector<std::uint8_t> attitude(std::int64_t mono, double roll) { return frame(emu.attitude(ms(mono), roll, 0.0, 0.5, buf)); }
  std::vector<std::uint8_t> height(std::int64_t mono, double h) {
    return frame(emu.global_position_int(ms(mono), 47.0, 8.0, 500.0 + h, h, buf));
  }
  std::vector<std::uint8_t> ack(std::uint8_t result) { return frame(emu.command_ack(kSetMessageInterval, result, buf)); }
};

SessionConfig config() {
  SessionConfig c;
  c.outputs.nmea = true;
  c.outputs.mavlink = true;
  c.origin = {47.0, 8.0, 500.0};
  return c;
}

struct Rig {
  CapturePort nmea, mav;
  Telemetry tel;
  Events events;
  Fc fc;
  FcSession s;
  explicit Rig(const SessionConfig& c = config()) : s(c, &nmea, &mav, tel, &events) {}
  void from_fc(const std::vector<std::uint8_t>& b, std::int64_t rx) { s.on_bytes(b, rx); }
};

TEST(FcSession, RequestsTheStreamsOneAtATimeUntilAcknowledged) {
  Rig r;
  r.s.tick(0);
  auto cmds = of_id(r.mav.frames(), test::kMsgCommandLong);
  ASSERT_EQ(cmds.size(), 1U);
  EXPECT_EQ(cmds[0].command, kSetMessageInterval);
  EXPECT_EQ(cmds[0].param1, static_cast<float>(kAttitudeId));
  EXPECT_EQ(cmds[0].param2, 20000.0F) << "50 Hz = every 20000 µs";
  EXPECT_EQ(of_id(r.mav.frames(), test::kMsgTimesync).size(), 1U);
  r.s.tick(100 * kMs);  // no ack yet: nothing new
  EXPECT_EQ(of_id(r.mav.frames(), test::kMsgCommandLong).size(), 1U);
  r.from_fc(r.fc.ack(0), 150 * kMs);
  r.s.tick(200 * kMs);
  cmds = of_id(r.mav.frames(), test::kMsgCommandLong);
  ASSERT_EQ(cmds.size(), 2U);
  EXPECT_EQ(cmds[1].param1, static_cast<float>(kGlobalPositionIntId));
  EXPECT_EQ(r.mav.frames().crc_errors, 0U);
}

TEST(FcSession, AStreamAcceptedButNotDeliveredIsRequestedAgainUntilItArrives) {
  Rig r;
  std::int64_t t = 0;
  for (int i = 0; i < 6; ++i, t += 200 * kMs) {  // every request acknowledged
    r.s.tick(t);
    r.from_fc(r.fc.ack(0), t + kMs);
  }
  r.mav.clear();
  // The FC said yes but sends no ATTITUDE: after the grace period it is asked again.
  for (; t < 6'000 * kMs; t += 100 * kMs) {
    r.from_fc(r.fc.ack(0), t);
    r.s.tick(t);
  }
  auto att_requests = [&] {
    int n = 0;
    for (const auto& f : of_id(r.mav.frames(), test::kMsgCommandLong)) n += f.param1 == static_cast<float>(kAttitudeId);
    return n;
  };
  EXPECT_GE(att_requests(), 1);
  EXPECT_EQ(r.events.count("ATTITUDE arrives at 0.0 Hz"), 1) << "logged once, not per request";
  // Now it arrives at 50 Hz: no further requests, and the recovery is logged.
  r.mav.clear();
  for (int i = 0; i < 300; ++i, t += 20 * kMs) {
    r.from_fc(r.fc.attitude(t, 0.01), t);
    if (i % 5 == 0) r.s.tick(t);
  }
  const int before = att_requests();
  for (int i = 0; i < 300; ++i, t += 20 * kMs) {
    r.from_fc(r.fc.attitude(t, 0.01), t);
    if (i % 5 == 0) r.s.tick(t);
  }
  EXPECT_EQ(att_requests(), before);
  EXPECT_EQ(r.events.count("ATTITUDE delivered at"), 1);
}

TEST(FcSession, AnFcThatRefusesAttitudeIsAskedForTheQuaternion) {
  Rig r;
  r.s.tick(0);
  r.from_fc(r.fc.ack(4), kMs);  // MAV_RESULT_FAILED for ATTITUDE
  for (std::int64_t t = 100 * kMs; t < 2000 * kMs; t += 100 * kMs) {
    r.s.tick(t);
    r.from_fc(r.fc.ack(0), t + kMs);
  }
  bool asked = false;
  for (const auto& f : of_id(r.mav.frames(), test::kMsgCommandLong))
    asked = asked || f.param1 == static_cast<float>(kAttitudeQuaternionId);
  EXPECT_TRUE(asked);
  EXPECT_EQ(r.events.count("ATTITUDE refused"), 1);
}

TEST(FcSession, TelemetryReachesThePipelineOnOurClockWithItsReceiveTime) {
  Rig r;
  for (int i = 0; i < 10; ++i) {
    const std::int64_t t = 10'000 * kMs + i * 20 * kMs;
    r.from_fc(r.fc.attitude(t, 0.1 * i), t + 2 * kMs);  // 2 ms on the line
    if (i % 5 == 0) r.from_fc(r.fc.height(t, 40.0 + i), t + 3 * kMs);
  }
  ASSERT_EQ(r.tel.att.size(), 10U);
  ASSERT_EQ(r.tel.hgt.size(), 2U);
  EXPECT_EQ(r.tel.att[3].second, 10'000 * kMs + 60 * kMs + 2 * kMs);
  // One-way stamps only (no TIMESYNC reply yet): the minimum latency seen, 2 ms, is in the offset.
  EXPECT_NEAR(static_cast<double>(r.tel.att[3].first.t_ns), static_cast<double>(10'060 * kMs + 2 * kMs), 1e6);
  EXPECT_NEAR(r.tel.att[3].first.roll_rad, 0.3, 1e-6);
  EXPECT_NEAR(r.tel.hgt[1].first.height_m, 45.0, 1e-3);
}

TEST(FcSession, AnswersTheFcsTimesyncAtOnce) {
  Rig r;
  r.from_fc(r.fc.frame(r.fc.emu.timesync(0, 777'000'000, r.fc.buf)), 12'345 * kMs);
  const auto ts = of_id(r.mav.frames(), test::kMsgTimesync);
  ASSERT_EQ(ts.size(), 1U);
  EXPECT_EQ(ts[0].ts1, 777'000'000);
  EXPECT_EQ(ts[0].tc1, 12'345 * kMs);
}

TEST(FcSession, AfterAnFcRebootTheOriginAndTheRequestsAreSentAgain) {
  SessionConfig c = config();
  c.outputs.mavlink_config.vision_position = true;
  Rig r(c);
  Fix fix;
  fix.valid = true;
  fix.status = FixStatus::ok;
  std::int64_t t = 20'000 * kMs;
  for (int i = 0; i < 20; ++i, t += 20 * kMs) r.from_fc(r.fc.attitude(t, 0.0), t + kMs);
  fix.t_ns = t;
  r.s.on_fix({fix, {}});
  EXPECT_EQ(of_id(r.mav.frames(), test::kMsgSetGpsGlobalOrigin).size(), 1U);
  r.s.tick(t);
  r.from_fc(r.fc.ack(0), t + kMs);
  r.s.tick(t + 200 * kMs);
  // The FC reboots: its clock starts again from 0.
  r.fc.boot_offset_ns = t + 300 * kMs;
  for (int i = 0; i < 10; ++i) r.from_fc(r.fc.attitude(t + 400 * kMs + i * 20 * kMs, 0.0), t + 401 * kMs + i * 20 * kMs);
  EXPECT_EQ(r.s.state().reboots, 1);
  EXPECT_EQ(r.events.count("FC clock restarted"), 1);
  r.mav.clear();
  fix.t_ns = t + 700 * kMs;
  r.s.on_fix({fix, {}});
  EXPECT_EQ(of_id(r.mav.frames(), test::kMsgSetGpsGlobalOrigin).size(), 1U) << "the origin is sent again";
  r.s.tick(t + 800 * kMs);
  const auto cmds = of_id(r.mav.frames(), test::kMsgCommandLong);
  ASSERT_FALSE(cmds.empty());
  EXPECT_EQ(cmds[0].param1, static_cast<float>(kAttitudeId)) << "the streams are requested again from the first";
}

TEST(FcSession, StaleAttitudeIsReportedOnceAndItsReturnOnce) {
  Rig r;
  std::int64_t t = 30'000 * kMs;
  auto run = [&](int n, bool send) {
    for (int i = 0; i < n; ++i, t += 20 * kMs) {
      if (send) r.from_fc(r.fc.attitude(t, 0.0), t);
      if (i % 5 == 0) {
        r.from_fc(r.fc.heartbeat(), t);
        r.s.tick(t);
      }
    }
  };
  run(50, true);
  EXPECT_TRUE(r.s.state().link_up());
  run(100, false);  // 2 s without attitude
  EXPECT_FALSE(r.s.state().link_up());
  run(50, true);
  EXPECT_TRUE(r.s.state().link_up());
  std::vector<std::string> texts;
  for (const auto& f : of_id(r.mav.frames(), test::kMsgStatustext)) texts.push_back(f.text);
  ASSERT_EQ(texts.size(), 2U);
  EXPECT_EQ(texts[0], "tvp: FC telemetry stale, no fix");
  EXPECT_EQ(texts[1], "tvp: FC telemetry back");
  EXPECT_EQ(r.events.count("FC attitude stale"), 1);
}

TEST(FcSession, FixesAreStampedWithTheFcsUtcAndTaggedWithTheirExposureTime) {
  Rig r;
  const std::int64_t t = 40'000 * kMs;
  const std::uint64_t unix_us = 1'717'236'000'000'000ULL;
  r.from_fc(r.fc.frame(r.fc.emu.system_time(unix_us, r.fc.ms(t), r.fc.buf)), t);
  Fix fix;
  fix.t_ns = t + 100 * kMs;
  const std::int64_t utc = r.s.on_fix({fix, {}});
  // Mapped by the one-way offset (0 latency here): UTC of the exposure time, exact.
  EXPECT_EQ(utc, static_cast<std::int64_t>(unix_us) * 1000 + 100 * kMs);
  EXPECT_FALSE(r.nmea.bytes.empty());
  for (std::int64_t tag : r.nmea.tags) EXPECT_EQ(tag, fix.t_ns);
  const auto gps = of_id(r.mav.frames(), test::kMsgGpsInput);
  ASSERT_EQ(gps.size(), 1U);
  EXPECT_EQ(gps[0].fix_type, 1) << "an invalid fix is NO_FIX";
}

TEST(FcSession, StatustextCanBeSwitchedOff) {
  SessionConfig c = config();
  c.statustext = false;
  Rig r(c);
  r.s.status_text(link::StatusSeverity::warning, "tvp: camera lost");
  EXPECT_TRUE(of_id(r.mav.frames(), test::kMsgStatustext).empty());
  Rig on;
  on.s.status_text(link::StatusSeverity::warning, "tvp: camera lost");
  ASSERT_EQ(of_id(on.mav.frames(), test::kMsgStatustext).size(), 1U);
  EXPECT_EQ(of_id(on.mav.frames(), test::kMsgStatustext)[0].text, "tvp: camera lost");
}

TEST(FcSession, OneSequenceOfFrameNumbersOnTheTelemetryPort) {
  Rig r;
  Fix fix;
  for (int i = 0; i < 30; ++i) {
    fix.t_ns = 50'000 * kMs + i * 100 * kMs;
    r.s.on_fix({fix, {}});
    r.s.tick(fix.t_ns);
    r.s.status_text(link::StatusSeverity::info, "x");
  }
  const auto s = r.mav.frames();
  ASSERT_GT(s.frames.size(), 30U);
  for (std::size_t i = 1; i < s.frames.size(); ++i)
    EXPECT_EQ(static_cast<std::uint8_t>(s.frames[i - 1].seq + 1), s.frames[i].seq) << i;
}

}  // namespace
}  // namespace tvp::fc
