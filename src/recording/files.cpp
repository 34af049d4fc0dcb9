#include "tvp/recording/files.hpp"

#include <algorithm>
#include <cmath>

namespace tvp::recording {

namespace {

constexpr double kDegPerRad = 180.0 / M_PI;
constexpr double kRadPerDeg = M_PI / 180.0;
constexpr int kAngleDecimals = 9;
constexpr int kLatLonDecimals = 10;
constexpr int kMetreDecimals = 6;
constexpr int kPixelDecimals = 4;
constexpr int kScoreDecimals = 4;

// Column index if present.
using Col = std::optional<std::size_t>;

// A daemon processes a frame after its exposure, but its clocks may place the exposure a
// little after the moment processing starts (a file source on the FC's clock, TIMESYNC's
// ±RTT/2). Further than this is a corrupt column.
constexpr std::int64_t kMaxEarlyProcNs = 10'000'000'000;

double as_written(double v, int decimals) {
  std::string s;
  append_fixed(s, v, decimals);
  return parse_double(s).value_or(v);
}

// The t_ns of each row must be strictly greater than the previous one.
void check_increasing(const CsvTable& t, std::size_t row, std::size_t col, std::int64_t prev, std::int64_t now,
                      bool strict) {
  if (row == 0) return;
  if (strict ? now <= prev : now < prev)
    t.fail(row, col,
           "t_ns " + std::to_string(now) + (strict ? " not after " : " before ") + "the previous row's " +
               std::to_string(prev) + " (rows must be in time order)");
}

// A cell that must lie in [lo, hi]: telemetry from a flight controller that is outside its
// physical range is a corrupt or misread log, and must not reach the pipeline as a value
// that wraps silently (roll 720°) or poisons the height (baro 1e308).
double get_in_range(const CsvTable& t, std::size_t row, std::size_t col, double lo, double hi, const char* why) {
  const double v = t.get_double(row, col);
  if (v < lo || v > hi) {
    std::string s;
    append_fixed(s, v, 3);
    std::string range = "[";
    append_fixed(range, lo, 0);
    range += ", ";
    append_fixed(range, hi, 0);
    range += "]";
    t.fail(row, col, s + " is outside " + range + " (" + why + ")");
  }
  return v;
}

// Physical ranges of the telemetry columns (conventions: ZYX Tait–Bryan angles in degrees;
// the barometric height above the take-off platform in metres).
constexpr double kMaxRollDeg = 180.0;
constexpr double kMaxPitchDeg = 90.0;
constexpr double kMaxYawDeg = 360.0;  // 0…360 compass or ±180 both occur
constexpr double kMinBaroM = -1000.0, kMaxBaroM = 20000.0;

// All or none of a group of columns.
bool require_group(const CsvTable& t, std::initializer_list<const char*> names) {
  std::size_t present = 0;
  for (const char* n : names) present += t.find_column(n).has_value();
  if (present == 0) return false;
  if (present != names.size())
    for (const char* n : names) t.require_column(n);  // throws for the first missing one
  return true;
}

}  // namespace

// ------------------------------------------------------------------------------ frames.csv

std::vector<FrameRow> parse_frames_csv(const CsvTable& t) {
  const std::size_t ci = t.require_column("index");
  const std::size_t ct = t.require_column("t_ns");
  if (t.rows() == 0) throw CsvError(t.name() + ": no frame rows, only a header (an empty recording?)");
  const Col cu = t.find_column("utc_ns");
  const Col cs = t.find_column("sequence"), cpr = t.find_column("proc_ns"), cun = t.find_column("unrecorded_before");
  std::vector<FrameRow> rows;
  rows.reserve(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    FrameRow f;
    f.index = t.get_int(r, ci);
    f.t_ns = t.get_int(r, ct);
    if (cu && !t.cell(r, *cu).empty()) {
      f.utc_ns = t.get_int(r, *cu);
      if (*f.utc_ns < 0) t.fail(r, *cu, "utc_ns " + std::to_string(*f.utc_ns) + " before 1970");
    }
    if (cs && !t.cell(r, *cs).empty()) f.sequence = t.get_int(r, *cs);
    if (cpr && !t.cell(r, *cpr).empty()) {
      f.proc_ns = t.get_int(r, *cpr);
      if (*f.proc_ns < f.t_ns - kMaxEarlyProcNs)
        t.fail(r, *cpr, "proc_ns " + std::to_string(*f.proc_ns) + " long before the frame's t_ns " + std::to_string(f.t_ns));
      if (r > 0 && rows.back().proc_ns && *f.proc_ns <= *rows.back().proc_ns)
        t.fail(r, *cpr, "proc_ns " + std::to_string(*f.proc_ns) + " not after the previous frame's (frames are processed in order)");
    }
    if (cun && !t.cell(r, *cun).empty()) {
      f.unrecorded_before = t.get_int(r, *cun);
      if (*f.unrecorded_before < 0) t.fail(r, *cun, "a negative count");
    }
    if (f.index != static_cast<std::int64_t>(r))
      t.fail(r, ci, "index " + std::to_string(f.index) + ", expected " + std::to_string(r) +
                        " (frames are numbered 0, 1, 2, ... in video order)");
    if (r > 0) check_increasing(t, r, ct, rows.back().t_ns, f.t_ns, true);
    rows.push_back(f);
  }
  return rows;
}

std::vector<FrameRow> read_frames_csv(const std::string& path) { return parse_frames_csv(CsvTable::read_file(path)); }

void write_frames_csv(const std::string& path, const std::vector<FrameRow>& rows) {
  const bool utc = std::any_of(rows.begin(), rows.end(), [](const FrameRow& f) { return f.utc_ns.has_value(); });
  CsvWriter w(path, utc ? std::vector<std::string>{"index", "t_ns", "utc_ns"} : std::vector<std::string>{"index", "t_ns"});
  for (const auto& f : rows) {
    w.integer(f.index).integer(f.t_ns);
    if (utc) f.utc_ns ? w.integer(*f.utc_ns) : w.empty();
    w.end_row();
  }
  w.close();
}

// --------------------------------------------------------------------------- telemetry.csv

TelemetryLog parse_telemetry_csv(const CsvTable& t) {
  const std::size_t ct = t.require_column("t_ns");
  const std::size_t cr = t.require_column("roll_deg");
  const std::size_t cp = t.require_column("pitch_deg");
  const std::size_t cy = t.require_column("yaw_deg");
  const std::size_t cb = t.require_column("baro_alt_m");
  const Col crx = t.find_column("rx_ns");
  TelemetryLog log;
  log.attitude.reserve(t.rows());
  log.height.reserve(t.rows());
  auto rx_of = [&](std::size_t r) {
    if (t.cell(r, *crx).empty()) t.fail(r, *crx, "empty rx_ns (every sample of a daemon recording has one)");
    return t.get_int(r, *crx);
  };
  std::int64_t prev = 0;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const std::int64_t t_ns = t.get_int(r, ct);
    check_increasing(t, r, ct, prev, t_ns, false);
    prev = t_ns;
    const int n_att = !t.cell(r, cr).empty() + !t.cell(r, cp).empty() + !t.cell(r, cy).empty();
    if (n_att != 0 && n_att != 3)
      t.fail_row(r, "roll_deg, pitch_deg and yaw_deg must be all present or all empty (a partial attitude)");
    if (n_att == 3) {
      if (!log.attitude.empty() && log.attitude.back().t_ns >= t_ns)
        t.fail(r, ct, "attitude sample at t_ns " + std::to_string(t_ns) + " not after the previous attitude sample");
      const double roll = get_in_range(t, r, cr, -kMaxRollDeg, kMaxRollDeg, "roll is within ±180°");
      const double pitch = get_in_range(t, r, cp, -kMaxPitchDeg, kMaxPitchDeg, "pitch is within ±90°");
      const double yaw = get_in_range(t, r, cy, -kMaxYawDeg, kMaxYawDeg, "yaw is within ±360°");
      log.attitude.push_back({t_ns, roll * kRadPerDeg, pitch * kRadPerDeg, yaw * kRadPerDeg});
      if (crx) log.attitude_rx_ns.push_back(rx_of(r));
    }
    if (!t.cell(r, cb).empty()) {
      if (!log.height.empty() && log.height.back().t_ns >= t_ns)
        t.fail(r, ct, "baro sample at t_ns " + std::to_string(t_ns) + " not after the previous baro sample");
      log.height.push_back(
          {t_ns, get_in_range(t, r, cb, kMinBaroM, kMaxBaroM, "height above the take-off platform, metres")});
      if (crx) log.height_rx_ns.push_back(rx_of(r));
    }
    if (n_att == 0 && t.cell(r, cb).empty()) t.fail_row(r, "row has neither attitude nor baro_alt_m");
  }
  return log;
}

