#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "tvp/output/fix_outputs.hpp"

using namespace tvp;

namespace {

struct Collect : output::ByteSink {
  std::vector<std::vector<std::uint8_t>> messages;
  void write(std::span<const std::uint8_t> b) override { messages.emplace_back(b.begin(), b.end()); }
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

}  // namespace

TEST(FixOutputs, EachStreamAtItsRate) {
  output::OutputsConfig cfg;
  cfg.mavlink_config.vision_position = true;
  cfg.mavlink_config.landing_target = true;
  output::FixOutputs out(cfg, {31.5, 104.7, 500.0});
  Collect nmea, mav;
  for (int i = 0; i < 60; ++i) {  // 2 s at 30 fps
    const Fix f = make_fix(1'000'000'000 + i * kFrameNs, true);
    out.on_fix(f, {f.t_ns, 0.01, -0.02, 0.5}, std::nullopt, std::nullopt, &nmea, &mav);
  }
  EXPECT_EQ(nmea.messages.size(), 10u);  // 5 Hz
  Sentences s;
  link::NmeaReader reader;
  for (const auto& m : nmea.messages) reader.feed(m.data(), m.size(), s);
  EXPECT_EQ(reader.stats().checksum_errors, 0u);
  EXPECT_EQ(s.count["GGA"], 10);
  EXPECT_EQ(s.count["RMC"], 10);
  EXPECT_EQ(s.count["HDT"], 10);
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

TEST(FixOutputs, InvalidFixIsNeverAPosition) {
  output::OutputsConfig cfg;
  cfg.mavlink_config.vision_position = true;
  cfg.mavlink_config.landing_target = true;
  output::FixOutputs out(cfg, {31.5, 104.7, 500.0});
  Collect nmea, mav;
  for (int i = 0; i < 30; ++i) {
    const Fix f = make_fix(1'000'000'000 + i * kFrameNs, false);
    out.on_fix(f, {f.t_ns, 0, 0, 0}, std::nullopt, std::nullopt, &nmea, &mav);
  }
  Sentences s;
  link::NmeaReader reader;
  for (const auto& m : nmea.messages) reader.feed(m.data(), m.size(), s);
  ASSERT_FALSE(s.gga.empty());
  for (const auto& g : s.gga) EXPECT_EQ(g.quality, 0);
  for (const auto& m : mav.messages) {
    EXPECT_NE(msgid(m), 102u) << "VISION_POSITION_ESTIMATE sent for an invalid fix";
    EXPECT_NE(msgid(m), 149u) << "LANDING_TARGET sent for an invalid fix";
  }
}

TEST(FixOutputs, DisabledStreamsStaySilentAndBadConfigIsRejected) {
  output::OutputsConfig cfg;
  cfg.nmea = false;
  output::FixOutputs out(cfg, {});
  Collect nmea, mav;
  const Fix f = make_fix(1'000'000'000, true);
  out.on_fix(f, {}, std::nullopt, std::nullopt, &nmea, &mav);
  EXPECT_TRUE(nmea.messages.empty());
  EXPECT_FALSE(mav.messages.empty());

  output::OutputsConfig bad;
  bad.nmea_config.rate_hz = 50.0;
  EXPECT_THROW(output::FixOutputs(bad, {}), std::invalid_argument);
}
