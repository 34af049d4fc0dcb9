#pragma once
// The "done when" of issue 8, checked on whole byte streams (nmea.txt and mavlink.bin of a
// replay) with the firmware oracles (fc_oracles.hpp) against the fixes they were made from
// (fixes.csv) and the UTC each fix should carry:
//  * PX4 GPSDriverNMEA: one report per epoch, in order, each with a strictly later time;
//    valid fixes fix_type 3, position within 1e-7° and 1 cm, that epoch's own heading (none
//    when it has none), eph = √2·σ_h and epv = σ_v of that epoch; invalid fixes fix_type 0.
//  * ArduPilot AP_GPS_NMEA: one fix per epoch (GGA/RMC/VTG within 150 ms on the configured
//    line), FIX_3D / NO_FIX, position, altitude, HDOP, GPS week and time of week from the
//    date, the epoch's own course and HDT, no term too long, no speed without a course.
//  * ArduPilot AP_GPS_MAV (GPS_INPUT): FIX_3D / NO_FIX, position, accuracies, yaw, and the
//    GPS week and time of week (GPS = UTC + leap seconds) time-aligning every valid fix.
// Header-only: included by the replay and golden tests, which link GoogleTest.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fc_oracles.hpp"
#include "tvp/core/fix.hpp"
#include "tvp/output/fix_outputs.hpp"