TelemetryLog read_telemetry_csv(const std::string& path) { return parse_telemetry_csv(CsvTable::read_file(path)); }

TelemetryCsvWriter::TelemetryCsvWriter(const std::string& path, bool rx_column)
    : csv_(path, rx_column ? std::vector<std::string>{"t_ns", "roll_deg", "pitch_deg", "yaw_deg", "baro_alt_m", "rx_ns"}
                           : std::vector<std::string>{"t_ns", "roll_deg", "pitch_deg", "yaw_deg", "baro_alt_m"}),
      rx_column_(rx_column) {}

AttitudeSample as_recorded(const AttitudeSample& a) {
  // The same conversions as the writer and parse_telemetry_csv, in the same order.
  return {a.t_ns, as_written(a.roll_rad * kDegPerRad, kAngleDecimals) * kRadPerDeg,
          as_written(a.pitch_rad * kDegPerRad, kAngleDecimals) * kRadPerDeg,
          as_written(a.yaw_rad * kDegPerRad, kAngleDecimals) * kRadPerDeg};
}

HeightSample as_recorded(const HeightSample& h) { return {h.t_ns, as_written(h.height_m, kMetreDecimals)}; }

void TelemetryCsvWriter::write(std::int64_t t_ns, const AttitudeSample* a, const HeightSample* h,
                               std::optional<std::int64_t> rx_ns) {
  csv_.integer(t_ns);
  if (a)
    csv_.fixed(a->roll_rad * kDegPerRad, kAngleDecimals)
        .fixed(a->pitch_rad * kDegPerRad, kAngleDecimals)
        .fixed(a->yaw_rad * kDegPerRad, kAngleDecimals);
  else
    csv_.empty().empty().empty();
  if (h)
    csv_.fixed(h->height_m, kMetreDecimals);
  else
    csv_.empty();
  if (rx_column_) rx_ns ? csv_.integer(*rx_ns) : csv_.empty();
  csv_.end_row();
}

