// bench_recording — the figures of issue 13 (src/recording/README.md, "Measured"):
//
//   bench_recording eval SOURCE… [--modes ffv1,h264:8000,h265:4000,region] [--work DIR]
//     SOURCE: a lossless recording with truth.csv (tvp-sim). One live pass runs the
//     daemon's pipeline over SOURCE's frames (the lossless replay) and feeds every mode's
//     RecordingWriter, region mode with the live search region; then each mode's recording
//     is replayed through a fresh pipeline. Prints per mode: bytes/frame, MB/s at the
//     recording's rate, hours on 64 GB, the recorder's wall/CPU ms per frame, replay
//     frames/s, availability, centre error, horizontal RMS/p95 against the truth, false
//     fixes, and how many fixes are byte-identical to the lossless replay's.
//   bench_recording decode RECORDING [--threads N] [--prefetch N] [--pipeline]
//     Decode-only (or decode + pipeline) throughput of one recording: frames/s, and the
//     time the consumer waited for frames. Run under callgrind for instruction counts.
//   bench_recording record SOURCE --mode M[:arg] [--frames N]
//     The recorder alone: SOURCE's frames (and, for region mode, the live pipeline's regions)
//     are prepared first, then only RecordingWriter::write_frame is inside the callgrind
//     measurement region (valgrind --tool=callgrind --collect-atstart=no; divide by N).
//   bench_recording town OUT [--frames N]
//     A target-free lossless recording over the procedural town of bench/town.hpp (issue 14's
//     bench; compiled in only when that header is in bench/): 1920×1080 crops moving 64 px
//     right and 16 px down per frame, σ 2 DN noise, level attitude, baro 110 m. `eval` on it
//     measures the bytes of a harsh ground and the false fixes a codec adds (every valid fix
//     there is false).
//   bench_recording ffv1 SOURCE [--frames N]
//     FFV1 settings (coder, context model, slices, keyframe interval) on SOURCE's frames:
//     bytes/frame, encode and decode ms per frame at 1 and 2 decoder threads.
//
// Not a test: nothing here is timed against a bar; the figures depend on the machine.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "region.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include "tvp/config/config.hpp"
#include "tvp/pipeline/evaluation.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/frames.hpp"
#include "tvp/recording/recording.hpp"
#if __has_include("town.hpp")
#include "town.hpp"
#define TVP_BENCH_HAVE_TOWN 1
#endif

namespace {

namespace fs = std::filesystem;
using namespace tvp;
using Clock = std::chrono::steady_clock;

constexpr double kCardBytes = 64e9;      // the 64 GB card of the issue
constexpr double kFalseFixCentrePx = 5;  // a valid fix whose detection is this far from the truth is of something else
constexpr double kBytesPerMB = 1e6;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct ModeSpec {
  std::string label;
  recording::RecordingMode mode = recording::RecordingMode::ffv1_mkv;
  recording::EncoderOptions enc;
};

ModeSpec parse_mode(const std::string& s) {
  ModeSpec m;
  m.label = s;
  const auto colon = s.find(':');
  const std::string name = s.substr(0, colon);
  if (!recording::recording_mode_from_string(name, m.mode)) throw std::runtime_error("--modes: unknown mode " + name);
  if (colon != std::string::npos) {
    const std::string arg = s.substr(colon + 1);
    if (m.mode == recording::RecordingMode::regions) {
      m.enc.region_margin = std::stod(arg);
    } else {
      m.enc.bitrate_kbps = std::stoi(arg);
    }
  }
  m.enc.encoder = "software";
  if (m.mode != recording::RecordingMode::h264_mkv && m.mode != recording::RecordingMode::h265_mkv) m.enc.encoder = "auto";
  return m;
}

/// The daemon's feeding of telemetry: every sample up to t + latency + max gap.
class TelemetryFeeder {
 public:
  TelemetryFeeder(const recording::TelemetryLog& log, const config::Config& cfg)
      : log_(log),
        lookahead_ns_(static_cast<std::int64_t>(std::llround((cfg.telemetry.latency_ms + cfg.telemetry.max_gap_ms) * 1e6))) {}
  void feed(pipeline::Pipeline& p, std::int64_t t_ns) {
    while (ia_ < log_.attitude.size() && log_.attitude[ia_].t_ns <= t_ns + lookahead_ns_) p.push(log_.attitude[ia_++]);
    while (ih_ < log_.height.size() && log_.height[ih_].t_ns <= t_ns + lookahead_ns_) p.push(log_.height[ih_++]);
  }

