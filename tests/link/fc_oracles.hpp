#pragma once
// Test oracles: our own models of what the flight-controller firmware does with the bytes
// we send. They are OUR READING of the firmware sources named below, written for these
// tests (no firmware code is copied or compiled here); each rule cites the function it
// comes from. Byte streams are fed one byte at a time, as a UART delivers them.
//
//  * Px4NmeaOracle — PX4-GPSDrivers src/nmea.cpp, GPSDriverNMEA::parseChar,
//    ::handleMessage and ::handleHeading, read at commits 039b9ef (2021) and cb00fcd (2024)
//    and the newest stored one (nmeaNextField helpers, same rules for these sentences);
//    plus PX4-Autopilot src/drivers/gps/gps.cpp GPS::publish(), which clears the heading
//    after each published report. A report is what GPS::run() publishes when receive()
//    returns bit 0, taken at the sentence that set it (byte-wise reads).
//  * ArduPilotNmeaOracle — ArduPilot libraries/AP_GPS/AP_GPS_NMEA.cpp, AP_GPS_NMEA::_decode,
//    ::_term_complete, ::_have_new_message, ::_parse_decimal_100, ::_parse_degrees (read at
//    commit 01dc368, 2025, the version with KSXT/AGRICA support), and AP_GPS_Backend::
//    make_gps_time (AP_GPS_Backend.cpp, the ap_mktime version). _term is 15 bytes there.
//  * ArduPilotGpsInputOracle — ArduPilot libraries/AP_GPS/AP_GPS_MAV.cpp,
//    AP_GPS_MAV::handle_msg, case GPS_INPUT (read at commit 0033c49).
//
// Where the firmware parses text with strtod/strtof/strtol while walking a pointer along
// the sentence, the model splits the sentence into fields and parses each with the same
// function and precision (float where the firmware uses float); a field that the
// firmware's pointer walk would not consume whole (trailing characters, a two-character
// N/S field) would misalign every following field there, and is counted in
// Px4Stats::misaligned instead of being guessed at.

#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace tvp::test {

// ---------------------------------------------------------------------------- PX4 (NMEA)

/// The sensor_gps fields GPSDriverNMEA fills, as published.
struct Px4Report {
  int fix_type = 0;  ///< 0 no fix; GGA quality q > 0 gives 3 + q − 1 (q = 5 counts as 3)
  double latitude_deg = 0.0, longitude_deg = 0.0;
  double altitude_msl_m = 0.0, altitude_ellipsoid_m = 0.0;  ///< GGA alt, alt + geoid separation (floats)
  float hdop = 0.0F, vdop = 0.0F;   ///< GGA/GSA, GSA
  float eph = 0.0F, epv = 0.0F;     ///< GST: √(σ_lat² + σ_lon²), σ_alt
  float vel_m_s = 0.0F, vel_n_m_s = 0.0F, vel_e_m_s = 0.0F, cog_rad = 0.0F;  ///< RMC/VTG
  float heading = std::numeric_limits<float>::quiet_NaN();  ///< HDT, rad in (−π, π]; NaN = none since the last report
  float heading_accuracy = std::numeric_limits<float>::quiet_NaN();  ///< HDT carries none
  std::uint64_t time_utc_usec = 0;  ///< ZDA/RMC date + time; 0 before 2009 (GPS_EPOCH_SECS)
  int satellites_used = 0;
  double utc_time_of_day = 0.0;     ///< hhmmss.ss of the position that completed the report
  std::string completed_by;         ///< sentence type whose handling published it
  std::size_t stream_offset = 0;    ///< bytes fed when it was published
};

struct Px4Stats {
  std::size_t sentences = 0;         ///< checksum OK
  std::size_t checksum_errors = 0;
  std::size_t ignored = 0;           ///< unknown type or a field count the driver rejects
  std::size_t misaligned = 0;        ///< a field the pointer walk would not consume whole
  /// A GGA whose time is not later than the last position's, or an RMC earlier than it:
  /// an epoch PX4 drops (an RMC at its own GGA's time, after that GGA, is not counted).
  std::size_t positions_dropped = 0;
};