void TelemetryCsvWriter::write_attitude(const AttitudeSample& s) { write(s.t_ns, &s, nullptr); }
void TelemetryCsvWriter::write_height(const HeightSample& s) { write(s.t_ns, nullptr, &s); }

void write_telemetry_csv(const std::string& path, const TelemetryLog& log) {
  TelemetryCsvWriter w(path);
  write_telemetry(w, log);
  w.close();
}

void write_telemetry(TelemetryCsvWriter& w, const TelemetryLog& log) {
  std::size_t ia = 0, ih = 0;
  while (ia < log.attitude.size() || ih < log.height.size()) {
    const AttitudeSample* a = ia < log.attitude.size() ? &log.attitude[ia] : nullptr;
    const HeightSample* h = ih < log.height.size() ? &log.height[ih] : nullptr;
    if (a && h && a->t_ns == h->t_ns) {
      w.write(a->t_ns, a, h);
      ++ia, ++ih;
    } else if (a && (!h || a->t_ns < h->t_ns)) {
      w.write(a->t_ns, a, nullptr);
      ++ia;
    } else {
      w.write(h->t_ns, nullptr, h);
      ++ih;
    }
  }
}

// ------------------------------------------------------------------------------- truth.csv

std::vector<TruthRow> parse_truth_csv(const CsvTable& t) {
  const std::size_t ct = t.require_column("t_ns");
  const bool has_ned = require_group(t, {"north_m", "east_m", "down_m"});
  const bool has_geo = require_group(t, {"lat_deg", "lon_deg", "alt_m"});
  if (!has_ned && !has_geo)
    throw CsvError(t.name() + ": a reference track needs north_m,east_m,down_m and/or lat_deg,lon_deg,alt_m");
  const Col cn = t.find_column("north_m"), ce = t.find_column("east_m"), cd = t.find_column("down_m");
  const Col cla = t.find_column("lat_deg"), clo = t.find_column("lon_deg"), cal = t.find_column("alt_m");
  const Col cy = t.find_column("yaw_deg"), cr = t.find_column("roll_deg"), cp = t.find_column("pitch_deg");
  const Col cv = t.find_column("target_visible");
  const bool has_px = require_group(t, {"target_px_u", "target_px_v"});
  const Col cu = t.find_column("target_px_u"), cvv = t.find_column("target_px_v");
  const Col cs = t.find_column("target_size_px");

  std::vector<TruthRow> rows;
  rows.reserve(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    TruthRow row;
    row.t_ns = t.get_int(r, ct);
    if (r > 0) check_increasing(t, r, ct, rows.back().t_ns, row.t_ns, true);
    if (has_ned) row.uav_ned_m = Eigen::Vector3d(t.get_double(r, *cn), t.get_double(r, *ce), t.get_double(r, *cd));
    if (has_geo) row.geodetic = geometry::GeodeticPoint{t.get_double(r, *cla), t.get_double(r, *clo), t.get_double(r, *cal)};
    if (cy) row.yaw_rad = t.get_double(r, *cy) * kRadPerDeg;
    if (cr) row.roll_rad = t.get_double(r, *cr) * kRadPerDeg;
    if (cp) row.pitch_rad = t.get_double(r, *cp) * kRadPerDeg;
    if (cv) row.target_visible = t.get_bool(r, *cv);
    if (has_px) {
      const auto u = t.get_optional_double(r, *cu);
      const auto v = t.get_optional_double(r, *cvv);
      if (u.has_value() != v.has_value()) t.fail_row(r, "target_px_u and target_px_v must be both present or both empty");
      if (u) row.target_px = Eigen::Vector2d(*u, *v);
    }
    if (cs) row.target_size_px = t.get_optional_double(r, *cs);
    rows.push_back(row);
  }
  return rows;
}

