#include "tvp/link/mavlink.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mavlink_frames.hpp"

#include "fc_oracles.hpp"

namespace tvp::link {
namespace {

using Bytes = std::vector<std::uint8_t>;

struct Recorder : MavlinkSink {
  std::vector<AttitudeSample> attitudes;
  std::vector<AttitudeSource> attitude_sources;
  std::vector<HeightSample> heights;
  std::vector<FcHeartbeat> heartbeats;
  std::vector<FcSystemTime> times;
  std::vector<std::int64_t> timesync_requests;
  std::vector<std::uint32_t> msgids;
  void on_attitude(const AttitudeSample& a, AttitudeSource s) override {
    attitudes.push_back(a);
    attitude_sources.push_back(s);
  }
  void on_height(const HeightSample& h, FcHeightSource) override { heights.push_back(h); }
  void on_heartbeat(const FcHeartbeat& h) override { heartbeats.push_back(h); }
  void on_system_time(const FcSystemTime& t) override { times.push_back(t); }
  void on_timesync_request(std::int64_t ts1) override { timesync_requests.push_back(ts1); }
  void on_frame(std::uint32_t id, std::uint8_t, std::uint8_t) override { msgids.push_back(id); }
};

template <typename F>
void append(Bytes& out, F&& encode) {
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  const std::size_t n = encode(std::span<std::uint8_t>(buf));
  ASSERT_GT(n, 0U);
  out.insert(out.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
}

TEST(MavlinkReader, DecodesFcMessagesV2AndV1AndMapsTime) {
  FcEmulator fc;
  Bytes s;
  append(s, [&](auto out) { return fc.heartbeat(3, out); });
  append(s, [&](auto out) { return fc.attitude(1000, 0.1, -0.2, 3.0, out); });
  fc.set_mavlink1(true);
  append(s, [&](auto out) { return fc.attitude(1020, 0.11, -0.21, 3.01, out); });
  fc.set_mavlink1(false);
  append(s, [&](auto out) { return fc.global_position_int(1030, 48.0, 11.0, 600.0, 123.456, out); });
  append(s, [&](auto out) { return fc.altitude(1'040'000, 99.5, out); });
  append(s, [&](auto out) { return fc.system_time(1'700'000'000'123'456ULL, 1050, out); });
  append(s, [&](auto out) { return fc.timesync(0, 777, out); });
  const std::array<double, 4> q{std::cos(0.25), 0.0, 0.0, std::sin(0.25)};  // yaw 0.5 rad
  append(s, [&](auto out) { return fc.attitude_quaternion(1060, q, out); });

  MavlinkReader reader(MavlinkConfig{});
  Recorder rec;
  const std::int64_t rx = 5'000'000'000;
  reader.feed(s, rx, rec);
  EXPECT_EQ(reader.stats().frames, 8U);
  EXPECT_EQ(reader.stats().frames_mavlink1, 1U);
  EXPECT_EQ(reader.stats().crc_errors, 0U);
  ASSERT_EQ(rec.heartbeats.size(), 1U);
  EXPECT_EQ(rec.heartbeats[0].autopilot, 3);
  ASSERT_EQ(rec.attitudes.size(), 3U);
  EXPECT_FLOAT_EQ(static_cast<float>(rec.attitudes[0].roll_rad), 0.1F);
  EXPECT_FLOAT_EQ(static_cast<float>(rec.attitudes[1].yaw_rad), 3.01F);
  EXPECT_NEAR(rec.attitudes[2].yaw_rad, 0.5, 1e-6);
  EXPECT_NEAR(rec.attitudes[2].roll_rad, 0.0, 1e-6);
  EXPECT_EQ(rec.attitude_sources[2], AttitudeSource::attitude_quaternion);
  // one-way mapping: the latest stamp (1060 ms) arrived at rx, so offset = rx − 1060 ms is the
  // minimum and every stamp maps relative to it
  const std::int64_t offset = rx - 1'060'000'000;
  EXPECT_EQ(*reader.time_sync().offset_ns(), offset);
  EXPECT_EQ(rec.attitudes[2].t_ns, 1'060'000'000 + offset);
  ASSERT_EQ(rec.heights.size(), 2U);
  EXPECT_DOUBLE_EQ(rec.heights[0].height_m, 123.456);
  EXPECT_FLOAT_EQ(static_cast<float>(rec.heights[1].height_m), 99.5F);
  ASSERT_EQ(rec.times.size(), 1U);
  EXPECT_EQ(rec.times[0].unix_ns, 1'700'000'000'123'456'000);
  ASSERT_EQ(rec.timesync_requests.size(), 1U);
  EXPECT_EQ(rec.timesync_requests[0], 777);
}

TEST(MavlinkReader, TimesyncReplyDrivesTheOffset) {
  FcEmulator fc;
  MavlinkEncoder enc(MavlinkConfig{});
  MavlinkReader reader(MavlinkConfig{});
  Recorder rec;
  const std::int64_t fc_offset = 7'000'000'000;  // mono = fc + 7 s
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  ASSERT_GT(enc.timesync_request(10'000'000'000, buf), 0U);
  Bytes reply;
  append(reply, [&](auto out) { return fc.timesync(10'000'400'000 - fc_offset, 10'000'000'000, out); });
  reader.feed(reply, 10'000'800'000, rec);
  EXPECT_TRUE(reader.time_sync().round_trip_synced());
  EXPECT_EQ(*reader.time_sync().offset_ns(), fc_offset);
}

TEST(MavlinkReader, ReportsAnFcRebootOnce) {
  FcEmulator fc;
  MavlinkReader reader(MavlinkConfig{});
  struct Reboots : MavlinkSink {
    int n = 0;
    void on_fc_reboot() override { ++n; }
  } sink;
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  std::int64_t rx = 100'000'000'000;
  for (std::uint32_t ms = 600'000; ms < 601'000; ms += 100, rx += 100'000'000)
    reader.feed(std::span(buf.data(), fc.attitude(ms, 0, 0, 0, buf)), rx, sink);
  EXPECT_EQ(sink.n, 0);
  for (std::uint32_t ms = 50; ms < 1000; ms += 100, rx += 100'000'000)  // booted again
    reader.feed(std::span(buf.data(), fc.attitude(ms, 0, 0, 0, buf)), rx, sink);
  EXPECT_EQ(sink.n, 1);
  EXPECT_EQ(reader.time_sync().resets(), 1);
}

TEST(MavlinkReader, IgnoresOtherSystems) {
  FcEmulator gcs(255, 190);
  Bytes s;
  append(s, [&](auto out) { return gcs.attitude(1, 0, 0, 0, out); });
  MavlinkReader reader(MavlinkConfig{});
  Recorder rec;
  reader.feed(s, 1, rec);
  EXPECT_EQ(reader.stats().foreign, 1U);
  EXPECT_TRUE(rec.attitudes.empty());
}

TEST(MavlinkEncoder, FramesAreValidMavlink2) {
  MavlinkConfig cfg;
  cfg.fc_system_id = 1;
  cfg.fc_component_id = 191;  // let the reader accept our own frames
  MavlinkEncoder enc(cfg);
  Fix f;
  f.t_ns = 1'000'000'000;
  f.valid = true;
  f.lat_deg = 48.0;
  f.lon_deg = 11.0;
  f.alt_m = 500.0;
  f.uav_ned_m = Eigen::Vector3d(1, 2, -30);
  f.sigma_h_m = 0.3;
  f.sigma_v_m = 0.5;
  Bytes s;
  append(s, [&](auto out) { return enc.heartbeat(true, out); });
  append(s, [&](auto out) { return enc.gps_input(f, 1'797'154'215'000'000'000, out); });
  append(s, [&](auto out) { return enc.vision_position_estimate(f, out); });
  append(s, [&](auto out) { return enc.set_gps_global_origin(GeodeticPoint{48, 11, 470}, 5, out); });
  append(s, [&](auto out) { return enc.landing_target(f, AttitudeSample{}, std::nullopt, out); });
  append(s, [&](auto out) { return enc.timesync_request(1, out); });
  append(s, [&](auto out) { return enc.set_message_interval(FcStream::attitude, 50, out); });
  EXPECT_EQ(s[0], 0xFD);
  MavlinkReader reader(cfg);
  Recorder rec;
  reader.feed(s, 1, rec);
  EXPECT_EQ(rec.msgids, (std::vector<std::uint32_t>{0, 232, 102, 48, 149, 111, 76}));
  EXPECT_EQ(reader.stats().crc_errors, 0U);

  // nothing to send: invalid fix, target above the UAV, missing local position, small buffer
  Fix invalid = f;
  invalid.valid = false;
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  EXPECT_EQ(enc.vision_position_estimate(invalid, buf), 0U);
  EXPECT_EQ(enc.landing_target(invalid, AttitudeSample{}, std::nullopt, buf), 0U);
  Fix below = f;
  below.uav_ned_m.z() = 5.0;
  EXPECT_EQ(enc.landing_target(below, AttitudeSample{}, std::nullopt, buf), 0U);
  MavlinkConfig px4 = cfg;
  px4.landing_target_mode = LandingTargetMode::px4_local_ned;
  MavlinkEncoder enc_px4(px4);
  EXPECT_EQ(enc_px4.landing_target(f, AttitudeSample{}, std::nullopt, buf), 0U);
  EXPECT_GT(enc_px4.landing_target(f, AttitudeSample{}, Eigen::Vector3d(0, 0, -30), buf), 0U);
  std::array<std::uint8_t, 100> small{};
  EXPECT_EQ(enc.gps_input(f, 1'797'154'215'000'000'000, small), 0U);
}

TEST(MavlinkEncoder, MaxFrameBytesBoundsEveryFrameWeWrite) {
  MavlinkConfig cfg;
  MavlinkEncoder enc(cfg);
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  Fix f;
  f.t_ns = 1'000'000'000;
  f.valid = true;
  f.lat_deg = -89.9999999;
  f.lon_deg = -179.9999999;
  f.alt_m = -400.0;
  f.uav_ned_m = Eigen::Vector3d(-123.4, 567.8, -300.0);
  f.yaw_valid = true;
  f.yaw_rad = -3.1;
  f.sigma_h_m = f.sigma_v_m = 1e3;
  f.sigma_yaw_rad = 0.1;
  EXPECT_LE(enc.heartbeat(true, buf), max_frame_bytes(OutMessage::heartbeat));
  EXPECT_EQ(enc.gps_input(f, 4'102'444'799'000'000'000, buf), max_frame_bytes(OutMessage::gps_input));
  EXPECT_LE(enc.vision_position_estimate(f, buf), max_frame_bytes(OutMessage::vision_position_estimate));
  EXPECT_LE(enc.set_gps_global_origin(GeodeticPoint{-89, -179, 4000}, 1, buf), max_frame_bytes(OutMessage::set_gps_global_origin));
  EXPECT_LE(enc.landing_target(f, AttitudeSample{0, 0.1, -0.1, 2.0}, std::nullopt, buf),
            max_frame_bytes(OutMessage::landing_target));
  EXPECT_LE(enc.timesync_request(1, buf), max_frame_bytes(OutMessage::timesync));
  EXPECT_LE(enc.set_message_interval(FcStream::attitude, 50, buf), max_frame_bytes(OutMessage::command_long));
  EXPECT_EQ(max_frame_bytes(OutMessage::gps_input), 65U + 12U);  // GPS_INPUT: 63 + 2 (yaw) payload bytes
}

// GPS_INPUT as ArduPilot's AP_GPS_MAV::handle_msg reads it (tests/link/fc_oracles.hpp):
// valid fixes are 3D fixes time-aligned by their GPS week and time of week (GPS = UTC + 18 s),
// invalid ones NO_FIX, the week/ms monotonic across the GPS week boundary.
TEST(GpsInputVsArduPilot, WeekAndTimeOfWeekAlignEveryValidFix) {
  MavlinkConfig cfg;
  MavlinkEncoder enc(cfg);
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  test::ArduPilotGpsInputOracle ap;
  // Saturday 2026-12-12 23:59:40 UTC + 18 s leap = 23:59:58 GPS: the GPS week ends 2 s later.
  const std::int64_t utc0 = 1'797'119'980'000'000'000;
  std::vector<std::int64_t> utc;
  std::vector<Fix> fixes;
  for (int k = 0; k < 25; ++k) {
    Fix f;
    f.t_ns = 1'000'000'000 + k * 200'000'000LL;
    f.valid = k < 8 || k > 12;
    f.status = f.valid ? FixStatus::ok : FixStatus::no_target;
    f.lat_deg = 47.3977419 + 1e-6 * k;
    f.lon_deg = 8.5455938;
    f.alt_m = 535.25;
    f.sigma_h_m = 0.3;
    f.sigma_v_m = 0.6;
    f.yaw_valid = true;
    f.yaw_rad = 0.5;
    fixes.push_back(f);
    utc.push_back(utc0 + k * 200'000'000LL);
    ap.feed(std::span(buf.data(), enc.gps_input(f, utc.back(), buf)));
  }
  const auto& m = ap.messages();
  ASSERT_EQ(m.size(), 25U);
  std::uint32_t last_ts = 0;
  bool crossed = false;
  for (std::size_t k = 0; k < m.size(); ++k) {
    SCOPED_TRACE("message " + std::to_string(k));
    const test::GpsTime t = test::gps_time_of(utc[k]);
    EXPECT_EQ(m[k].time_week, t.week);
    EXPECT_EQ(m[k].time_week_ms, t.week_ms);
    crossed = crossed || (k > 0 && m[k].time_week > m[k - 1].time_week);
    if (!fixes[k].valid) {
      EXPECT_EQ(m[k].status, 1);  // NO_FIX
      EXPECT_FALSE(m[k].time_aligned);
      EXPECT_FALSE(m[k].have_gps_yaw);
      EXPECT_FALSE(m[k].have_horizontal_accuracy);
      continue;
    }
    EXPECT_EQ(m[k].status, 3);
    EXPECT_TRUE(m[k].time_aligned);
    EXPECT_GT(m[k].jitter_timestamp_ms, last_ts);
    last_ts = m[k].jitter_timestamp_ms;
    EXPECT_EQ(m[k].lat_e7, static_cast<std::int32_t>(std::llround(fixes[k].lat_deg * 1e7)));
    EXPECT_EQ(m[k].alt_cm, 53525);
    EXPECT_NEAR(m[k].horizontal_accuracy_m, 0.3, 1e-6);
    EXPECT_NEAR(m[k].vertical_accuracy_m, 0.6, 1e-6);
    EXPECT_TRUE(m[k].have_gps_yaw);
    EXPECT_NEAR(m[k].gps_yaw_deg, 0.5 * 180 / M_PI, 0.01);
    EXPECT_FALSE(m[k].have_velocity);  // send_velocity = false: ArduPilot keeps velocity 0
  }
  EXPECT_TRUE(crossed) << "the flight crosses a GPS week boundary";
}

// Stream of ATTITUDE frames (v2, every 5th v1), frame i carrying roll = i·1e-4 and pitch/yaw
// that follow from i, corrupted with 1 % byte errors, insertions and drops. A corrupted frame
// must never be accepted; every frame whose bytes arrived intact must be.
TEST(MavlinkReader, SurvivesOnePercentByteErrorsInsertionsAndDrops) {
  FcEmulator fc;
  constexpr int kFrames = 20000;
  auto values = [](int i) {
    return std::array<float, 3>{static_cast<float>(i * 1e-4), static_cast<float>(std::sin(i)),
                                static_cast<float>(std::cos(i) * 3.0)};
  };
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes stream;
  std::vector<bool> intact(kFrames, true);
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  bool prev_tail_dropped = false;
  for (int i = 0; i < kFrames; ++i) {
    // A drop of the previous frame's last byte lets that frame borrow this frame's start
    // marker when the two bytes are equal (then both frames look intact and the earlier
    // one wins): no parser can tell, so such a frame does not count as intact.
    if (prev_tail_dropped) intact[static_cast<std::size_t>(i)] = false;
    prev_tail_dropped = false;
    const auto v = values(i);
    fc.set_mavlink1(i % 5 == 0);
    const std::size_t n = fc.attitude(static_cast<std::uint32_t>(1000 + i * 10), v[0], v[1], v[2], buf);
    for (std::size_t k = 0; k < n; ++k) {
      const double r = u(rng);
      if (r < 0.01 / 3) {  // byte error
        stream.push_back(static_cast<std::uint8_t>(buf[k] ^ (1 + byte(rng) % 255)));
        intact[static_cast<std::size_t>(i)] = false;
      } else if (r < 0.02 / 3) {  // insertion before this byte
        stream.push_back(static_cast<std::uint8_t>(byte(rng)));
        stream.push_back(buf[k]);
        intact[static_cast<std::size_t>(i)] = false;
      } else if (r < 0.01) {  // drop
        intact[static_cast<std::size_t>(i)] = false;
        prev_tail_dropped = k + 1 == n;
      } else {
        stream.push_back(buf[k]);
      }
    }
  }
  stream.insert(stream.end(), kMavlinkMaxFrameBytes, 0);  // flush a pending candidate

  struct Check : MavlinkSink {
    std::vector<int> seen = std::vector<int>(kFrames, 0);
    int corrupted = 0;
    std::function<std::array<float, 3>(int)> truth;
    void on_attitude(const AttitudeSample& a, AttitudeSource) override {
      const auto i = static_cast<int>(std::lround(a.roll_rad * 1e4));
      if (i < 0 || i >= kFrames) {
        ++corrupted;
        return;
      }
      const auto v = truth(i);
      if (static_cast<float>(a.roll_rad) != v[0] || static_cast<float>(a.pitch_rad) != v[1] ||
          static_cast<float>(a.yaw_rad) != v[2]) {
        ++corrupted;
      } else {
        ++seen[static_cast<std::size_t>(i)];
      }
    }
  } check;
  check.truth = values;
  MavlinkReader reader(MavlinkConfig{});
  std::size_t pos = 0;
  std::uniform_int_distribution<std::size_t> chunk(1, 64);
  while (pos < stream.size()) {  // irregular read() sizes
    const std::size_t n = std::min(chunk(rng), stream.size() - pos);
    reader.feed(std::span<const std::uint8_t>(stream.data() + pos, n), 1'000'000'000'000, check);
    pos += n;
  }
  ASSERT_EQ(check.corrupted, 0);
  int n_intact = 0, n_intact_seen = 0, n_duplicates = 0;
  for (int i = 0; i < kFrames; ++i) {
    n_duplicates += check.seen[static_cast<std::size_t>(i)] > 1;
    if (!intact[static_cast<std::size_t>(i)]) continue;
    ++n_intact;
    n_intact_seen += check.seen[static_cast<std::size_t>(i)] == 1;
    if (check.seen[static_cast<std::size_t>(i)] != 1) ADD_FAILURE() << "intact frame " << i << " (v" << (i % 5 == 0 ? 1 : 2) << ") not accepted; previous intact: " << intact[static_cast<std::size_t>(i - 1)];
  }
  EXPECT_EQ(n_intact_seen, n_intact);
  EXPECT_EQ(n_duplicates, 0);
  EXPECT_GT(reader.stats().crc_errors, 1000U);
  EXPECT_LT(n_intact, kFrames * 0.8);  // the corruption really hit a good share of frames
  std::printf("intact %d/%d frames, all accepted; %llu CRC/length rejections, 0 corrupted accepted\n", n_intact,
              kFrames, static_cast<unsigned long long>(reader.stats().crc_errors));
}

}  // namespace
}  // namespace tvp::link

namespace tvp::link {
namespace {

TEST(MavlinkEncoder, StatustextCarriesSeverityAndTextCutAtFiftyCharacters) {
  MavlinkEncoder enc(MavlinkConfig{});
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  std::vector<std::uint8_t> stream;
  auto add = [&](std::size_t n) {
    ASSERT_GT(n, 0U);
    stream.insert(stream.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  };
  add(enc.statustext(StatusSeverity::warning, "tvp: camera lost", buf));
  const std::string long_text(70, 'z');
  add(enc.statustext(StatusSeverity::info, long_text, buf));
  const test::FrameStream s = test::decode_frames(stream);
  EXPECT_EQ(s.crc_errors, 0U);
  ASSERT_EQ(s.frames.size(), 2U);
  EXPECT_EQ(s.frames[0].msgid, test::kMsgStatustext);
  EXPECT_EQ(s.frames[0].severity, 4);  // MAV_SEVERITY_WARNING
  EXPECT_EQ(s.frames[0].text, "tvp: camera lost");
  EXPECT_EQ(s.frames[1].text, std::string(kStatusTextMaxChars, 'z'));
  EXPECT_EQ(s.frames[1].severity, 6);
  EXPECT_LE(stream.size(), 2 * max_frame_bytes(OutMessage::statustext));
}

}  // namespace
}  // namespace tvp::link
