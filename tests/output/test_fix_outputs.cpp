#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fc_oracles.hpp"
#include "tvp/link/utc_time.hpp"
#include "tvp/output/fix_outputs.hpp"

using namespace tvp;

namespace {

struct Collect : output::ByteSink {
  std::vector<std::vector<std::uint8_t>> messages;
  void write(std::span<const std::uint8_t> b) override { messages.emplace_back(b.begin(), b.end()); }
  [[nodiscard]] std::string text() const {
    std::string s;
    for (const auto& m : messages) s.append(m.begin(), m.end());
    return s;
  }
  [[nodiscard]] std::vector<std::uint8_t> bytes() const {
    std::vector<std::uint8_t> s;
    for (const auto& m : messages) s.insert(s.end(), m.begin(), m.end());
    return s;
  }
};

struct Sentences : link::NmeaReader::Sink {
  std::map<std::string, int> count;
  std::vector<link::GgaData> gga;
  void on_sentence(const link::NmeaSentence& s) override {
    ++count[std::string(s.type())];
    if (auto g = link::parse_gga(s)) gga.push_back(*g);
  }
};

// MAVLink 2 frame header: magic 0xFD, len, incompat, compat, seq, sysid, compid, msgid (3 bytes LE).
std::uint32_t msgid(const std::vector<std::uint8_t>& f) {
  EXPECT_EQ(f.at(0), 0xFD);
  EXPECT_EQ(f.size(), 12u + f[1]);
  return f[7] | (f[8] << 8) | (f[9] << 16);
}

Fix make_fix(std::int64_t t_ns, bool valid) {
  Fix f;
  f.t_ns = t_ns;
  f.valid = valid;
  f.status = valid ? FixStatus::ok : FixStatus::no_target;
  f.uav_ned_m = {1.0, -2.0, -220.0};
  f.lat_deg = 31.5;
  f.lon_deg = 104.7;
  f.alt_m = 720.0;
  f.yaw_valid = valid;
  f.yaw_rad = 0.5;
  f.sigma_h_m = 0.7;
  f.sigma_v_m = 3.0;
  return f;
}

constexpr std::int64_t kFrameNs = 33'333'333;  // 30 fps
constexpr std::int64_t kUtc = 1'797'154'215'000'000'000;  // 2026-12-13 09:30:15 UTC

std::string problem(const output::OutputsConfig& cfg) {
  const auto p = output::check_lines(cfg);
  return p ? p->section + "." + p->key + ": " + p->message : std::string();
}

}  // namespace

