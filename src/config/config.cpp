#include "tvp/config/config.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string_view>

#include <toml++/toml.h>

#include "tvp_default_toml.hpp"  // kDefaultToml: config/tvpd.toml, embedded at build time

namespace tvp::config {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDegToRad = std::numbers::pi / 180.0;

/// Allowed interval of a number key; the text goes into error messages.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  bool contains(double v) const noexcept {
    if (!std::isfinite(v)) return false;
    if (lo_open ? !(v > lo) : !(v >= lo)) return false;
    if (hi_open ? !(v < hi) : !(v <= hi)) return false;
    return true;
  }
  std::string text() const {
    std::ostringstream os;
    os << "a number";
    const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
    if (has_lo && has_hi) {
      os << " in " << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    } else if (has_lo) {
      os << (lo_open ? " > " : " >= ") << lo;
    } else if (has_hi) {
      os << (hi_open ? " < " : " <= ") << hi;
    }
    return os.str();
  }
};
Range at_least(double lo) { return Range{lo, kInf, false, false}; }
Range above(double lo) { return Range{lo, kInf, true, false}; }
Range between(double lo, double hi) { return Range{lo, hi, false, false}; }
Range any_number() { return Range{}; }

std::string describe(const toml::node& n) {
  if (auto s = n.as_string()) return "\"" + s->get() + "\"";
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  std::ostringstream os;
  n.visit([&os](auto&& v) {
    if constexpr (toml::is_value<decltype(v)>) os << v.get();
  });
  if (n.is_boolean()) return n.as_boolean()->get() ? "true" : "false";
  return os.str();
}

struct Context {
  std::string name;  ///< file name used in messages
  std::string base_dir;
  /// "section.key" → the --set text that put it there (such nodes have no source line).
  std::map<std::string, std::string> overridden;

  std::string where(std::string_view section, std::string_view key, const toml::node* n) const {
    std::ostringstream os;
    auto it = overridden.find(std::string(section) + "." + std::string(key));
    if (it != overridden.end()) {
      os << "--set " << it->second << ": ";
    } else if (n != nullptr && n->source().begin.line > 0) {
      os << name << ":" << n->source().begin.line << ": ";
    } else {
      os << name << ": ";
    }
    os << "[" << section << "]";
    if (!key.empty()) os << " " << key;
    os << ": ";
    return os.str();
  }
};

/// Reads the keys of one section, remembering which it knows so that the rest are errors.
class Section {
 public:
  /// parent: the table holding this section; key: its name there; name: as shown in
  /// messages ("outputs.nmea" for a nested table).
  Section(const Context& ctx, const toml::table* parent, std::string name, std::string_view key = {})
      : ctx_(ctx), name_(std::move(name)) {
    if (parent == nullptr) return;
    const toml::node* n = parent->get(key.empty() ? std::string_view(name_) : key);
    if (n == nullptr) return;
    tbl_ = n->as_table();
    if (tbl_ == nullptr) {
      throw ConfigError(ctx_.where(name_, "", n) + "expected a table (section), got " + describe(*n));
    }
  }

  double number(const char* key, double def, const Range& r) {
    known_.emplace_back(key);
    const toml::node* n = find(key);
    if (n == nullptr) {
      return def;
    }
    double v = 0.0;
    if (auto i = n->as_integer()) {
      v = static_cast<double>(i->get());
    } else if (auto f = n->as_floating_point()) {
      v = f->get();
    } else {
      fail(key, n, "expected " + r.text() + ", got " + describe(*n));
    }
    if (!r.contains(v)) fail(key, n, "expected " + r.text() + ", got " + describe(*n));
    return v;
  }

  int integer(const char* key, int def, std::int64_t lo, std::int64_t hi) {
    known_.emplace_back(key);
    const toml::node* n = find(key);
    if (n == nullptr) return def;
    std::ostringstream expect;
    expect << "expected an integer in [" << lo << ", " << hi << "]";
    auto i = n->as_integer();
    if (i == nullptr || i->get() < lo || i->get() > hi) fail(key, n, expect.str() + ", got " + describe(*n));
    return static_cast<int>(i->get());
  }

  bool boolean(const char* key, bool def) {
    known_.emplace_back(key);
    const toml::node* n = find(key);
    if (n == nullptr) return def;
    auto b = n->as_boolean();
    if (b == nullptr) fail(key, n, "expected true or false, got " + describe(*n));
    return b->get();
  }

  std::string string(const char* key, const std::string& def, const std::vector<std::string>& allowed = {}) {
    known_.emplace_back(key);
    const toml::node* n = find(key);
    if (n == nullptr) return def;
    auto s = n->as_string();
    std::string expect = "expected a string";
    if (!allowed.empty()) {
      expect = "expected one of";
      for (const auto& a : allowed) expect += " \"" + a + "\"";
    }
    if (s == nullptr) fail(key, n, expect + ", got " + describe(*n));
    if (!allowed.empty()) {
      bool ok = false;
      for (const auto& a : allowed) ok = ok || a == s->get();
      if (!ok) fail(key, n, expect + ", got " + describe(*n));
    }
    return s->get();
  }