std::vector<TruthRow> read_truth_csv(const std::string& path) { return parse_truth_csv(CsvTable::read_file(path)); }

void write_truth_csv(const std::string& path, const std::vector<TruthRow>& rows) {
  const TruthRow first = rows.empty() ? TruthRow{0, Eigen::Vector3d::Zero(), {}, {}, {}, {}, {}, {}, {}} : rows.front();
  std::vector<std::string> cols{"t_ns"};
  if (first.uav_ned_m) cols.insert(cols.end(), {"north_m", "east_m", "down_m"});
  if (first.yaw_rad) cols.push_back("yaw_deg");
  if (first.geodetic) cols.insert(cols.end(), {"lat_deg", "lon_deg", "alt_m"});
  if (first.roll_rad) cols.push_back("roll_deg");
  if (first.pitch_rad) cols.push_back("pitch_deg");
  if (first.target_visible) cols.push_back("target_visible");
  // The pixel columns exist when any row has them (the target may start outside the view).
  bool any_px = false, any_size = false;
  for (const auto& r : rows) any_px |= r.target_px.has_value(), any_size |= r.target_size_px.has_value();
  if (any_px) cols.insert(cols.end(), {"target_px_u", "target_px_v"});
  if (any_size) cols.push_back("target_size_px");

  CsvWriter w(path, cols);
  for (const auto& r : rows) {
    const auto mismatch = [&](const char* what) {
      throw CsvError(path + ": truth row at t_ns " + std::to_string(r.t_ns) + " differs from the first row in " + what);
    };
    if (r.uav_ned_m.has_value() != first.uav_ned_m.has_value()) mismatch("north/east/down");
    if (r.yaw_rad.has_value() != first.yaw_rad.has_value()) mismatch("yaw");
    if (r.geodetic.has_value() != first.geodetic.has_value()) mismatch("lat/lon/alt");
    if (r.roll_rad.has_value() != first.roll_rad.has_value()) mismatch("roll");
    if (r.pitch_rad.has_value() != first.pitch_rad.has_value()) mismatch("pitch");
    if (r.target_visible.has_value() != first.target_visible.has_value()) mismatch("target_visible");
    w.integer(r.t_ns);
    if (r.uav_ned_m)
      w.fixed(r.uav_ned_m->x(), kMetreDecimals).fixed(r.uav_ned_m->y(), kMetreDecimals).fixed(r.uav_ned_m->z(), kMetreDecimals);
    if (r.yaw_rad) w.fixed(*r.yaw_rad * kDegPerRad, kAngleDecimals);
    if (r.geodetic)
      w.fixed(r.geodetic->lat_deg, kLatLonDecimals).fixed(r.geodetic->lon_deg, kLatLonDecimals).fixed(r.geodetic->alt_m, kMetreDecimals);
    if (r.roll_rad) w.fixed(*r.roll_rad * kDegPerRad, kAngleDecimals);
    if (r.pitch_rad) w.fixed(*r.pitch_rad * kDegPerRad, kAngleDecimals);
    if (r.target_visible) w.integer(*r.target_visible ? 1 : 0);
    if (any_px) {
      if (r.target_px)
        w.fixed(r.target_px->x(), kPixelDecimals).fixed(r.target_px->y(), kPixelDecimals);
      else
        w.empty().empty();
    }
    if (any_size) w.fixed(r.target_size_px, kPixelDecimals);
    w.end_row();
  }
  w.close();
}

