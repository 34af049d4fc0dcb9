#include "tvp/link/nmea.hpp"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace tvp::link {
namespace {

struct Collect : NmeaReader::Sink {
  std::vector<std::string> types;
  std::vector<std::vector<std::string>> fields;
  std::vector<GgaData> gga;
  void on_sentence(const NmeaSentence& s) override {
    types.emplace_back(s.fields[0]);
    std::vector<std::string> f;
    for (std::size_t i = 0; i < s.n_fields; ++i) f.emplace_back(s.fields[i]);
    fields.push_back(f);
    if (auto g = parse_gga(s)) gga.push_back(*g);
  }
};

Fix make_fix(double lat, double lon, double alt) {
  Fix f;
  f.t_ns = 1'000'000'000;
  f.valid = true;
  f.status = FixStatus::ok;
  f.lat_deg = lat;
  f.lon_deg = lon;
  f.alt_m = alt;
  f.sigma_h_m = 0.5;
  f.sigma_v_m = 1.5;
  f.yaw_valid = true;
  f.yaw_rad = 0.5;
  return f;
}

Collect read_all(std::string_view bytes) {
  Collect c;
  NmeaReader r;
  r.feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), c);
  EXPECT_EQ(r.stats().checksum_errors, 0U);
  return c;
}

// 2026-12-13 09:30:15.250 UTC
constexpr std::int64_t kUtcNs = 1'797'154'215'250'000'000;

TEST(NmeaChecksum, MatchesTheTextbookGgaExample) {
  // The NMEA 0183 GGA example quoted in every reference, checksum 47.
  EXPECT_EQ(nmea_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"), 0x47);
}

TEST(NmeaAngle, RoundsOnMicroMinutesWithoutPrinting60) {
  char buf[20];
  char hemi = 0;
  format_nmea_angle(47.9999999999, true, buf, sizeof buf, hemi);
  EXPECT_STREQ(buf, "4800.000000");
  EXPECT_EQ(hemi, 'N');
  format_nmea_angle(-11.5166666666, false, buf, sizeof buf, hemi);
  EXPECT_STREQ(buf, "01131.000000");
  EXPECT_EQ(hemi, 'W');
  format_nmea_angle(-0.0000001, true, buf, sizeof buf, hemi);
  EXPECT_STREQ(buf, "0000.000006");
  EXPECT_EQ(hemi, 'S');
}

TEST(NmeaEncoder, EpochHasAllSentencesInOrderWithValidChecksums) {
  NmeaEncoder enc(NmeaConfig{});
  const std::string_view out = enc.encode(make_fix(48.1173, 11.5166667, 545.4), kUtcNs);
  const Collect c = read_all(out);
  const std::vector<std::string> expected{"GPGGA", "GPRMC", "GPVTG", "GPGSA", "GPGST", "GPHDT"};
  EXPECT_EQ(c.types, expected);
  // every sentence within NMEA's 82-character limit (incl. $ and CRLF)
  std::size_t start = 0;
  while (start < out.size()) {
    const std::size_t end = out.find("\r\n", start);
    ASSERT_NE(end, std::string_view::npos);
    EXPECT_LE(end + 2 - start, 82U) << out.substr(start, end - start);
    start = end + 2;
  }
}

TEST(NmeaEncoder, GgaRoundTripsPositionAndAltitude) {
  NmeaConfig cfg;
  cfg.geoid_separation_m = 47.25;
  NmeaEncoder enc(cfg);
  for (const auto& [lat, lon] : {std::pair{48.1173, 11.5166667}, {-33.8567844, 151.2152967}, {0.0000001, -179.9999999}}) {
    const Collect c = read_all(enc.encode(make_fix(lat, lon, 100.0), kUtcNs));
    ASSERT_EQ(c.gga.size(), 1U);
    const GgaData& g = c.gga[0];
    EXPECT_TRUE(g.has_position);
    EXPECT_NEAR(g.lat_deg, lat, 1e-8);
    EXPECT_NEAR(g.lon_deg, lon, 1e-8);
    EXPECT_NEAR(g.alt_msl_m + g.geoid_separation_m, 100.0, 1e-3);
    EXPECT_DOUBLE_EQ(g.geoid_separation_m, 47.25);
    EXPECT_EQ(g.quality, 1);
    EXPECT_EQ(g.satellites, 12);
    EXPECT_NEAR(g.hdop, std::sqrt(2.0) * 0.5, 0.006);
    EXPECT_TRUE(g.has_time);
    EXPECT_NEAR(g.utc_seconds_of_day, 9 * 3600 + 30 * 60 + 15.25, 1e-6);
  }
}

TEST(NmeaEncoder, RmcCarriesDateStatusAndCourseFromMotion) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  enc.encode(f, kUtcNs);
  // 0.2 s later, moved 0.2 m north-east: 1.41 m/s at 45°
  f.t_ns += 200'000'000;
  f.uav_ned_m = Eigen::Vector3d(0.2, 0.2, 0.0);
  const Collect c = read_all(enc.encode(f, kUtcNs + 200'000'000));
  ASSERT_GE(c.fields.size(), 3U);
  const auto& rmc = c.fields[1];
  EXPECT_EQ(rmc[0], "GPRMC");
  EXPECT_EQ(rmc[1], "093015.45");
  EXPECT_EQ(rmc[2], "A");
  EXPECT_EQ(rmc[9], "131226");
  EXPECT_NEAR(std::stod(rmc[8]), 45.0, 0.01);
  EXPECT_NEAR(std::stod(rmc[7]), std::sqrt(0.08) / 0.2 * 3600.0 / 1852.0, 1e-3);
  EXPECT_EQ(rmc[12], "A");
  const auto& vtg = c.fields[2];
  EXPECT_NEAR(std::stod(vtg[1]), 45.0, 0.01);
  const auto& gsa = c.fields[3];  // mode, fix, 12 PRN slots, PDOP, HDOP, VDOP
  ASSERT_EQ(gsa.size(), 18U);
  EXPECT_EQ(gsa[2], "3");
  EXPECT_NEAR(std::stod(gsa[16]), std::sqrt(2.0) * 0.5, 0.006);
  EXPECT_NEAR(std::stod(gsa[17]), 1.5, 0.006);
  const auto& gst = c.fields[4];
  ASSERT_EQ(gst.size(), 9U);
  EXPECT_EQ(gst[6], "0.500");  // σ latitude, m
  EXPECT_EQ(gst[8], "1.500");  // σ altitude, m
  const auto& hdt = c.fields[5];
  EXPECT_NEAR(std::stod(hdt[1]), 0.5 * 180.0 / M_PI, 0.006);
}

