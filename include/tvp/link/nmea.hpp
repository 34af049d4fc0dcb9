#pragma once
// NMEA 0183 GPS emulation towards the flight controller's GPS input (paper §1: the position
// is sent back "as an emulated GPS signal"), and a strict NMEA sentence reader (used by the
// tests and the fuzzer; also usable to inspect a real receiver's output).
//
// One epoch per call, in this order (each sentence selectable):
//   ZDA, GST, HDT, GSA, VTG, GGA, RMC
// The order follows from what the FC firmware does with it (src/link/README.md, "What each
// flight controller uses"):
//  * PX4 (GPSDriverNMEA::handleMessage) publishes a report as soon as it holds a position
//    (GGA/RMC with a UTC time of day later than the last one) and a velocity (RMC, or VTG
//    at any time), with whatever heading (HDT), eph/epv (GST), VDOP (GSA) and UTC date
//    (ZDA/RMC) it has parsed by then; GPS::publish() then clears the heading. So everything
//    that belongs to the epoch comes first, VTG arms the velocity, and GGA, which sets the
//    fix type, position and altitude, completes the report. RMC comes after it.
//  * ArduPilot (AP_GPS_NMEA::_have_new_message) declares a fix when GGA, RMC and (once it
//    has seen one) VTG all arrived within 150 ms, i.e. at this epoch's RMC, and drops the
//    GPS yaw if the last HDT is more than 300 ms older: HDT first keeps it fresh.
// Every epoch carries a UTC time of day and date (never empty, strictly increasing at the
// printed 10 ms resolution) and, whenever it carries a speed, a course.
// No heap allocation per epoch.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "tvp/core/fix.hpp"
#include "tvp/core/params.hpp"
#include "tvp/link/velocity.hpp"

namespace tvp::link {

/// `[outputs.nmea]` settings (config key = field name).
struct NmeaConfig {
  std::string talker = "GP";  ///< "GP" (GPS) or "GN" (multi-constellation); any two letters A–Z
  double rate_hz = 5.0;       ///< epochs per second, 1–20 (applied by the caller with RateGate)
  /// GGA and RMC are required (validate()): both FCs need them for a fix. ZDA gives PX4 the
  /// date and time before the report is published (without it PX4's report carries the
  /// previous epoch's RMC time); ArduPilot ignores ZDA, GSA and GST.
  bool gga = true, rmc = true, vtg = true, gsa = true, gst = true, hdt = true, zda = true;
  /// Satellites reported in GGA. We use none; FCs gate on the count (ArduPilot's EKF wants ≥ 6).
  int satellites = 12;
  /// GGA fix quality for a valid fix: 1 = GPS, 2 = DGPS, 4 = RTK fixed, 5 = RTK float.
  int fix_quality = 1;
  /// Geoid undulation N at the site, m: GGA altitude = h_ellipsoid − N, separation = N
  /// (0 reports ellipsoidal height as "MSL"; gpsd's altHAE then equals Fix::alt_m).
  double geoid_separation_m = 0.0;
  /// User-equivalent range error that turns σ into DOPs, m: HDOP = √2·σ_h / uere (the
  /// horizontal RMS error of two axes of σ_h each, divided by the ranging error).
  double uere_m = 1.0;
  VelocityConfig velocity{};  ///< ground speed/course in RMC/VTG from consecutive fixes
};

/// The `[outputs.nmea]` keys and their allowed values (the "enabled" key is OutputsConfig's).
template <class V>
void visit_params(V& v, NmeaConfig& c) {
  v.text("talker", c.talker);  // two capital letters: validate()
  v.number("rate_hz", c.rate_hz, between(1.0, 20.0));
  v.boolean("gga", c.gga);
  v.boolean("rmc", c.rmc);
  v.boolean("vtg", c.vtg);
  v.boolean("gsa", c.gsa);
  v.boolean("gst", c.gst);
  v.boolean("hdt", c.hdt);
  v.boolean("zda", c.zda);
  v.integer("satellites", c.satellites, IntRange{0, 99});
  v.integer("fix_quality", c.fix_quality, IntRange{1, 8});
  v.number("geoid_separation_m", c.geoid_separation_m, Range{-200.0, 200.0, true, true});
  v.number("uere_m", c.uere_m, above(0.0));
  v.number("velocity_tau_s", c.velocity.tau_s, at_least(0.0));
  v.number("velocity_max_gap_s", c.velocity.max_gap_s, above(0.0));
}

/// Throws tvp::ParamError naming the offending key of [outputs.nmea].
void validate(const NmeaConfig& config);

/// Lowest NMEA rate at which HDT is allowed, Hz: ArduPilot drops the GPS yaw when its last HDT
/// is more than 300 ms older than a fix (AP_GPS_NMEA::_have_new_message), so below 4 Hz
/// (an epoch period plus the line time above 300 ms) one lost HDT already loses the heading.
inline constexpr double kNmeaMinHdtRateHz = 4.0;

/// What an epoch can print at most (the encoder's field widths). A fix outside these is not
/// a tethered UAV's fix and is sent as "no fix"; a ground speed outside them is "unknown".
inline constexpr double kNmeaMaxAbsAltitudeM = 99'999.0;  ///< GGA altitude (MSL), ≤ 10 characters
inline constexpr double kNmeaMaxSigmaM = 9'999.0;         ///< GST σ, ≤ 8 characters
inline constexpr double kNmeaMaxSpeedKnots = 999.0;       ///< RMC/VTG speed (514 m/s), ≤ 7 characters

/// Degrees → NMEA "ddmm.mmmmmm" / "dddmm.mmmmmm" (6 decimals of minutes = 1.9 mm) and
/// hemisphere; rounding is done on integer micro-minutes so 59.9999996' never prints as 60'.
/// Returns the number of characters written (≤ 15) into out.
std::size_t format_nmea_angle(double deg, bool is_latitude, char* out, std::size_t size, char& hemisphere) noexcept;
/// XOR of the characters between '$' and '*'.
std::uint8_t nmea_checksum(std::string_view body) noexcept;

class NmeaEncoder {
 public:
  static constexpr std::size_t kMaxEpochBytes = 640;  ///< 7 sentences × ≤ 82 characters, with room

