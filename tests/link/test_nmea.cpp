#include "tvp/link/nmea.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fc_oracles.hpp"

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

const std::vector<std::string>& fields_of(const Collect& c, const std::string& type) {
  for (std::size_t i = 0; i < c.types.size(); ++i)
    if (c.types[i].substr(2) == type) return c.fields[i];
  static const std::vector<std::string> none;
  ADD_FAILURE() << "no " << type << " sentence";
  return none;
}
bool has(const Collect& c, const std::string& type) {
  for (const auto& t : c.types)
    if (t.substr(2) == type) return true;
  return false;
}

TEST(NmeaEncoder, EpochHasAllSentencesInTheFcOrderWithValidChecksums) {
  NmeaEncoder enc(NmeaConfig{});
  const std::string_view out = enc.encode(make_fix(48.1173, 11.5166667, 545.4), kUtcNs);
  const Collect c = read_all(out);
  // Epoch data first, VTG arms PX4's velocity, GGA completes PX4's report, RMC ArduPilot's fix.
  const std::vector<std::string> expected{"GPZDA", "GPGST", "GPHDT", "GPGSA", "GPVTG", "GPGGA", "GPRMC"};
  EXPECT_EQ(c.types, expected);
  // every sentence within NMEA's 82-character limit (incl. $ and CRLF)
  std::size_t start = 0;
  while (start < out.size()) {
    const std::size_t end = out.find("\r\n", start);
    ASSERT_NE(end, std::string_view::npos);
    EXPECT_LE(end + 2 - start, 82U) << out.substr(start, end - start);
    start = end + 2;
  }
  EXPECT_LE(out.size(), NmeaEncoder::worst_case_epoch_bytes(NmeaConfig{}));
}

TEST(NmeaEncoder, GgaRoundTripsPositionAndAltitude) {
  NmeaConfig cfg;
  cfg.geoid_separation_m = 47.25;
  NmeaEncoder enc(cfg);
  std::int64_t utc = kUtcNs;
  for (const auto& [lat, lon] : {std::pair{48.1173, 11.5166667}, {-33.8567844, 151.2152967}, {0.0000001, -179.9999999}}) {
    const Collect c = read_all(enc.encode(make_fix(lat, lon, 100.0), utc));
    utc += 200'000'000;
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
  }
  const Collect c = read_all(NmeaEncoder(cfg).encode(make_fix(48.0, 11.0, 100.0), kUtcNs));
  EXPECT_NEAR(c.gga.at(0).utc_seconds_of_day, 9 * 3600 + 30 * 60 + 15.25, 1e-6);
}

TEST(NmeaEncoder, RmcVtgGsaGstHdtZdaCarryTheEpoch) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  enc.encode(f, kUtcNs);
  // 0.2 s later, moved 0.2 m north-east: 1.41 m/s at 45°
  f.t_ns += 200'000'000;
  f.uav_ned_m = Eigen::Vector3d(0.2, 0.2, 0.0);
  const Collect c = read_all(enc.encode(f, kUtcNs + 200'000'000));
  const auto& rmc = fields_of(c, "RMC");
  ASSERT_EQ(rmc.size(), 13U);
  EXPECT_EQ(rmc[1], "093015.45");
  EXPECT_EQ(rmc[2], "A");
  EXPECT_EQ(rmc[9], "131226");
  EXPECT_NEAR(std::stod(rmc[8]), 45.0, 0.01);
  EXPECT_NEAR(std::stod(rmc[7]), std::sqrt(0.08) / 0.2 * 3600.0 / 1852.0, 1e-3);
  EXPECT_EQ(rmc[12], "A");
  EXPECT_NEAR(std::stod(fields_of(c, "VTG")[1]), 45.0, 0.01);
  const auto& gsa = fields_of(c, "GSA");  // mode, fix, 12 PRN slots, PDOP, HDOP, VDOP
  ASSERT_EQ(gsa.size(), 18U);
  EXPECT_EQ(gsa[2], "3");
  EXPECT_NEAR(std::stod(gsa[16]), std::sqrt(2.0) * 0.5, 0.006);
  EXPECT_NEAR(std::stod(gsa[17]), 1.5, 0.006);
  const auto& gst = fields_of(c, "GST");
  ASSERT_EQ(gst.size(), 9U);
  EXPECT_EQ(gst[1], "093015.45");
  EXPECT_EQ(gst[6], "0.500");  // σ latitude, m
  EXPECT_EQ(gst[8], "1.500");  // σ altitude, m
  EXPECT_NEAR(std::stod(fields_of(c, "HDT")[1]), 0.5 * 180.0 / M_PI, 0.006);
  const std::vector<std::string> zda{"GPZDA", "093015.45", "13", "12", "2026", "00", "00"};
  EXPECT_EQ(fields_of(c, "ZDA"), zda);
}