TEST(NmeaEncoder, InvalidFixIsMarkedNoFix) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  f.valid = false;
  f.status = FixStatus::no_target;
  const Collect c = read_all(enc.encode(f, kUtcNs));
  ASSERT_EQ(c.gga.size(), 1U);
  EXPECT_EQ(c.gga[0].quality, 0);
  EXPECT_FALSE(c.gga[0].has_position);
  EXPECT_EQ(c.fields[1][2], "V");   // RMC status
  EXPECT_EQ(c.fields[1][12], "N");  // mode: not valid
  EXPECT_EQ(c.fields[3][2], "1");   // GSA: no fix
  for (const auto& t : c.types) EXPECT_NE(t, "GPGST");  // no error estimate without a fix
  EXPECT_EQ(c.fields.back()[1], "");  // HDT empty
}

TEST(NmeaEncoder, UnknownUtcLeavesTimeAndDateEmpty) {
  NmeaConfig cfg;
  cfg.talker = "GN";
  NmeaEncoder enc(cfg);
  const Collect c = read_all(enc.encode(make_fix(48.0, 11.0, 500.0), std::nullopt));
  EXPECT_EQ(c.types[0], "GNGGA");
  EXPECT_EQ(c.fields[0][1], "");
  EXPECT_EQ(c.fields[1][1], "");
  EXPECT_EQ(c.fields[1][9], "");
}

TEST(NmeaEncoder, NorthHeadingPrintsZeroNot360) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  f.yaw_rad = -1e-6;
  const Collect c = read_all(enc.encode(f, kUtcNs));
  EXPECT_EQ(c.fields.back()[1], "0.00");
}

TEST(NmeaConfigValidation, NamesTheKey) {
  NmeaConfig cfg;
  cfg.rate_hz = 50;
  try {
    validate(cfg);
    FAIL() << "expected an exception";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key(), "rate_hz");
    EXPECT_EQ(e.message(), "expected a number in [1, 20], got 50");
  }
  cfg = {};
  cfg.talker = "gp";
  EXPECT_THROW(NmeaEncoder{cfg}, std::invalid_argument);
}

TEST(NmeaReader, ResynchronisesOnDollarAndRejectsBadChecksums) {
  const std::string good = "$GPHDT,123.45,T*" ;
  char cs[3];
  std::snprintf(cs, sizeof cs, "%02X", nmea_checksum("GPHDT,123.45,T"));
  const std::string s1 = good + cs + "\r\n";
  std::string bad = s1;
  bad[8] = '9';  // corrupt a digit
  const std::string stream = "garbage" + bad + "$GPGGA,12" /* lost line end */ + s1 + s1.substr(0, 5) + "\x01" + s1;
  Collect c;
  NmeaReader r;
  r.feed(reinterpret_cast<const std::uint8_t*>(stream.data()), stream.size(), c);
  EXPECT_EQ(c.types.size(), 2U);
  EXPECT_EQ(r.stats().checksum_errors, 3U);
  EXPECT_GT(r.stats().garbage_bytes, 0U);
}

// Found by fuzz_nmea_reader: an overlong time field used to overflow the hour computation.
TEST(NmeaReader, GgaWithOutOfRangeTimeIsRejected) {
  for (const std::string body : {"GPGGA,093014444444444445.00,,,,,0,00,,,M,,M,,", "GPGGA,256015.00,,,,,0,00,,,M,,M,,",
                                 "GPGGA,09x015.00,,,,,0,00,,,M,,M,,"}) {
    char cs[3];
    std::snprintf(cs, sizeof cs, "%02X", nmea_checksum(body));
    const std::string line = "$" + body + "*" + cs + "\r\n";
    Collect c;
    NmeaReader r;
    r.feed(reinterpret_cast<const std::uint8_t*>(line.data()), line.size(), c);
    EXPECT_EQ(c.types.size(), 1U) << line;
    EXPECT_TRUE(c.gga.empty()) << line;
  }
}

}  // namespace
}  // namespace tvp::link