  template <std::size_t N>
  std::array<int, N> int_array(const char* key, const std::array<int, N>& def, std::int64_t lo, std::int64_t hi) {
    known_.emplace_back(key);
    const toml::node* n = find(key);
    if (n == nullptr) return def;
    std::ostringstream expect;
    expect << "expected an array of " << N << " integers in [" << lo << ", " << hi << "]";
    const toml::array* a = n->as_array();
    if (a == nullptr || a->size() != N) fail(key, n, expect.str() + ", got " + describe(*n));
    std::array<int, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      auto v = a->get(i)->as_integer();
      if (v == nullptr || v->get() < lo || v->get() > hi) fail(key, n, expect.str() + ", got " + describe(*n));
      out[i] = static_cast<int>(v->get());
    }
    return out;
  }

  const toml::node* node(const char* key) const { return find(key); }

  /// A nested section ([name.key]); it is a known key of this one.
  Section sub(const char* key) {
    known_.emplace_back(key);
    return Section(ctx_, tbl_, name_ + "." + key, key);
  }

  [[noreturn]] void fail(std::string_view key, const toml::node* n, const std::string& what) const {
    throw ConfigError(ctx_.where(name_, key, n) + what);
  }

  /// Every key not read is unknown: an error (a typo must not silently keep a default).
  void finish() const {
    if (tbl_ == nullptr) return;
    for (auto&& [k, v] : *tbl_) {
      bool known = false;
      for (const auto& kn : known_) known = known || kn == k.str();
      if (!known) {
        std::string list;
        for (const auto& kn : known_) list += (list.empty() ? "" : ", ") + kn;
        fail(k.str(), &v, "unknown key (known keys: " + list + ")");
      }
    }
  }

 private:
  const toml::node* find(const char* key) const { return tbl_ == nullptr ? nullptr : tbl_->get(key); }

  const Context& ctx_;
  std::string name_;
  const toml::table* tbl_ = nullptr;
  std::vector<std::string> known_;
};

const std::vector<std::string> kSections = {"camera",    "mount",  "target",    "survey",      "detector",
                                            "telemetry", "height", "smoothing", "uncertainty", "outputs",
                                            "capture",   "daemon", "logging",   "recording"};
/// Every section a `--set` may name, nested ones included.
const std::vector<std::string> kSetSections = {"camera",    "mount",       "target",  "survey",
                                               "detector",  "telemetry",   "height",  "smoothing",
                                               "uncertainty", "outputs", "outputs.nmea", "outputs.mavlink",
                                               "capture",   "daemon",      "logging", "recording"};

void read_camera(const Context& ctx, const toml::table& root, CameraConfig& c) {
  Section s(ctx, &root, "camera");
  c.calibration_file = s.string("calibration_file", c.calibration_file);
  c.width_px = s.integer("width_px", c.width_px, 1, 100000);
  c.height_px = s.integer("height_px", c.height_px, 1, 100000);
  c.fov_x_deg = s.number("fov_x_deg", c.fov_x_deg, Range{0.0, 180.0, true, true});
  c.fov_y_deg = s.number("fov_y_deg", c.fov_y_deg, Range{0.0, 180.0, false, true});
  c.distortion.k1 = s.number("k1", c.distortion.k1, any_number());
  c.distortion.k2 = s.number("k2", c.distortion.k2, any_number());
  c.distortion.p1 = s.number("p1", c.distortion.p1, any_number());
  c.distortion.p2 = s.number("p2", c.distortion.p2, any_number());
  c.distortion.k3 = s.number("k3", c.distortion.k3, any_number());
  s.finish();

  if (!c.calibration_file.empty()) {
    std::filesystem::path p(c.calibration_file);
    if (p.is_relative() && !ctx.base_dir.empty()) p = std::filesystem::path(ctx.base_dir) / p;
    c.resolved_calibration_path = p.string();
    try {
      c.intrinsics = geometry::CameraModel::from_opencv_file(c.resolved_calibration_path).intrinsics();
    } catch (const std::exception& e) {
      s.fail("calibration_file", s.node("calibration_file"), e.what());
    }
  } else {
    c.resolved_calibration_path.clear();
    try {
      geometry::Intrinsics k = geometry::CameraModel::from_fov(c.width_px, c.height_px, c.fov_x_deg * kDegToRad,
                                                               c.fov_y_deg * kDegToRad)
                                   .intrinsics();
      k.distortion = c.distortion;
      c.intrinsics = k;
    } catch (const std::exception& e) {
      s.fail("", nullptr, e.what());
    }
  }
}

void read_mount(const Context& ctx, const toml::table& root, MountConfig& m) {
  Section s(ctx, &root, "mount");
  // Misalignment beyond a few degrees means the default mount is wrong, not misaligned.
  const Range small_angle = between(-45.0, 45.0);
  m.roll_deg = s.number("roll_deg", m.roll_deg, small_angle);
  m.pitch_deg = s.number("pitch_deg", m.pitch_deg, small_angle);
  m.yaw_deg = s.number("yaw_deg", m.yaw_deg, between(-180.0, 180.0));
  const Range arm = between(-10.0, 10.0);
  m.lever_arm_x_m = s.number("lever_arm_x_m", m.lever_arm_x_m, arm);
  m.lever_arm_y_m = s.number("lever_arm_y_m", m.lever_arm_y_m, arm);
  m.lever_arm_z_m = s.number("lever_arm_z_m", m.lever_arm_z_m, arm);
  s.finish();
}

void read_target(const Context& ctx, const toml::table& root, target::TargetSpec& t) {
  Section s(ctx, &root, "target");
  t.big_size_m = s.number("big_size_m", t.big_size_m, above(0.0));
  t.small_size_m = s.number("small_size_m", t.small_size_m, above(0.0));
  s.finish();
  try {
    target::validate(t);
  } catch (const std::invalid_argument& e) {
    s.fail("", s.node("small_size_m"), e.what());
  }
}

