// tvp-sim: renders a synthetic flight into a recording directory (docs/conventions.md) with
// exact truth, for tvp-replay, the detector's evaluation and the golden replay tests.
//
//   tvp-sim --scenario landing --out DIR [--config FILE] [--width 1280 --height 720]
//           [--fps 30] [--duration-s N] [--seed N] [--noise-model paper|none] [--height-m 220]
//           [--format auto|mkv|png|ffv1|h264|h265|region] [--bitrate-kbps N]
//           [--keyframe-interval-s S] [--encoder auto|software|NAME]
//           [--utc-start 2024-06-01T10:00:00Z | --no-utc]
//
// --format region runs the daemon's pipeline on every rendered frame, through the daemon's
// run loop with tvp-replay's model of telemetry arrival (src/runloop), to know its search
// region, and writes the fixes it gave as fixes.csv: the replay of such a recording must
// reproduce them.
//
// frames.csv carries each frame's UTC (column utc_ns) from a fixed simulated date, so that
// a replay of a rendered flight is stamped like a real recording, deterministically.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <toml++/toml.h>

#include "tvp/config/config.hpp"
#include "interrupt.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/runloop/playback.hpp"
#include "tvp/runloop/run_loop.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/csv.hpp"
#include "tvp/recording/output_files.hpp"
#include "tvp/recording/recording.hpp"
#include "tvp/sim/flight.hpp"
#include "tvp/sim/random.hpp"
#include "tvp/sim/renderer.hpp"
#include "tvp/sim/scene.hpp"

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string scenario = "hover";
  std::string out;
  std::string config;
  std::vector<std::string> sets;
  int width_px = 0, height_px = 0;
  double fps = 30.0;
  double duration_s = -1.0;
  std::uint64_t seed = 1;
  std::string noise_model = "paper";
  double fc_yaw_drift_deg_s = 0.0;
  double height_m = 220.0;
  double start_height_m = 60.0, end_height_m = 0.3;
  double yaw_deg = 30.0;
  double rock_deg = 0.0, rock_hz = 0.5;
  double drift = 1.0;
  std::string keyframes;
  std::string format = "auto";
  int bitrate_kbps = 8000;
  double keyframe_interval_s = 1.0;
  std::string encoder = "auto";
  int threads = 1;
  double sensor_noise_dn = 1.0;
  double exposure_ms = 4.0;
  double psf_px = 0.0;
  double telemetry_latency_ms = 0.0;
  std::vector<std::string> attitude_gaps;
  double drop_frames = 0.0;
  bool no_gain_changes = false;
  bool no_distractors = false;
  bool shadow_on_target = false;
  int max_supersample = 8;
  double yaw_sweep_deg = 0.0, yaw_rate_deg_s = 90.0, yaw_accel_deg_s2 = 270.0, yaw_dwell_s = 1.0,
         yaw_sweep_start_s = 1.0;
  double climb_rate_m_s = 4.0, climb_accel_m_s2 = 2.0;
  double handoff_speed_m_s = 1.0, handoff_accel_m_s2 = 1.0, handoff_dir_deg = 90.0, handoff_margin_px = 24.0,
         handoff_hold_s = 2.0;
  /// UTC of the first frame; the fixed default keeps renders (and their replays) identical.
  std::string utc_start = "2024-06-01T10:00:00Z";
  bool no_utc = false;
};

