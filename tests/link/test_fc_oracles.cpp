// The oracles themselves, checked against the behaviours of the firmware that issue 8
// reported (PX4 publishing nothing without NMEA times and a heading one epoch late; ArduPilot
// keeping an old course, logging week 1042 without a date, dropping an old HDT, wanting
// GGA/RMC within 150 ms, time-aligning GPS_INPUT only with a week > 0). If an oracle did not
// reproduce these, it would not be a model of the firmware.
#include "fc_oracles.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tvp/link/mavlink.hpp"
#include "tvp/link/nmea.hpp"

namespace tvp::test {
namespace {

std::string sentence(const std::string& body) {
  char cs[8];
  std::snprintf(cs, sizeof cs, "*%02X\r\n", link::nmea_checksum(body));
  return "$" + body + cs;
}

// One epoch in the order tvp sent before issue 8 (GGA, RMC, VTG, GSA, GST, HDT).
std::string old_epoch(const std::string& hms, const std::string& date, double heading_deg, double sigma) {
  char hdt[32], gst[96];
  std::snprintf(hdt, sizeof hdt, "GPHDT,%.2f,T", heading_deg);
  std::snprintf(gst, sizeof gst, "GPGST,%s,1.000,%.3f,%.3f,0.0,%.3f,%.3f,%.3f", hms.c_str(), sigma, sigma, sigma, sigma,
                2 * sigma);
  return sentence("GPGGA," + hms + ",4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,") +
         sentence("GPRMC," + hms + ",A,4723.864645,N,00832.735628,E,0.000,,"+ date + ",,,A") +
         sentence("GPVTG,,T,,M,0.000,N,0.000,K,A") + sentence("GPGSA,A,3,,,,,,,,,,,,,0.86,0.71,0.50") + sentence(gst) +
         sentence(hdt);
}

TEST(Px4NmeaOracle, EmptyTimeFieldsPublishNothing) {
  // Issue 8, finding 1: with empty time fields GPSDriverNMEA never takes the position.
  Px4NmeaOracle px4;
  for (int i = 0; i < 25; ++i) px4.feed(old_epoch("", "", 10.0 * i, 0.5));
  EXPECT_EQ(px4.stats().sentences, 150u);
  EXPECT_EQ(px4.stats().checksum_errors, 0u);
  EXPECT_EQ(px4.reports().size(), 0u);
  EXPECT_GT(px4.stats().positions_dropped, 0u);
}

TEST(Px4NmeaOracle, OldOrderReportsThePreviousEpochsHeadingAndSigma) {
  // Issue 8, finding 2: GST and HDT after GGA/RMC reach the next report.
  Px4NmeaOracle px4;
  for (int i = 0; i < 5; ++i) {
    char hms[16];
    std::snprintf(hms, sizeof hms, "093015.%02d", 20 * i);
    px4.feed(old_epoch(hms, "131226", 10.0 * (i + 1), 0.1 * (i + 1)));
  }
  const auto& r = px4.reports();
  ASSERT_EQ(r.size(), 5u);
  EXPECT_TRUE(std::isnan(r[0].heading));  // the first report has no heading and eph = 0
  EXPECT_EQ(r[0].eph, 0.0F);
  EXPECT_EQ(r[0].completed_by, "RMC");
  for (std::size_t i = 1; i < r.size(); ++i) {
    EXPECT_EQ(r[i].completed_by, "GGA") << "the previous epoch's VTG armed the velocity";
    EXPECT_NEAR(r[i].heading, 10.0 * static_cast<double>(i) * M_PI / 180.0, 1e-5) << "heading of epoch " << i - 1;
    EXPECT_NEAR(r[i].eph, std::sqrt(2.0) * 0.1 * static_cast<double>(i), 1e-5);
    EXPECT_EQ(r[i].fix_type, 3);
  }
}

TEST(Px4NmeaOracle, TimeMustIncreaseAndInvalidFixesReportFixType0) {
  Px4NmeaOracle px4;
  px4.feed(sentence("GPVTG,,T,,M,0.000,N,0.000,K,A"));
  px4.feed(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"));
  ASSERT_EQ(px4.reports().size(), 1u);
  EXPECT_NEAR(px4.reports()[0].latitude_deg, 47.0 + 23.864645 / 60.0, 1e-12);
  EXPECT_NEAR(px4.reports()[0].altitude_ellipsoid_m, 582.123, 1e-4);
  // The same time again, and an earlier one: no report.
  px4.feed(sentence("GPVTG,,T,,M,0.000,N,0.000,K,A"));
  px4.feed(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"));
  px4.feed(sentence("GPGGA,093015.10,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"));
  EXPECT_EQ(px4.reports().size(), 1u);
  // No fix, but a later time: a report with fix_type 0.
  px4.feed(sentence("GPGGA,093015.40,,,,,0,00,,,M,,M,,"));
  ASSERT_EQ(px4.reports().size(), 2u);
  EXPECT_EQ(px4.reports()[1].fix_type, 0);
  // A two-letter hemisphere would misalign the driver's pointer walk.
  px4.feed(sentence("GPGGA,093015.60,4723.864645,NN,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"));
  EXPECT_EQ(px4.stats().misaligned, 1u);
}

struct ApFeed {
  ArduPilotNmeaOracle ap;
  void operator()(const std::string& s, std::uint32_t now_ms) {
    for (char c : s) ap.feed(static_cast<std::uint8_t>(c), now_ms);
  }
};

TEST(ArduPilotNmeaOracle, GgaAndRmcWithin150msMakeAFixWithTheDate) {
  ApFeed f;
  f(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"), 1000);
  f(sentence("GPRMC,093015.20,A,4723.864645,N,00832.735628,E,1.000,45.00,131226,,,A"), 1010);
  ASSERT_EQ(f.ap.fixes().size(), 1u);
  const ApNmeaFix& x = f.ap.fixes()[0];
  EXPECT_EQ(x.status, 3);
  EXPECT_NEAR(x.lat_e7, (47.0 + 23.864645 / 60.0) * 1e7, 1.5);
  EXPECT_EQ(x.alt_amsl_cm, 53512);
  EXPECT_NEAR(x.ground_course_deg, 45.0, 1e-4);
  EXPECT_TRUE(x.time_set);
  const GpsTime t = gps_time_of(1'797'154'215'200'000'000);  // 2026-12-13 09:30:15.20 UTC
  EXPECT_EQ(x.time_week, t.week);
  EXPECT_EQ(x.time_week_ms, t.week_ms);
  // 160 ms apart: no fix.
  f(sentence("GPGGA,093015.40,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,47.000,M,,"), 2000);
  f(sentence("GPRMC,093015.40,A,4723.864645,N,00832.735628,E,1.000,45.00,131226,,,A"), 2160);
  EXPECT_EQ(f.ap.fixes().size(), 1u);
}

TEST(ArduPilotNmeaOracle, EmptyDateGivesWeek1042AndEmptyCourseKeepsTheOldOne) {
  ApFeed f;
  f(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1000);
  f(sentence("GPRMC,093015.20,A,4723.864645,N,00832.735628,E,1.000,45.00,,,,A"), 1005);
  ASSERT_EQ(f.ap.fixes().size(), 1u);
  EXPECT_EQ(f.ap.fixes()[0].time_week, 1042);  // 30 Nov 1999: "year 1999" in the log
  f(sentence("GPGGA,093015.40,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1200);
  f(sentence("GPRMC,093015.40,A,4723.864645,N,00832.735628,E,0.500,,131226,,,A"), 1205);
  ASSERT_EQ(f.ap.fixes().size(), 2u);
  EXPECT_NEAR(f.ap.fixes()[1].ground_course_deg, 45.0, 1e-4) << "the empty course kept the previous one";
  EXPECT_EQ(f.ap.stats().empty_course_with_speed, 1u);
}

TEST(ArduPilotNmeaOracle, HdtOlderThan300msIsDroppedAtTheFix) {
  ApFeed f;
  f(sentence("GPHDT,123.45,T"), 1000);
  f(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1250);
  f(sentence("GPRMC,093015.20,A,4723.864645,N,00832.735628,E,0.000,0.00,131226,,,A"), 1260);
  ASSERT_EQ(f.ap.fixes().size(), 1u);
  EXPECT_TRUE(f.ap.fixes()[0].have_gps_yaw);
  EXPECT_NEAR(f.ap.fixes()[0].gps_yaw_deg, 123.45, 1e-3);
  f(sentence("GPGGA,093015.40,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1320);
  f(sentence("GPRMC,093015.40,A,4723.864645,N,00832.735628,E,0.000,0.00,131226,,,A"), 1330);
  ASSERT_EQ(f.ap.fixes().size(), 2u);
  EXPECT_FALSE(f.ap.fixes()[1].have_gps_yaw) << "330 ms after the HDT";
  // An empty HDT is ignored (the yaw is neither set nor cleared by it).
  f(sentence("GPHDT,,T"), 1400);
  EXPECT_EQ(f.ap.stats().sentences, 6u);
}

TEST(ArduPilotNmeaOracle, VtgOnceSeenIsRequiredWithin150ms) {
  ApFeed f;
  f(sentence("GPVTG,10.00,T,,M,1.000,N,1.852,K,A"), 900);
  f(sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1000);
  f(sentence("GPRMC,093015.20,A,4723.864645,N,00832.735628,E,1.000,10.00,131226,,,A"), 1010);
  ASSERT_EQ(f.ap.fixes().size(), 1u);
  f(sentence("GPGGA,093015.40,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,"), 1200);
  f(sentence("GPRMC,093015.40,A,4723.864645,N,00832.735628,E,1.000,10.00,131226,,,A"), 1210);
  EXPECT_EQ(f.ap.fixes().size(), 1u) << "no VTG in this epoch: no fix";
  f(sentence("GPVTG,10.00,T,,M,1.000,N,1.852,K,A"), 1220);
  EXPECT_EQ(f.ap.fixes().size(), 2u) << "the VTG completes it";
}

TEST(ArduPilotGpsInputOracle, TimeAlignedOnlyWithAWeekAndA3dFix) {
  link::MavlinkConfig cfg;
  link::MavlinkEncoder enc(cfg);
  std::array<std::uint8_t, link::kMavlinkMaxFrameBytes> buf{};
  Fix f;
  f.t_ns = 5'000'000'000;
  f.valid = true;
  f.status = FixStatus::ok;
  f.lat_deg = 47.3977419;
  f.lon_deg = 8.5455938;
  f.alt_m = 535.0;
  f.sigma_h_m = 0.4;
  f.sigma_v_m = 0.9;
  ArduPilotGpsInputOracle ap;
  const std::int64_t utc = 1'797'154'215'250'000'000;
  ap.feed(std::span(buf.data(), enc.gps_input(f, utc, buf)));
  Fix lost = f;
  lost.valid = false;
  ap.feed(std::span(buf.data(), enc.gps_input(lost, utc + 200'000'000, buf)));
  ASSERT_EQ(ap.messages().size(), 2u);
  const ApGpsInputState& a = ap.messages()[0];
  EXPECT_EQ(a.status, 3);
  EXPECT_TRUE(a.time_aligned);
  EXPECT_EQ(a.time_week, gps_time_of(utc).week);
  EXPECT_EQ(a.time_week_ms, gps_time_of(utc).week_ms);
  EXPECT_EQ(a.lat_e7, 473977419);
  EXPECT_NEAR(a.horizontal_accuracy_m, 0.4, 1e-6);
  EXPECT_FALSE(a.have_gps_yaw);
  const ApGpsInputState& b = ap.messages()[1];
  EXPECT_EQ(b.status, 1);  // NO_FIX
  EXPECT_FALSE(b.time_aligned);
  EXPECT_EQ(b.alt_cm, 0);  // altitude flagged ignored
}

TEST(NmeaArrival, EpochsStartAtTheirTimeAndBytesTakeTenBitsEach) {
  const std::string e1 = sentence("GPVTG,,T,,M,0.000,N,0.000,K,A") +
                         sentence("GPGGA,093015.00,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,");
  const std::string e2 = sentence("GPGGA,093015.20,4723.864645,N,00832.735628,E,1,12,0.71,535.123,M,0.000,M,,");
  const auto t = nmea_arrival_ms(e1 + e2, 9600, 1000);
  ASSERT_EQ(t.size(), e1.size() + e2.size());
  EXPECT_EQ(t.front(), 1001u);                        // first byte: 1.04 ms
  EXPECT_EQ(t[e1.size() - 1], 1000u + static_cast<std::uint32_t>(e1.size() * 10 * 1000 / 9600));
  EXPECT_EQ(t[e1.size()], 1201u);                     // second epoch 200 ms later
}

}  // namespace
}  // namespace tvp::test