void read_survey(const Context& ctx, const toml::table& root, SurveyConfig& v) {
  Section s(ctx, &root, "survey");
  v.lat_deg = s.number("lat_deg", v.lat_deg, between(-90.0, 90.0));
  v.lon_deg = s.number("lon_deg", v.lon_deg, between(-180.0, 180.0));
  v.alt_m = s.number("alt_m", v.alt_m, between(-1000.0, 10000.0));
  v.heading_deg = s.number("heading_deg", v.heading_deg, between(-360.0, 360.0));
  s.finish();
}

void read_telemetry(const Context& ctx, const toml::table& root, TelemetryConfig& t) {
  Section s(ctx, &root, "telemetry");
  t.max_gap_ms = s.number("max_gap_ms", t.max_gap_ms, above(0.0));
  t.latency_ms = s.number("latency_ms", t.latency_ms, between(-1000.0, 1000.0));
  t.yaw_source = s.string("yaw_source", t.yaw_source, {"vision", "telemetry"});
  t.attitude_mode = s.string("attitude_mode", t.attitude_mode, {"interpolate", "latest"});
  s.finish();
}

void read_height(const Context& ctx, const toml::table& root, HeightConfig& h) {
  Section s(ctx, &root, "height");
  h.vision_below_m = s.number("vision_below_m", h.vision_below_m, at_least(0.0));
  h.vision_min_size_px = s.number("vision_min_size_px", h.vision_min_size_px, above(0.0));
  h.baro_stale_ms = s.number("baro_stale_ms", h.baro_stale_ms, above(0.0));
  s.finish();
}

void read_smoothing(const Context& ctx, const toml::table& root, SmoothingConfig& m) {
  Section s(ctx, &root, "smoothing");
  m.step_h_m = s.number("step_h_m", m.step_h_m, above(0.0));
  m.step_v_m = s.number("step_v_m", m.step_v_m, above(0.0));
  m.step_yaw_deg = s.number("step_yaw_deg", m.step_yaw_deg, Range{0.0, 180.0, true, false});
  m.reset_after_loss_s = s.number("reset_after_loss_s", m.reset_after_loss_s, at_least(0.0));
  m.hold_s = s.number("hold_s", m.hold_s, at_least(0.0));
  m.max_speed_m_s = s.number("max_speed_m_s", m.max_speed_m_s, above(0.0));
  m.gate_margin_m = s.number("gate_margin_m", m.gate_margin_m, at_least(0.0));
  m.confirm_frames = s.integer("confirm_frames", m.confirm_frames, 1, 1000);
  m.acquire_frames = s.integer("acquire_frames", m.acquire_frames, 1, 1000);
  s.finish();
}

void read_uncertainty(const Context& ctx, const toml::table& root, UncertaintyConfig& u) {
  Section s(ctx, &root, "uncertainty");
  u.attitude_deg = s.number("attitude_deg", u.attitude_deg, at_least(0.0));
  u.yaw_deg = s.number("yaw_deg", u.yaw_deg, at_least(0.0));
  u.mount_deg = s.number("mount_deg", u.mount_deg, at_least(0.0));
  u.pixel_px = s.number("pixel_px", u.pixel_px, at_least(0.0));
  u.baro_floor_m = s.number("baro_floor_m", u.baro_floor_m, at_least(0.0));
  u.baro_fraction = s.number("baro_fraction", u.baro_fraction, at_least(0.0));
  u.size_px = s.number("size_px", u.size_px, at_least(0.0));
  u.target_angle_deg_px = s.number("target_angle_deg_px", u.target_angle_deg_px, at_least(0.0));
  s.finish();
}