/// "YYYY-MM-DDThh:mm:ss[.fff]Z" → Unix time, ns.
std::int64_t parse_utc(const std::string& text) {
  int y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0, used = 0;
  const bool ok = std::sscanf(text.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d%n", &y, &mo, &d, &h, &mi, &sec, &used) == 6;
  std::int64_t frac_ns = 0;
  std::size_t i = ok ? static_cast<std::size_t>(used) : 0;
  if (ok && i < text.size() && text[i] == '.') {
    std::int64_t scale = 100'000'000;
    for (++i; i < text.size() && std::isdigit(static_cast<unsigned char>(text[i])) && scale > 0; ++i, scale /= 10)
      frac_ns += (text[i] - '0') * scale;
  }
  if (!ok || i + 1 != text.size() || text[i] != 'Z' || y < 1970 || mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 ||
      mi > 59 || sec > 60)
    throw std::runtime_error("--utc-start " + text + ": expected YYYY-MM-DDThh:mm:ss[.fff]Z (UTC)");
  std::tm tm{};
  tm.tm_year = y - 1900;
  tm.tm_mon = mo - 1;
  tm.tm_mday = d;
  tm.tm_hour = h;
  tm.tm_min = mi;
  tm.tm_sec = sec;
  return static_cast<std::int64_t>(::timegm(&tm)) * 1'000'000'000 + frac_ns;
}

// The four sections tvp-sim rendered with ([camera] naming the calibration file copied into
// the recording, if any, and its image size), written by the configuration library from
// the stages' own key lists; then every other section of the input file unchanged
// (toml++'s formatting).
std::string recording_config_text(const tvp::config::Config& cfg, const std::string& calibration_name,
                                  const std::string& input_path, const Args& a) {
  std::ostringstream o;
  o << "# Written by tvp-sim: the configuration this flight was rendered with.\n"
    << "# scenario = " << a.scenario << ", seed = " << a.seed << ", noise-model = " << a.noise_model << "\n\n";
  tvp::config::Config rendered = cfg;
  rendered.camera.calibration_file = calibration_name;
  rendered.camera.width_px = cfg.camera.intrinsics.width_px;
  rendered.camera.height_px = cfg.camera.intrinsics.height_px;
  o << tvp::config::to_toml(rendered, {"camera", "mount", "target", "survey"});
  if (!input_path.empty()) {
    const toml::table in = toml::parse_file(input_path);
    for (auto&& [key, node] : in) {
      const std::string k(key.str());
      if (k == "camera" || k == "mount" || k == "target" || k == "survey") continue;
      toml::table one;
      one.insert(k, node);
      o << "\n" << one << "\n";
    }
  }
  return o.str();
}

// The calibration used, as an OpenCV file inside the recording (so it is self-contained).
void write_calibration(const std::string& path, const tvp::geometry::Intrinsics& k) {
  cv::FileStorage fs(path, cv::FileStorage::WRITE);
  if (!fs.isOpened()) throw std::runtime_error(path + ": cannot write camera calibration");
  const cv::Mat K = (cv::Mat_<double>(3, 3) << k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1);
  const cv::Mat D = (cv::Mat_<double>(1, 5) << k.distortion.k1, k.distortion.k2, k.distortion.p1, k.distortion.p2,
                     k.distortion.k3);
  fs << "image_width" << k.width_px << "image_height" << k.height_px << "camera_matrix" << K
     << "distortion_coefficients" << D;
}

// Every number on the command line is checked before anything is rendered: a NaN, a
// negative duration or a zero frame rate is a mistake to report, not to replace silently.
void check_number(const char* flag, double v, double lo, double hi, bool lo_open = false) {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  if (ok) return;
  std::ostringstream os;
  os << flag << " " << v << ": expected a number " << (lo_open ? "> " : ">= ") << lo;
  if (std::isfinite(hi)) os << " and <= " << hi;
  throw std::runtime_error(os.str());
}

void check_args(const Args& a, bool duration_given) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (duration_given) check_number("--duration-s", a.duration_s, 0.0, 24.0 * 3600.0, true);
  check_number("--fps", a.fps, 0.0, 1000.0, true);
  check_number("--height-m", a.height_m, 0.0, 100000.0, true);
  check_number("--start-height-m", a.start_height_m, 0.0, 100000.0, true);
  check_number("--end-height-m", a.end_height_m, 0.0, 100000.0, true);
  check_number("--yaw-deg", a.yaw_deg, -360.0, 360.0);
  check_number("--rock-deg", a.rock_deg, 0.0, 45.0);
  check_number("--rock-hz", a.rock_hz, 0.0, 100.0, true);
  check_number("--drift", a.drift, 0.0, kInf);
  check_number("--fc-yaw-drift-deg-s", a.fc_yaw_drift_deg_s, -10.0, 10.0);
  check_number("--sensor-noise-dn", a.sensor_noise_dn, 0.0, 255.0);
  check_number("--exposure-ms", a.exposure_ms, 0.0, 1000.0);
  check_number("--psf-px", a.psf_px, 0.0, 100.0);
  check_number("--telemetry-latency-ms", a.telemetry_latency_ms, -1000.0, 1000.0);
  if (!(a.drop_frames >= 0.0 && a.drop_frames < 1.0)) throw std::runtime_error("--drop-frames must be in [0, 1)");
  if (a.threads < 1) throw std::runtime_error("--threads " + std::to_string(a.threads) + ": expected >= 1");
  if (a.max_supersample < 1)
    throw std::runtime_error("--max-supersample " + std::to_string(a.max_supersample) + ": expected >= 1");
  if (a.width_px < 0 || a.height_px < 0) throw std::runtime_error("--width and --height must be > 0");
}