class Px4NmeaOracle {
 public:
  void feed(std::uint8_t byte);
  void feed(std::string_view bytes) {
    for (char c : bytes) feed(static_cast<std::uint8_t>(c));
  }
  [[nodiscard]] const std::vector<Px4Report>& reports() const noexcept { return reports_; }
  [[nodiscard]] const Px4Stats& stats() const noexcept { return stats_; }

 private:
  void handle(std::string_view sentence);  // "$GPGGA,...*hh" without line end
  Px4Report state_{};                      // the driver's _gps_position
  bool pos_received_ = false, vel_received_ = false;
  double last_pos_time_utc_ = 0.0, last_vel_time_utc_ = 0.0;
  int sat_num_gga_ = 0;
  enum class Decode { uninit, got_sync1, got_asterisk, got_first_cs_byte } decode_ = Decode::uninit;
  std::string buf_;
  std::size_t offset_ = 0;
  std::vector<Px4Report> reports_;
  Px4Stats stats_;
};

// ------------------------------------------------------------------------ ArduPilot (NMEA)

/// AP_GPS::GPS_State as AP_GPS_NMEA leaves it when _have_new_message() declares a fix.
struct ApNmeaFix {
  int status = 0;  ///< AP_GPS_FixType: 1 NONE (no fix), 3 FIX_3D, 4 DGPS, 5 RTK_FLOAT, 6 RTK_FIXED
  std::int32_t lat_e7 = 0, lng_e7 = 0;
  std::int32_t alt_amsl_cm = 0;
  bool have_geoid_separation = false;
  std::int32_t geoid_separation_cm = 0;
  float ground_speed_mps = 0.0F, ground_course_deg = 0.0F;
  std::uint16_t hdop_cdop = 0;  ///< HDOP × 100
  std::uint8_t num_sats = 0;
  bool time_set = false;        ///< make_gps_time() ran at this fix's RMC (status ≥ FIX_3D)
  std::uint16_t time_week = 0;
  std::uint32_t time_week_ms = 0;
  bool have_gps_yaw = false;
  float gps_yaw_deg = 0.0F;
  std::uint32_t yaw_age_ms = 0;  ///< now − time of the HDT it came from
  std::uint32_t now_ms = 0;      ///< when the fix was declared (the last byte of its RMC)
};

struct ApNmeaStats {
  std::size_t sentences = 0, checksum_errors = 0;
  std::size_t long_terms = 0;  ///< terms longer than _term holds (14 characters): silently cut there
  std::size_t empty_course_with_speed = 0;  ///< RMC/VTG with a speed but no course: the old course is kept
};

class ArduPilotNmeaOracle {
 public:
  /// One byte that arrived at now_ms (AP_HAL::millis()).
  void feed(std::uint8_t byte, std::uint32_t now_ms);
  [[nodiscard]] const std::vector<ApNmeaFix>& fixes() const noexcept { return fixes_; }
  [[nodiscard]] const ApNmeaStats& stats() const noexcept { return stats_; }

  static constexpr std::size_t kTermBytes = 15;  ///< char _term[15] in AP_GPS_NMEA.h

 private:
  enum class Type { other, rmc, gga, vtg, hdt, ths };
  bool term_complete(std::uint32_t now_ms);
  bool have_new_message(std::uint32_t now_ms);
  void make_gps_time(std::uint32_t bcd_date, std::uint32_t bcd_milliseconds);
  static std::int32_t parse_decimal_100(const char* p);
  std::int32_t parse_degrees() const;