void read_detector(const Context& ctx, const toml::table& root, const geometry::Intrinsics& camera,
                   detector::DetectorParams& d) {
  Section s(ctx, &root, "detector");
  const std::string mode = s.string("threshold_mode",
                                    d.threshold_mode == detector::ThresholdMode::otsu      ? "otsu"
                                    : d.threshold_mode == detector::ThresholdMode::learned ? "learned"
                                                                                           : "adaptive",
                                    {"adaptive", "otsu", "learned"});
  d.threshold_mode = mode == "otsu"      ? detector::ThresholdMode::otsu
                     : mode == "learned" ? detector::ThresholdMode::learned
                                         : detector::ThresholdMode::adaptive;
  d.decimate = s.integer("decimate", d.decimate, 1, 8);
  if (d.decimate != 1 && d.decimate != 2 && d.decimate != 4 && d.decimate != 8) {
    s.fail("decimate", s.node("decimate"), "expected 1, 2, 4 or 8, got " + std::to_string(d.decimate));
  }
  d.tile_px = s.integer("tile_px", d.tile_px, 2, 256);
  d.reach_tiles = s.int_array("reach_tiles", d.reach_tiles, 1, 256);
  d.min_contrast_dn = s.integer("min_contrast_dn", d.min_contrast_dn, 1, 255);
  d.threshold_fraction = s.number("threshold_fraction", d.threshold_fraction, Range{0.0, 1.0, true, true});
  d.dark_margin_dn = s.integer("dark_margin_dn", d.dark_margin_dn, 0, 255);
  d.min_size_px = s.number("min_size_px", d.min_size_px, above(0.0));
  d.max_size_px = s.number("max_size_px", d.max_size_px, at_least(0.0));
  d.max_aspect = s.number("max_aspect", d.max_aspect, at_least(1.0));
  d.min_fill = s.number("min_fill", d.min_fill, between(0.0, 1.0));
  d.max_fill = s.number("max_fill", d.max_fill, between(0.0, 1.0));
  d.min_depth_dn = s.number("min_depth_dn", d.min_depth_dn, between(0.0, 255.0));
  d.max_candidates = s.integer("max_candidates", d.max_candidates, 1, 100000);
  d.template_px = s.integer("template_px", d.template_px, 8, 256);
  d.angle_step_deg = s.number("angle_step_deg", d.angle_step_deg, Range{0.0, 90.0, true, false});
  d.coarse_step_deg = s.number("coarse_step_deg", d.coarse_step_deg, Range{0.0, 90.0, true, false});
  d.template_blur_px = s.number("template_blur_px", d.template_blur_px, at_least(0.0));
  d.min_score = s.number("min_score", d.min_score, between(-1.0, 1.0));
  d.min_target_contrast_dn = s.integer("min_target_contrast_dn", d.min_target_contrast_dn, 0, 255);
  d.full_res_seed_below_px = s.number("full_res_seed_below_px", d.full_res_seed_below_px, at_least(0.0));
  d.homography_min_px = s.number("homography_min_px", d.homography_min_px, at_least(0.0));
  d.edge_samples = s.integer("edge_samples", d.edge_samples, 1, 1000);
  d.refine_iterations = s.integer("refine_iterations", d.refine_iterations, 0, 100);
  d.track_roi_scale = s.number("track_roi_scale", d.track_roi_scale, above(0.0));
  d.track_motion_gain = s.number("track_motion_gain", d.track_motion_gain, at_least(0.0));
  d.track_min_dec_px = s.integer("track_min_dec_px", d.track_min_dec_px, 1, 10000);
  d.max_track_decimate = s.integer("max_track_decimate", d.max_track_decimate, 1, 64);
  d.track_size_tolerance = s.number("track_size_tolerance", d.track_size_tolerance, at_least(1.0));
  d.grow_factor = s.number("grow_factor", d.grow_factor, above(1.0));
  d.thresh_val_px2_per_m = s.number("thresh_val_px2_per_m", d.thresh_val_px2_per_m, above(0.0));
  d.switch_hysteresis = s.number("switch_hysteresis", d.switch_hysteresis, Range{0.0, 1.0, false, true});
  d.size_height_tolerance = s.number("size_height_tolerance", d.size_height_tolerance, at_least(0.0));
  d.border_margin_px = s.number("border_margin_px", d.border_margin_px, at_least(0.0));
  s.finish();
  if (d.min_fill > d.max_fill) s.fail("min_fill", s.node("min_fill"), "must not exceed max_fill");
  // eq. 6 compares sizes with heights through the focal length: the camera's, not a key.
  d.fx_px = camera.fx_px;
}

/// A MAVLink message rate, Hz; a stream is sent once per fix at most, so the camera's frame
/// rate caps it in practice.
Range rate_range() { return Range{0.0, 100.0, true, false}; }

std::uint8_t mavlink_id(Section& s, const char* key, std::uint8_t def) {
  return static_cast<std::uint8_t>(s.integer(key, def, 1, 255));
}

/// `device`, `baud`, `rtscts` of a serial line (the daemon opens it; a replay only checks it).
void read_port(Section& s, serial::SerialConfig& port) {
  port.device = s.string("device", port.device);
  port.baud = s.integer("baud", port.baud, 50, 4'000'000);
  if (!serial::baud_supported(port.baud))
    s.fail("baud", s.node("baud"), std::to_string(port.baud) + " is not a standard rate (9600, 57600, 115200, 230400, "
                                                              "460800, 921600, …)");
  port.rtscts = s.boolean("rtscts", port.rtscts);
}