namespace tvp::test {

struct FcStreamSummary {
  std::size_t epochs = 0;           ///< GGA sentences in the stream
  std::size_t px4_reports = 0, px4_valid = 0, px4_invalid = 0, px4_heading = 0;
  std::size_t ap_fixes = 0, ap_valid = 0, ap_invalid = 0, ap_heading = 0;
  std::size_t gps_inputs = 0, gps_inputs_aligned = 0;
  double px4_worst_dlat_deg = 0, px4_worst_dlon_deg = 0, px4_worst_dalt_m = 0;
};

namespace detail {
inline std::int64_t cs_of(std::int64_t utc_ns) { return (utc_ns + 5'000'000) / 10'000'000; }
inline double wrap_deg(double d) { return std::remainder(d, 360.0); }
}  // namespace detail

/// fixes[i] was stamped utc_ns[i] (what the time line gave for its frame). The streams are
/// checked with the given output settings (baud for ArduPilot's timing, geoid separation).
inline FcStreamSummary check_fc_streams(const std::string& nmea, const std::vector<std::uint8_t>& mavlink,
                                        const std::vector<Fix>& fixes, const std::vector<std::int64_t>& utc_ns,
                                        const output::OutputsConfig& cfg) {
  FcStreamSummary sum;
  EXPECT_EQ(fixes.size(), utc_ns.size());
  std::map<std::int64_t, std::size_t> by_cs, by_ms;  // printed time → fix
  for (std::size_t i = 0; i < utc_ns.size(); ++i) {
    by_cs[detail::cs_of(utc_ns[i])] = i;
    by_ms[utc_ns[i] / 1'000'000] = i;
  }
  for (std::size_t p = nmea.find("GGA,"); p != std::string::npos; p = nmea.find("GGA,", p + 1)) ++sum.epochs;
  const double deg = 180.0 / M_PI;

  if (cfg.nmea) {
    Px4NmeaOracle px4;
    px4.feed(nmea);
    EXPECT_EQ(px4.stats().checksum_errors, 0u);
    EXPECT_EQ(px4.stats().ignored, 0u);
    EXPECT_EQ(px4.stats().misaligned, 0u);
    EXPECT_EQ(px4.stats().positions_dropped, 0u);
    const auto& reports = px4.reports();
    sum.px4_reports = reports.size();
    EXPECT_EQ(reports.size(), sum.epochs) << "PX4: one report per epoch";
    for (std::size_t k = 0; k < reports.size(); ++k) {
      const Px4Report& r = reports[k];
      SCOPED_TRACE("PX4 report " + std::to_string(k));
      if (k > 0) {
        EXPECT_GT(r.time_utc_usec, reports[k - 1].time_utc_usec);
      }
      const auto it = by_cs.find(detail::cs_of(static_cast<std::int64_t>(r.time_utc_usec) * 1000 + 1000));
      if (it == by_cs.end()) {
        ADD_FAILURE() << "report time " << r.time_utc_usec << " µs is no fix's time";
        continue;
      }
      const Fix& f = fixes[it->second];
      EXPECT_DOUBLE_EQ(r.utc_time_of_day, nmea_time_of_day(utc_ns[it->second]));
      if (!f.valid) {
        ++sum.px4_invalid;
        EXPECT_EQ(r.fix_type, 0);
        continue;
      }
      ++sum.px4_valid;
      EXPECT_EQ(r.fix_type, 2 + cfg.nmea_config.fix_quality - (cfg.nmea_config.fix_quality == 5 ? 2 : 0));
      const double dlat = std::abs(r.latitude_deg - f.lat_deg), dlon = std::abs(r.longitude_deg - f.lon_deg);
      const double dalt = std::abs(r.altitude_ellipsoid_m - f.alt_m);
      sum.px4_worst_dlat_deg = std::max(sum.px4_worst_dlat_deg, dlat);
      sum.px4_worst_dlon_deg = std::max(sum.px4_worst_dlon_deg, dlon);
      sum.px4_worst_dalt_m = std::max(sum.px4_worst_dalt_m, dalt);
      EXPECT_LE(dlat, 1e-7);
      EXPECT_LE(dlon, 1e-7);
      EXPECT_LE(dalt, 0.01);
      if (cfg.nmea_config.gst) {
        EXPECT_NEAR(r.eph, std::sqrt(2.0) * f.sigma_h_m, 1e-3);
        EXPECT_NEAR(r.epv, f.sigma_v_m, 1e-3);
      }
      if (cfg.nmea_config.hdt && f.yaw_valid) {
        ++sum.px4_heading;
        EXPECT_NEAR(detail::wrap_deg(r.heading * deg - f.yaw_rad * deg), 0.0, 0.006);
      } else {
        EXPECT_TRUE(std::isnan(r.heading)) << "a heading from another epoch";
      }
    }

    ArduPilotNmeaOracle ap;
    const auto arrival = nmea_arrival_ms(nmea, cfg.nmea_port.baud);
    for (std::size_t i = 0; i < nmea.size(); ++i) ap.feed(static_cast<std::uint8_t>(nmea[i]), arrival[i]);
    EXPECT_EQ(ap.stats().checksum_errors, 0u);
    EXPECT_EQ(ap.stats().long_terms, 0u);
    EXPECT_EQ(ap.stats().empty_course_with_speed, 0u);
    sum.ap_fixes = ap.fixes().size();
    EXPECT_EQ(ap.fixes().size(), sum.epochs) << "ArduPilot: one fix per epoch";
    std::size_t last_valid = SIZE_MAX;
    for (std::size_t k = 0; k < ap.fixes().size(); ++k) {
      const ApNmeaFix& x = ap.fixes()[k];
      SCOPED_TRACE("ArduPilot NMEA fix " + std::to_string(k));
      if (x.status == 1) {  // NO_FIX: which fix it was cannot be read from it (no date without a fix)
        ++sum.ap_invalid;
        continue;
      }
      EXPECT_TRUE(x.time_set);
      // GPS week/ms back to UTC (ArduPilot's 18 leap seconds), then to the fix.
      const std::int64_t utc_ms = static_cast<std::int64_t>(x.time_week) * 604'800'000LL + x.time_week_ms +
                                  315'964'800'000LL - 18'000;
      const auto it = by_cs.find(detail::cs_of(utc_ms * 1'000'000));
      if (it == by_cs.end()) {
        ADD_FAILURE() << "ArduPilot's GPS time " << x.time_week << "/" << x.time_week_ms << " is no fix's time";
        continue;
      }
      const Fix& f = fixes[it->second];
      EXPECT_TRUE(f.valid);
      ++sum.ap_valid;
      EXPECT_NEAR(x.lat_e7 * 1e-7, f.lat_deg, 1.5e-7);
      EXPECT_NEAR(x.lng_e7 * 1e-7, f.lon_deg, 1.5e-7);
      EXPECT_NEAR(x.alt_amsl_cm * 0.01 + cfg.nmea_config.geoid_separation_m, f.alt_m, 0.01);
      EXPECT_NEAR(x.hdop_cdop * 0.01,
                  std::clamp(std::sqrt(2.0) * f.sigma_h_m / cfg.nmea_config.uere_m, 0.1, 99.99), 0.011);
      EXPECT_EQ(x.num_sats, cfg.nmea_config.satellites);
      if (cfg.nmea_config.hdt && f.yaw_valid) {
        ++sum.ap_heading;
        EXPECT_TRUE(x.have_gps_yaw);
        EXPECT_LT(x.yaw_age_ms, 100u) << "the HDT of this epoch";
        EXPECT_NEAR(detail::wrap_deg(x.gps_yaw_deg - f.yaw_rad * deg), 0.0, 0.006);
      }
      if (last_valid != SIZE_MAX && last_valid + 1 == k) {
        // Consecutive valid epochs: a velocity, so a course (the direction of motion).
        EXPECT_GE(x.ground_course_deg, 0.0F);
        EXPECT_LT(x.ground_course_deg, 360.0F);
      }
      last_valid = k;
    }
  }

  if (cfg.mavlink && cfg.mavlink_config.gps_input) {
    ArduPilotGpsInputOracle gi;
    gi.feed(mavlink);
    sum.gps_inputs = gi.messages().size();
    EXPECT_GT(sum.gps_inputs, 0u);
    for (std::size_t k = 0; k < gi.messages().size(); ++k) {
      const ApGpsInputState& g = gi.messages()[k];
      SCOPED_TRACE("GPS_INPUT " + std::to_string(k));
      const std::int64_t gps_ms = static_cast<std::int64_t>(g.time_week) * 604'800'000LL + g.time_week_ms;
      const std::int64_t utc_ms = gps_ms + 315'964'800'000LL - cfg.mavlink_config.gps_leap_seconds * 1000LL;
      const auto it = by_ms.find(utc_ms);
      if (it == by_ms.end()) {
        ADD_FAILURE() << "GPS_INPUT week/ms " << g.time_week << "/" << g.time_week_ms << " is no fix's GPS time";
        continue;
      }
      const Fix& f = fixes[it->second];
      if (!f.valid) {
        EXPECT_EQ(g.status, 1);  // NO_FIX
        EXPECT_FALSE(g.time_aligned);
        continue;
      }
      EXPECT_EQ(g.status, 3);
      EXPECT_TRUE(g.time_aligned) << "week > 0: ArduPilot time-aligns it";
      sum.gps_inputs_aligned += g.time_aligned;
      EXPECT_EQ(g.lat_e7, static_cast<std::int32_t>(std::llround(f.lat_deg * 1e7)));
      EXPECT_EQ(g.lng_e7, static_cast<std::int32_t>(std::llround(f.lon_deg * 1e7)));
      EXPECT_NEAR(g.alt_cm * 0.01 + cfg.mavlink_config.geoid_separation_m, f.alt_m, 0.011);
      EXPECT_NEAR(g.horizontal_accuracy_m, f.sigma_h_m, 1e-4 + 1e-6 * f.sigma_h_m);
      EXPECT_NEAR(g.vertical_accuracy_m, f.sigma_v_m, 1e-4 + 1e-6 * f.sigma_v_m);
      EXPECT_EQ(g.have_gps_yaw, f.yaw_valid);
      if (f.yaw_valid) {
        EXPECT_NEAR(detail::wrap_deg(g.gps_yaw_deg - f.yaw_rad * deg), 0.0, 0.006);
      }
    }
  }
  return sum;
}

}  // namespace tvp::test
