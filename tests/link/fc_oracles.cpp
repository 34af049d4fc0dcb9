// Our reading of the FC firmware's NMEA and GPS_INPUT handling (see fc_oracles.hpp for the
// files, functions and versions). Comments name the function each rule comes from.
#include "fc_oracles.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <numbers>

#include <common/mavlink.h>

namespace tvp::test {

namespace {

constexpr float kPiF = 3.14159265358979323846F;
// GPS_EPOCH_SECS in PX4-GPSDrivers gps_helper.h: dates before it give time_utc_usec = 0.
constexpr std::time_t kPx4GpsEpochSecs = 1234567890;
// knots → m/s as GPSDriverNMEA divides (RMC/VTG).
constexpr float kPx4KnotsPerMps = 1.9438445F;
// AP_GPS_Backend::make_gps_time: Unix → GPS seconds, and ArduPilot's compiled leap seconds.
constexpr std::uint32_t kUnixToGpsSecs = 315964800U;
constexpr std::uint32_t kApLeapSeconds = 18U;
constexpr std::uint32_t kSecPerWeek = 604800U;
constexpr std::uint32_t kMsPerWeek = 604800000U;
// AP_GPS_NMEA::_have_new_message timings.
constexpr std::uint32_t kApFixWindowMs = 150;
constexpr std::uint32_t kApYawTimeoutMs = 300;

std::vector<std::string_view> split_fields(std::string_view body) {
  std::vector<std::string_view> f;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = body.find(',', start);
    f.push_back(body.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return f;
}

// PX4 parses a non-empty field with strtod/strtof/strtol from its first character and
// continues after what the conversion consumed: anything left over in the field shifts
// every later field. These helpers parse a field that way and report a leftover.
struct FieldReader {
  const std::vector<std::string_view>& f;
  bool misaligned = false;
  [[nodiscard]] std::string_view at(std::size_t i) const { return i < f.size() ? f[i] : std::string_view{}; }
  template <typename T, typename Conv>
  void num(std::size_t i, T& out, Conv conv) {
    const std::string field(at(i));
    if (field.empty()) return;
    char* end = nullptr;
    out = static_cast<T>(conv(field.c_str(), &end));
    if (end != field.c_str() + field.size()) misaligned = true;
  }
  void d(std::size_t i, double& out) { num(i, out, [](const char* s, char** e) { return std::strtod(s, e); }); }
  void fl(std::size_t i, float& out) { num(i, out, [](const char* s, char** e) { return std::strtof(s, e); }); }
  void in(std::size_t i, int& out) { num(i, out, [](const char* s, char** e) { return std::strtol(s, e, 10); }); }
  void ch(std::size_t i, char& out) {
    const std::string_view field = at(i);
    if (field.empty()) return;
    out = field[0];
    if (field.size() != 1) misaligned = true;
  }
};

// "ddmm.mmmm" → degrees as GPSDriverNMEA converts it (whole degrees plus minutes / 60).
double px4_degrees(double v) {
  const double hundredths = v * 0.01;
  const double whole = static_cast<double>(static_cast<int>(hundredths));
  return whole + (hundredths - whole) * 100.0 / 60.0;
}

// time_utc_usec from a date and "hhmmss.ss" (GPSDriverNMEA::setTimeUtc / the inline
// mktime code of the older versions, both in UTC on the FC): 0 before GPS_EPOCH_SECS.
std::uint64_t px4_time_utc_usec(int year, int month, int day, double hhmmss) {
  const int hour = static_cast<int>(hhmmss / 10000);
  const int minute = static_cast<int>((hhmmss - hour * 10000) / 100);
  const double sec = hhmmss - hour * 10000 - minute * 100;
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = static_cast<int>(sec);
  const std::time_t epoch = ::timegm(&tm);
  if (epoch <= kPx4GpsEpochSecs) return 0;
  const auto usecs = static_cast<std::uint64_t>((sec - static_cast<double>(static_cast<std::uint64_t>(sec))) * 1e6);
  return static_cast<std::uint64_t>(epoch) * 1'000'000ULL + usecs;
}

float px4_wrap_track(float track_deg) {
  float r = track_deg * kPiF / 180.0F;  // [0, 2π]
  if (r > kPiF) r -= 2.0F * kPiF;       // [−π, π]
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------- PX4

void Px4NmeaOracle::feed(std::uint8_t b) {
  ++offset_;
  // GPSDriverNMEA::parseChar: '$' starts a sentence (also inside one), '*' is followed by
  // exactly two checksum characters compared with the upper-case hex XOR of the bytes
  // between '$' and '*'. Line ends are not needed (they are skipped while waiting for '$').
  switch (decode_) {
    case Decode::uninit:
      if (b == '$') {
        decode_ = Decode::got_sync1;
        buf_.assign(1, '$');
      }
      return;
    case Decode::got_sync1:
      if (b == '$') {
        buf_.clear();
      } else if (b == '*') {
        decode_ = Decode::got_asterisk;
      }
      buf_.push_back(static_cast<char>(b));
      return;
    case Decode::got_asterisk:
      buf_.push_back(static_cast<char>(b));
      decode_ = Decode::got_first_cs_byte;
      return;
    case Decode::got_first_cs_byte: {
      buf_.push_back(static_cast<char>(b));
      decode_ = Decode::uninit;
      std::uint8_t x = 0;
      for (std::size_t i = 1; i + 3 < buf_.size(); ++i) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(buf_[i]));
      static constexpr char kHex[] = "0123456789ABCDEF";
      if (buf_[buf_.size() - 2] == kHex[x >> 4] && buf_[buf_.size() - 1] == kHex[x & 0xF]) {
        ++stats_.sentences;
        handle(buf_);
      } else {
        ++stats_.checksum_errors;
      }
      return;
    }
  }
}

void Px4NmeaOracle::handle(std::string_view s) {
  // GPSDriverNMEA::handleMessage: fewer than 7 bytes are ignored; the sentence type is
  // bytes 3..6 followed by ','; the field count is the number of commas.
  if (s.size() < 7) return;
  const auto commas = static_cast<int>(std::count(s.begin(), s.end(), ','));
  const std::string_view type = s.substr(3, 4);
  const std::vector<std::string_view> f = split_fields(s.substr(1, s.size() - 4));  // f[0] = "GPGGA"
  FieldReader r{f};
  bool handled = true;
  std::string completed = std::string(type.substr(0, 3));

  if (type == "ZDA," && commas == 6) {
    double utc = 0.0;
    int day = 0, month = 0, year = 0;
    r.d(1, utc);
    r.in(2, day);
    r.in(3, month);
    r.in(4, year);
    state_.time_utc_usec = px4_time_utc_usec(year, month, day, utc);
  } else if (type == "GGA," && commas >= 14) {
    double utc = 0.0, lat = 0.0, lon = 0.0;
    float alt = 0.0F, geoid = 0.0F, hdop = 99.9F;
    int sats = 0, quality = 0;
    char ns = '?', ew = '?';
    r.d(1, utc);
    r.d(2, lat);
    r.ch(3, ns);
    r.d(4, lon);
    r.ch(5, ew);
    r.in(6, quality);
    r.in(7, sats);
    r.fl(8, hdop);
    r.fl(9, alt);
    r.fl(11, geoid);
    if (ns == 'S') lat = -lat;
    if (ew == 'W') lon = -lon;
    state_.longitude_deg = px4_degrees(lon);
    state_.latitude_deg = px4_degrees(lat);
    state_.hdop = hdop;
    state_.altitude_msl_m = static_cast<double>(alt);
    state_.altitude_ellipsoid_m = static_cast<double>(alt + geoid);
    sat_num_gga_ = sats;
    if (quality <= 0) {
      state_.fix_type = 0;
    } else {
      if (quality == 5) quality = 3;  // RTK float ranks below RTK fixed
      state_.fix_type = 3 + quality - 1;
    }
    if (!pos_received_ && last_pos_time_utc_ < utc) {
      last_pos_time_utc_ = utc;
      pos_received_ = true;
      state_.utc_time_of_day = utc;
    } else if (!pos_received_) {
      ++stats_.positions_dropped;  // a GGA not later than the last position: its epoch is lost
    }
  } else if (type == "HDT," && commas == 2) {
    float heading_deg = 0.0F;
    if (!r.at(1).empty()) {
      r.fl(1, heading_deg);
      // GPSDriverNMEA::handleHeading (heading_offset 0): to rad, wrapped to (−π, π]; HDT has no σ.
      float h = heading_deg * kPiF / 180.0F;
      if (h > kPiF) h -= 2.0F * kPiF;
      state_.heading = h;
      state_.heading_accuracy = std::nanf("");
    }
  } else if (type == "RMC," && commas >= 11) {
    double utc = 0.0, lat = 0.0, lon = 0.0;
    char status = 'V', ns = '?', ew = '?';
    float speed_kn = 0.0F, track = 0.0F;
    int date = 0;
    r.d(1, utc);
    r.ch(2, status);
    r.d(3, lat);
    r.ch(4, ns);
    r.d(5, lon);
    r.ch(6, ew);
    r.fl(7, speed_kn);
    r.fl(8, track);
    r.in(9, date);
    if (ns == 'S') lat = -lat;
    if (ew == 'W') lon = -lon;
    if (status == 'V') state_.fix_type = 0;
    const float track_rad = px4_wrap_track(track);
    const float v = speed_kn / kPx4KnotsPerMps;
    state_.cog_rad = track_rad;
    state_.latitude_deg = px4_degrees(lat);
    state_.longitude_deg = px4_degrees(lon);
    if (!pos_received_ && last_pos_time_utc_ < utc) {
      last_pos_time_utc_ = utc;
      pos_received_ = true;
      state_.utc_time_of_day = utc;
    } else if (!pos_received_ && utc < last_pos_time_utc_) {
      ++stats_.positions_dropped;  // (an RMC at its own GGA's time is not a loss)
    }
    state_.vel_m_s = v;
    state_.vel_n_m_s = v * std::cos(track_rad);
    state_.vel_e_m_s = v * std::sin(track_rad);
    if (!vel_received_ && last_vel_time_utc_ < utc) {
      last_vel_time_utc_ = utc;
      vel_received_ = true;
    }
    const int day = date / 10000, month = (date - day * 10000) / 100, year = date - day * 10000 - month * 100;
    state_.time_utc_usec = px4_time_utc_usec(year + 2000, month, day, utc);
  } else if (type == "GST," && commas == 8) {
    float lat_err = 0.0F, lon_err = 0.0F, alt_err = 0.0F;
    r.fl(6, lat_err);
    r.fl(7, lon_err);
    r.fl(8, alt_err);
    state_.eph = std::sqrt(lat_err * lat_err + lon_err * lon_err);
    state_.epv = alt_err;
  } else if (type == "GSA," && commas >= 17) {
    int mode = 0;
    float hdop = 99.9F, vdop = 99.9F;
    r.in(2, mode);
    r.fl(16, hdop);
    r.fl(17, vdop);
    if (mode <= 1) {
      state_.fix_type = 0;
    } else {
      state_.hdop = hdop;
      state_.vdop = vdop;
    }
  } else if (type == "VTG," && commas >= 8) {
    float track = 0.0F, speed_kn = 0.0F;
    r.fl(1, track);
    r.fl(5, speed_kn);
    const float track_rad = px4_wrap_track(track);
    const float v = speed_kn / kPx4KnotsPerMps;
    state_.vel_m_s = v;
    state_.vel_n_m_s = v * std::cos(track_rad);
    state_.vel_e_m_s = v * std::sin(track_rad);
    state_.cog_rad = track_rad;
    vel_received_ = true;  // VTG sets it whatever its time (it has none)
  } else {
    handled = false;
    ++stats_.ignored;
  }
  if (r.misaligned) ++stats_.misaligned;
  if (sat_num_gga_ > 0) state_.satellites_used = sat_num_gga_;
  if (handled && vel_received_ && pos_received_) {
    // The report GPS::run() publishes; GPS::publish() then sets the heading to NaN.
    vel_received_ = false;
    pos_received_ = false;
    Px4Report out = state_;
    out.completed_by = completed;
    out.stream_offset = offset_;
    reports_.push_back(out);
    state_.heading = std::nanf("");
  }
}

// ---------------------------------------------------------------------- ArduPilot NMEA

std::int32_t ArduPilotNmeaOracle::parse_decimal_100(const char* p) {
  // AP_GPS_NMEA::_parse_decimal_100: value × 100 from the integer part and up to two
  // decimals, the third decimal rounding; the sign taken from the text.
  char* end = nullptr;
  long ret = 100 * std::strtol(p, &end, 10);
  const int sign = *p == '-' ? -1 : 1;
  if (ret >= static_cast<long>(INT32_MAX)) return INT32_MAX;
  if (ret <= static_cast<long>(INT32_MIN)) return INT32_MIN;
  if (end == nullptr || *end != '.') return static_cast<std::int32_t>(ret);
  if (std::isdigit(static_cast<unsigned char>(end[1]))) {
    ret += sign * 10 * (end[1] - '0');
    if (std::isdigit(static_cast<unsigned char>(end[2]))) {
      ret += sign * (end[2] - '0');
      if (std::isdigit(static_cast<unsigned char>(end[3]))) ret += sign * ((end[3] - '0') >= 5);
    }
  }
  return static_cast<std::int32_t>(ret);
}

std::int32_t ArduPilotNmeaOracle::parse_degrees() const {
  // AP_GPS_NMEA::_parse_degrees: the digits before the last two before '.' are degrees,
  // those two the minutes, the fraction accumulated in float; result in 1e-7° (truncated).
  const char* p = term_;
  while (*p != 0 && std::isdigit(static_cast<unsigned char>(*p))) ++p;
  const char* q = term_;
  int deg = 0, min = 0;
  while (p - q > 2 && *q != 0) deg = deg * 10 + (*q++ - '0');
  while (p > q && *q != 0) min = min * 10 + (*q++ - '0');
  float frac_min = 0.0F;
  if (*p == '.') {
    float scale = 0.1F;
    for (q = p + 1; *q != 0 && std::isdigit(static_cast<unsigned char>(*q)); ++q) {
      frac_min += static_cast<float>(*q - '0') * scale;
      scale *= 0.1F;
    }
  }
  std::int32_t ret = deg * 10'000'000;
  ret += min * 10'000'000 / 60;
  ret += static_cast<std::int32_t>(frac_min * (1.0e7F / 60.0F));
  return ret;
}

void ArduPilotNmeaOracle::make_gps_time(std::uint32_t bcd_date, std::uint32_t bcd_ms) {
  // AP_GPS_Backend::make_gps_time: ddmmyy (years 2000 + yy) and hhmmssmmm, in UTC
  // (ap_mktime), + GPS_LEAPSECONDS_MILLIS / 1000, since the GPS epoch.
  int year = 2000 + static_cast<int>(bcd_date % 100U);
  int mon = static_cast<int>((bcd_date / 100U) % 100U) - 1;
  const int mday = static_cast<int>(bcd_date / 10000U);
  std::uint32_t v = bcd_ms;
  const std::uint32_t msec = v % 1000U;
  v /= 1000U;
  const int sec = static_cast<int>(v % 100U);
  v /= 100U;
  const int min = static_cast<int>(v % 100U);
  v /= 100U;
  const int hour = static_cast<int>(v % 100U);
  // ap_mktime (AP_Common/time.cpp) does not normalise like timegm: a month past December
  // rolls into the next years, a negative month (an empty date: month 0 − 1) counts as
  // January, and the day of the month is added as (mday − 1) days, so day 0 is the day
  // before the 1st. An empty date thus gives 1999-12-31, GPS week 1042.
  if (mon > 11) {
    year += mon / 12;
    mon %= 12;
  } else if (mon < 0) {
    mon = 0;
  }
  std::tm tm{};
  tm.tm_year = year - 1900;
  tm.tm_mon = mon;
  tm.tm_mday = 1;
  const std::int64_t unix_s = static_cast<std::int64_t>(::timegm(&tm)) + (mday - 1) * 86400LL + hour * 3600LL +
                              min * 60LL + sec;
  const auto unix_time = static_cast<std::uint32_t>(unix_s);
  const std::uint32_t ret = unix_time + kApLeapSeconds - kUnixToGpsSecs;
  state_.time_week = static_cast<std::uint16_t>(ret / kSecPerWeek);
  state_.time_week_ms = (ret % kSecPerWeek) * 1000U + msec;
}

bool ArduPilotNmeaOracle::have_new_message(std::uint32_t now) {
  // AP_GPS_NMEA::_have_new_message (no PHD/KSXT/AGRICA here: those branches never apply).
  if (last_rmc_ms_ == 0 || last_gga_ms_ == 0) return false;
  if (now - last_rmc_ms_ > kApFixWindowMs || now - last_gga_ms_ > kApFixWindowMs) return false;
  if (last_vtg_ms_ != 0 && now - last_vtg_ms_ > kApFixWindowMs) return false;
  if (last_vtg_ms_ != 0) last_vtg_ms_ = 1;  // used up
  if (now - last_yaw_ms_ > kApYawTimeoutMs) state_.have_gps_yaw = false;
  last_gga_ms_ = 1;
  last_rmc_ms_ = 1;
  return true;
}

bool ArduPilotNmeaOracle::term_complete(std::uint32_t now) {
  // AP_GPS_NMEA::_term_complete
  if (is_checksum_term_) {
    sentence_done_ = true;
    const auto crc = static_cast<std::uint8_t>(std::strtoul(term_, nullptr, 16));
    if (crc != parity_) {
      ++stats_.checksum_errors;
      return false;
    }
    ++stats_.sentences;
    if ((type_ == Type::rmc || type_ == Type::vtg) && sentence_has_speed_ && !sentence_has_course_)
      ++stats_.empty_course_with_speed;
    switch (type_) {
      case Type::rmc:
        last_rmc_ms_ = now;
        state_.lat_e7 = new_latitude_;
        state_.lng_e7 = new_longitude_;
        state_.ground_speed_mps = static_cast<float>(new_speed_) * 0.01F;
        state_.ground_course_deg = std::fmod(static_cast<float>(new_course_) * 0.01F + 360.0F, 360.0F);
        state_.time_set = state_.status >= 3;
        if (state_.time_set) make_gps_time(new_date_, static_cast<std::uint32_t>(new_time_) * 10U);
        break;
      case Type::gga:
        last_gga_ms_ = now;
        state_.alt_amsl_cm = new_altitude_;
        state_.have_geoid_separation = new_have_geoid_separation_;
        state_.geoid_separation_cm = new_geoid_separation_;
        state_.lat_e7 = new_latitude_;
        state_.lng_e7 = new_longitude_;
        state_.num_sats = new_satellite_count_;
        state_.hdop_cdop = new_hdop_;
        switch (new_quality_indicator_) {
          case 0: state_.status = 1; break;  // NONE
          case 1: state_.status = 3; break;  // FIX_3D
          case 2: state_.status = 4; break;  // DGPS
          case 3: state_.status = 3; break;  // PPS
          case 4: state_.status = 6; break;  // RTK_FIXED
          case 5: state_.status = 5; break;  // RTK_FLOAT
          case 6: state_.status = 1; break;  // dead reckoning: NONE
          default: state_.status = 3; break;
        }
        break;
      case Type::vtg:
        last_vtg_ms_ = now;
        state_.ground_speed_mps = static_cast<float>(new_speed_) * 0.01F;
        state_.ground_course_deg = std::fmod(static_cast<float>(new_course_) * 0.01F + 360.0F, 360.0F);
        break;
      case Type::hdt:
      case Type::ths:
        if (std::isnan(new_gps_yaw_)) break;  // empty sentence
        last_yaw_ms_ = now;
        state_.gps_yaw_deg = std::fmod(new_gps_yaw_ * 0.01F + 360.0F, 360.0F);
        state_.have_gps_yaw = true;
        gps_yaw_time_ms_ = now;
        break;
      case Type::other: break;
    }
    if (!have_new_message(now)) return false;
    ApNmeaFix fix = state_;
    fix.now_ms = now;
    fix.yaw_age_ms = now - gps_yaw_time_ms_;
    fixes_.push_back(fix);
    return true;
  }
  if (term_number_ == 0) {
    // The first term: two talker letters A–Z, then the type.
    type_ = Type::other;
    if (term_[0] < 'A' || term_[0] > 'Z' || term_[1] < 'A' || term_[1] > 'Z') return false;
    const std::string_view t(term_ + 2);
    if (t == "RMC") type_ = Type::rmc;
    if (t == "GGA") {
      type_ = Type::gga;
      new_have_geoid_separation_ = false;
    }
    if (t == "HDT") type_ = Type::hdt;
    if (t == "THS") type_ = Type::ths;
    if (t == "VTG") type_ = Type::vtg;
    return false;
  }
  if (type_ == Type::other || term_[0] == 0) return false;  // empty terms change nothing
  const int n = term_number_;
  switch (type_) {
    case Type::rmc:
      if (n == 1) new_time_ = parse_decimal_100(term_);
      if (n == 3) new_latitude_ = parse_degrees();
      if (n == 4 && term_[0] == 'S') new_latitude_ = -new_latitude_;
      if (n == 5) new_longitude_ = parse_degrees();
      if (n == 6 && term_[0] == 'W') new_longitude_ = -new_longitude_;
      if (n == 7) {
        new_speed_ = parse_decimal_100(term_) * 514 / 1000;  // knots → cm/s (× 0.514)
        sentence_has_speed_ = true;
      }
      if (n == 8) {
        new_course_ = parse_decimal_100(term_);
        sentence_has_course_ = true;
      }
      if (n == 9) new_date_ = static_cast<std::uint32_t>(std::atol(term_));
      break;
    case Type::gga:
      if (n == 1) new_time_ = parse_decimal_100(term_);
      if (n == 2) new_latitude_ = parse_degrees();
      if (n == 3 && term_[0] == 'S') new_latitude_ = -new_latitude_;
      if (n == 4) new_longitude_ = parse_degrees();
      if (n == 5 && term_[0] == 'W') new_longitude_ = -new_longitude_;
      if (n == 6) new_quality_indicator_ = term_[0] > '0' ? static_cast<std::uint8_t>(term_[0] - '0') : 0;
      if (n == 7) new_satellite_count_ = static_cast<std::uint8_t>(std::atol(term_));
      if (n == 8) new_hdop_ = static_cast<std::uint16_t>(parse_decimal_100(term_));
      if (n == 9) new_altitude_ = parse_decimal_100(term_);
      if (n == 11) {
        new_have_geoid_separation_ = true;
        new_geoid_separation_ = parse_decimal_100(term_);
      }
      break;
    case Type::vtg:
      if (n == 1) {
        new_course_ = parse_decimal_100(term_);
        sentence_has_course_ = true;
      }
      if (n == 5) {
        new_speed_ = parse_decimal_100(term_) * 514 / 1000;
        sentence_has_speed_ = true;
      }
      break;
    case Type::hdt:
    case Type::ths:
      if (n == 1) new_gps_yaw_ = static_cast<float>(parse_decimal_100(term_));
      break;
    case Type::other: break;
  }
  return false;
}

void ArduPilotNmeaOracle::feed(std::uint8_t byte, std::uint32_t now_ms) {
  // AP_GPS_NMEA::_decode
  const char c = static_cast<char>(byte);
  switch (c) {
    case ',':
      parity_ = static_cast<std::uint8_t>(parity_ ^ byte);
      [[fallthrough]];
    case '\r':
    case '\n':
    case '*': {
      if (sentence_done_) return;
      if (term_too_long_) ++stats_.long_terms;
      if (term_offset_ < kTermBytes) {
        term_[term_offset_] = 0;
        term_complete(now_ms);
      }
      ++term_number_;
      term_offset_ = 0;
      term_too_long_ = false;
      is_checksum_term_ = c == '*';
      return;
    }
    case '$':
      term_number_ = 0;
      term_offset_ = 0;
      parity_ = 0;
      type_ = Type::other;
      is_checksum_term_ = false;
      sentence_done_ = false;
      term_too_long_ = false;
      sentence_has_speed_ = sentence_has_course_ = false;
      new_gps_yaw_ = std::nanf("");
      return;
    default: break;
  }
  if (term_offset_ < kTermBytes - 1) {
    term_[term_offset_++] = c;
  } else {
    term_too_long_ = true;
  }
  if (!is_checksum_term_) parity_ = static_cast<std::uint8_t>(parity_ ^ byte);
}

// ----------------------------------------------------------------- ArduPilot GPS_INPUT

struct ArduPilotGpsInputOracle::Parser {
  mavlink_status_t status{};
  mavlink_message_t msg{};
};

ArduPilotGpsInputOracle::ArduPilotGpsInputOracle() : parser_(new Parser) {}
ArduPilotGpsInputOracle::~ArduPilotGpsInputOracle() { delete parser_; }

void ArduPilotGpsInputOracle::feed(std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) {
    if (mavlink_frame_char_buffer(&parser_->msg, &parser_->status, b, &parser_->msg, &parser_->status) !=
        MAVLINK_FRAMING_OK)
      continue;
    ++frames_;
    if (parser_->msg.msgid != MAVLINK_MSG_ID_GPS_INPUT) continue;
    mavlink_gps_input_t p;
    mavlink_msg_gps_input_decode(&parser_->msg, &p);
    // AP_GPS_MAV::handle_msg, case MAVLINK_MSG_ID_GPS_INPUT
    ApGpsInputState s;
    const auto have = [&](unsigned flag) { return (p.ignore_flags & flag) == 0; };
    s.time_usec = p.time_usec;
    s.time_week = p.time_week;
    s.time_week_ms = p.time_week_ms;
    s.status = p.fix_type;
    s.lat_e7 = p.lat;
    s.lng_e7 = p.lon;
    if (have(GPS_INPUT_IGNORE_FLAG_ALT)) s.alt_cm = static_cast<std::int32_t>(p.alt * 100);
    if (have(GPS_INPUT_IGNORE_FLAG_HDOP)) s.hdop_cdop = static_cast<std::uint16_t>(p.hdop * 100);
    if (have(GPS_INPUT_IGNORE_FLAG_VDOP)) s.vdop_cdop = static_cast<std::uint16_t>(p.vdop * 100);
    if (have(GPS_INPUT_IGNORE_FLAG_VEL_HORIZ)) {
      s.have_velocity = true;
      s.vel_n = p.vn;
      s.vel_e = p.ve;
      if (have(GPS_INPUT_IGNORE_FLAG_VEL_VERT)) s.vel_d = p.vd;
    }
    s.have_speed_accuracy = have(GPS_INPUT_IGNORE_FLAG_SPEED_ACCURACY);
    if ((s.have_horizontal_accuracy = have(GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY))) s.horizontal_accuracy_m = p.horiz_accuracy;
    if ((s.have_vertical_accuracy = have(GPS_INPUT_IGNORE_FLAG_VERTICAL_ACCURACY))) s.vertical_accuracy_m = p.vert_accuracy;
    if ((s.have_gps_yaw = p.yaw != 0)) s.gps_yaw_deg = std::fmod(static_cast<float>(p.yaw) * 0.01F + 360.0F, 360.0F);
    if (p.fix_type >= 3 && p.time_week > 0) {
      if (first_week_ == 0) first_week_ = p.time_week;
      s.time_aligned = true;
      s.jitter_timestamp_ms = static_cast<std::uint32_t>(p.time_week - first_week_) * kMsPerWeek + p.time_week_ms;
    }
    s.num_sats = p.satellites_visible;
    messages_.push_back(s);
  }
}

// ---------------------------------------------------------------------------- helpers

GpsTime gps_time_of(std::int64_t utc_ns, int leap_seconds) {
  const std::int64_t gps_ms = utc_ns / 1'000'000 - static_cast<std::int64_t>(kUnixToGpsSecs) * 1000 + leap_seconds * 1000LL;
  return GpsTime{static_cast<std::uint16_t>(gps_ms / kMsPerWeek), static_cast<std::uint32_t>(gps_ms % kMsPerWeek)};
}

double nmea_time_of_day(std::int64_t utc_ns) {
  const std::int64_t cs = (utc_ns + 5'000'000) / 10'000'000;
  const std::int64_t day_cs = cs % (86400 * 100);
  const std::int64_t s = day_cs / 100;
  return static_cast<double>((s / 3600) * 10000 + (s / 60 % 60) * 100 + s % 60) + static_cast<double>(day_cs % 100) / 100.0;
}

std::vector<std::uint32_t> nmea_arrival_ms(std::string_view stream, int baud, std::uint32_t start_ms) {
  // Sentence spans and, where a sentence has one, its time of day in seconds.
  struct Span {
    std::size_t begin, end;
    std::optional<double> tod_s;
  };
  std::vector<Span> spans;
  for (std::size_t begin = stream.find('$'); begin != std::string_view::npos;) {
    const std::size_t next = stream.find('$', begin + 1);
    const std::size_t end = next == std::string_view::npos ? stream.size() : next;
    Span sp{begin, end, std::nullopt};
    const std::string_view type = stream.substr(begin + 3, 3);
    if (type == "ZDA" || type == "GST" || type == "GGA" || type == "RMC") {
      const std::string_view field = stream.substr(begin + 7, 9);
      if (field.size() == 9 && std::isdigit(static_cast<unsigned char>(field[0]))) {
        const double v = std::strtod(std::string(field).c_str(), nullptr);
        const int h = static_cast<int>(v / 10000), m = static_cast<int>(v / 100) % 100;
        sp.tod_s = h * 3600.0 + m * 60.0 + (v - h * 10000 - m * 100);
      }
    }
    spans.push_back(sp);
    begin = next;
  }
  // A sentence without a time belongs to the epoch of the next sentence that has one.
  std::optional<double> next_tod;
  for (auto it = spans.rbegin(); it != spans.rend(); ++it) {
    if (it->tod_s) next_tod = it->tod_s;
    it->tod_s = next_tod;
  }
  std::vector<std::uint32_t> out(stream.size(), start_ms);
  const double byte_ms = 10.0 * 1000.0 / baud;
  std::optional<double> first_tod;
  double day_offset_s = 0.0, prev_tod = 0.0, line_ms = 0.0;
  for (const Span& sp : spans) {
    double epoch_ms = line_ms;
    if (sp.tod_s) {
      if (!first_tod) first_tod = prev_tod = *sp.tod_s;
      if (*sp.tod_s + 43200.0 < prev_tod) day_offset_s += 86400.0;  // past midnight
      prev_tod = *sp.tod_s;
      epoch_ms = (*sp.tod_s + day_offset_s - *first_tod) * 1000.0;
    }
    line_ms = std::max(line_ms, epoch_ms);  // the line is busy until the previous epoch went out
    for (std::size_t i = sp.begin; i < sp.end; ++i) {
      line_ms += byte_ms;
      out[i] = start_ms + static_cast<std::uint32_t>(line_ms);
    }
  }
  return out;
}

}  // namespace tvp::test