std::string describe_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void read_outputs(const Context& ctx, const toml::table& root, output::OutputsConfig& o) {
  Section s(ctx, &root, "outputs");
  constexpr double kNsPerMs = 1e6;
  o.utc.max_slew_ppm = s.number("utc_slew_ppm", o.utc.max_slew_ppm, Range{0.0, 100000.0, true, false});
  o.utc.system_clock_max_error_ns = static_cast<std::int64_t>(
      s.number("utc_system_clock_max_error_ms", static_cast<double>(o.utc.system_clock_max_error_ns) / kNsPerMs,
               above(0.0)) *
      kNsPerMs);

  Section n = s.sub("nmea");
  o.nmea = n.boolean("enabled", o.nmea);
  link::NmeaConfig& nc = o.nmea_config;
  nc.talker = n.string("talker", nc.talker);
  const bool talker_ok = nc.talker.size() == 2 && std::all_of(nc.talker.begin(), nc.talker.end(),
                                                               [](char ch) { return ch >= 'A' && ch <= 'Z'; });
  if (!talker_ok) n.fail("talker", n.node("talker"), "expected two capital letters (GP, GN), got \"" + nc.talker + "\"");
  nc.rate_hz = n.number("rate_hz", nc.rate_hz, between(1.0, 20.0));
  nc.gga = n.boolean("gga", nc.gga);
  nc.rmc = n.boolean("rmc", nc.rmc);
  nc.vtg = n.boolean("vtg", nc.vtg);
  nc.gsa = n.boolean("gsa", nc.gsa);
  nc.gst = n.boolean("gst", nc.gst);
  nc.hdt = n.boolean("hdt", nc.hdt);
  nc.zda = n.boolean("zda", nc.zda);
  nc.satellites = n.integer("satellites", nc.satellites, 0, 99);
  nc.fix_quality = n.integer("fix_quality", nc.fix_quality, 1, 8);
  nc.geoid_separation_m = n.number("geoid_separation_m", nc.geoid_separation_m, between(-200.0, 200.0));
  nc.uere_m = n.number("uere_m", nc.uere_m, above(0.0));
  nc.velocity.tau_s = n.number("velocity_tau_s", nc.velocity.tau_s, at_least(0.0));
  nc.velocity.max_gap_s = n.number("velocity_max_gap_s", nc.velocity.max_gap_s, above(0.0));
  read_port(n, o.nmea_port);
  n.finish();
  // Combinations a flight controller would silently drop (src/link/README.md).
  if (!nc.gga) n.fail("gga", n.node("gga"), "must be true: PX4 takes the fix type only from GGA, ArduPilot needs GGA for a fix");
  if (!nc.rmc) n.fail("rmc", n.node("rmc"), "must be true: ArduPilot needs RMC for a fix and takes the date from it");
  if (nc.hdt && nc.rate_hz < link::kNmeaMinHdtRateHz) {
    // Point at hdt if the file sets it, else at rate_hz (hdt is on by default).
    const char* key = n.node("hdt") ? "hdt" : "rate_hz";
    n.fail(key, n.node(key),
           "hdt = true needs rate_hz >= 4, got rate_hz = " + describe_number(nc.rate_hz) +
               ": ArduPilot drops the GPS yaw when the last HDT is more than 300 ms older than a fix, so below "
               "4 Hz one lost HDT loses the heading; raise rate_hz or set hdt = false");
  }
  try {
    link::validate(nc);
  } catch (const std::invalid_argument& e) {
    n.fail("", nullptr, e.what());
  }

  Section m = s.sub("mavlink");
  o.mavlink = m.boolean("enabled", o.mavlink);
  link::MavlinkConfig& mc = o.mavlink_config;
  mc.system_id = mavlink_id(m, "system_id", mc.system_id);
  mc.component_id = mavlink_id(m, "component_id", mc.component_id);
  mc.fc_system_id = mavlink_id(m, "fc_system_id", mc.fc_system_id);
  mc.fc_component_id = mavlink_id(m, "fc_component_id", mc.fc_component_id);
  mc.heartbeat = m.boolean("heartbeat", mc.heartbeat);
  mc.heartbeat_rate_hz = m.number("heartbeat_rate_hz", mc.heartbeat_rate_hz, rate_range());
  mc.gps_input = m.boolean("gps_input", mc.gps_input);
  mc.gps_input_rate_hz = m.number("gps_input_rate_hz", mc.gps_input_rate_hz, rate_range());
  mc.vision_position = m.boolean("vision_position", mc.vision_position);
  mc.vision_position_rate_hz = m.number("vision_position_rate_hz", mc.vision_position_rate_hz, rate_range());
  mc.landing_target = m.boolean("landing_target", mc.landing_target);
  mc.landing_target_rate_hz = m.number("landing_target_rate_hz", mc.landing_target_rate_hz, rate_range());
  const std::string lt = m.string("landing_target_mode",
                                  mc.landing_target_mode == link::LandingTargetMode::px4_local_ned ? "px4_local_ned"
                                                                                                   : "ardupilot_body_frd",
                                  {"ardupilot_body_frd", "px4_local_ned"});
  mc.landing_target_mode =
      lt == "px4_local_ned" ? link::LandingTargetMode::px4_local_ned : link::LandingTargetMode::ardupilot_body_frd;
  mc.gps_id = static_cast<std::uint8_t>(m.integer("gps_id", mc.gps_id, 0, 255));
  mc.satellites = m.integer("satellites", mc.satellites, 0, 255);
  mc.geoid_separation_m = m.number("geoid_separation_m", mc.geoid_separation_m, between(-200.0, 200.0));
  mc.uere_m = m.number("uere_m", mc.uere_m, above(0.0));
  mc.gps_leap_seconds = m.integer("gps_leap_seconds", mc.gps_leap_seconds, 0, 100);
  mc.send_velocity = m.boolean("send_velocity", mc.send_velocity);
  mc.velocity.tau_s = m.number("velocity_tau_s", mc.velocity.tau_s, at_least(0.0));
  mc.velocity.max_gap_s = m.number("velocity_max_gap_s", mc.velocity.max_gap_s, above(0.0));
  mc.unmeasured_angle_variance_rad2 =
      m.number("unmeasured_angle_variance_rad2", mc.unmeasured_angle_variance_rad2, above(0.0));
  mc.time_sync.max_rtt_ns = static_cast<std::int64_t>(
      m.number("timesync_max_rtt_ms", static_cast<double>(mc.time_sync.max_rtt_ns) / kNsPerMs, above(0.0)) * kNsPerMs);
  mc.time_sync.reset_threshold_ns = static_cast<std::int64_t>(
      m.number("timesync_reset_threshold_ms", static_cast<double>(mc.time_sync.reset_threshold_ns) / kNsPerMs,
               above(0.0)) *
      kNsPerMs);
  mc.time_sync.reset_after_samples =
      m.integer("timesync_reset_after_samples", mc.time_sync.reset_after_samples, 1, 1000);
  mc.time_sync.one_way_window_ns = static_cast<std::int64_t>(
      m.number("timesync_window_ms", static_cast<double>(mc.time_sync.one_way_window_ns) / kNsPerMs, above(0.0)) *
      kNsPerMs);
  read_port(m, o.mavlink_port);
  m.finish();
  try {
    link::validate(mc);
  } catch (const std::invalid_argument& e) {
    m.fail("", nullptr, e.what());
  }
  s.finish();
  try {
    link::validate(o.utc);
  } catch (const std::invalid_argument& e) {
    s.fail("", nullptr, e.what());
  }
  // The line budgets and ArduPilot's 150 ms window, from the encoders' worst-case sizes.
  if (auto p = output::check_lines(o)) {
    Section& sec = p->section == "outputs.nmea" ? n : m;
    sec.fail(p->key, sec.node(p->key.c_str()), p->message);
  }
}

