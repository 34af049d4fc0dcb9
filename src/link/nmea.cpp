#include "tvp/link/nmea.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <stdexcept>
#include <string>

namespace tvp::link {

namespace {

constexpr double kKnotsPerMps = 3600.0 / 1852.0;
constexpr double kKmhPerMps = 3.6;
// DOPs are printed with 2 decimals; a receiver never reports below this, and 0 would read
// as "unknown" to some parsers.
constexpr double kMinDop = 0.1;
constexpr double kMaxDop = 99.99;
constexpr std::int64_t kNsPerCs = 10'000'000;  // the printed time resolution, 10 ms
constexpr std::int64_t kCsPerS = 100;

double rad_to_compass_deg(double rad) noexcept {
  double deg = std::fmod(rad * 180.0 / std::numbers::pi, 360.0);
  if (deg < 0.0) deg += 360.0;
  if (deg >= 359.995) deg = 0.0;  // would print as 360.00
  return deg;
}

// Appends printf-formatted text; bounded by the buffer (a full buffer truncates, which the
// encoder treats as a bug: kMaxEpochBytes is sized for the longest epoch).
class Writer {
 public:
  Writer(char* buf, std::size_t cap) : buf_(buf), cap_(cap) {}
  template <typename... Args>
  void put(const char* fmt, Args... args) {
    if (len_ >= cap_) return;
    const int n = std::snprintf(buf_ + len_, cap_ - len_, fmt, args...);
    if (n > 0) len_ = std::min(cap_, len_ + static_cast<std::size_t>(n));
  }
  void begin_sentence(std::string_view talker, const char* type) {
    start_ = len_;
    put("$%.2s%s", talker.data(), type);
  }
  void end_sentence() {
    const std::string_view body(buf_ + start_ + 1, len_ - start_ - 1);
    put("*%02X\r\n", static_cast<unsigned>(nmea_checksum(body)));
  }
  [[nodiscard]] std::size_t size() const noexcept { return len_; }