  explicit NmeaEncoder(NmeaConfig config);

  /// One epoch for `fix`. utc_ns: UTC (Unix time, ns) of the fix's exposure time, from the
  /// time line (UtcTimeline); always printed. Should it not be later than the previous
  /// epoch's at the printed 10 ms resolution, 10 ms after that one is printed instead (and
  /// counted): PX4 drops a position whose time is not later. The view stays valid until
  /// the next call.
  std::string_view encode(const Fix& fix, std::int64_t utc_ns);

  [[nodiscard]] const NmeaConfig& config() const noexcept { return config_; }

  struct Counters {
    std::uint64_t epochs = 0;
    std::uint64_t time_clamped = 0;  ///< epochs whose time was moved forward to stay increasing
  };
  [[nodiscard]] const Counters& counters() const noexcept { return counters_; }

  /// The longest epoch this configuration can produce, bytes: computed by encoding fixes
  /// whose every field has its widest printable value (the widths are bounded above).
  static std::size_t worst_case_epoch_bytes(const NmeaConfig& config);
  /// The longest run of bytes ArduPilot must receive within 150 ms: from the end of the
  /// first of VTG/GGA/RMC in an epoch to the end of its RMC (AP_GPS_NMEA::_have_new_message).
  static std::size_t worst_case_fix_window_bytes(const NmeaConfig& config);

 private:
  NmeaConfig config_;
  VelocityEstimator velocity_;
  std::array<char, kMaxEpochBytes> buf_{};
  std::size_t len_ = 0;
  std::int64_t last_cs_ = -1;  ///< centiseconds since 1970 of the previous epoch
  Counters counters_;
};

/// One checksum-verified sentence. fields[0] is the address ("GPGGA"); at most kMaxFields.
struct NmeaSentence {
  static constexpr std::size_t kMaxFields = 32;
  std::array<std::string_view, kMaxFields> fields{};
  std::size_t n_fields = 0;
  [[nodiscard]] std::string_view type() const noexcept {  // "GGA" for "GPGGA"
    return fields[0].size() >= 3 ? fields[0].substr(fields[0].size() - 3) : fields[0];
  }
  [[nodiscard]] std::string_view talker() const noexcept {
    return fields[0].size() >= 5 ? fields[0].substr(0, 2) : std::string_view{};
  }
};

struct NmeaReaderStats {
  std::uint64_t sentences = 0;         ///< checksum OK
  std::uint64_t checksum_errors = 0;   ///< framed, wrong or missing checksum
  std::uint64_t overlong = 0;          ///< '$' … beyond kMaxSentence without a line end
  std::uint64_t garbage_bytes = 0;     ///< bytes outside any sentence
};

/// Byte stream → sentences. Resynchronises on every '$' (a '$' inside a sentence starts a
/// new one: a dropped line end must not swallow the next sentence).
class NmeaReader {
 public:
  static constexpr std::size_t kMaxSentence = 120;  ///< NMEA says 82; receivers exceed it

  class Sink {
   public:
    virtual ~Sink() = default;
    virtual void on_sentence(const NmeaSentence& sentence) = 0;
  };

  void feed(const std::uint8_t* data, std::size_t size, Sink& sink);
  [[nodiscard]] const NmeaReaderStats& stats() const noexcept { return stats_; }

 private:
  void finish(Sink& sink);
  std::array<char, kMaxSentence> buf_{};
  std::size_t len_ = 0;
  bool in_sentence_ = false;
  NmeaReaderStats stats_;
};

/// Decoded GGA (the fields the tests and ArduPilot use).
struct GgaData {
  bool has_time = false;
  double utc_seconds_of_day = 0.0;
  bool has_position = false;
  double lat_deg = 0.0, lon_deg = 0.0;
  int quality = 0;
  int satellites = 0;
  double hdop = 0.0;
  double alt_msl_m = 0.0, geoid_separation_m = 0.0;
};
/// nullopt if the sentence is not a well-formed GGA.
std::optional<GgaData> parse_gga(const NmeaSentence& sentence) noexcept;

}  // namespace tvp::link