/// [capture] (tvp/capture/params.hpp). Self-contained: the keys, then the size against
/// [camera], then CaptureParams' own consistency check, each error naming its key.
void read_capture(const Context& ctx, const toml::table& root, const geometry::Intrinsics& camera,
                  capture::CaptureParams& c) {
  namespace cap = tvp::capture;
  Section s(ctx, &root, "capture");
  c.source = *cap::source_kind_from_string(
      s.string("source", std::string(cap::to_string(c.source)), {"v4l2", "libcamera", "file"}));
  c.device = s.string("device", c.device);
  c.pixel_format = *cap::pixel_format_from_string(s.string(
      "pixel_format", std::string(cap::to_string(c.pixel_format)), {"auto", "grey", "nv12", "nv16", "yuv420", "yuyv", "uyvy"}));
  // 0 (the default) = [camera]'s size.
  c.width_px = s.integer("width_px", 0, 0, 100000);
  c.height_px = s.integer("height_px", 0, 0, 100000);
  c.fps = s.number("fps", c.fps, between(0.0, 1000.0));
  constexpr int kMaxExposureUs = 10'000'000;  // 10 s: beyond any video exposure
  c.exposure_us = s.integer("exposure_us", c.exposure_us, 0, kMaxExposureUs);
  c.max_exposure_us = s.integer("max_exposure_us", c.max_exposure_us, 0, kMaxExposureUs);
  c.gain = s.number("gain", c.gain, at_least(0.0));
  c.buffers = s.integer("buffers", c.buffers, cap::kMinBuffers, cap::kMaxBuffers);
  c.stall_timeout_ms = s.integer("stall_timeout_ms", c.stall_timeout_ms, 1, 600'000);
  c.readout_us = s.integer("readout_us", c.readout_us, 0, 1'000'000);
  c.file_pace = *cap::file_pace_from_string(s.string("file_pace", std::string(cap::to_string(c.file_pace)),
                                                     {"realtime", "fast"}));
  s.finish();

  // The pipeline's camera model is for one image size: the frames must have it.
  if (c.width_px == 0 && c.height_px == 0) {
    c.width_px = camera.width_px;
    c.height_px = camera.height_px;
  } else if (c.width_px != camera.width_px || c.height_px != camera.height_px) {
    const char* key = c.width_px != camera.width_px ? "width_px" : "height_px";
    s.fail(key, s.node(key),
           std::to_string(c.width_px) + "x" + std::to_string(c.height_px) + " disagrees with [camera] " +
               std::to_string(camera.width_px) + "x" + std::to_string(camera.height_px) +
               " (set both, or leave [capture] width_px/height_px at 0)");
  }
  if (c.source == cap::SourceKind::file && !c.device.empty()) {
    std::filesystem::path p(c.device);
    if (p.is_relative() && !ctx.base_dir.empty()) c.device = (std::filesystem::path(ctx.base_dir) / p).string();
  }
  if (const auto e = cap::validate(c)) s.fail(e->key, s.node(e->key.c_str()), e->message);
}

/// [daemon] (tvp/daemon/params.hpp): the keys, then DaemonParams' own check naming the key.
void read_daemon(const Context& ctx, const toml::table& root, daemon::DaemonParams& d) {
  Section s(ctx, &root, "daemon");
  d.ready_timeout_s = s.number("ready_timeout_s", d.ready_timeout_s, Range{0.0, 600.0, true, false});
  d.telemetry_wait_ms = s.number("telemetry_wait_ms", d.telemetry_wait_ms, between(0.0, 1000.0));
  d.target_lost_s = s.number("target_lost_s", d.target_lost_s, Range{0.0, 3600.0, true, false});
  d.telemetry_stale_ms = s.number("telemetry_stale_ms", d.telemetry_stale_ms, Range{0.0, 60000.0, true, false});
  d.statustext = s.boolean("statustext", d.statustext);
  d.file_clock = s.string("file_clock", std::string(daemon::to_string(d.file_clock)), {"start", "fc"}) == "fc"
                     ? daemon::FileClock::fc
                     : daemon::FileClock::start;
  s.finish();
  if (const auto e = daemon::validate(d)) s.fail(e->key, s.node(e->key.c_str()), e->message);
}

/// [logging]: one level for everything, and a level per category ("" = the general one).
void read_logging(const Context& ctx, const toml::table& root, daemon::LoggingParams& l) {
  Section s(ctx, &root, "logging");
  const std::vector<std::string> levels(daemon::kLogLevelNames.begin(), daemon::kLogLevelNames.end());
  l.level = *daemon::log_level_from_string(s.string("level", std::string(daemon::to_string(l.level)), levels));
  std::vector<std::string> or_inherit = levels;
  or_inherit.insert(or_inherit.begin(), "");
  for (std::size_t c = 1; c < daemon::kLogCategoryNames.size(); ++c) {  // "daemon" is `level` itself
    const std::string key(daemon::kLogCategoryNames[c]);
    const std::optional<daemon::LogLevel> def = l.category[c];
    const std::string v = s.string(key.c_str(), def ? std::string(daemon::to_string(*def)) : "", or_inherit);
    l.category[c] = v.empty() ? std::nullopt : daemon::log_level_from_string(v);
  }
  s.finish();
}

/// [recording]: the format's keys (tvp/recording/params.hpp), then the daemon's
/// (tvp/daemon/params.hpp), one section; each set checked by its own validate().
void read_recording(const Context& ctx, const toml::table& root, recording::RecordingParams& r,
                    daemon::RecorderParams& d) {
  Section s(ctx, &root, "recording");
  const std::string mode = s.string("mode", recording::to_string(r.mode), {"region", "ffv1", "h264", "h265", "png"});
  recording::recording_mode_from_string(mode, r.mode);
  r.bitrate_kbps = s.integer("bitrate_kbps", r.bitrate_kbps, recording::kMinBitrateKbps, recording::kMaxBitrateKbps);
  r.keyframe_interval_s = s.number("keyframe_interval_s", r.keyframe_interval_s,
                                   between(recording::kMinKeyframeIntervalS, recording::kMaxKeyframeIntervalS));
  r.encoder = s.string("encoder", r.encoder);
  d.enabled = s.boolean("enabled", d.enabled);
  d.directory = s.string("directory", d.directory);
  d.split_mb = s.number("split_mb", d.split_mb, between(1.0, 1'000'000.0));
  d.min_free_mb = s.number("min_free_mb", d.min_free_mb, between(0.0, 1'000'000.0));
  d.queue_frames = s.integer("queue_frames", d.queue_frames, 1, 64);
  s.finish();
  if (const auto e = recording::validate(r)) s.fail(e->key, s.node(e->key.c_str()), e->message);
  if (const auto e = daemon::validate(d)) s.fail(e->key, s.node(e->key.c_str()), e->message);
  std::filesystem::path p(d.directory);
  if (!d.directory.empty() && p.is_relative() && !ctx.base_dir.empty())
    d.directory = (std::filesystem::path(ctx.base_dir) / p).string();
}

void apply_overrides(Context& ctx, toml::table& root, const std::vector<Override>& overrides) {
  for (const Override& o : overrides) {
    const std::string text = o.section + "." + o.key + "=" + o.value;
    bool known_section = false;
    for (const auto& s : kSetSections) known_section = known_section || s == o.section;
    if (!known_section) {
      std::string list;
      for (const auto& s : kSetSections) list += (list.empty() ? "" : ", ") + s;
      throw ConfigError("--set " + text + ": unknown section [" + o.section + "] (known: " + list + ")");
    }
    // Walk (and create) the tables of a dotted section name.
    toml::table* tbl = &root;
    std::string_view rest = o.section;
    while (!rest.empty()) {
      const auto dot = rest.find('.');
      const std::string part(rest.substr(0, dot));
      rest = dot == std::string_view::npos ? std::string_view{} : rest.substr(dot + 1);
      if (tbl->get(part) == nullptr) tbl->insert_or_assign(part, toml::table{});
      tbl = tbl->get(part)->as_table();
      if (tbl == nullptr) throw ConfigError("--set " + text + ": [" + o.section + "] is not a table in " + ctx.name);
    }
    // The value is TOML; a bare word that is not TOML (yaw_source=vision) is a string.
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + o.value);
    } catch (const toml::parse_error&) {
      parsed = toml::table{};
      parsed.insert_or_assign("v", o.value);
    }
    tbl->insert_or_assign(o.key, std::move(*parsed.get("v")));
    ctx.overridden[o.section + "." + o.key] = text;
  }
}