TEST(NmeaEncoder, InvalidFixIsMarkedNoFixButKeepsItsTime) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  f.valid = false;
  f.status = FixStatus::no_target;
  const Collect c = read_all(enc.encode(f, kUtcNs));
  ASSERT_EQ(c.gga.size(), 1U);
  EXPECT_EQ(c.gga[0].quality, 0);
  EXPECT_FALSE(c.gga[0].has_position);
  EXPECT_TRUE(c.gga[0].has_time);
  EXPECT_EQ(fields_of(c, "RMC")[2], "V");   // RMC status
  EXPECT_EQ(fields_of(c, "RMC")[9], "131226");
  EXPECT_EQ(fields_of(c, "RMC")[12], "N");  // mode: not valid
  EXPECT_EQ(fields_of(c, "RMC")[7], "");    // no speed ...
  EXPECT_EQ(fields_of(c, "RMC")[8], "");    // ... and no course
  EXPECT_EQ(fields_of(c, "GSA")[2], "1");   // GSA: no fix
  EXPECT_FALSE(has(c, "GST"));              // no error estimate without a fix
  EXPECT_EQ(fields_of(c, "HDT")[1], "");
}

TEST(NmeaEncoder, TimeIsAlwaysPresentAndStrictlyIncreasing) {
  NmeaConfig cfg;
  cfg.talker = "GN";
  NmeaEncoder enc(cfg);
  Fix f = make_fix(48.0, 11.0, 500.0);
  const Collect a = read_all(enc.encode(f, kUtcNs));
  EXPECT_EQ(a.types[0], "GNZDA");
  EXPECT_EQ(fields_of(a, "GGA")[1], "093015.25");
  // The same time again, then an earlier one: each printed 10 ms after the previous epoch.
  f.t_ns += 200'000'000;
  const Collect b = read_all(enc.encode(f, kUtcNs));
  EXPECT_EQ(fields_of(b, "GGA")[1], "093015.26");
  EXPECT_EQ(fields_of(b, "RMC")[1], "093015.26");
  f.t_ns += 200'000'000;
  const Collect c = read_all(enc.encode(f, kUtcNs - 1'000'000'000));
  EXPECT_EQ(fields_of(c, "GGA")[1], "093015.27");
  EXPECT_EQ(enc.counters().time_clamped, 2U);
  // Midnight: the date moves on with the time.
  NmeaEncoder enc2(cfg);
  const Collect m = read_all(enc2.encode(f, kUtcNs - (9 * 3600 + 30 * 60 + 15) * 1'000'000'000LL - 260'000'000));
  EXPECT_EQ(fields_of(m, "RMC")[1], "235959.99");
  EXPECT_EQ(fields_of(m, "RMC")[9], "121226");
}

TEST(NmeaEncoder, ASpeedAlwaysComesWithACourseEvenWhenHovering) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  const Collect first = read_all(enc.encode(f, kUtcNs));
  EXPECT_EQ(fields_of(first, "RMC")[7], "") << "no velocity yet: neither speed ...";
  EXPECT_EQ(fields_of(first, "RMC")[8], "") << "... nor course";
  EXPECT_EQ(fields_of(first, "VTG")[1], "");
  EXPECT_EQ(fields_of(first, "VTG")[5], "");
  // 4 mm south-west in 0.2 s: 2 cm/s, a hovering UAV's jitter. The course is still sent,
  // so that both FCs rebuild the same north/east velocity we estimated.
  f.t_ns += 200'000'000;
  f.uav_ned_m = Eigen::Vector3d(-0.002, -0.002, 0.0);
  const Collect c = read_all(enc.encode(f, kUtcNs + 200'000'000));
  EXPECT_NEAR(std::stod(fields_of(c, "RMC")[8]), 225.0, 0.01);
  EXPECT_NEAR(std::stod(fields_of(c, "VTG")[1]), 225.0, 0.01);
  EXPECT_EQ(fields_of(c, "RMC")[7], "0.027");
  // Exactly still: speed 0 with course 0.
  f.t_ns += 200'000'000;
  enc.encode(f, kUtcNs + 400'000'000);
  f.t_ns += 200'000'000;
  NmeaConfig raw;
  raw.velocity.tau_s = 0.0;
  NmeaEncoder still(raw);
  still.encode(f, kUtcNs);
  f.t_ns += 200'000'000;
  const Collect s = read_all(still.encode(f, kUtcNs + 200'000'000));
  EXPECT_EQ(fields_of(s, "RMC")[7], "0.000");
  EXPECT_EQ(fields_of(s, "RMC")[8], "0.00");
}

TEST(NmeaEncoder, NorthHeadingPrintsZeroNot360) {
  NmeaEncoder enc(NmeaConfig{});
  Fix f = make_fix(48.0, 11.0, 500.0);
  f.yaw_rad = -1e-6;
  const Collect c = read_all(enc.encode(f, kUtcNs));
  EXPECT_EQ(fields_of(c, "HDT")[1], "0.00");
}

TEST(NmeaEncoder, WorstCaseEpochBoundsEveryEpoch) {
  // Random fixes over (and beyond) every field's range, valid or not, with and without
  // motion: no epoch is longer than the computed worst case, which fits the buffer.
  for (const bool all : {true, false}) {
    NmeaConfig cfg;
    cfg.geoid_separation_m = -199.5;
    cfg.zda = cfg.gst = cfg.gsa = cfg.vtg = all;
    const std::size_t worst = NmeaEncoder::worst_case_epoch_bytes(cfg);
    EXPECT_LE(worst, NmeaEncoder::kMaxEpochBytes);
    NmeaEncoder enc(cfg);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::size_t longest = 0;
    Fix f = make_fix(0, 0, 0);
    for (int i = 0; i < 20000; ++i) {
      f.t_ns += 50'000'000 + static_cast<std::int64_t>(u(rng) * 1e8);
      f.valid = u(rng) < 0.9;
      f.lat_deg = -90.0 + 180.0 * u(rng);
      f.lon_deg = -180.0 + 360.0 * u(rng);
      f.alt_m = std::pow(10.0, 6.0 * u(rng)) * (u(rng) < 0.5 ? -1 : 1);
      f.sigma_h_m = std::pow(10.0, 6.0 * u(rng) - 3.0);
      f.sigma_v_m = std::pow(10.0, 6.0 * u(rng) - 3.0);
      f.yaw_valid = u(rng) < 0.9;
      f.yaw_rad = -4.0 + 8.0 * u(rng);
      f.uav_ned_m += Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5) * std::pow(10.0, 4.0 * u(rng));
      if (i % 1000 == 0) f.alt_m = std::nan("");
      longest = std::max(longest, enc.encode(f, kUtcNs + i * 100'000'000LL).size());
    }
    EXPECT_LE(longest, worst);
    EXPECT_GE(longest + 12, worst) << "the worst case should be reachable, not a loose bound";
    std::printf("worst-case epoch %s: %zu bytes (longest of 20000 random: %zu)\n", all ? "all sentences" : "GGA RMC HDT",
                worst, longest);
  }
  // ArduPilot's window (first of VTG/GGA/RMC to the end of RMC) is a part of the epoch.
  EXPECT_LT(NmeaEncoder::worst_case_fix_window_bytes(NmeaConfig{}), NmeaEncoder::worst_case_epoch_bytes(NmeaConfig{}));
}

TEST(NmeaConfigValidation, NamesTheKeys) {
  auto what = [](const NmeaConfig& cfg) {
    try {
      validate(cfg);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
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
  cfg.rate_hz = 3.0;  // HDT below 4 Hz: ArduPilot loses the heading after one lost HDT
  EXPECT_NE(what(cfg).find("hdt: hdt = true needs rate_hz >= 4"), std::string::npos) << what(cfg);
  cfg.hdt = false;
  EXPECT_EQ(what(cfg), "");
  cfg = {};
  cfg.gga = false;
  EXPECT_EQ(what(cfg).rfind("gga: must be true", 0), 0u) << what(cfg);
  cfg = {};
  cfg.rmc = false;
  EXPECT_EQ(what(cfg).rfind("rmc: must be true", 0), 0u) << what(cfg);
  cfg = {};
  cfg.talker = "gp";
  EXPECT_THROW(NmeaEncoder{cfg}, std::invalid_argument);
}

// ---- what the flight controllers make of our epochs (tests/link/fc_oracles.hpp) ----------

// 40 epochs at 5 Hz: moving, heading and σ changing every epoch, invalid from 15 to 24
// (target lost), a fix without a measured heading at 30.
struct Flight {
  std::vector<Fix> fixes;
  std::vector<std::int64_t> utc;
  std::string bytes;
  explicit Flight(const NmeaConfig& cfg) {
    NmeaEncoder enc(cfg);
    for (int k = 0; k < 40; ++k) {
      Fix f = make_fix(47.3977419 + 1e-6 * k, 8.5455938 - 2e-6 * k, 535.0 + 0.013 * k);
      f.t_ns = 1'000'000'000 + k * 200'000'000LL;
      f.uav_ned_m = Eigen::Vector3d(0.11 * k, -0.15 * k, -30.0);
      f.yaw_rad = -3.0 + 0.15 * k;  // across north and ±180°
      f.sigma_h_m = 0.05 + 0.01 * k;
      f.sigma_v_m = 0.2 + 0.02 * k;
      f.valid = k < 15 || k >= 25;
      f.status = f.valid ? FixStatus::ok : FixStatus::no_target;
      f.yaw_valid = k != 30;
      fixes.push_back(f);
      utc.push_back(kUtcNs + k * 200'000'000LL);
      bytes += enc.encode(f, utc.back());
    }
  }
};

double wrap_pi(double a) { return std::remainder(a, 2.0 * M_PI); }

TEST(NmeaVsPx4, OneReportPerEpochWithThatEpochsValues) {
  const Flight flight{NmeaConfig{}};
  test::Px4NmeaOracle px4;
  px4.feed(flight.bytes);
  EXPECT_EQ(px4.stats().checksum_errors, 0U);
  EXPECT_EQ(px4.stats().ignored, 0U);
  EXPECT_EQ(px4.stats().misaligned, 0U);
  EXPECT_EQ(px4.stats().positions_dropped, 0U);
  const auto& r = px4.reports();
  ASSERT_EQ(r.size(), flight.fixes.size());
  for (std::size_t k = 0; k < r.size(); ++k) {
    const Fix& f = flight.fixes[k];
    SCOPED_TRACE("epoch " + std::to_string(k));
    EXPECT_EQ(r[k].completed_by, "GGA");
    EXPECT_DOUBLE_EQ(r[k].utc_time_of_day, test::nmea_time_of_day(flight.utc[k]));
    // ZDA before GGA: the report carries its own epoch's date and time (PX4 truncates the
    // fraction of a second to µs after a floating-point subtraction: ≤ 1 µs short).
    EXPECT_NEAR(static_cast<double>(r[k].time_utc_usec), static_cast<double>(flight.utc[k] / 1000), 1.0);
    if (!f.valid) {
      EXPECT_EQ(r[k].fix_type, 0);
      EXPECT_TRUE(std::isnan(r[k].heading));
      continue;
    }
    EXPECT_EQ(r[k].fix_type, 3);
    EXPECT_NEAR(r[k].latitude_deg, f.lat_deg, 1e-7);
    EXPECT_NEAR(r[k].longitude_deg, f.lon_deg, 1e-7);
    EXPECT_NEAR(r[k].altitude_ellipsoid_m, f.alt_m, 0.01);
    EXPECT_NEAR(r[k].eph, std::sqrt(2.0) * f.sigma_h_m, 1e-3);
    EXPECT_NEAR(r[k].epv, f.sigma_v_m, 1e-3);
    EXPECT_NEAR(r[k].hdop, std::max(0.1, std::sqrt(2.0) * f.sigma_h_m), 0.006);  // DOPs ≥ 0.1
    EXPECT_NEAR(r[k].vdop, std::max(0.1, f.sigma_v_m), 0.006);
    EXPECT_EQ(r[k].satellites_used, 12);
    if (f.yaw_valid) {
      EXPECT_NEAR(wrap_pi(r[k].heading - f.yaw_rad), 0.0, 1e-4);
    } else {
      EXPECT_TRUE(std::isnan(r[k].heading)) << "no heading measured: none reported (not the previous one)";
    }
  }
}

TEST(NmeaVsArduPilot, OneFixPerEpochWithDateCourseAndFreshHeading) {
  const Flight flight{NmeaConfig{}};
  test::ArduPilotNmeaOracle ap;
  const auto arrival = test::nmea_arrival_ms(flight.bytes, 115200);
  for (std::size_t i = 0; i < flight.bytes.size(); ++i) ap.feed(static_cast<std::uint8_t>(flight.bytes[i]), arrival[i]);
  EXPECT_EQ(ap.stats().checksum_errors, 0U);
  EXPECT_EQ(ap.stats().long_terms, 0U);
  EXPECT_EQ(ap.stats().empty_course_with_speed, 0U);
  const auto& x = ap.fixes();
  ASSERT_EQ(x.size(), flight.fixes.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    const Fix& f = flight.fixes[k];
    SCOPED_TRACE("epoch " + std::to_string(k));
    if (!f.valid) {
      EXPECT_EQ(x[k].status, 1);  // NO_FIX
      EXPECT_FALSE(x[k].time_set);
      continue;
    }
    EXPECT_EQ(x[k].status, 3);
    EXPECT_NEAR(x[k].lat_e7 * 1e-7, f.lat_deg, 1.5e-7);
    EXPECT_NEAR(x[k].lng_e7 * 1e-7, f.lon_deg, 1.5e-7);
    EXPECT_NEAR(x[k].alt_amsl_cm * 0.01, f.alt_m, 0.01);
    EXPECT_TRUE(x[k].time_set);
    const test::GpsTime t = test::gps_time_of(flight.utc[k]);
    EXPECT_EQ(x[k].time_week, t.week);
    EXPECT_NEAR(static_cast<double>(x[k].time_week_ms), static_cast<double>(t.week_ms), 10.0);  // 10 ms print resolution
    EXPECT_NEAR(x[k].hdop_cdop, std::round(100 * std::max(0.1, std::sqrt(2.0) * f.sigma_h_m)), 1.0);
    if (k > 0 && flight.fixes[k - 1].valid) {  // a velocity: the course of this epoch
      const Eigen::Vector2d d = (f.uav_ned_m - flight.fixes[k - 1].uav_ned_m).head<2>();
      EXPECT_NEAR(x[k].ground_course_deg, std::fmod(std::atan2(d.y(), d.x()) * 180 / M_PI + 360, 360), 0.02);
    }
    if (f.yaw_valid) {
      EXPECT_TRUE(x[k].have_gps_yaw);
      EXPECT_LT(x[k].yaw_age_ms, 50U) << "this epoch's HDT, just before its GGA/RMC";
      EXPECT_NEAR(std::remainder(x[k].gps_yaw_deg - f.yaw_rad * 180 / M_PI, 360.0), 0.0, 0.01);
    } else {
      // ArduPilot keeps the previous HDT for up to 300 ms (_have_new_message): at 5 Hz that
      // is one epoch old. It never claims a heading older than that.
      EXPECT_TRUE(!x[k].have_gps_yaw || x[k].yaw_age_ms <= 300U);
    }
  }
}

TEST(NmeaVsArduPilot, SlowLinesBreakThe150msWindow) {
  // The fix window at 9600 baud: VTG, GGA, RMC take longer than 150 ms, ArduPilot never
  // declares a fix. This is what the config refusal (outputs.nmea.baud) protects against.
  const Flight flight{NmeaConfig{}};
  test::ArduPilotNmeaOracle ap;
  const auto arrival = test::nmea_arrival_ms(flight.bytes, 9600);
  for (std::size_t i = 0; i < flight.bytes.size(); ++i) ap.feed(static_cast<std::uint8_t>(flight.bytes[i]), arrival[i]);
  // (Only the short "no fix" epochs still fit.)
  EXPECT_EQ(std::count_if(ap.fixes().begin(), ap.fixes().end(), [](const test::ApNmeaFix& x) { return x.status == 3; }), 0);
  const double window_s = static_cast<double>(NmeaEncoder::worst_case_fix_window_bytes(NmeaConfig{})) * 10.0 / 9600.0;
  EXPECT_GT(window_s, 0.150);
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