  // parser (_decode)
  char term_[kTermBytes] = {};
  std::size_t term_offset_ = 0;
  int term_number_ = 0;
  std::uint8_t parity_ = 0;
  bool is_checksum_term_ = false;
  bool sentence_done_ = false;
  bool term_too_long_ = false;
  Type type_ = Type::other;
  bool sentence_has_speed_ = false, sentence_has_course_ = false;
  // _new_* values: kept from sentence to sentence when a term is empty
  std::int32_t new_time_ = 0, new_latitude_ = 0, new_longitude_ = 0, new_altitude_ = 0, new_speed_ = 0,
               new_course_ = 0, new_geoid_separation_ = 0;
  std::uint32_t new_date_ = 0;
  std::uint16_t new_hdop_ = 0;
  std::uint8_t new_satellite_count_ = 0, new_quality_indicator_ = 0;
  bool new_have_geoid_separation_ = false;
  float new_gps_yaw_ = 0.0F;  // NaN at every '$'
  // timing
  std::uint32_t last_rmc_ms_ = 0, last_gga_ms_ = 0, last_vtg_ms_ = 0, last_yaw_ms_ = 0;
  // state
  ApNmeaFix state_{};
  std::uint32_t gps_yaw_time_ms_ = 0;
  std::vector<ApNmeaFix> fixes_;
  ApNmeaStats stats_;
};

// ------------------------------------------------------------------- ArduPilot (GPS_INPUT)

/// AP_GPS::GPS_State after AP_GPS_MAV::handle_msg(GPS_INPUT).
struct ApGpsInputState {
  int status = 0;  ///< = fix_type: 1 NO_FIX, 3 FIX_3D
  std::int32_t lat_e7 = 0, lng_e7 = 0;
  std::int32_t alt_cm = 0;  ///< 0 when ALT is flagged ignored
  std::uint16_t hdop_cdop = 0, vdop_cdop = 0;
  bool have_horizontal_accuracy = false, have_vertical_accuracy = false, have_speed_accuracy = false;
  float horizontal_accuracy_m = 0.0F, vertical_accuracy_m = 0.0F;
  bool have_velocity = false;  ///< VEL_HORIZ not ignored (velocity and course then set)
  float vel_n = 0.0F, vel_e = 0.0F, vel_d = 0.0F;
  bool have_gps_yaw = false;   ///< yaw ≠ 0 in this message
  float gps_yaw_deg = 0.0F;
  std::uint16_t time_week = 0;
  std::uint32_t time_week_ms = 0;
  /// fix_type ≥ 3 and time_week > 0: the week/ms went into the jitter correction as
  /// (week − first_week) · 604800000 + time_week_ms.
  bool time_aligned = false;
  std::uint32_t jitter_timestamp_ms = 0;
  std::uint8_t num_sats = 0;
  std::uint64_t time_usec = 0;  ///< in the message; AP_GPS_MAV never reads it
};

class ArduPilotGpsInputOracle {
 public:
  ArduPilotGpsInputOracle();
  ~ArduPilotGpsInputOracle();
  ArduPilotGpsInputOracle(const ArduPilotGpsInputOracle&) = delete;
  ArduPilotGpsInputOracle& operator=(const ArduPilotGpsInputOracle&) = delete;

  void feed(std::span<const std::uint8_t> bytes);
  [[nodiscard]] const std::vector<ApGpsInputState>& messages() const noexcept { return messages_; }
  [[nodiscard]] std::size_t frames() const noexcept { return frames_; }

 private:
  struct Parser;
  Parser* parser_;
  std::uint16_t first_week_ = 0;
  std::vector<ApGpsInputState> messages_;
  std::size_t frames_ = 0;
};

// ---------------------------------------------------------------------------- helpers

/// GPS week and time of week (ms) of a UTC instant: GPS = UTC + leap seconds, from 1980-01-06.
struct GpsTime {
  std::uint16_t week = 0;
  std::uint32_t week_ms = 0;
};
GpsTime gps_time_of(std::int64_t utc_ns, int leap_seconds = 18);

/// "hhmmss.ss" of a UTC instant, as a number (PX4 compares these).
double nmea_time_of_day(std::int64_t utc_ns);

/// Byte arrival times of a stream of NMEA epochs on a line of `baud` (8N1): each sentence
/// starts when the epoch's UTC time says (read from its time field, relative to the first
/// one; an epoch's sentences go out back to back) and every byte takes 10 bits. Returns one
/// millisecond stamp (offset by start_ms) per byte, for ArduPilotNmeaOracle::feed.
std::vector<std::uint32_t> nmea_arrival_ms(std::string_view stream, int baud, std::uint32_t start_ms = 1000);

}  // namespace tvp::test