// ------------------------------------------------------------------------------- fixes.csv

std::optional<TargetKind> target_kind_from_string(std::string_view s) noexcept {
  for (auto k : {TargetKind::none, TargetKind::big, TargetKind::small})
    if (to_string(k) == s) return k;
  return std::nullopt;
}

std::optional<SearchMode> search_mode_from_string(std::string_view s) noexcept {
  for (auto m : {SearchMode::full, SearchMode::tracking, SearchMode::growing})
    if (to_string(m) == s) return m;
  return std::nullopt;
}

std::optional<FixStatus> fix_status_from_string(std::string_view s) noexcept {
  for (auto st : {FixStatus::ok, FixStatus::no_target, FixStatus::telemetry_missing, FixStatus::telemetry_gap,
                  FixStatus::no_height, FixStatus::geometry, FixStatus::held_too_long, FixStatus::implausible,
                  FixStatus::bad_frame})
    if (to_string(st) == s) return st;
  return std::nullopt;
}

std::optional<HeightSource> height_source_from_string(std::string_view s) noexcept {
  for (auto h : {HeightSource::none, HeightSource::baro, HeightSource::vision})
    if (to_string(h) == s) return h;
  return std::nullopt;
}

namespace {

const std::vector<std::string>& fixes_columns() {
  static const std::vector<std::string> cols{"t_ns",      "valid",   "north_m",   "east_m",        "down_m",
                                             "lat_deg",   "lon_deg", "alt_m",     "yaw_deg",       "sigma_h_m",
                                             "target",    "mode",    "status",    "sigma_v_m",     "sigma_yaw_deg",
                                             "height_m",  "height_source", "score"};
  return cols;
}

template <typename E>
E parse_word(const CsvTable& t, std::size_t r, std::size_t c, std::optional<E> (*parse)(std::string_view) noexcept,
             const char* allowed) {
  if (auto v = parse(t.cell(r, c))) return *v;
  t.fail(r, c, "unknown value '" + std::string(t.cell(r, c)) + "' (expected one of " + allowed + ")");
}

}  // namespace