TEST(FixOutputs, EachStreamAtItsRate) {
  output::OutputsConfig cfg;
  cfg.mavlink_config.vision_position = true;
  cfg.mavlink_config.landing_target = true;
  output::FixOutputs out(cfg, {31.5, 104.7, 500.0});
  Collect nmea, mav;
  for (int i = 0; i < 60; ++i) {  // 2 s at 30 fps
    const Fix f = make_fix(1'000'000'000 + i * kFrameNs, true);
    out.on_fix(f, {f.t_ns, 0.01, -0.02, 0.5}, kUtc + i * kFrameNs, std::nullopt, &nmea, &mav);
  }
  EXPECT_EQ(nmea.messages.size(), 10u);  // 5 Hz
  Sentences s;
  link::NmeaReader reader;
  for (const auto& m : nmea.messages) reader.feed(m.data(), m.size(), s);
  EXPECT_EQ(reader.stats().checksum_errors, 0u);
  for (const char* t : {"ZDA", "GST", "HDT", "GSA", "VTG", "GGA", "RMC"}) EXPECT_EQ(s.count[t], 10) << t;
  ASSERT_FALSE(s.gga.empty());
  EXPECT_EQ(s.gga[0].quality, 1);
  EXPECT_NEAR(s.gga[0].lat_deg, 31.5, 1e-7);

  std::map<std::uint32_t, int> ids;
  for (const auto& m : mav.messages) ++ids[msgid(m)];
  EXPECT_EQ(ids[0], 2);     // HEARTBEAT 1 Hz
  EXPECT_EQ(ids[48], 1);    // SET_GPS_GLOBAL_ORIGIN once, before the first estimate
  EXPECT_EQ(ids[232], 10);  // GPS_INPUT 5 Hz
  EXPECT_EQ(ids[102], 30);  // VISION_POSITION_ESTIMATE 15 Hz
  EXPECT_EQ(ids[149], 30);  // LANDING_TARGET 15 Hz
  std::size_t first_vpe = 0, origin = 0;
  for (std::size_t i = 0; i < mav.messages.size(); ++i) {
    if (msgid(mav.messages[i]) == 102 && first_vpe == 0) first_vpe = i;
    if (msgid(mav.messages[i]) == 48) origin = i;
  }
  EXPECT_LT(origin, first_vpe);
  EXPECT_EQ(out.counters().mavlink_frames, mav.messages.size());
}

TEST(FixOutputs, InvalidFixIsNeverAPositionButReachesTheFcsAsNoFix) {
  output::OutputsConfig cfg;
  cfg.mavlink_config.vision_position = true;
  cfg.mavlink_config.landing_target = true;
  output::FixOutputs out(cfg, {31.5, 104.7, 500.0});
  Collect nmea, mav;
  for (int i = 0; i < 30; ++i) {
    const Fix f = make_fix(1'000'000'000 + i * kFrameNs, false);
    out.on_fix(f, {f.t_ns, 0, 0, 0}, kUtc + i * kFrameNs, std::nullopt, &nmea, &mav);
  }
  for (const auto& m : mav.messages) {
    EXPECT_NE(msgid(m), 102u) << "VISION_POSITION_ESTIMATE sent for an invalid fix";
    EXPECT_NE(msgid(m), 149u) << "LANDING_TARGET sent for an invalid fix";
  }
  test::Px4NmeaOracle px4;
  px4.feed(nmea.text());
  ASSERT_EQ(px4.reports().size(), nmea.messages.size()) << "PX4 still gets a report per epoch ...";
  for (const auto& r : px4.reports()) EXPECT_EQ(r.fix_type, 0) << "... with fix_type 0";
  test::ArduPilotNmeaOracle ap;
  const std::string text = nmea.text();
  const auto at = test::nmea_arrival_ms(text, cfg.nmea_port.baud);
  for (std::size_t i = 0; i < text.size(); ++i) ap.feed(static_cast<std::uint8_t>(text[i]), at[i]);
  ASSERT_EQ(ap.fixes().size(), nmea.messages.size());
  for (const auto& x : ap.fixes()) EXPECT_EQ(x.status, 1) << "ArduPilot: NO_FIX";
  test::ArduPilotGpsInputOracle gi;
  gi.feed(mav.bytes());
  ASSERT_FALSE(gi.messages().empty());
  for (const auto& g : gi.messages()) EXPECT_EQ(g.status, 1) << "GPS_INPUT NO_FIX";
}

// The time line feeding the outputs: fallback first, then the FC's SYSTEM_TIME (ahead: a step
// forward), then the system clock is ignored (worse), then a second FC reading 0.4 s behind
// (a slew). Every NMEA epoch still completes a PX4 report with a strictly later time, ArduPilot
// still gets one fix per epoch, and every GPS_INPUT's week/ms is the time it was stamped with.
TEST(FixOutputs, TimeStaysPresentAndIncreasingAcrossSourceChanges) {
  output::OutputsConfig cfg;
  output::FixOutputs out(cfg, {31.5, 104.7, 500.0});
  link::UtcTimeline utc(cfg.utc);
  Collect nmea, mav;
  std::vector<std::int64_t> stamped;
  for (int i = 0; i < 300; ++i) {  // 10 s at 30 fps
    const std::int64_t t = 5'000'000'000 + i * kFrameNs;
    if (i == 60) utc.offer(link::UtcSource::flight_controller, kUtc, t);
    if (i == 120) utc.offer(link::KernelClockReading{kUtc + 10'000'000'000, t, true, 1'000'000});
    if (i == 180) utc.offer(link::UtcSource::flight_controller, kUtc + 120 * kFrameNs - 400'000'000, t);
    const Fix f = make_fix(t, i % 100 < 80);
    const std::int64_t u = utc.utc_ns(t);
    if (i > 0) {
      ASSERT_GT(u, stamped.back());
    }
    stamped.push_back(u);
    out.on_fix(f, {t, 0, 0, 0}, u, std::nullopt, &nmea, &mav);
  }
  EXPECT_EQ(utc.source(), link::UtcSource::flight_controller);
  EXPECT_EQ(utc.counters().steps_forward, 1u);
  EXPECT_EQ(utc.counters().slews, 1u);
  EXPECT_GT(utc.ahead_ns(), 390'000'000) << "still slewing at 500 ppm after 4 s";

  test::Px4NmeaOracle px4;
  px4.feed(nmea.text());
  EXPECT_EQ(px4.stats().positions_dropped, 0u);
  ASSERT_EQ(px4.reports().size(), nmea.messages.size());
  for (std::size_t k = 1; k < px4.reports().size(); ++k)
    EXPECT_GT(px4.reports()[k].time_utc_usec, px4.reports()[k - 1].time_utc_usec);
  test::ArduPilotNmeaOracle ap;
  const std::string text = nmea.text();
  const auto at = test::nmea_arrival_ms(text, cfg.nmea_port.baud);
  for (std::size_t i = 0; i < text.size(); ++i) ap.feed(static_cast<std::uint8_t>(text[i]), at[i]);
  EXPECT_EQ(ap.fixes().size(), nmea.messages.size());

  test::ArduPilotGpsInputOracle gi;
  gi.feed(mav.bytes());
  EXPECT_NEAR(static_cast<double>(gi.messages().size()), 50.0, 1.0);  // 5 Hz for 10 s
  std::set<std::pair<std::uint16_t, std::uint32_t>> frame_times;
  for (std::int64_t u : stamped) frame_times.insert({test::gps_time_of(u).week, test::gps_time_of(u).week_ms});
  for (std::size_t k = 0; k < gi.messages().size(); ++k) {
    const auto& g = gi.messages()[k];
    EXPECT_TRUE(frame_times.count({g.time_week, g.time_week_ms})) << "message " << k << ": the time of its frame";
    if (k > 0) {
      EXPECT_GT(std::pair(g.time_week, g.time_week_ms),
                std::pair(gi.messages()[k - 1].time_week, gi.messages()[k - 1].time_week_ms));
    }
  }
}

TEST(FixOutputs, DisabledStreamsStaySilentAndBadConfigIsRejected) {
  output::OutputsConfig cfg;
  cfg.nmea = false;
  output::FixOutputs out(cfg, {});
  Collect nmea, mav;
  const Fix f = make_fix(1'000'000'000, true);
  out.on_fix(f, {}, kUtc, std::nullopt, &nmea, &mav);
  EXPECT_TRUE(nmea.messages.empty());
  EXPECT_FALSE(mav.messages.empty());

  output::OutputsConfig bad;
  bad.nmea_config.rate_hz = 50.0;
  EXPECT_THROW(output::FixOutputs(bad, {}), std::invalid_argument);
  bad = {};
  bad.nmea_port.baud = 9600;
  EXPECT_THROW(output::FixOutputs(bad, {}), std::invalid_argument);
}

TEST(LineBudgets, NmeaEpochBytesTimesRateAgainstTheBaud) {
  output::OutputsConfig cfg;  // defaults: 5 Hz, all sentences, 115200 baud
  EXPECT_EQ(problem(cfg), "");
  const output::LineLoads l = output::line_loads(cfg);
  EXPECT_EQ(l.nmea_epoch_bytes, static_cast<double>(link::NmeaEncoder::worst_case_epoch_bytes(cfg.nmea_config)));
  EXPECT_GT(l.nmea_epoch_bytes, 350.0);  // seven sentences
  // 20 Hz of worst-case epochs (~7700 bytes/s) fit 115200 baud (80 % = 9216 bytes/s), not
  // 57600 (4608 bytes/s).
  cfg.nmea_config.rate_hz = 20.0;
  EXPECT_EQ(problem(cfg), "");
  cfg.nmea_port.baud = 57600;
  EXPECT_NE(problem(cfg).find("outputs.nmea.rate_hz: an epoch is up to"), std::string::npos) << problem(cfg);
  EXPECT_NE(problem(cfg).find("baud = 57600"), std::string::npos);
  // 38400 baud carries 5 Hz but ArduPilot's 150 ms window holds; 9600 does not.
  cfg.nmea_config.rate_hz = 5.0;
  cfg.nmea_port.baud = 38400;
  EXPECT_EQ(problem(cfg), "");
  cfg.nmea_port.baud = 9600;
  EXPECT_NE(problem(cfg).find("outputs.nmea."), std::string::npos) << problem(cfg);
  // 9600 baud at 1 Hz with GGA, RMC, HDT only (HDT then needs 4 Hz: off): fits both rules.
  cfg.nmea_config.rate_hz = 1.0;
  cfg.nmea_config.zda = cfg.nmea_config.gst = cfg.nmea_config.gsa = cfg.nmea_config.vtg = cfg.nmea_config.hdt = false;
  EXPECT_EQ(problem(cfg), "");
  // A disabled stream is not checked.
  cfg.nmea_config.rate_hz = 20.0;
  cfg.nmea_config.zda = cfg.nmea_config.gst = cfg.nmea_config.gsa = cfg.nmea_config.vtg = true;
  EXPECT_NE(problem(cfg), "");
  cfg.nmea = false;
  EXPECT_EQ(problem(cfg), "");
}

TEST(LineBudgets, MavlinkBothDirectionsAgainstTheBaud) {
  output::OutputsConfig cfg;
  cfg.nmea = false;
  EXPECT_EQ(problem(cfg), "");
  const output::LineLoads l = output::line_loads(cfg);
  // FC → us: ATTITUDE 50 Hz (28+12 bytes), GLOBAL_POSITION_INT, ALTITUDE, SCALED_PRESSURE 10 Hz, …
  EXPECT_GT(l.mavlink_rx_bytes_per_s, 50.0 * 40.0);
  // 57600 baud (5760 bytes/s): the requested telemetry alone needs more than 80 % of it? No:
  cfg.mavlink_port.baud = 57600;
  EXPECT_EQ(problem(cfg), "") << "defaults fit 57600";
  // Every stream at 100 Hz does not.
  cfg.mavlink_config.vision_position = cfg.mavlink_config.landing_target = true;
  cfg.mavlink_config.gps_input_rate_hz = cfg.mavlink_config.vision_position_rate_hz =
      cfg.mavlink_config.landing_target_rate_hz = 100.0;
  EXPECT_NE(problem(cfg).find("outputs.mavlink.baud: our messages need up to"), std::string::npos) << problem(cfg);
  cfg.mavlink_port.baud = 921600;
  EXPECT_EQ(problem(cfg), "");
  // 19200 baud cannot carry the 50 Hz attitude we ask for.
  cfg = {};
  cfg.nmea = false;
  cfg.mavlink_port.baud = 19200;
  EXPECT_NE(problem(cfg).find("the telemetry we ask the FC for"), std::string::npos) << problem(cfg);
  cfg.mavlink_port.baud = 12345;
  EXPECT_NE(problem(cfg).find("not a standard rate"), std::string::npos);
}