 private:
  char* buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
  std::size_t start_ = 0;
};

struct UtcParts {
  char hms[48];   // "hhmmss.ss"
  char date[48];  // "ddmmyy" (RMC)
  char zda[48];   // "dd,mm,yyyy" (ZDA)
};

UtcParts utc_parts(std::int64_t cs) noexcept {
  UtcParts p{};
  const std::time_t secs = static_cast<std::time_t>(cs / kCsPerS);
  std::tm tm{};
  gmtime_r(&secs, &tm);
  std::snprintf(p.hms, sizeof p.hms, "%02d%02d%02d.%02d", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(cs % kCsPerS));
  std::snprintf(p.date, sizeof p.date, "%02d%02d%02d", tm.tm_mday, tm.tm_mon + 1, tm.tm_year % 100);
  std::snprintf(p.zda, sizeof p.zda, "%02d,%02d,%04d", tm.tm_mday, tm.tm_mon + 1, tm.tm_year + 1900);
  return p;
}

// Sentence boundaries of an encoded epoch: [begin, end) of each "$...\r\n" and its type.
struct SentenceSpan {
  std::string_view type;
  std::size_t begin, end;
};
template <typename F>
void for_each_sentence(std::string_view epoch, F&& f) {
  std::size_t begin = 0;
  while (begin < epoch.size()) {
    const std::size_t end = epoch.find("\r\n", begin);
    if (end == std::string_view::npos) return;
    f(SentenceSpan{epoch.substr(begin + 3, 3), begin, end + 2});
    begin = end + 2;
  }
}

// Fixes whose every printed field has its widest value, for the worst-case sizes: a valid
// one, a second one moving at just under the largest printable speed (so that speed and
// course are printed with their widest values), and an invalid one.
std::size_t widest_epochs(const NmeaConfig& config, std::size_t (*measure)(std::string_view)) {
  NmeaEncoder enc(config);
  Fix f;
  f.t_ns = 1'000'000'000;
  f.valid = true;
  f.status = FixStatus::ok;
  f.lat_deg = -89.9999999;
  f.lon_deg = -179.9999999;
  f.alt_m = config.geoid_separation_m - (kNmeaMaxAbsAltitudeM - 0.001);
  f.sigma_h_m = kNmeaMaxSigmaM - 0.001;  // HDOP and PDOP at their 99.99 ceiling too
  f.sigma_v_m = kNmeaMaxSigmaM - 0.001;
  f.yaw_valid = true;
  f.yaw_rad = -0.0001;  // 359.99°
  // 23:59:59.99 on 31 Dec 2099: every time field is fixed-width anyway.
  constexpr std::int64_t kUtcNs = 4'102'444'799'990'000'000;
  std::size_t worst = measure(enc.encode(f, kUtcNs));
  const double dt_s = std::min(0.2, 0.5 * config.velocity.max_gap_s);  // within the velocity's gap limit
  const double speed_mps = (kNmeaMaxSpeedKnots - 0.001) / kKnotsPerMps;
  const double course_rad = -0.02 * std::numbers::pi / 180.0;  // 359.98°
  f.t_ns += static_cast<std::int64_t>(dt_s * 1e9);
  f.uav_ned_m = speed_mps * dt_s * Eigen::Vector3d(std::cos(course_rad), std::sin(course_rad), 0.0);
  worst = std::max(worst, measure(enc.encode(f, kUtcNs + 200'000'000)));
  f.valid = false;
  f.status = FixStatus::no_target;
  worst = std::max(worst, measure(enc.encode(f, kUtcNs + 400'000'000)));
  return worst;
}

bool parse_double(std::string_view s, double& out) noexcept {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && std::isfinite(out);
}

bool parse_int(std::string_view s, int& out) noexcept {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

// "ddmm.mmmm" + hemisphere → signed degrees
bool parse_angle(std::string_view value, std::string_view hemi, int deg_digits, double& out) noexcept {
  if (value.size() < static_cast<std::size_t>(deg_digits) + 2 || hemi.size() != 1) return false;
  int deg = 0;
  double minutes = 0.0;
  if (!parse_int(value.substr(0, static_cast<std::size_t>(deg_digits)), deg)) return false;
  if (!parse_double(value.substr(static_cast<std::size_t>(deg_digits)), minutes)) return false;
  if (deg < 0 || minutes < 0.0 || minutes >= 60.0) return false;
  out = deg + minutes / 60.0;
  if (hemi == "S" || hemi == "W") {
    out = -out;
  } else if (hemi != "N" && hemi != "E") {
    return false;
  }
  return true;
}

}  // namespace

void validate(const NmeaConfig& c) {
  check_params(c);
  if (c.talker.size() != 2 || !std::all_of(c.talker.begin(), c.talker.end(), [](char ch) { return ch >= 'A' && ch <= 'Z'; }))
    throw ParamError("talker", "expected two capital letters (GP, GN), got \"" + c.talker + "\"");
  // Combinations a flight controller would silently drop (src/link/README.md).
  if (!c.gga) throw ParamError("gga", "must be true: PX4 takes the fix type only from GGA, ArduPilot needs GGA for a fix");
  if (!c.rmc) throw ParamError("rmc", "must be true: ArduPilot needs RMC for a fix and takes the date from it");
  if (c.hdt && c.rate_hz < kNmeaMinHdtRateHz)
    throw ParamError("hdt",
                     "hdt = true needs rate_hz >= 4, got rate_hz = " + number_text(c.rate_hz) +
                         ": ArduPilot drops the GPS yaw when the last HDT is more than 300 ms older than a fix, so "
                         "below 4 Hz one lost HDT loses the heading; raise rate_hz or set hdt = false",
                     {"rate_hz"});
}

std::size_t NmeaEncoder::worst_case_epoch_bytes(const NmeaConfig& config) {
  return widest_epochs(config, [](std::string_view epoch) { return epoch.size(); });
}

std::size_t NmeaEncoder::worst_case_fix_window_bytes(const NmeaConfig& config) {
  return widest_epochs(config, [](std::string_view epoch) {
    std::size_t first_end = 0, rmc_end = 0;
    for_each_sentence(epoch, [&](const SentenceSpan& s) {
      if ((s.type == "VTG" || s.type == "GGA" || s.type == "RMC") && first_end == 0) first_end = s.end;
      if (s.type == "RMC") rmc_end = s.end;
    });
    return rmc_end - first_end;
  });
}

std::uint8_t nmea_checksum(std::string_view body) noexcept {
  std::uint8_t x = 0;
  for (char ch : body) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(ch));
  return x;
}

std::size_t format_nmea_angle(double deg, bool is_latitude, char* out, std::size_t size, char& hemisphere) noexcept {
  hemisphere = is_latitude ? (deg < 0.0 ? 'S' : 'N') : (deg < 0.0 ? 'W' : 'E');
  const auto micro_min = static_cast<std::int64_t>(std::llround(std::abs(deg) * 60.0 * 1e6));
  const std::int64_t whole_deg = micro_min / 60'000'000;
  const std::int64_t rem = micro_min % 60'000'000;
  const int n = std::snprintf(out, size, is_latitude ? "%02lld%02lld.%06lld" : "%03lld%02lld.%06lld",
                              static_cast<long long>(whole_deg), static_cast<long long>(rem / 1'000'000),
                              static_cast<long long>(rem % 1'000'000));
  return n > 0 ? std::min(static_cast<std::size_t>(n), size - 1) : 0;
}

NmeaEncoder::NmeaEncoder(NmeaConfig config) : config_(std::move(config)), velocity_(config_.velocity) {
  validate(config_);
}

std::string_view NmeaEncoder::encode(const Fix& fix, std::int64_t utc_ns) {
  const double alt_msl_m = fix.alt_m - config_.geoid_separation_m;
  // A fix we cannot print within the field widths is no tethered UAV's fix (kNmeaMax*).
  const bool valid = fix.valid && std::isfinite(fix.lat_deg) && std::isfinite(fix.lon_deg) &&
                     std::abs(fix.lat_deg) <= 90.0 && std::abs(fix.lon_deg) <= 180.0 &&
                     std::abs(alt_msl_m) < kNmeaMaxAbsAltitudeM && fix.sigma_h_m >= 0.0 &&
                     fix.sigma_h_m < kNmeaMaxSigmaM && fix.sigma_v_m >= 0.0 && fix.sigma_v_m < kNmeaMaxSigmaM;
  const GroundVelocity vel = velocity_.update(fix);

  // Time: round to the printed centiseconds first (59.999 s never prints as "60.00"), then
  // keep it strictly later than the previous epoch's.
  std::int64_t cs = utc_ns >= 0 ? (utc_ns + kNsPerCs / 2) / kNsPerCs : 0;
  if (cs <= last_cs_) {
    cs = last_cs_ + 1;
    ++counters_.time_clamped;
  }
  last_cs_ = cs;
  ++counters_.epochs;
  const UtcParts t = utc_parts(cs);
  const std::string_view talker = config_.talker;

  char lat[20] = "", lon[20] = "";
  char ns = 'N', ew = 'E';
  if (valid) {
    format_nmea_angle(fix.lat_deg, true, lat, sizeof lat, ns);
    format_nmea_angle(fix.lon_deg, false, lon, sizeof lon, ew);
  }
  const char* ns_field = valid ? (ns == 'N' ? "N" : "S") : "";
  const char* ew_field = valid ? (ew == 'E' ? "E" : "W") : "";

  const double hdop = std::clamp(std::numbers::sqrt2 * fix.sigma_h_m / config_.uere_m, kMinDop, kMaxDop);
  const double vdop = std::clamp(fix.sigma_v_m / config_.uere_m, kMinDop, kMaxDop);
  const double pdop = std::min(std::hypot(hdop, vdop), kMaxDop);

  // Speed and course always together: PX4 turns an empty course into 0° (north) and
  // ArduPilot keeps the previous one, so a speed without its course is a wrong velocity
  // vector in both. Even when hovering the course is the direction of the velocity we
  // report (its noise does not matter: both FCs rebuild north/east = speed × cos/sin course,
  // which is exactly our estimate). Without an estimate (first fix after an acquisition)
  // both fields are empty, as a receiver does without a velocity solution.
  const double speed_mps = vel.valid ? std::hypot(vel.ned_mps.x(), vel.ned_mps.y()) : 0.0;
  const bool have_vel = valid && vel.valid && std::isfinite(speed_mps) && speed_mps * kKnotsPerMps < kNmeaMaxSpeedKnots;
  char course[16] = "", speed_kn[16] = "", speed_kmh[16] = "";
  if (have_vel) {
    std::snprintf(course, sizeof course, "%.2f", rad_to_compass_deg(std::atan2(vel.ned_mps.y(), vel.ned_mps.x())));
    std::snprintf(speed_kn, sizeof speed_kn, "%.3f", speed_mps * kKnotsPerMps);
    std::snprintf(speed_kmh, sizeof speed_kmh, "%.3f", speed_mps * kKmhPerMps);
  }
  const char* mode = valid ? "A" : "N";  // NMEA 2.3 mode indicator: autonomous / not valid

  Writer w(buf_.data(), buf_.size());
  if (config_.zda) {
    w.begin_sentence(talker, "ZDA");
    w.put(",%s,%s,00,00", t.hms, t.zda);  // local zone offset 0: the time is UTC
    w.end_sentence();
  }
  if (config_.gst && valid) {
    // σ of latitude and longitude are both the per-axis σ_h; the error ellipse is a circle.
    // PX4 makes eph = √(σ_lat² + σ_lon²) = √2·σ_h of it, epv = σ_alt.
    w.begin_sentence(talker, "GST");
    w.put(",%s,%.3f,%.3f,%.3f,0.0,%.3f,%.3f,%.3f", t.hms, config_.uere_m, fix.sigma_h_m, fix.sigma_h_m,
          fix.sigma_h_m, fix.sigma_h_m, fix.sigma_v_m);
    w.end_sentence();
  }
  if (config_.hdt) {
    w.begin_sentence(talker, "HDT");
    if (valid && fix.yaw_valid && std::isfinite(fix.yaw_rad)) {
      w.put(",%.2f,T", rad_to_compass_deg(fix.yaw_rad));
    } else {
      w.put(",,T");
    }
    w.end_sentence();
  }
  if (config_.gsa) {
    // No satellites are used: the 12 PRN fields stay empty.
    w.begin_sentence(talker, "GSA");
    if (valid) {
      w.put(",A,3,,,,,,,,,,,,,%.2f,%.2f,%.2f", pdop, hdop, vdop);
    } else {
      w.put(",A,1,,,,,,,,,,,,,,,");
    }
    w.end_sentence();
  }
  if (config_.vtg) {
    w.begin_sentence(talker, "VTG");
    w.put(",%s,T,,M,%s,N,%s,K,%s", course, speed_kn, speed_kmh, mode);
    w.end_sentence();
  }
  if (config_.gga) {
    w.begin_sentence(talker, "GGA");
    if (valid) {
      w.put(",%s,%s,%s,%s,%s,%d,%02d,%.2f,%.3f,M,%.3f,M,,", t.hms, lat, ns_field, lon, ew_field,
            config_.fix_quality, config_.satellites, hdop, alt_msl_m, config_.geoid_separation_m);
    } else {
      w.put(",%s,,,,,0,00,,,M,,M,,", t.hms);
    }
    w.end_sentence();
  }
  if (config_.rmc) {
    w.begin_sentence(talker, "RMC");
    w.put(",%s,%s,%s,%s,%s,%s,%s,%s,%s,,,%s", t.hms, valid ? "A" : "V", lat, ns_field, lon, ew_field,
          speed_kn, course, t.date, mode);
    w.end_sentence();
  }
  len_ = w.size();
  return {buf_.data(), len_};
}

void NmeaReader::finish(Sink& sink) {
  in_sentence_ = false;
  const std::string_view s(buf_.data(), len_);
  len_ = 0;
  // s = "$BODY*HH" (line end already stripped)
  const std::size_t star = s.rfind('*');
  if (s.size() < 2 || star == std::string_view::npos || star + 3 != s.size()) {
    ++stats_.checksum_errors;
    return;
  }
  unsigned expected = 0;
  const auto r = std::from_chars(s.data() + star + 1, s.data() + s.size(), expected, 16);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size() ||
      nmea_checksum(s.substr(1, star - 1)) != expected) {
    ++stats_.checksum_errors;
    return;
  }
  NmeaSentence out;
  std::string_view body = s.substr(1, star - 1);
  while (out.n_fields < NmeaSentence::kMaxFields) {
    const std::size_t comma = body.find(',');
    out.fields[out.n_fields++] = body.substr(0, comma);
    if (comma == std::string_view::npos) break;
    body.remove_prefix(comma + 1);
  }
  if (out.fields[0].size() < 3) {
    ++stats_.checksum_errors;
    return;
  }
  ++stats_.sentences;
  sink.on_sentence(out);
}