int run(const Args& a, bool duration_given) {
  using namespace tvp;
  check_args(a, duration_given);
  // The recording is rendered under a hidden name beside --out and renamed when complete,
  // so --out never holds half a recording (an interrupted render leaves nothing that blocks
  // a rerun). --out must be new or empty.
  {
    std::error_code ec;
    if (fs::exists(fs::path(a.out) / recording::RecordingLayout::frames_csv, ec))
      throw std::runtime_error("--out " + a.out + ": already holds a recording (frames.csv exists); choose a new directory");
    if (fs::exists(a.out, ec) && (!fs::is_directory(a.out, ec) || !fs::is_empty(a.out, ec)))
      throw std::runtime_error("--out " + a.out + ": exists and is not an empty directory; choose a new one");
  }
  const auto kind = sim::scenario_from_string(a.scenario);
  if (!kind)
    throw std::runtime_error("--scenario " + a.scenario +
                             ": expected hover, landing, leave, no-target, keyframes, climb or handoff");
  if (a.noise_model != "paper" && a.noise_model != "none")
    throw std::runtime_error("--noise-model " + a.noise_model + ": expected paper or none");
  if (*kind == sim::ScenarioKind::keyframes && a.keyframes.empty())
    throw std::runtime_error("--scenario keyframes needs --keyframes FILE");
  if ((a.width_px > 0) != (a.height_px > 0)) throw std::runtime_error("--width and --height go together");

  std::vector<config::Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(config::Override::parse(s));
  if (a.width_px > 0) {
    overrides.push_back(config::Override::parse("camera.width_px=" + std::to_string(a.width_px)));
    overrides.push_back(config::Override::parse("camera.height_px=" + std::to_string(a.height_px)));
  }
  const config::Config cfg = a.config.empty()
                                 ? config::load_string("", "built-in defaults", fs::current_path().string(), overrides)
                                 : config::load_file(a.config, overrides);
  if (!cfg.camera.calibration_file.empty() && a.width_px > 0 &&
      (cfg.camera.intrinsics.width_px != a.width_px || cfg.camera.intrinsics.height_px != a.height_px))
    throw std::runtime_error("--width/--height " + std::to_string(a.width_px) + "x" + std::to_string(a.height_px) +
                             " differ from the calibration file " + cfg.camera.resolved_calibration_path);
  const geometry::CameraModel camera(cfg.camera.intrinsics);
  const geometry::Mount mount = cfg.mount.mount();
  const geometry::LocalFrame local(cfg.survey.origin());
  const double heading_rad = cfg.survey.heading_rad();

  sim::ScenarioSpec spec;
  spec.kind = *kind;
  spec.height_m = a.height_m;
  spec.start_height_m = a.start_height_m;
  spec.end_height_m = a.end_height_m;
  spec.yaw_deg = a.yaw_deg;
  spec.rock_amplitude_deg = a.rock_deg;
  spec.rock_hz = a.rock_hz;
  spec.drift_scale = a.drift;
  spec.keyframes_path = a.keyframes;
  spec.seed = a.seed;
  spec.yaw_sweep_deg = a.yaw_sweep_deg;
  spec.yaw_rate_deg_s = a.yaw_rate_deg_s;
  spec.yaw_accel_deg_s2 = a.yaw_accel_deg_s2;
  spec.yaw_dwell_s = a.yaw_dwell_s;
  spec.yaw_sweep_start_s = a.yaw_sweep_start_s;
  spec.climb_rate_m_s = a.climb_rate_m_s;
  spec.climb_accel_m_s2 = a.climb_accel_m_s2;
  spec.handoff_speed_m_s = a.handoff_speed_m_s;
  spec.handoff_accel_m_s2 = a.handoff_accel_m_s2;
  spec.handoff_dir_deg = a.handoff_dir_deg;
  spec.handoff_margin_px = a.handoff_margin_px;
  spec.handoff_hold_s = a.handoff_hold_s;
  spec.small_target_size_m = cfg.target.small_size_m;
  spec.duration_s = a.duration_s > 0 ? a.duration_s
                                     : (*kind == sim::ScenarioKind::landing  ? 60.0
                                        : *kind == sim::ScenarioKind::climb  ? 30.0
                                        : *kind == sim::ScenarioKind::handoff ? 20.0
                                                                              : 10.0);
  const auto trajectory = sim::make_trajectory(spec, camera);
  const double duration_s =
      *kind == sim::ScenarioKind::keyframes && a.duration_s <= 0 ? trajectory->duration_s() : spec.duration_s;

  sim::SceneOptions so;
  so.seed = a.seed;
  so.target_present = *kind != sim::ScenarioKind::no_target;
  so.distractors = !a.no_distractors;
  so.shadow_on_target = a.shadow_on_target;
  sim::RenderOptions ro;
  ro.threads = a.threads;
  ro.read_noise_dn = a.sensor_noise_dn;
  ro.shot_noise_dn = a.sensor_noise_dn > 0 ? 0.05 : 0.0;
  ro.max_supersample = a.max_supersample;
  ro.psf_sigma_px = a.psf_px;
  sim::Renderer renderer(camera, mount, sim::make_default_scene(cfg.target, heading_rad, so), ro);

  sim::TimingSpec timing;
  timing.fps = a.fps;
  timing.exposure_ms = a.exposure_ms;
  timing.telemetry_latency_ms = a.telemetry_latency_ms;
  timing.frame_drop_probability = a.drop_frames;
  for (const auto& g : a.attitude_gaps) {
    const auto comma = g.find(',');
    const auto start = recording::parse_double(g.substr(0, comma));
    const auto len = comma == std::string::npos ? std::nullopt : recording::parse_double(g.substr(comma + 1));
    if (!start || !len || *len <= 0.0)
      throw std::runtime_error("--attitude-gap " + g + ": expected START_S,DURATION_S (e.g. 3.5,0.2)");
    timing.attitude_gaps.push_back({*start, *len});
  }
  const std::vector<std::int64_t> t_ns = sim::frame_times_ns(timing, duration_s, a.seed);
  if (t_ns.empty()) throw std::runtime_error("--duration-s gives no frames at this --fps");
  sim::TelemetryNoise noise;
  noise.enabled = a.noise_model == "paper";
  noise.yaw_drift_deg_s = a.fc_yaw_drift_deg_s;
  const recording::TelemetryLog telemetry =
      sim::make_telemetry(*trajectory, timing, noise, t_ns.front(), t_ns.back(), a.seed);
  const sim::GainSchedule gain(duration_s, !a.no_gain_changes, a.seed);

  recording::RecordingMode format = recording::RecordingMode::png_sequence;
  if (a.format != "auto" && a.format != "mkv" && !recording::recording_mode_from_string(a.format, format))
    throw std::runtime_error("--format " + a.format + ": expected auto, mkv, png, ffv1, h264, h265 or region");
  recording::RecordingParams rp;
  rp.mode = format;
  rp.bitrate_kbps = a.bitrate_kbps;
  rp.keyframe_interval_s = a.keyframe_interval_s;
  rp.encoder = a.encoder;
  if (a.format != "auto" && a.format != "mkv")
    try {
      recording::validate(rp);
    } catch (const tvp::ParamError& e) {
      throw std::runtime_error("--" + e.key() + ": " + e.message());
    }
  recording::StagedDirectory staging(a.out, "tvp-sim");
  const std::string dir = staging.staging_dir();
  if (a.format == "mkv" || (a.format == "auto" && recording::ffv1_round_trip_works(dir)))
    format = recording::RecordingMode::ffv1_mkv;
  const bool live = format == recording::RecordingMode::regions;
  const std::int64_t utc0_ns = a.no_utc ? 0 : parse_utc(a.utc_start);
  recording::RecordingWriter writer(
      dir, {format, camera.width_px(), camera.height_px(), a.fps, rp.encoder_options(), !a.no_utc});

  // The recording's config, written now: a region recording's live pipeline runs on exactly
  // the configuration its replay will read.
  std::string calibration_name;
  if (!cfg.camera.calibration_file.empty()) {
    calibration_name = "camera.yml";
    write_calibration((fs::path(dir) / calibration_name).string(), camera.intrinsics());
  }
  const std::string config_text = recording_config_text(cfg, calibration_name, a.config, a);
  writer.write_config(config_text);
  std::optional<pipeline::Pipeline> pipe;
  std::optional<recording::FixesCsvWriter> live_fixes;
  // The live pipeline is fed the telemetry as telemetry.csv holds it (its decimals), so
  // that a replay of the recording sees exactly what the live run saw.
  recording::write_telemetry(writer.telemetry(), telemetry);
  writer.telemetry().flush();
  recording::TelemetryLog fed;
  std::optional<runloop::RunLoop> loop;
  std::optional<runloop::TelemetryPlayback> playback;
  if (live) {
    fed = recording::read_telemetry_csv((fs::path(dir) / recording::RecordingLayout::telemetry_csv).string());
    const config::Config live_cfg = config::load_string(config_text, (fs::path(dir) / "config.toml").string(), dir, {});
    pipe.emplace(live_cfg);
    // As tvp-replay models the daemon (runloop/playback.hpp): a frame is processed once the
    // telemetry covers its exposure, the samples arriving as the model says.
    const runloop::LoopParams lp = runloop::loop_params(live_cfg);
    loop.emplace(*pipe, lp);
    playback.emplace(fed, lp);
    live_fixes.emplace((fs::path(dir) / recording::RecordingLayout::fixes_csv).string());
  }

  std::vector<recording::TruthRow> truth;
  truth.reserve(t_ns.size());
  std::vector<double> render_ms;
  render_ms.reserve(t_ns.size());
  double sensor_ms = 0.0, cpu_ms = 0.0;
  long supersampled = 0;
  cv::Mat frame;
  const auto at = [&](std::int64_t t) { return static_cast<double>(t - timing.t0_ns) * 1e-9; };
  for (std::size_t i = 0; i < t_ns.size(); ++i) {
    tools::InterruptGuard::check();
    const double ts = at(t_ns[i]);
    sim::FrameParams fp;
    fp.pose = trajectory->pose(ts);
    const double half_exposure_s = 0.5e-3 * timing.exposure_ms;
    fp.blur_px = sim::image_motion_px(camera, mount, trajectory->pose(ts - half_exposure_s),
                                      trajectory->pose(ts + half_exposure_s));
    fp.gain = gain.gain(ts);
    fp.noise_seed = sim::Rng::derive(a.seed, 1000 + i);
    renderer.render(fp, frame);
    const std::optional<std::int64_t> utc_ns =
        a.no_utc ? std::nullopt : std::optional<std::int64_t>(utc0_ns + (t_ns[i] - t_ns.front()));
    if (pipe) {
      const std::int64_t proc_ns = runloop::modelled_processing_time(*loop, *playback, t_ns[i], t_ns[i]);
      const pipeline::FrameResult& r = loop->process(frame, t_ns[i], proc_ns);
      live_fixes->write(r.fix);
      writer.write_frame(frame, t_ns[i], r.detection != nullptr ? r.detection->search_region : cv::Rect(), utc_ns);
    } else {
      writer.write_frame(frame, t_ns[i], utc_ns);
    }
    truth.push_back(sim::truth_row(t_ns[i], fp.pose, camera, mount, local, renderer.scene().target));
    render_ms.push_back(renderer.stats().render_ms);
    sensor_ms += renderer.stats().sensor_ms;
    cpu_ms += renderer.stats().render_cpu_ms;
    supersampled += renderer.stats().pixels_supersampled;
    if ((i + 1) % 100 == 0) std::fprintf(stderr, "tvp-sim: %zu/%zu frames\n", i + 1, t_ns.size());
  }
  writer.close();
  if (live_fixes) live_fixes->close();
  recording::write_truth_csv((fs::path(dir) / recording::RecordingLayout::truth_csv).string(), truth);
  tools::InterruptGuard::check();
  staging.commit_as_new();

  std::vector<double> sorted = render_ms;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0.0;
  for (double v : render_ms) mean += v;
  mean /= static_cast<double>(render_ms.size());
  const std::size_t n = t_ns.size();
  const recording::SinkStats& ws = writer.stats();
  std::printf("tvp-sim: %zu frames %dx%d (%s, %s%s) -> %s\n", n, camera.width_px(), camera.height_px(),
              recording::frames_file_name(format), writer.encoder_name().c_str(), live ? ", live fixes.csv" : "",
              a.out.c_str());
  std::printf("recorder: %.0f bytes/frame (%.3f MB/s at %.0f fps), %.2f ms/frame wall, %.2f ms CPU\n",
              static_cast<double>(ws.bytes) / static_cast<double>(n),
              static_cast<double>(ws.bytes) / static_cast<double>(n) * a.fps * 1e-6, a.fps,
              ws.total_wall_ms / static_cast<double>(n), ws.total_cpu_ms / static_cast<double>(n));
  std::printf("render ms/frame: mean %.1f, median %.1f, p95 %.1f, max %.1f (wall, threads %d), CPU %.1f; sensor "
              "%.1f ms/frame; supersampled pixels/frame %.0f\n",
              mean, sorted[n / 2], sorted[std::min(n - 1, n * 95 / 100)], sorted.back(), a.threads,
              cpu_ms / static_cast<double>(n),
              sensor_ms / static_cast<double>(n), static_cast<double>(supersampled) / static_cast<double>(n));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"tvp-sim: render a synthetic flight into a recording directory (video, frames.csv, telemetry.csv, "
               "truth.csv, config.toml)"};
  app.add_option("--scenario", a.scenario, "hover | landing | leave | no-target | keyframes | climb | handoff")
      ->capture_default_str();
  app.add_option("--out", a.out, "recording directory to create (must not hold a recording)")->required();
  app.add_option("--config", a.config, "tvpd.toml-schema file for [camera] [mount] [target] [survey] (default: built-in defaults)");
  app.add_option("--set", a.sets, "override a config key: section.key=value (repeatable)");
  app.add_option("--width", a.width_px, "image width, px (overrides [camera] width_px)");
  app.add_option("--height", a.height_px, "image height, px (overrides [camera] height_px)");
  app.add_option("--fps", a.fps, "frame rate, Hz")->capture_default_str();
  app.add_option("--duration-s", a.duration_s, "flight length, s (default 10; landing 60; climb 30; handoff 20; keyframes: their span)");
  app.add_option("--seed", a.seed, "random seed (scene, motion, noise)")->capture_default_str();
  app.add_option("--noise-model", a.noise_model, "telemetry errors: paper (attitude ±0.2°, baro ±10 m high up) | none")
      ->capture_default_str();
  app.add_option("--fc-yaw-drift-deg-s", a.fc_yaw_drift_deg_s,
                 "the FC's yaw error grows at this rate, deg/s (a compass or gyro drift; on top of --noise-model)")
      ->capture_default_str();
  app.add_option("--height-m", a.height_m, "hover / leave / no-target / handoff height above the target, m")->capture_default_str();
  app.add_option("--start-height-m", a.start_height_m, "landing, climb: start height, m")->capture_default_str();
  app.add_option("--end-height-m", a.end_height_m, "landing, climb: end height, m")->capture_default_str();
  app.add_option("--climb-rate-m-s", a.climb_rate_m_s, "climb: vertical speed of each move, m/s")->capture_default_str();
  app.add_option("--climb-accel-m-s2", a.climb_accel_m_s2, "climb: vertical acceleration, m/s²")->capture_default_str();
  app.add_option("--yaw-sweep-deg", a.yaw_sweep_deg,
                 "yaw sweeps of this size (signed), back and forth, on top of any scenario but keyframes (0 = none)")
      ->capture_default_str();
  app.add_option("--yaw-rate-deg-s", a.yaw_rate_deg_s, "yaw sweeps: peak yaw rate, deg/s")->capture_default_str();
  app.add_option("--yaw-accel-deg-s2", a.yaw_accel_deg_s2, "yaw sweeps: yaw acceleration, deg/s²")->capture_default_str();
  app.add_option("--yaw-dwell-s", a.yaw_dwell_s, "yaw sweeps: pause between sweeps, s")->capture_default_str();
  app.add_option("--yaw-sweep-start-s", a.yaw_sweep_start_s, "yaw sweeps: time of the first sweep, s")
      ->capture_default_str();
  app.add_option("--handoff-speed-m-s", a.handoff_speed_m_s, "handoff: horizontal speed, m/s")->capture_default_str();
  app.add_option("--handoff-accel-m-s2", a.handoff_accel_m_s2, "handoff: horizontal acceleration, m/s²")
      ->capture_default_str();
  app.add_option("--handoff-dir-deg", a.handoff_dir_deg,
                 "handoff: image direction the target moves to (0 = up, 90 = right), deg")
      ->capture_default_str();
  app.add_option("--handoff-margin-px", a.handoff_margin_px,
                 "handoff: closest the small target's circumscribed circle comes to the border, px")
      ->capture_default_str();
  app.add_option("--handoff-hold-s", a.handoff_hold_s, "handoff: time spent at the border, s")->capture_default_str();
  app.add_option("--yaw-deg", a.yaw_deg, "initial UAV heading, deg")->capture_default_str();
  app.add_option("--rock-deg", a.rock_deg, "extra roll/pitch rocking amplitude, deg")->capture_default_str();
  app.add_option("--rock-hz", a.rock_hz, "rocking frequency, Hz")->capture_default_str();
  app.add_option("--drift", a.drift, "scale of the random drift (0 = none)")->capture_default_str();
  app.add_option("--keyframes", a.keyframes, "keyframes CSV: t_s,north_m,east_m,down_m,roll_deg,pitch_deg,yaw_deg");
  app.add_option("--format", a.format,
                 "auto (FFV1 mkv if it round-trips, else PNG) | mkv (= ffv1) | png | ffv1 | h264 | h265 | region "
                 "(runs the pipeline live for the search regions, writes its fixes.csv)")
      ->capture_default_str();
  app.add_option("--bitrate-kbps", a.bitrate_kbps, "h264/h265 bitrate, kbit/s")->capture_default_str();
  app.add_option("--keyframe-interval-s", a.keyframe_interval_s, "h264/h265 GOP; region: full-frame interval, s")
      ->capture_default_str();
  app.add_option("--encoder", a.encoder, "h264/h265: auto | software | an FFmpeg encoder name")->capture_default_str();
  app.add_option("--threads", a.threads, "render threads")->capture_default_str();
  app.add_option("--sensor-noise-dn", a.sensor_noise_dn, "read noise σ, DN (0 = noise-free images)")->capture_default_str();
  app.add_option("--exposure-ms", a.exposure_ms, "exposure time for the motion blur, ms")->capture_default_str();
  app.add_option("--telemetry-latency-ms", a.telemetry_latency_ms,
                 "telemetry stamped this much after the instant it describes, ms")
      ->capture_default_str();
  app.add_option("--attitude-gap", a.attitude_gaps, "START_S,DURATION_S: no attitude samples then (repeatable)");
  app.add_option("--drop-frames", a.drop_frames, "probability that a frame is lost")->capture_default_str();
  app.add_option("--psf-px", a.psf_px, "lens blur, Gaussian σ in px (0 = sharp)")->capture_default_str();
  app.add_option("--max-supersample", a.max_supersample, "largest per-axis supersampling on the target")->capture_default_str();
  app.add_flag("--no-gain-changes", a.no_gain_changes, "keep exposure and gain constant");
  app.add_flag("--no-distractors", a.no_distractors, "plain ground: no lines, rectangles, helipad, tree shadows");
  app.add_flag("--shadow-on-target", a.shadow_on_target, "a mast's shadow across part of the target");
  app.add_option("--utc-start", a.utc_start, "UTC of the first frame (frames.csv utc_ns), YYYY-MM-DDThh:mm:ss[.fff]Z")
      ->capture_default_str();
  app.add_flag("--no-utc", a.no_utc, "no utc_ns column (a recorder without a clock: replays use the fallback time)");
  CLI11_PARSE(app, argc, argv);
  tvp::recording::quiet_libav_logging();
  tvp::tools::InterruptGuard interrupts;
  try {
    return run(a, app.count("--duration-s") > 0);
  } catch (const tvp::tools::Interrupted& e) {
    std::fprintf(stderr, "tvp-sim: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvp-sim: %s\n", e.what());
    return 1;
  }
}