 private:
  const recording::TelemetryLog& log_;
  std::int64_t lookahead_ns_;
  std::size_t ia_ = 0, ih_ = 0;
};

/// What one run of the pipeline over a flight gave.
struct RunResult {
  std::vector<Fix> fixes;
  std::vector<std::optional<Eigen::Vector2d>> centre;  // detection centre per frame
  std::string fixes_csv;                               // the fixes as fixes.csv text
  double wall_s = 0;
  double wait_ms = 0;  // consumer waiting for decoded frames
};

std::string fixes_text(const std::string& path, const std::vector<Fix>& fixes) {
  recording::write_fixes_csv(path, fixes);
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Accuracy {
  double availability = 0, centre_rms_px = 0, h_rms_m = 0, h_p95_m = 0;
  int false_fixes = 0, identical = 0;
};

Accuracy accuracy(const RunResult& r, const std::vector<recording::TruthRow>& truth, const pipeline::ReferenceTrack& ref,
                  const RunResult* lossless) {
  Accuracy a;
  const auto ev = pipeline::evaluate(r.fixes, ref);
  a.availability = static_cast<double>(ev.valid) / static_cast<double>(std::max<std::size_t>(1, ev.fixes));
  a.h_rms_m = ev.horizontal_m.rms;
  a.h_p95_m = ev.horizontal_m.p95;
  double se = 0;
  int n = 0;
  for (std::size_t i = 0; i < r.fixes.size() && i < truth.size(); ++i) {
    const bool visible = truth[i].target_visible.value_or(true) && truth[i].target_px.has_value();
    double err = 1e9;
    if (r.centre[i] && visible) err = (*r.centre[i] - *truth[i].target_px).norm();
    if (r.centre[i] && visible && err < kFalseFixCentrePx) {
      se += err * err;
      ++n;
    }
    if (r.fixes[i].valid && err >= kFalseFixCentrePx) ++a.false_fixes;
  }
  a.centre_rms_px = n > 0 ? std::sqrt(se / n) : 0.0;
  if (lossless) {
    std::istringstream x(r.fixes_csv), y(lossless->fixes_csv);
    std::string lx, ly;
    std::getline(x, lx);
    std::getline(y, ly);  // headers
    while (std::getline(x, lx) && std::getline(y, ly)) a.identical += lx == ly ? 1 : 0;
  }
  return a;
}

RunResult replay(const std::string& dir, const config::Config& cfg, const std::string& scratch) {
  recording::RecordingReader reader(dir);
  pipeline::Pipeline pipe(cfg);
  TelemetryFeeder feed(reader.telemetry(), cfg);
  RunResult r;
  cv::Mat grey;
  recording::FrameRow row;
  const auto t0 = Clock::now();
  for (;;) {
    const auto w0 = Clock::now();
    if (!reader.next(grey, row)) break;
    r.wait_ms += ms_since(w0);
    feed.feed(pipe, row.t_ns);
    const auto& res = pipe.process(grey, row.t_ns);
    r.fixes.push_back(res.fix);
    r.centre.push_back(res.detection && res.detection->found ? std::optional(res.detection->centre_px) : std::nullopt);
  }
  r.wall_s = ms_since(t0) * 1e-3;
  r.fixes_csv = fixes_text(scratch, r.fixes);
  return r;
}

pipeline::ReferenceTrack reference_of(const std::vector<recording::TruthRow>& truth) {
  std::vector<pipeline::ReferencePoint> pts;
  for (const auto& t : truth) {
    if (!t.uav_ned_m) continue;
    pipeline::ReferencePoint p;
    p.t_ns = t.t_ns;
    p.uav_ned_m = *t.uav_ned_m;
    p.yaw_rad = t.yaw_rad;
    pts.push_back(p);
  }
  return pipeline::ReferenceTrack(std::move(pts));
}

int eval(const std::vector<std::string>& sources, const std::vector<std::string>& mode_names, const std::string& work,
         int max_frames) {
  std::vector<ModeSpec> modes;
  for (const auto& m : mode_names) modes.push_back(parse_mode(m));
  std::printf("| flight | mode | encoder | bytes/frame | MB/s | h on 64 GB | rec ms/frame wall / CPU | replay fps | "
              "avail | centre RMS px | horiz RMS m | horiz p95 m | false fixes | identical fixes |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& src : sources) {
    recording::RecordingReader reader(src);
    const config::Config cfg = config::load_file(reader.config_path());
    const auto truth = reader.read_truth().value_or(std::vector<recording::TruthRow>{});
    if (truth.size() != reader.frames().size()) throw std::runtime_error(src + ": needs a truth.csv row per frame");
    const auto ref = reference_of(truth);
    const auto& fr = reader.frames();
    const double fps = fr.size() > 1 ? (static_cast<double>(fr.size()) - 1) * 1e9 / static_cast<double>(fr.back().t_ns - fr.front().t_ns)
                                     : 30.0;
    const std::string base = (fs::path(work) / fs::path(src).filename()).string();
    fs::remove_all(base);
    fs::create_directories(base);
    std::vector<std::unique_ptr<recording::RecordingWriter>> writers;
    for (const auto& m : modes) {
      writers.push_back(std::make_unique<recording::RecordingWriter>(
          (fs::path(base) / m.label).string(),
          recording::RecordingWriterOptions{m.mode, cfg.camera.intrinsics.width_px, cfg.camera.intrinsics.height_px, fps, m.enc}));
    }
    // The live pass: the lossless replay, and every mode recorded from it.
    pipeline::Pipeline pipe(cfg);
    TelemetryFeeder feed(reader.telemetry(), cfg);
    RunResult lossless;
    cv::Mat grey;
    recording::FrameRow row;
    const auto t0 = Clock::now();
    while (static_cast<int>(lossless.fixes.size()) < max_frames && reader.next(grey, row)) {
      feed.feed(pipe, row.t_ns);
      const auto& res = pipe.process(grey, row.t_ns);
      lossless.fixes.push_back(res.fix);
      lossless.centre.push_back(res.detection && res.detection->found ? std::optional(res.detection->centre_px)
                                                                     : std::nullopt);
      const cv::Rect region = res.detection ? res.detection->search_region : cv::Rect();
      for (auto& w : writers) w->write_frame(grey, row.t_ns, region);
    }
    lossless.wall_s = ms_since(t0) * 1e-3;
    for (auto& w : writers) {
      w->telemetry().close();
      w->close();
    }
    lossless.fixes_csv = fixes_text(base + "/lossless-fixes.csv", lossless.fixes);
    const Accuracy la = accuracy(lossless, truth, ref, nullptr);
    const double n = static_cast<double>(lossless.fixes.size());
    std::printf("| %s | source (lossless replay) | %s | | | | | | %.4f | %.4f | %.4f | %.4f | %d | |\n",
                fs::path(src).filename().c_str(), reader.decoder_description().c_str(), la.availability,
                la.centre_rms_px, la.h_rms_m, la.h_p95_m, la.false_fixes);
    for (std::size_t k = 0; k < modes.size(); ++k) {
      const auto& st = writers[k]->stats();
      // Each mode's recording needs the telemetry and config to be replayable.
      const std::string dir = (fs::path(base) / modes[k].label).string();
      fs::copy_file(fs::path(src) / "telemetry.csv", fs::path(dir) / "telemetry.csv", fs::copy_options::overwrite_existing);
      const RunResult r = replay(dir, cfg, dir + "-fixes.csv");
      const Accuracy a = accuracy(r, truth, ref, &lossless);
      const double bpf = static_cast<double>(st.bytes) / n;
      std::printf("| %s | %s | %s | %.0f | %.3f | %.1f | %.2f / %.2f | %.1f | %.4f | %.4f | %.4f | %.4f | %d | %d/%zu |\n",
                  fs::path(src).filename().c_str(), modes[k].label.c_str(), writers[k]->encoder_name().c_str(), bpf,
                  bpf * fps / kBytesPerMB, kCardBytes / (bpf * fps) / 3600.0, st.total_wall_ms / n, st.total_cpu_ms / n,
                  n / r.wall_s, a.availability, a.centre_rms_px, a.h_rms_m, a.h_p95_m, a.false_fixes, a.identical,
                  lossless.fixes.size());
      std::fflush(stdout);
    }
  }
  return 0;
}

int decode(const std::string& rec, int threads, int prefetch, bool with_pipeline, int max_frames) {
  recording::RecordingReader reader(rec, {prefetch, threads});
  std::optional<config::Config> cfg;
  std::optional<pipeline::Pipeline> pipe;
  std::optional<TelemetryFeeder> feed;
  if (with_pipeline) {
    cfg = config::load_file(reader.config_path());
    pipe.emplace(*cfg);
    feed.emplace(reader.telemetry(), *cfg);
  }
  cv::Mat grey;
  recording::FrameRow row;
  double wait_ms = 0, pipe_ms = 0;
  int n = 0;
  const auto t0 = Clock::now();
  while (n < max_frames) {
    const auto w0 = Clock::now();
    tvp::bench::region_begin();  // the measurement region: the consumer's next() alone
    const bool got = reader.next(grey, row);
    tvp::bench::region_end();
    if (!got) break;
    wait_ms += ms_since(w0);
    if (pipe) {
      const auto p0 = Clock::now();
      feed->feed(*pipe, row.t_ns);
      pipe->process(grey, row.t_ns);
      pipe_ms += ms_since(p0);
    }
    ++n;
  }
  const double wall = ms_since(t0);
  std::printf("%s: %d frames %dx%d, %s\n", rec.c_str(), n, grey.cols, grey.rows, reader.decoder_description().c_str());
  std::printf("%.1f frames/s; per frame: %.3f ms wall, %.3f ms waiting for frames, %.3f ms pipeline\n", n / (wall * 1e-3),
              wall / n, wait_ms / n, pipe_ms / n);
  return 0;
}

int record(const std::string& src, const std::string& mode_name, const std::string& work, int max_frames) {
  const ModeSpec m = parse_mode(mode_name);
  recording::RecordingReader reader(src);
  const config::Config cfg = config::load_file(reader.config_path());
  pipeline::Pipeline pipe(cfg);
  TelemetryFeeder feed(reader.telemetry(), cfg);
  std::vector<cv::Mat> frames;
  std::vector<cv::Rect> regions;
  std::vector<std::int64_t> times;
  cv::Mat g;
  recording::FrameRow row;
  while (static_cast<int>(frames.size()) < max_frames && reader.next(g, row)) {
    feed.feed(pipe, row.t_ns);
    const auto& res = pipe.process(g, row.t_ns);
    regions.push_back(res.detection ? res.detection->search_region : cv::Rect());
    frames.push_back(g.clone());
    times.push_back(row.t_ns);
  }
  const std::string dir = (fs::path(work) / ("record-" + m.label)).string();
  fs::remove_all(dir);
  recording::RecordingWriter w(dir, {m.mode, frames[0].cols, frames[0].rows, 30.0, m.enc});
  for (std::size_t i = 0; i < frames.size(); ++i) {
    tvp::bench::region_begin();
    w.write_frame(frames[i], times[i], regions[i]);
    tvp::bench::region_end();
  }
  w.close();
  const auto& st = w.stats();
  const double n = static_cast<double>(frames.size());
  std::printf("%s (%s): %zu frames, %.0f bytes/frame, write_frame %.2f ms wall, %.2f ms CPU (calling thread) per frame\n",
              m.label.c_str(), w.encoder_name().c_str(), frames.size(), static_cast<double>(st.bytes) / n,
              st.total_wall_ms / n, st.total_cpu_ms / n);
  return 0;
}

int town(const std::string& out, int n) {
#ifdef TVP_BENCH_HAVE_TOWN
  constexpr int kW = 1920, kH = 1080, kStepX = 64, kStepY = 16;
  constexpr double kNoiseDn = 2.0, kPxPerM = 12.0, kHeightM = 110.0;
  constexpr std::int64_t kT0 = 1'000'000'000, kFrameNs = 33'333'333, kAttNs = 20'000'000;
  const cv::Mat mosaic = tvp::bench::make_town(kW + kStepX * n, kH + kStepY * n, kPxPerM, 2024);
  recording::RecordingWriter w(out, {recording::RecordingMode::ffv1_mkv, kW, kH, 30.0});
  cv::RNG rng(7);
  cv::Mat noise(kH, kW, CV_16S), frame16, frame;
  std::vector<recording::TruthRow> truth;
  for (int i = 0; i < n; ++i) {
    mosaic(cv::Rect(kStepX * i, kStepY * i, kW, kH)).convertTo(frame16, CV_16S);
    rng.fill(noise, cv::RNG::NORMAL, 0, kNoiseDn);
    frame16 += noise;
    frame16.convertTo(frame, CV_8U);
    const std::int64_t t = kT0 + kFrameNs * i;
    w.write_frame(frame, t);
    recording::TruthRow r;
    r.t_ns = t;
    r.uav_ned_m = Eigen::Vector3d(0, 0, -kHeightM);
    r.target_visible = false;
    truth.push_back(r);
  }
  for (std::int64_t t = kT0 - 500'000'000; t <= kT0 + kFrameNs * n + 500'000'000; t += kAttNs) {
    const AttitudeSample a{t, 0.0, 0.0, 0.0};
    const HeightSample h{t, kHeightM};
    w.telemetry().write(t, &a, (t / kAttNs) % 2 == 0 ? &h : nullptr);
  }
  w.write_config("[camera]\nwidth_px = 1920\nheight_px = 1080\n");
  w.close();
  recording::write_truth_csv((fs::path(out) / "truth.csv").string(), truth);
  std::printf("%s: %d town frames (no target)\n", out.c_str(), n);
  return 0;
#else
  (void)out;
  (void)n;
  throw std::runtime_error("built without bench/town.hpp (issue 14's procedural town)");
#endif
}

int ffv1_sweep(const std::string& src, const std::string& work, int max_frames) {
  recording::RecordingReader reader(src);
  std::vector<cv::Mat> frames;
  cv::Mat g;
  recording::FrameRow row;
  while (static_cast<int>(frames.size()) < max_frames && reader.next(g, row)) frames.push_back(g.clone());
  struct Variant {
    const char* name;
    recording::Ffv1Settings s;
  };
  const std::vector<Variant> variants = {
      {"golomb, small ctx, 4 slices, gop 1", {0, 0, 4, 1}},   {"range custom, small ctx, 4 slices, gop 1", {1, 0, 4, 1}},
      {"range default, small ctx, 4 slices, gop 1", {-2, 0, 4, 1}}, {"range custom, large ctx, 4 slices, gop 1", {1, 1, 4, 1}},
      {"range custom, small ctx, 16 slices, gop 1", {1, 0, 16, 1}}, {"range custom, small ctx, 4 slices, gop 30", {1, 0, 4, 30}},
      {"golomb, small ctx, 4 slices, gop 30", {0, 0, 4, 30}},
  };
  std::printf("| FFV1 settings | bytes/frame | MB/s at 30 fps | encode ms/frame (1 thread) | decode fps 1 thread | decode fps 2 threads |\n");
  std::printf("|---|---|---|---|---|---|\n");
  fs::create_directories(work);
  for (const auto& v : variants) {
    const std::string path = (fs::path(work) / "ffv1-sweep.mkv").string();
    fs::remove(path);
    recording::EncoderOptions o;
    o.ffv1 = v.s;
    o.threads = 1;
    auto sink = recording::FrameSink::open(recording::RecordingMode::ffv1_mkv, path, frames[0].cols, frames[0].rows, 30.0, o);
    for (const auto& f : frames) sink->write(f);
    sink->close();
    double fps[2] = {0, 0};
    for (int t = 1; t <= 2; ++t) {
      auto s = recording::FrameSource::open(path, {0, t});
      const auto t0 = Clock::now();
      int n = 0;
      while (s->read(g)) ++n;
      fps[t - 1] = n / (ms_since(t0) * 1e-3);
    }
    const double bpf = static_cast<double>(sink->stats().bytes) / static_cast<double>(frames.size());
    std::printf("| %s | %.0f | %.2f | %.1f | %.1f | %.1f |\n", v.name, bpf, bpf * 30 / kBytesPerMB,
                sink->stats().total_wall_ms / static_cast<double>(frames.size()), fps[0], fps[1]);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"bench_recording: bytes/s, recorder cost, replay speed and accuracy of each recording mode"};
  app.require_subcommand(1);
  std::vector<std::string> sources;
  std::vector<std::string> modes = {"ffv1", "h264:4000", "h264:8000", "h264:16000", "h265:2000", "h265:4000", "region"};
  std::string work = (fs::temp_directory_path() / "tvp-bench-recording").string();
  int frames = 1 << 30;
  auto* ev = app.add_subcommand("eval", "record SOURCE in every mode, replay each, compare");
  ev->add_option("SOURCE", sources, "lossless recordings with truth.csv")->required();
  ev->add_option("--modes", modes, "mode[:bitrate_kbps | :region_margin], …")->delimiter(',');
  ev->add_option("--work", work, "scratch directory (recordings of every mode)");
  ev->add_option("--frames", frames, "only the first N frames of each source");
  std::string rec;
  int threads = 0, prefetch = 4;
  bool with_pipeline = false;
  auto* de = app.add_subcommand("decode", "decode throughput of one recording");
  de->add_option("RECORDING", rec)->required();
  de->add_option("--threads", threads, "codec threads (0 = one per core)");
  de->add_option("--prefetch", prefetch, "frames decoded ahead on the decode thread (0 = none)");
  de->add_option("--frames", frames, "at most this many frames");
  de->add_flag("--pipeline", with_pipeline, "run the pipeline on every frame too");
  std::string mode = "region";
  auto* rc = app.add_subcommand("record", "the recorder's cost alone (callgrind measurement region)");
  rc->add_option("SOURCE", rec)->required();
  rc->add_option("--mode", mode, "mode[:bitrate_kbps | :region_margin]")->capture_default_str();
  rc->add_option("--frames", frames, "frames to record");
  rc->add_option("--work", work, "scratch directory");
  std::string town_out;
  auto* tw = app.add_subcommand("town", "a target-free recording over bench/town.hpp's town");
  tw->add_option("OUT", town_out)->required();
  tw->add_option("--frames", frames, "frames");
  auto* ff = app.add_subcommand("ffv1", "FFV1 settings on a recording's frames");
  ff->add_option("SOURCE", rec)->required();
  ff->add_option("--frames", frames, "frames to use")->capture_default_str();
  ff->add_option("--work", work, "scratch directory");
  CLI11_PARSE(app, argc, argv);
  recording::quiet_libav_logging();
  try {
    if (*ev) return eval(sources, modes, work, frames);
    if (*de) return decode(rec, threads, prefetch, with_pipeline, frames);
    if (*tw) return town(town_out, std::min(frames, 3000));
    if (*rc) return record(rec, mode, work, frames);
    if (*ff) return ffv1_sweep(rec, work, std::min(frames, 60));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_recording: %s\n", e.what());
    return 1;
  }
  return 0;
}
