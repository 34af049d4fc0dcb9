#include "tvp/config/config.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>

#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>

namespace tvp::config {
namespace {

std::string error_of(const std::string& text, const std::vector<Override>& overrides = {}) {
  try {
    (void)load_string(text, "t.toml", "", overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Config, ShippedFileLoadsAndMatchesTheDefaults) {
  const Config c = load_file(TVP_SOURCE_DIR "/config/tvpd.toml");
  const Config d = defaults();
  EXPECT_EQ(c.camera.width_px, d.camera.width_px);
  EXPECT_EQ(c.camera.height_px, d.camera.height_px);
  EXPECT_DOUBLE_EQ(c.camera.intrinsics.fx_px, d.camera.intrinsics.fx_px);
  EXPECT_DOUBLE_EQ(c.target.big_size_m, d.target.big_size_m);
  EXPECT_DOUBLE_EQ(c.target.small_size_m, d.target.small_size_m);
  EXPECT_DOUBLE_EQ(c.smoothing.step_h_m, 0.4);
  EXPECT_DOUBLE_EQ(c.smoothing.step_yaw_deg, 3.0);
  EXPECT_DOUBLE_EQ(c.height.vision_below_m, 40.0);
  EXPECT_EQ(c.telemetry.yaw_source, d.telemetry.yaw_source);
  EXPECT_EQ(c.telemetry.attitude_mode, d.telemetry.attitude_mode);
  EXPECT_DOUBLE_EQ(c.telemetry.max_gap_ms, d.telemetry.max_gap_ms);
  EXPECT_DOUBLE_EQ(c.uncertainty.baro_fraction, d.uncertainty.baro_fraction);
  // The detector section documents the detector's own defaults.
  const detector::DetectorParams dp;
#define TVP_SAME(field) EXPECT_EQ(c.detector.field, dp.field) << #field
  TVP_SAME(threshold_mode);
  TVP_SAME(decimate);
  TVP_SAME(tile_px);
  TVP_SAME(reach_tiles);
  TVP_SAME(min_contrast_dn);
  TVP_SAME(threshold_fraction);
  TVP_SAME(dark_margin_dn);
  TVP_SAME(min_size_px);
  TVP_SAME(max_size_px);
  TVP_SAME(max_aspect);
  TVP_SAME(min_fill);
  TVP_SAME(max_fill);
  TVP_SAME(min_depth_dn);
  TVP_SAME(max_candidates);
  TVP_SAME(template_px);
  TVP_SAME(angle_step_deg);
  TVP_SAME(coarse_step_deg);
  TVP_SAME(template_blur_px);
  TVP_SAME(min_score);
  TVP_SAME(min_target_contrast_dn);
  TVP_SAME(full_res_seed_below_px);
  TVP_SAME(homography_min_px);
  TVP_SAME(edge_samples);
  TVP_SAME(refine_iterations);
  TVP_SAME(track_roi_scale);
  TVP_SAME(track_motion_gain);
  TVP_SAME(track_min_dec_px);
  TVP_SAME(max_track_decimate);
  TVP_SAME(track_size_tolerance);
  TVP_SAME(grow_factor);
  TVP_SAME(thresh_val_px2_per_m);
  TVP_SAME(switch_hysteresis);
  TVP_SAME(size_height_tolerance);
  TVP_SAME(border_margin_px);
#undef TVP_SAME
  // fx for eq. 6 comes from the camera, not from a key.
  EXPECT_DOUBLE_EQ(c.detector.fx_px, c.camera.intrinsics.fx_px);
}

// Every key the parser knows appears in the shipped file (it documents them all). The
// known keys are taken from the parser's own "unknown key" message.
TEST(Config, ShippedFileDocumentsEveryKey) {
  const std::string shipped = [] {
    std::ifstream in(TVP_SOURCE_DIR "/config/tvpd.toml");
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  for (const char* section : {"camera", "mount", "target", "survey", "detector", "telemetry", "height", "smoothing",
                              "uncertainty", "outputs.nmea", "outputs.mavlink", "daemon", "logging", "recording"}) {
    const std::string e = error_of(std::string("[") + section + "]\nzz_not_a_key = 1\n");
    const auto open = e.find("(known keys: ");
    ASSERT_NE(open, std::string::npos) << e;
    std::string list = e.substr(open + 13, e.size() - open - 14);
    std::istringstream keys(list);
    const auto sec_pos = shipped.find(std::string("\n[") + section + "]\n");
    ASSERT_NE(sec_pos, std::string::npos) << section;
    const auto next = shipped.find("\n[", sec_pos + 2);
    const std::string body = shipped.substr(sec_pos, next == std::string::npos ? std::string::npos : next - sec_pos);
    for (std::string k; std::getline(keys, k, ',');) {
      if (!k.empty() && k.front() == ' ') k.erase(0, 1);
      EXPECT_NE(body.find("\n" + k + " = "), std::string::npos) << "[" << section << "] " << k << " not in tvpd.toml";
    }
  }
}

TEST(Config, OutputsSectionsMapOntoTheLinkSettings) {
  const Config shipped = load_file(TVP_SOURCE_DIR "/config/tvpd.toml");
  const output::OutputsConfig d;
  EXPECT_EQ(shipped.outputs.nmea, d.nmea);
  EXPECT_EQ(shipped.outputs.nmea_config.talker, d.nmea_config.talker);
  EXPECT_DOUBLE_EQ(shipped.outputs.nmea_config.rate_hz, d.nmea_config.rate_hz);
  EXPECT_EQ(shipped.outputs.mavlink_config.component_id, d.mavlink_config.component_id);
  EXPECT_EQ(shipped.outputs.mavlink_config.landing_target_mode, d.mavlink_config.landing_target_mode);
  EXPECT_EQ(shipped.outputs.mavlink_config.time_sync.max_rtt_ns, d.mavlink_config.time_sync.max_rtt_ns);

  const Config c = load_string(
      "[outputs.nmea]\nenabled = false\ntalker = \"GN\"\nrate_hz = 10\n"
      "[outputs.mavlink]\nvision_position = true\nlanding_target_mode = \"px4_local_ned\"\ntimesync_max_rtt_ms = 20\n",
      "t.toml", "", {Override::parse("outputs.mavlink.gps_input_rate_hz=2"), Override::parse("outputs.nmea.gst=false")});
  EXPECT_FALSE(c.outputs.nmea);
  EXPECT_EQ(c.outputs.nmea_config.talker, "GN");
  EXPECT_DOUBLE_EQ(c.outputs.nmea_config.rate_hz, 10.0);
  EXPECT_FALSE(c.outputs.nmea_config.gst);
  EXPECT_TRUE(c.outputs.mavlink_config.vision_position);
  EXPECT_EQ(c.outputs.mavlink_config.landing_target_mode, link::LandingTargetMode::px4_local_ned);
  EXPECT_EQ(c.outputs.mavlink_config.time_sync.max_rtt_ns, 20'000'000);
  EXPECT_DOUBLE_EQ(c.outputs.mavlink_config.gps_input_rate_hz, 2.0);
}

TEST(Config, OutputsErrorsNameTheNestedSection) {
  EXPECT_EQ(error_of("[outputs.nmea]\nrate_hz = 50\n"),
            "t.toml:2: [outputs.nmea] rate_hz: expected a number in [1, 20], got 50");
  EXPECT_EQ(error_of("[outputs.nmea]\ntalker = \"gp\"\n"),
            "t.toml:2: [outputs.nmea] talker: expected two capital letters (GP, GN), got \"gp\"");
  EXPECT_NE(error_of("[outputs.mavlink]\nlanding_target_mode = \"px4\"\n")
                .find("t.toml:2: [outputs.mavlink] landing_target_mode: expected one of"),
            std::string::npos);
  EXPECT_NE(error_of("[outputs.serial]\nbaud = 1\n").find("[outputs] serial: unknown key"), std::string::npos);
  EXPECT_NE(error_of("", {Override::parse("outputs.nmea.rate=5")}).find("--set outputs.nmea.rate=5: [outputs.nmea] rate: unknown key"),
            std::string::npos);
}

TEST(Config, OutputsSerialLinesAndTimeKeys) {
  const Config d = load_string("", "t.toml", "");
  EXPECT_EQ(d.outputs.nmea_port.baud, 115200);
  EXPECT_EQ(d.outputs.mavlink_port.baud, 921600);
  EXPECT_TRUE(d.outputs.nmea_config.zda);
  EXPECT_DOUBLE_EQ(d.outputs.utc.max_slew_ppm, 500.0);
  const Config c = load_string(
      "[outputs]\nutc_slew_ppm = 1000\nutc_system_clock_max_error_ms = 20\n"
      "[outputs.nmea]\ndevice = \"/dev/ttyS1\"\nbaud = 230400\nrtscts = true\nzda = false\n"
      "[outputs.mavlink]\ndevice = \"/dev/serial/by-id/usb-FTDI\"\nbaud = 460800\n",
      "t.toml", "");
  EXPECT_EQ(c.outputs.nmea_port.device, "/dev/ttyS1");
  EXPECT_EQ(c.outputs.nmea_port.baud, 230400);
  EXPECT_TRUE(c.outputs.nmea_port.rtscts);
  EXPECT_FALSE(c.outputs.nmea_config.zda);
  EXPECT_EQ(c.outputs.mavlink_port.device, "/dev/serial/by-id/usb-FTDI");
  EXPECT_EQ(c.outputs.mavlink_port.baud, 460800);
  EXPECT_FALSE(c.outputs.mavlink_port.rtscts);
  EXPECT_DOUBLE_EQ(c.outputs.utc.max_slew_ppm, 1000.0);
  EXPECT_EQ(c.outputs.utc.system_clock_max_error_ns, 20'000'000);
}

// Combinations a flight controller would silently drop are refused when the file is read,
// naming the file, line and keys.
TEST(Config, RefusesWhatTheFlightControllersWouldDrop) {
  // HDT below 4 Hz: ArduPilot loses the heading with one lost HDT.
  std::string e = error_of("[outputs.nmea]\nrate_hz = 2\nhdt = true\n");
  EXPECT_NE(e.find("t.toml:3: [outputs.nmea] hdt: hdt = true needs rate_hz >= 4, got rate_hz = 2"), std::string::npos) << e;
  e = error_of("[outputs.nmea]\nrate_hz = 3\n");  // hdt on by default: the line of rate_hz
  EXPECT_NE(e.find("t.toml:2: [outputs.nmea] rate_hz: hdt = true needs rate_hz >= 4"), std::string::npos) << e;
  EXPECT_EQ(error_of("[outputs.nmea]\nrate_hz = 3\nhdt = false\n"), "(no error)");
  // An epoch's worst-case bytes × rate above 80 % of the line.
  e = error_of("[outputs.nmea]\nrate_hz = 20\nbaud = 57600\n");
  EXPECT_NE(e.find("t.toml:2: [outputs.nmea] rate_hz: an epoch is up to "), std::string::npos) << e;
  EXPECT_NE(e.find("at baud = 57600"), std::string::npos) << e;
  EXPECT_EQ(error_of("[outputs.nmea]\nrate_hz = 20\nbaud = 230400\n"), "(no error)");
  // ArduPilot's 150 ms for VTG, GGA, RMC at 9600 baud (1 Hz fits the budget, not the window).
  e = error_of("[outputs.nmea]\nrate_hz = 1\nhdt = false\nzda = false\ngst = false\ngsa = false\nbaud = 9600\n");
  EXPECT_NE(e.find("t.toml:7: [outputs.nmea] baud: "), std::string::npos) << e;
  EXPECT_NE(e.find("150 ms"), std::string::npos) << e;
  EXPECT_EQ(error_of("[outputs.nmea]\nrate_hz = 1\nhdt = false\nzda = false\ngst = false\ngsa = false\nvtg = false\n"
                     "baud = 9600\n"),
            "(no error)");
  // A disabled stream is not checked.
  EXPECT_EQ(error_of("[outputs.nmea]\nenabled = false\nrate_hz = 20\nbaud = 9600\n"), "(no error)");
  // GGA and RMC are needed by both FCs.
  EXPECT_NE(error_of("[outputs.nmea]\ngga = false\n").find("t.toml:2: [outputs.nmea] gga: must be true"), std::string::npos);
  EXPECT_NE(error_of("[outputs.nmea]\nrmc = false\n").find("t.toml:2: [outputs.nmea] rmc: must be true"), std::string::npos);
  // MAVLink: our messages × rates, and the telemetry we ask for, against the baud.
  e = error_of("[outputs.mavlink]\nbaud = 57600\nvision_position = true\nvision_position_rate_hz = 100\n"
               "landing_target = true\nlanding_target_rate_hz = 100\n");
  EXPECT_NE(e.find("t.toml:2: [outputs.mavlink] baud: our messages need up to"), std::string::npos) << e;
  e = error_of("[outputs.mavlink]\nbaud = 19200\n");
  EXPECT_NE(e.find("t.toml:2: [outputs.mavlink] baud: the telemetry we ask the FC for"), std::string::npos) << e;
  e = error_of("[outputs.mavlink]\nbaud = 12345\n");
  EXPECT_NE(e.find("t.toml:2: [outputs.mavlink] baud: 12345 is not a standard rate"), std::string::npos) << e;
  e = error_of("", {Override::parse("outputs.nmea.rate_hz=2")});
  EXPECT_NE(e.find("--set outputs.nmea.rate_hz=2: [outputs.nmea] rate_hz: hdt = true needs rate_hz >= 4"), std::string::npos)
      << e;
  e = error_of("[outputs]\nutc_slew_ppm = 500000\n");
  EXPECT_NE(e.find("t.toml:2: [outputs] utc_slew_ppm: expected a number in (0, 100000]"), std::string::npos) << e;
}

TEST(Config, EmptyFileGivesDefaults) {
  const Config c = load_string("", "t.toml", "");
  EXPECT_EQ(c.camera.width_px, 1920);
  EXPECT_NEAR(c.camera.intrinsics.fx_px, 960.0 / std::tan(35.0 * std::numbers::pi / 180.0), 1e-9);
  EXPECT_DOUBLE_EQ(c.camera.intrinsics.cx_px, 959.5);
}

TEST(Config, WrongTypeNamesFileLineAndKey) {
  EXPECT_EQ(error_of("[camera]\nwidth_px = 640\n\n[smoothing]\nstep_h_m = \"abc\"\n"),
            "t.toml:5: [smoothing] step_h_m: expected a number > 0, got \"abc\"");
}

TEST(Config, OutOfRangeValue) {
  EXPECT_EQ(error_of("[survey]\nlat_deg = 91\n"), "t.toml:2: [survey] lat_deg: expected a number in [-90, 90], got 91");
  EXPECT_EQ(error_of("[camera]\nwidth_px = 12.5\n"),
            "t.toml:2: [camera] width_px: expected an integer in [1, 100000], got 12.5");
}

TEST(Config, UnknownKeyIsAnError) {
  const std::string e = error_of("[smoothing]\nstep_h_m = 0.3\nstep_hm = 0.3\n");
  EXPECT_EQ(e.rfind("t.toml:3: [smoothing] step_hm: unknown key (known keys: mode, step_h_m, ", 0), 0u) << e;
}

TEST(Config, UnknownSectionIsAnError) {
  const std::string e = error_of("[camera]\n\n[smothing]\nstep_h_m = 1\n");
  EXPECT_EQ(e.rfind("t.toml:3: unknown section or key \"smothing\"", 0), 0u) << e;
}

TEST(Config, SyntaxErrorNamesTheLine) {
  const std::string e = error_of("[camera]\nwidth_px = 640\nheight_px = = 3\n");
  EXPECT_EQ(e.rfind("t.toml:3: TOML syntax error: ", 0), 0u) << e;
}

TEST(Config, StringChoicesAreChecked) {
  EXPECT_EQ(error_of("[telemetry]\nyaw_source = \"compass\"\n"),
            "t.toml:2: [telemetry] yaw_source: expected one of \"vision\" \"telemetry\", got \"compass\"");
}

TEST(Config, SmoothingAndHeightModesAndFilterKeys) {
  // Issue 10: the filters' keys in physical units; the paper's per-frame step and 40-m rule
  // stay selectable for comparison.
  const Config d = load_string("", "t.toml", "");
  EXPECT_EQ(d.smoothing.mode, pipeline::SmoothingMode::predict);
  EXPECT_EQ(d.height.mode, pipeline::HeightMode::fused);
  const Config c = load_string(
      "[smoothing]\nmode = \"paper_step\"\nmax_yaw_correction_deg_s = 20\nvelocity_change_v_m_s = 2\n"
      "[height]\nmode = \"vision_below\"\nbaro_bias_time_s = 60\n",
      "t.toml", "");
  EXPECT_EQ(c.smoothing.mode, pipeline::SmoothingMode::paper_step);
  EXPECT_DOUBLE_EQ(c.smoothing.max_yaw_correction_deg_s, 20.0);
  EXPECT_DOUBLE_EQ(c.smoothing.velocity_change_v_m_s, 2.0);
  EXPECT_EQ(c.height.mode, pipeline::HeightMode::vision_below);
  EXPECT_DOUBLE_EQ(c.height.baro_bias_time_s, 60.0);
  EXPECT_EQ(error_of("[smoothing]\nmode = \"kalman\"\n"),
            "t.toml:2: [smoothing] mode: expected one of \"predict\" \"paper_step\", got \"kalman\"");
  EXPECT_EQ(error_of("[height]\nbaro_white_fraction = 0\n").rfind("t.toml:2: [height] baro_white_fraction: ", 0), 0u);
  EXPECT_EQ(error_of("[smoothing]\nmax_correction_h_m_s = 0\n").rfind("t.toml:2: [smoothing] max_correction_h_m_s: ", 0),
            0u);
}

TEST(Config, DetectorKeysMapOntoDetectorParams) {
  const Config c = load_string(
      "[detector]\nthreshold_mode = \"otsu\"\ndecimate = 4\nreach_tiles = [2, 4, 8]\nmin_score = 0.8\n", "t.toml", "");
  EXPECT_EQ(c.detector.threshold_mode, detector::ThresholdMode::otsu);
  EXPECT_EQ(c.detector.decimate, 4);
  EXPECT_EQ(c.detector.reach_tiles, (std::array<int, 3>{2, 4, 8}));
  EXPECT_DOUBLE_EQ(c.detector.min_score, 0.8);
  EXPECT_EQ(error_of("[detector]\ndecimate = 3\n"), "t.toml:2: [detector] decimate: expected 1, 2, 4 or 8, got 3");
  EXPECT_EQ(error_of("[detector]\nreach_tiles = [1, 2]\n"),
            "t.toml:2: [detector] reach_tiles: expected an array of 3 integers in [1, 64], got an array");
}

TEST(Config, TargetSizesAreValidated) {
  const std::string e = error_of("[target]\nbig_size_m = 1.0\nsmall_size_m = 0.5\n");
  EXPECT_EQ(e.rfind("t.toml:3: [target] small_size_m: 0.500000 m does not fit", 0), 0u) << e;
}

TEST(Config, OverridesApplyAndAreNamedInErrors) {
  const Config c = load_string("[smoothing]\nstep_h_m = 0.3\n", "t.toml", "",
                               {Override::parse("smoothing.step_h_m=0.2"), Override::parse("telemetry.yaw_source=telemetry"),
                                Override::parse("camera.width_px=640")});
  EXPECT_DOUBLE_EQ(c.smoothing.step_h_m, 0.2);
  EXPECT_EQ(c.telemetry.yaw_source, pipeline::YawSource::telemetry);
  EXPECT_EQ(c.camera.width_px, 640);
  EXPECT_DOUBLE_EQ(c.camera.intrinsics.cx_px, 319.5);

  EXPECT_EQ(error_of("", {Override::parse("smoothing.step_h_m=abc")}),
            "--set smoothing.step_h_m=abc: [smoothing] step_h_m: expected a number > 0, got \"abc\"");
  const std::string unknown = error_of("", {Override::parse("smoothing.nope=1")});
  EXPECT_EQ(unknown.rfind("--set smoothing.nope=1: [smoothing] nope: unknown key", 0), 0u) << unknown;
  const std::string section = error_of("", {Override::parse("nope.x=1")});
  EXPECT_EQ(section.rfind("--set nope.x=1: unknown section [nope]", 0), 0u) << section;
}

TEST(Config, OverrideSyntax) {
  EXPECT_THROW(Override::parse("step_h_m=1"), ConfigError);
  EXPECT_THROW(Override::parse("smoothing.step_h_m"), ConfigError);
  EXPECT_THROW(Override::parse("smoothing.step_h_m="), ConfigError);
  const Override o = Override::parse(" smoothing.step_h_m = 0.5 ");
  EXPECT_EQ(o.section, "smoothing");
  EXPECT_EQ(o.key, "step_h_m");
  EXPECT_EQ(o.value, "0.5");
}

TEST(Config, MountConvertsDegreesToRadians) {
  const Config c = load_string("[mount]\nroll_deg = 1.5\nyaw_deg = -90\nlever_arm_z_m = 0.1\n", "t.toml", "");
  const geometry::Mount m = c.mount.mount();
  EXPECT_NEAR(m.misalignment.roll_rad, 1.5 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(m.misalignment.yaw_rad, -std::numbers::pi / 2.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.lever_arm_b_m.z(), 0.1);
  EXPECT_NEAR(load_string("[survey]\nheading_deg = 270\n", "t.toml", "").survey.heading_rad(), -std::numbers::pi / 2,
              1e-12);
}

TEST(Config, CalibrationFileIsRelativeToTheConfigFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("tvp_config_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "cal");
  {
    cv::FileStorage fs((dir / "cal" / "cam.yaml").string(), cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 501, 240, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 5) << -0.1, 0.01, 0.001, 0.002, 0.0);
  }
  {
    std::ofstream(dir / "tvpd.toml") << "[camera]\ncalibration_file = \"cal/cam.yaml\"\n";
  }
  const Config c = load_file((dir / "tvpd.toml").string());
  EXPECT_EQ(c.camera.intrinsics.width_px, 640);
  EXPECT_DOUBLE_EQ(c.camera.intrinsics.fy_px, 501.0);
  EXPECT_DOUBLE_EQ(c.camera.intrinsics.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(c.detector.fx_px, 500.0);

  std::ofstream(dir / "bad.toml") << "[camera]\ncalibration_file = \"missing.yaml\"\n";
  // OpenCV logs the failed open itself; the test only wants our message.
  const auto level = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  try {
    (void)load_file((dir / "bad.toml").string());
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.toml:2: [camera] calibration_file: "), std::string::npos) << msg;
    EXPECT_NE(msg.find("missing.yaml"), std::string::npos) << msg;
  }
  cv::utils::logging::setLogLevel(level);
  std::filesystem::remove_all(dir);
}

// ---- the configuration accepts exactly what each stage accepts ----

/// Lists every number and integer key of a stage's parameter list with its range.
struct Probe : IgnoreParams {
  struct Key {
    std::string path;  ///< "rate_hz", "nmea.rate_hz"
    bool integer = false;
    double lo = 0, hi = 0;
    bool lo_open = false, hi_open = false;
  };
  Probe(std::string p, std::vector<Key>* k) : prefix(std::move(p)), keys(k) {}
  std::string prefix;
  std::vector<Key>* keys = nullptr;
  void number(const char* k, double&, const Range& r) {
    keys->push_back({prefix + k, false, r.lo, r.hi, r.lo_open, r.hi_open});
  }
  void duration_ms(const char* k, std::int64_t&, const Range& r) { number(k, dummy_, r); }
  template <class T>
  void integer(const char* k, T&, const IntRange& r) {
    keys->push_back({prefix + k, true, static_cast<double>(r.lo), static_cast<double>(r.hi), false, false});
  }
  template <class F>
  void section(const char* k, F&& fn) {
    Probe sub{prefix + k + ".", keys};
    fn(sub);
  }
  double dummy_ = 0;
};

/// Sets the field at one key path to a value.
struct Setter : IgnoreParams {
  Setter(std::string p, double v, std::string pre) : path(std::move(p)), value(v), prefix(std::move(pre)) {}
  std::string path;
  double value = 0;
  std::string prefix;
  void number(const char* k, double& f, const Range&) {
    if (prefix + k == path) f = value;
  }
  void duration_ms(const char* k, std::int64_t& ns, const Range&) {
    if (prefix + k == path) ns = static_cast<std::int64_t>(value * 1e6);
  }
  template <class T>
  void integer(const char* k, T& f, const IntRange&) {
    if (prefix + k != path) return;
    f = static_cast<T>(value);
    representable = static_cast<double>(f) == value;
  }
  template <class F>
  void section(const char* k, F&& fn) {
    Setter sub{path, value, prefix + k + "."};
    fn(sub);
    representable = representable && sub.representable;
  }
  bool representable = true;
};

std::string toml_number(double v, bool integer) {
  if (integer) return std::to_string(static_cast<long long>(v));
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

/// For every number/integer key of P: the values at and just beyond its bounds are
/// accepted by the configuration exactly when the stage's validate() accepts them, and a
/// rejection names the file, the line and the section.
template <class P>
void expect_config_agrees_with_stage(const std::string& section, const std::function<void(const P&)>& stage_validate) {
  std::vector<Probe::Key> keys;
  P probe_params{};
  Probe probe{"", &keys};
  visit_params(probe, probe_params);
  ASSERT_FALSE(keys.empty()) << section;
  for (const Probe::Key& k : keys) {
    std::vector<double> values;
    const double span = std::isfinite(k.hi - k.lo) ? k.hi - k.lo : std::isfinite(k.lo) ? std::abs(k.lo) : std::abs(k.hi);
    const double step = k.integer ? 1.0 : 1e-3 * std::max(1.0, std::isfinite(span) ? span : 1.0);
    for (double b : {k.lo, k.hi}) {
      if (!std::isfinite(b)) continue;
      values.push_back(b);
      values.push_back(b - step);
      values.push_back(b + step);
    }
    for (double v : values) {
      P p{};
      Setter set{k.path, v, ""};
      visit_params(set, p);
      if (!set.representable) continue;  // e.g. −1 for a std::uint8_t field: no struct can hold it
      bool stage_ok = true;
      try {
        stage_validate(p);
      } catch (const ParamError&) {
        stage_ok = false;
      }
      const auto dot = k.path.rfind('.');
      const std::string table = dot == std::string::npos ? section : section + "." + k.path.substr(0, dot);
      const std::string leaf = dot == std::string::npos ? k.path : k.path.substr(dot + 1);
      const std::string text = "[" + table + "]\n" + leaf + " = " + toml_number(v, k.integer) + "\n";
      const std::string e = error_of(text);
      const bool config_ok = e == "(no error)";
      EXPECT_EQ(stage_ok, config_ok) << text << e;
      if (!config_ok) {
        EXPECT_EQ(e.rfind("t.toml:", 0), 0u) << e;
        EXPECT_NE(e.find("[" + table + "] "), std::string::npos) << text << e;
      }
    }
  }
}

TEST(Config, AcceptsExactlyWhatEachStageAccepts) {
  expect_config_agrees_with_stage<geometry::CameraConfig>("camera", [](const auto& p) { geometry::validate(p); });
  expect_config_agrees_with_stage<geometry::MountConfig>("mount", [](const auto& p) { geometry::validate(p); });
  expect_config_agrees_with_stage<target::TargetSpec>("target", [](const auto& p) { target::validate(p); });
  expect_config_agrees_with_stage<geometry::SurveyConfig>("survey", [](const auto& p) { geometry::validate(p); });
  expect_config_agrees_with_stage<detector::DetectorParams>("detector", [](const auto& p) { detector::validate(p); });
  expect_config_agrees_with_stage<pipeline::TelemetryConfig>("telemetry", [](const auto& p) { pipeline::validate(p); });
  expect_config_agrees_with_stage<pipeline::HeightConfig>("height", [](const auto& p) { pipeline::validate(p); });
  expect_config_agrees_with_stage<pipeline::SmoothingConfig>("smoothing", [](const auto& p) { pipeline::validate(p); });
  expect_config_agrees_with_stage<pipeline::UncertaintyConfig>("uncertainty",
                                                               [](const auto& p) { pipeline::validate(p); });
  expect_config_agrees_with_stage<output::OutputsConfig>("outputs", [](const auto& p) { output::validate(p); });
}

TEST(Config, DetectorRangesAreTheDetectorsOwn) {
  // tile_px used to pass the configuration up to 256 and fail later, without a line.
  EXPECT_EQ(error_of("[detector]\ntile_px = 100\n"), "t.toml:2: [detector] tile_px: expected an integer in [2, 64], got 100");
  EXPECT_EQ(error_of("", {Override::parse("detector.min_score=0")}),
            "--set detector.min_score=0: [detector] min_score: expected a number in (0, 1), got 0");
  // A rule between two keys names the key and points at the section when it is not in the file.
  EXPECT_EQ(error_of("[detector]\nmax_fill = 0.2\n"),
            "t.toml:1: [detector] min_fill: must be less than max_fill (0.2), got 0.22");
  EXPECT_EQ(error_of("[detector]\nangle_step_deg = 5\ncoarse_step_deg = 2\n"),
            "t.toml:3: [detector] coarse_step_deg: must be at least angle_step_deg (5), got 2");
  // Every configuration the loader accepts builds a detector.
  const Config c = load_string("[detector]\ntile_px = 64\nreach_tiles = [64, 64, 64]\nrefine_iterations = 10\n", "t.toml", "");
  EXPECT_NO_THROW(detector::Detector(c.target, c.detector, 64, 64));
}

TEST(Config, EnumsAreParsedOnce) {
  const Config c = load_string("[telemetry]\nyaw_source = \"telemetry\"\nattitude_mode = \"latest\"\n"
                               "[detector]\nthreshold_mode = \"learned\"\n"
                               "[outputs.mavlink]\nlanding_target_mode = \"px4_local_ned\"\n",
                               "t.toml", "");
  EXPECT_EQ(c.telemetry.yaw_source, pipeline::YawSource::telemetry);
  EXPECT_EQ(c.telemetry.attitude_mode, pipeline::AttitudeMode::latest);
  EXPECT_EQ(c.detector.threshold_mode, detector::ThresholdMode::learned);
  EXPECT_EQ(c.outputs.mavlink_config.landing_target_mode, link::LandingTargetMode::px4_local_ned);
  EXPECT_EQ(error_of("[telemetry]\nattitude_mode = 1\n"),
            "t.toml:2: [telemetry] attitude_mode: expected one of \"interpolate\" \"latest\", got 1");
}

TEST(Config, NestedStageErrorsNameTheNestedSection) {
  // The stage's own rule (not a range) reported at the nested key's line.
  EXPECT_EQ(error_of("[outputs.mavlink]\nheartbeat = true\n[outputs.nmea]\nrate_hz = 5\ntalker = \"G1\"\n"),
            "t.toml:5: [outputs.nmea] talker: expected two capital letters (GP, GN), got \"G1\"");
  EXPECT_EQ(error_of("[outputs.mavlink]\ntimesync_window_ms = 0\n"),
            "t.toml:2: [outputs.mavlink] timesync_window_ms: expected a number > 0, got 0");
  const Config c = load_string("[outputs.mavlink]\ntimesync_window_ms = 2.5\n", "t.toml", "");
  EXPECT_EQ(c.outputs.mavlink_config.time_sync.one_way_window_ns, 2'500'000);
}

TEST(Config, WrittenSectionsReadBackToTheSameValues) {
  const Config c = load_string(
      "[camera]\nwidth_px = 640\nheight_px = 360\nfov_x_deg = 69.123456789012345\nk1 = -0.1\n"
      "[mount]\nroll_deg = 0.5\nlever_arm_z_m = 0.1\n[survey]\nlat_deg = 47.123456789012345\nheading_deg = 30\n"
      "[detector]\nthreshold_mode = \"otsu\"\nreach_tiles = [2, 4, 8]\n[telemetry]\nyaw_source = \"telemetry\"\n"
      "[outputs.nmea]\ntalker = \"GN\"\n[outputs.mavlink]\ntimesync_window_ms = 2.5\nlanding_target_mode = \"px4_local_ned\"\n",
      "t.toml", "");
  const std::vector<std::string> all = {"camera",    "mount",  "target",    "survey",      "detector",
                                        "telemetry", "height", "smoothing", "uncertainty", "outputs"};
  const std::string text = to_toml(c, all);
  const Config back = load_string(text, "written.toml", "");
  EXPECT_EQ(to_toml(back, all), text);
  EXPECT_EQ(back.camera.fov_x_deg, c.camera.fov_x_deg);  // exact, not rounded to a few decimals
  EXPECT_EQ(back.survey.lat_deg, c.survey.lat_deg);
  EXPECT_EQ(back.camera.distortion.k1, -0.1);
  EXPECT_EQ(back.detector.threshold_mode, detector::ThresholdMode::otsu);
  EXPECT_EQ(back.detector.reach_tiles, (std::array<int, 3>{2, 4, 8}));
  EXPECT_EQ(back.telemetry.yaw_source, pipeline::YawSource::telemetry);
  EXPECT_EQ(back.outputs.nmea_config.talker, "GN");
  EXPECT_EQ(back.outputs.mavlink_config.time_sync.one_way_window_ns, 2'500'000);
  EXPECT_EQ(back.outputs.mavlink_config.landing_target_mode, link::LandingTargetMode::px4_local_ned);
  EXPECT_EQ(text.rfind("[camera]\ncalibration_file = \"\"\nwidth_px = 640\n", 0), 0u) << text;
  EXPECT_NE(text.find("\n[outputs.nmea]\nenabled = true\ntalker = \"GN\"\n"), std::string::npos) << text;
  EXPECT_THROW((void)to_toml(c, {"outputs.nmea"}), ConfigError);
}

TEST(Config, MissingFile) {
  EXPECT_THROW((void)load_file("/nonexistent/tvpd.toml"), ConfigError);
}

}  // namespace
}  // namespace tvp::config