void NmeaReader::feed(const std::uint8_t* data, std::size_t size, Sink& sink) {
  for (std::size_t i = 0; i < size; ++i) {
    const char ch = static_cast<char>(data[i]);
    if (ch == '$') {
      if (in_sentence_) ++stats_.checksum_errors;  // previous one lost its line end
      in_sentence_ = true;
      len_ = 0;
      buf_[len_++] = ch;
      continue;
    }
    if (!in_sentence_) {
      if (ch != '\r' && ch != '\n') ++stats_.garbage_bytes;
      continue;
    }
    if (ch == '\r' || ch == '\n') {
      finish(sink);
      continue;
    }
    if (static_cast<unsigned char>(ch) < 0x20 || static_cast<unsigned char>(ch) > 0x7e || len_ == buf_.size()) {
      ++(len_ == buf_.size() ? stats_.overlong : stats_.checksum_errors);
      in_sentence_ = false;
      len_ = 0;
      continue;
    }
    buf_[len_++] = ch;
  }
}

std::optional<GgaData> parse_gga(const NmeaSentence& s) noexcept {
  if (s.type() != "GGA" || s.n_fields < 15) return std::nullopt;
  GgaData g;
  const auto& f = s.fields;
  if (!f[1].empty()) {
    // hhmmss[.ss]: two-digit fields, each range-checked (a fuzzer found huge values here)
    int h = 0, m = 0;
    double sec = 0.0;
    if (f[1].size() < 6 || !parse_int(f[1].substr(0, 2), h) || !parse_int(f[1].substr(2, 2), m) ||
        !parse_double(f[1].substr(4), sec) || h < 0 || h > 23 || m < 0 || m > 59 || !(sec >= 0.0 && sec < 61.0))
      return std::nullopt;
    g.utc_seconds_of_day = h * 3600.0 + m * 60.0 + sec;
    g.has_time = true;
  }
  if (!parse_int(f[6], g.quality)) return std::nullopt;
  if (!f[2].empty()) {
    if (!parse_angle(f[2], f[3], 2, g.lat_deg) || !parse_angle(f[4], f[5], 3, g.lon_deg)) return std::nullopt;
    g.has_position = true;
  }
  if (!f[7].empty() && !parse_int(f[7], g.satellites)) return std::nullopt;
  if (!f[8].empty() && !parse_double(f[8], g.hdop)) return std::nullopt;
  if (!f[9].empty() && !parse_double(f[9], g.alt_msl_m)) return std::nullopt;
  if (!f[11].empty() && !parse_double(f[11], g.geoid_separation_m)) return std::nullopt;
  return g;
}

}  // namespace tvp::link