Config from_table(Context& ctx, toml::table& root, const std::vector<Override>& overrides) {
  apply_overrides(ctx, root, overrides);
  for (auto&& [k, v] : root) {
    bool known = false;
    for (const auto& s : kSections) known = known || s == k.str();
    if (!known) {
      std::string list;
      for (const auto& s : kSections) list += (list.empty() ? "" : ", ") + s;
      std::ostringstream os;
      os << ctx.name << ":" << v.source().begin.line << ": unknown section or key \"" << k.str()
         << "\" (known sections: " << list << ")";
      throw ConfigError(os.str());
    }
  }
  Config cfg = defaults();
  cfg.path = ctx.name;
  read_camera(ctx, root, cfg.camera);
  read_mount(ctx, root, cfg.mount);
  read_target(ctx, root, cfg.target);
  read_survey(ctx, root, cfg.survey);
  read_detector(ctx, root, cfg.camera.intrinsics, cfg.detector);
  read_telemetry(ctx, root, cfg.telemetry);
  read_height(ctx, root, cfg.height);
  read_smoothing(ctx, root, cfg.smoothing);
  read_uncertainty(ctx, root, cfg.uncertainty);
  read_outputs(ctx, root, cfg.outputs);
  read_capture(ctx, root, cfg.camera.intrinsics, cfg.capture);
  read_daemon(ctx, root, cfg.daemon);
  read_logging(ctx, root, cfg.logging);
  read_recording(ctx, root, cfg.recording, cfg.recorder);
  return cfg;
}