std::vector<Fix> parse_fixes_csv(const CsvTable& t) {
  const std::size_t ct = t.require_column("t_ns"), cvalid = t.require_column("valid");
  const std::size_t cn = t.require_column("north_m"), ce = t.require_column("east_m"), cd = t.require_column("down_m");
  const std::size_t cla = t.require_column("lat_deg"), clo = t.require_column("lon_deg"), cal = t.require_column("alt_m");
  const std::size_t cy = t.require_column("yaw_deg"), csh = t.require_column("sigma_h_m");
  const std::size_t ctg = t.require_column("target"), cm = t.require_column("mode");
  const Col cst = t.find_column("status"), csv = t.find_column("sigma_v_m"), csy = t.find_column("sigma_yaw_deg");
  const Col ch = t.find_column("height_m"), chs = t.find_column("height_source"), csc = t.find_column("score");
  std::vector<Fix> fixes;
  fixes.reserve(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    Fix f;
    f.t_ns = t.get_int(r, ct);
    if (r > 0) check_increasing(t, r, ct, fixes.back().t_ns, f.t_ns, true);
    f.valid = t.get_bool(r, cvalid);
    f.uav_ned_m = Eigen::Vector3d(t.get_double(r, cn), t.get_double(r, ce), t.get_double(r, cd));
    f.lat_deg = t.get_double(r, cla);
    f.lon_deg = t.get_double(r, clo);
    f.alt_m = t.get_double(r, cal);
    if (auto y = t.get_optional_double(r, cy)) {
      f.yaw_valid = true;
      f.yaw_rad = *y * kRadPerDeg;
    }
    f.sigma_h_m = t.get_double(r, csh);
    f.target = parse_word<TargetKind>(t, r, ctg, &target_kind_from_string, "none, big, small");
    f.mode = parse_word<SearchMode>(t, r, cm, &search_mode_from_string, "full, tracking, growing");
    if (cst)
      f.status = parse_word<FixStatus>(t, r, *cst, &fix_status_from_string,
                                       "ok, no_target, telemetry_missing, telemetry_gap, no_height, geometry, "
                                       "held_too_long, implausible, bad_frame");
    else
      f.status = f.valid ? FixStatus::ok : FixStatus::no_target;
    if (csv) f.sigma_v_m = t.get_double(r, *csv);
    if (csy) f.sigma_yaw_rad = t.get_double(r, *csy) * kRadPerDeg;
    if (ch) f.height_m = t.get_double(r, *ch);
    if (chs) f.height_source = parse_word<HeightSource>(t, r, *chs, &height_source_from_string, "none, baro, vision");
    if (csc) f.score = t.get_double(r, *csc);
    fixes.push_back(f);
  }
  return fixes;
}

std::vector<Fix> read_fixes_csv(const std::string& path) { return parse_fixes_csv(CsvTable::read_file(path)); }

FixesCsvWriter::FixesCsvWriter(const std::string& path) : csv_(path, fixes_columns()) {}

void FixesCsvWriter::write(const Fix& f) {
  csv_.integer(f.t_ns).integer(f.valid ? 1 : 0);
  csv_.fixed(f.uav_ned_m.x(), kMetreDecimals).fixed(f.uav_ned_m.y(), kMetreDecimals).fixed(f.uav_ned_m.z(), kMetreDecimals);
  csv_.fixed(f.lat_deg, kLatLonDecimals).fixed(f.lon_deg, kLatLonDecimals).fixed(f.alt_m, kMetreDecimals);
  if (f.yaw_valid)
    csv_.fixed(f.yaw_rad * kDegPerRad, kAngleDecimals);
  else
    csv_.empty();
  csv_.fixed(f.sigma_h_m, kMetreDecimals).text(to_string(f.target)).text(to_string(f.mode));
  csv_.text(to_string(f.status)).fixed(f.sigma_v_m, kMetreDecimals).fixed(f.sigma_yaw_rad * kDegPerRad, kAngleDecimals);
  csv_.fixed(f.height_m, kMetreDecimals).text(to_string(f.height_source)).fixed(f.score, kScoreDecimals);
  csv_.end_row();
}

void write_fixes_csv(const std::string& path, const std::vector<Fix>& fixes) {
  FixesCsvWriter w(path);
  for (const auto& f : fixes) w.write(f);
  w.close();
}

}  // namespace tvp::recording