toml::table parse_toml(const std::string& text, const std::string& name) {
  try {
    return toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
}

Config parse_text(const std::string& text, const std::string& name, const std::string& base_dir,
                  const std::vector<Override>& overrides) {
  Context ctx{name, base_dir, {}};
  toml::table root = parse_toml(text, name);
  return from_table(ctx, root, overrides);
}

/// Every value of `from` replaces the same key's in `into` (tables merged key by key).
void overlay(toml::table& into, const toml::table& from) {
  for (auto&& [k, v] : from) {
    toml::node* have = into.get(k.str());
    if (v.is_table() && have != nullptr && have->is_table()) {
      overlay(*have->as_table(), *v.as_table());
    } else {
      into.insert_or_assign(k.str(), v);
    }
  }
}

}  // namespace

Override Override::parse(const std::string& text) {
  const auto eq = text.find('=');
  // The key is after the last dot before '=' (sections may be nested: outputs.nmea.rate_hz).
  const auto dot = eq == std::string::npos ? std::string::npos : text.rfind('.', eq);
  if (eq == std::string::npos || dot == std::string::npos || dot > eq || dot == 0 || dot + 1 == eq) {
    throw ConfigError("--set " + text + ": expected section.key=value (e.g. smoothing.step_h_m=0.2)");
  }
  auto trim = [](std::string s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  };
  Override o;
  o.section = trim(text.substr(0, dot));
  o.key = trim(text.substr(dot + 1, eq - dot - 1));
  o.value = trim(text.substr(eq + 1));
  if (o.value.empty()) throw ConfigError("--set " + text + ": empty value");
  return o;
}

Config defaults() {
  Config cfg;
  cfg.camera.intrinsics = geometry::CameraModel::from_fov(cfg.camera.width_px, cfg.camera.height_px,
                                                          cfg.camera.fov_x_deg * kDegToRad,
                                                          cfg.camera.fov_y_deg * kDegToRad)
                              .intrinsics();
  cfg.detector.fx_px = cfg.camera.intrinsics.fx_px;
  cfg.capture.width_px = cfg.camera.width_px;
  cfg.capture.height_px = cfg.camera.height_px;
  return cfg;
}

std::string_view default_toml() noexcept { return kDefaultToml; }

std::string effective_toml(const std::string& text, const std::string& name, const std::string& base_dir,
                           const std::vector<Override>& overrides) {
  parse_text(text, name, base_dir, overrides);  // the file must load: its errors name its own lines
  Context ctx{name, base_dir, {}};
  toml::table user = parse_toml(text, name);
  apply_overrides(ctx, user, overrides);
  toml::table all = parse_toml(std::string(kDefaultToml), "config/tvpd.toml (built in)");
  overlay(all, user);
  std::ostringstream os;
  os << "# The effective configuration of " << (name.empty() ? "the defaults" : name)
     << ": every key, the file's values and --set overrides in place of the defaults.\n"
     << "# Key by key documentation: config/tvpd.toml.\n\n"
     << all << "\n";
  return os.str();
}

Config load_string(const std::string& text, const std::string& name, const std::string& base_dir,
                   const std::vector<Override>& overrides) {
  return parse_text(text, name, base_dir, overrides);
}

Config load_file(const std::string& path, const std::vector<Override>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the configuration file");
  std::ostringstream ss;
  ss << in.rdbuf();
  const std::string base = std::filesystem::path(path).parent_path().string();
  Config cfg = parse_text(ss.str(), path, base, overrides);
  cfg.path = path;
  return cfg;
}

geometry::CameraModel to_camera(const Config& cfg) { return geometry::CameraModel(cfg.camera.intrinsics); }

geometry::Mount to_mount(const Config& cfg) {
  geometry::Mount m;
  m.misalignment.roll_rad = cfg.mount.roll_deg * kDegToRad;
  m.misalignment.pitch_rad = cfg.mount.pitch_deg * kDegToRad;
  m.misalignment.yaw_rad = cfg.mount.yaw_deg * kDegToRad;
  m.lever_arm_b_m = Eigen::Vector3d(cfg.mount.lever_arm_x_m, cfg.mount.lever_arm_y_m, cfg.mount.lever_arm_z_m);
  return m;
}

geometry::GeodeticPoint to_survey_point(const Config& cfg) {
  return geometry::GeodeticPoint{cfg.survey.lat_deg, cfg.survey.lon_deg, cfg.survey.alt_m};
}

double survey_heading_rad(const Config& cfg) { return geometry::wrap_pi(cfg.survey.heading_deg * kDegToRad); }

link::GeoPoint to_origin(const Config& cfg) {
  return link::GeoPoint{cfg.survey.lat_deg, cfg.survey.lon_deg, cfg.survey.alt_m};
}

geometry::ErrorSources to_error_sources(const Config& cfg) {
  geometry::ErrorSources e;
  e.attitude_rad = cfg.uncertainty.attitude_deg * kDegToRad;
  e.yaw_rad = cfg.uncertainty.yaw_deg * kDegToRad;
  e.mount_rad = cfg.uncertainty.mount_deg * kDegToRad;
  e.pixel_px = cfg.uncertainty.pixel_px;
  e.height_m = 0.0;  // per fix, from the height source (pipeline)
  return e;
}

}  // namespace tvp::config
