// tvp-replay: runs the daemon's pipeline over a recording, faster than real time, and
// reports fixes, a summary, accuracy against a reference and plots, and writes the serial
// byte streams the daemon would have sent to the flight controller (nmea.txt, mavlink.bin).
//
//   tvp-replay RECORDING [--config FILE] [--set section.key=value …] [--out DIR]
//              [--reference FILE] [--video-out FILE] [--realtime] [--quiet]
//
// RECORDING is a recording directory (docs/conventions.md) or a plain video file with
// --telemetry (and --frames, or the video's frame rate). Every output is written to a
// temporary name and renamed only when the whole run succeeded: an error leaves nothing
// half-written. Exit code 0 on success, 1 on any input or configuration error.

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "annotate.hpp"
#include "interrupt.hpp"
#include "report.hpp"
#include "tvp/config/config.hpp"
#include "tvp/link/utc_time.hpp"
#include "tvp/output/fix_outputs.hpp"
#include "tvp/pipeline/evaluation.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/pipeline/telemetry_floor.hpp"
#include "tvp/recording/files.hpp"
#include "tvp/recording/frames.hpp"
#include "tvp/recording/output_files.hpp"
#include "tvp/recording/recording.hpp"
#include "tvp/runloop/playback.hpp"
#include "tvp/runloop/run_loop.hpp"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::string recording;
  std::string config;
  std::vector<std::string> sets;
  std::string out;
  std::string reference;
  std::string video_out;
  std::string telemetry;  // plain-video input
  std::string frames;     // plain-video input
  bool realtime = false;
  bool quiet = false;
};

struct Inputs {
  std::unique_ptr<tvp::recording::RecordingReader> reader;  // a recording directory
  std::unique_ptr<tvp::recording::FrameSource> source;       // or a plain video
  std::string video;  // file or frames/ directory
  std::vector<tvp::recording::FrameRow> frames;
  tvp::recording::TelemetryLog telemetry;
  tvp::config::Config cfg;
  std::vector<tvp::recording::TruthRow> truth;
  std::string out_dir;
};

/// Frame times of a plain video without frames.csv: its frame rate, starting at the first
/// telemetry sample (an assumption the user must check; --set telemetry.latency_ms aligns).
std::vector<tvp::recording::FrameRow> frames_from_video_rate(const std::string& video,
                                                             const tvp::recording::TelemetryLog& tel) {
  cv::VideoCapture cap(video);
  if (!cap.isOpened()) throw std::runtime_error(video + ": cannot open the video");
  const double fps = cap.get(cv::CAP_PROP_FPS);
  const double count = cap.get(cv::CAP_PROP_FRAME_COUNT);
  if (!(fps > 0.0) || !(count > 0.0)) {
    throw std::runtime_error(video + ": no frame rate/count in the file; give the frame times with --frames FILE");
  }
  std::int64_t t0 = 0;
  if (!tel.attitude.empty()) t0 = tel.attitude.front().t_ns;
  std::vector<tvp::recording::FrameRow> rows;
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(count); ++i) {
    tvp::recording::FrameRow row;
    row.index = i;
    row.t_ns = t0 + static_cast<std::int64_t>(std::llround(static_cast<double>(i) * 1e9 / fps));
    rows.push_back(row);
  }
  return rows;
}

/// Outputs of an earlier run into the same --out that this run replaces (plots without a
/// reference must not survive beside new fixes).
const std::vector<std::string> kOutputNames = {"fixes.csv",     "summary.json",        "summary.txt",
                                               "north_east.png", "error_histogram.png", "error_vs_height.png",
                                               "nmea.txt",       "mavlink.bin"};

/// A directory that holds a recording (its frames.csv, video, and the fixes.csv the daemon
/// sent live) must never receive replay outputs.
bool is_recording_dir(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / tvp::recording::RecordingLayout::frames_csv, ec) ||
         fs::exists(dir / tvp::recording::RecordingLayout::video_mkv, ec) ||
         fs::exists(dir / tvp::recording::RecordingLayout::frames_dir, ec);
}

/// Every output is checked before the replay starts (a wrong --out must not fail only after
/// an hour of replay), and no output may be an input of this run.
/// Every output is checked before any input is read (a wrong --out must not fail only after
/// an hour of replay), and no output may be an input of this run. out_dir: --out or its default.
void check_outputs(const Options& o, const std::string& out_dir) {
  const fs::path out(out_dir);
  const bool rec_is_dir = fs::is_directory(o.recording);
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw std::runtime_error("--out " + out_dir + ": exists and is not a directory");
  if (rec_is_dir && tvp::recording::same_file(out_dir, o.recording))
    throw std::runtime_error(out_dir + ": is the recording itself; its fixes.csv (what the daemon sent) would be "
                             "overwritten — give another --out");
  if (fs::is_directory(out, ec) && is_recording_dir(out))
    throw std::runtime_error(out_dir + ": holds a recording (frames.csv/video); its fixes.csv (what the daemon "
                             "sent) would be overwritten — give another --out");
  // The files this run reads besides the recording's own.
  std::vector<std::string> inputs = {o.config, o.telemetry, o.frames, o.reference};
  if (!rec_is_dir) inputs.push_back(o.recording);
  for (const std::string& name : kOutputNames) {
    const std::string target = (out / name).string();
    for (const std::string& input : inputs)
      if (!input.empty() && tvp::recording::same_file(target, input))
        throw std::runtime_error("--out " + out_dir + ": would overwrite " + input +
                                 ", an input of this run; give another --out");
  }
  if (o.video_out.empty()) return;
  const fs::path v(o.video_out);
  if (fs::is_directory(v, ec)) throw std::runtime_error("--video-out " + o.video_out + ": is a directory");
  for (const std::string& input : inputs) {
    if (!input.empty() && tvp::recording::same_file(o.video_out, input))
      throw std::runtime_error("--video-out " + o.video_out + ": is an input of this run (" + input +
                               "); give another file");
  }
  if (!rec_is_dir) return;
  // Inside the recording: not one of its files (frames/ included), and no new video.*,
  // which would become the recording's video on the next read.
  for (const auto& e : fs::directory_iterator(o.recording, ec)) {
    if (tvp::recording::same_file(o.video_out, e.path().string()) ||
        (e.is_directory() && tvp::recording::is_within(o.video_out, e.path().string())))
      throw std::runtime_error("--video-out " + o.video_out + ": is an input of this run (" + e.path().string() +
                               "); give another file");
  }
  if (tvp::recording::same_file(v.parent_path().empty() ? "." : v.parent_path().string(), o.recording) &&
      v.stem() == "video")
    throw std::runtime_error("--video-out " + o.video_out + ": would add a video.* to the recording " + o.recording +
                             " (its frames); give another name");
}

/// The reference must overlap the flight in time, else every statistic would be empty.
void check_reference_overlap(const std::string& path, const std::vector<tvp::recording::TruthRow>& truth,
                             const std::vector<tvp::recording::FrameRow>& frames) {
  if (truth.empty()) throw std::runtime_error(path + ": no reference rows");
  const auto [lo, hi] = std::minmax_element(truth.begin(), truth.end(),
                                            [](const auto& a, const auto& b) { return a.t_ns < b.t_ns; });
  if (hi->t_ns < frames.front().t_ns || lo->t_ns > frames.back().t_ns) {
    auto s = [](std::int64_t t) { return std::to_string(static_cast<double>(t) * 1e-9); };
    throw std::runtime_error(path + ": covers t = " + s(lo->t_ns) + " … " + s(hi->t_ns) + " s, the flight " +
                             s(frames.front().t_ns) + " … " + s(frames.back().t_ns) +
                             " s: no overlap (a reference of another flight, or another clock?)");
  }
}

Inputs open_inputs(const Options& o) {
  Inputs in;
  std::vector<tvp::config::Override> overrides;
  for (const std::string& s : o.sets) overrides.push_back(tvp::config::Override::parse(s));

  const fs::path rec(o.recording);
  if (!fs::exists(rec)) throw std::runtime_error(o.recording + ": no such recording directory or video file");
  if (!o.config.empty() && fs::is_directory(o.config))
    throw std::runtime_error("--config " + o.config + ": is a directory; give the configuration file (e.g. " +
                             (fs::path(o.config) / "config.toml").string() + ")");
  in.out_dir = !o.out.empty()             ? o.out
               : fs::is_directory(rec) ? (rec / "replay").string()
                                       : (rec.parent_path() / (rec.stem().string() + ".replay")).string();
  check_outputs(o, in.out_dir);
  std::string config_path = o.config;
  if (fs::is_directory(rec)) {
    if (!o.frames.empty())
      throw std::runtime_error("--frames " + o.frames + ": only for a plain video; the recording " + o.recording +
                               " has its own frames.csv");
    in.reader = std::make_unique<tvp::recording::RecordingReader>(rec.string());
    in.video = in.reader->video_path();
    in.frames = in.reader->frames();
    in.telemetry = o.telemetry.empty() ? in.reader->telemetry() : tvp::recording::read_telemetry_csv(o.telemetry);
    if (config_path.empty()) {
      config_path = in.reader->config_path();
      if (config_path.empty()) throw std::runtime_error(o.recording + ": no config.toml; give one with --config FILE");
    }
  } else {
    in.video = rec.string();
    if (o.telemetry.empty()) throw std::runtime_error(o.recording + ": a plain video needs --telemetry FILE");
    in.telemetry = tvp::recording::read_telemetry_csv(o.telemetry);
    in.frames = o.frames.empty() ? frames_from_video_rate(in.video, in.telemetry) : tvp::recording::read_frames_csv(o.frames);
    if (config_path.empty()) {
      config_path = (rec.parent_path() / "config.toml").string();
      if (!fs::exists(config_path)) throw std::runtime_error(o.recording + ": give the configuration with --config FILE");
    }
    in.source = tvp::recording::FrameSource::open(in.video);
  }
  if (in.frames.empty()) throw std::runtime_error(in.video + ": no frames");
  in.cfg = tvp::config::load_file(config_path, overrides);
  if (!o.reference.empty()) {
    in.truth = tvp::recording::read_truth_csv(o.reference);
    check_reference_overlap(o.reference, in.truth, in.frames);
  }
  return in;
}

/// The next frame and its frames.csv row (time, UTC if recorded); false at the end. Throws
/// when the video and the frame times disagree (truncated video, extra frames).
bool next_frame(Inputs& in, cv::Mat& grey, tvp::recording::FrameRow& row) {
  if (in.reader) return in.reader->next(grey, row);
  const std::size_t i = static_cast<std::size_t>(in.source->frames_read());
  const bool got = in.source->read(grey);
  if (i >= in.frames.size()) {
    if (got) throw std::runtime_error(in.video + ": has more frames than the " + std::to_string(in.frames.size()) + " frame times");
    return false;
  }
  if (!got) {
    throw std::runtime_error(in.video + ": truncated: " + std::to_string(i) + " frames decoded, " +
                             std::to_string(in.frames.size()) + " frame times listed");
  }
  row = in.frames[i];
  return true;
}

/// The serial byte stream the daemon would have written to one port, as a file.
class FileSink final : public tvp::output::ByteSink {
 public:
  explicit FileSink(const std::string& path) : file_(path, "tvp-replay") {}
  void write(std::span<const std::uint8_t> bytes) override { file_.write(bytes); }
  void close() { file_.commit(); }

 private:
  tvp::recording::AtomicFile file_;
};

class Progress {
 public:
  Progress(std::size_t total, bool quiet) : total_(total), quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1) {}
  void update(std::size_t done, double fps) {
    if (quiet_) return;
    if (tty_) {
      const auto now = std::chrono::steady_clock::now();
      if (done != total_ && now - last_ < std::chrono::milliseconds(100)) return;
      last_ = now;
      const int width = 40;
      const int fill = static_cast<int>(width * static_cast<double>(done) / static_cast<double>(total_));
      std::fprintf(stderr, "\r[%-*s] %3d%%  %zu/%zu frames  %6.1f frames/s", width, std::string(fill, '#').c_str(),
                   static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total_)), done, total_, fps);
      if (done == total_) std::fprintf(stderr, "\n");
    } else {
      const std::size_t step = std::max<std::size_t>(total_ / 10, 1);
      if (done % step == 0 || done == total_) {
        std::fprintf(stderr, "tvp-replay: %zu/%zu frames (%.1f frames/s)\n", done, total_, fps);
      }
    }
  }

 private:
  std::size_t total_;
  bool quiet_, tty_;
  std::chrono::steady_clock::time_point last_{};
};

int run(const Options& o) {
  Inputs in = open_inputs(o);
  const tvp::config::Config& cfg = in.cfg;

  std::optional<tvp::pipeline::ReferenceTrack> reference;
  std::optional<tvp::replay::Visibility> visibility;
  if (!o.reference.empty()) {
    const tvp::geometry::LocalFrame local(cfg.survey.origin());
    std::vector<tvp::pipeline::ReferencePoint> pts;
    tvp::replay::Visibility vis;
    for (const auto& r : in.truth) {
      tvp::pipeline::ReferencePoint p;
      p.t_ns = r.t_ns;
      if (r.uav_ned_m) {
        p.uav_ned_m = *r.uav_ned_m;
      } else if (r.geodetic) {
        p.uav_ned_m = local.to_ned(*r.geodetic);
      } else {
        continue;
      }
      p.yaw_rad = r.yaw_rad;
      pts.push_back(p);
      if (r.target_visible) {
        vis.t_ns.push_back(r.t_ns);
        vis.visible.push_back(*r.target_visible);
        // The whole big target is inside when its centre is half a diagonal from every border.
        bool whole = *r.target_visible;
        if (whole && r.target_px && r.target_size_px) {
          const double half_diag = *r.target_size_px * std::numbers::sqrt2 / 2.0;
          const auto& K = cfg.camera.intrinsics;
          const Eigen::Vector2d& c = *r.target_px;
          whole = c.x() >= half_diag && c.y() >= half_diag && c.x() <= K.width_px - 1 - half_diag &&
                  c.y() <= K.height_px - 1 - half_diag;
        }
        vis.fully_visible.push_back(whole);
      }
    }
    if (pts.empty()) throw std::runtime_error(o.reference + ": no usable reference rows");
    reference.emplace(std::move(pts));
    if (!vis.t_ns.empty() && std::is_sorted(vis.t_ns.begin(), vis.t_ns.end())) visibility = std::move(vis);
  }

  std::optional<tvp::pipeline::Pipeline> pipe_storage;
  try {
    pipe_storage.emplace(cfg);
  } catch (const std::invalid_argument& e) {  // e.g. a detector parameter it rejects
    throw std::runtime_error(cfg.path + ": " + e.what());
  }
  tvp::pipeline::Pipeline& pipe = *pipe_storage;
  tvp::recording::StagedDirectory out(in.out_dir, "tvp-replay");
  tvp::recording::FixesCsvWriter fixes_csv(out.staged("fixes.csv"));

  // The bytes the daemon would send to the flight controller ([outputs]). Their UTC comes
  // from the recording (frames.csv utc_ns, what the recorder stamped its outputs with) or,
  // for frames without one, the fixed fallback (link::kFallbackUtcUnixNs + t_ns): the same
  // input always gives the same bytes. A replay has no FC local position: PX4-mode
  // LANDING_TARGET is not sent.
  tvp::output::FixOutputs fc_outputs(cfg.outputs, cfg.survey.origin());
  tvp::link::UtcTimeline utc(cfg.outputs.utc);
  std::optional<FileSink> nmea_sink, mavlink_sink;
  if (cfg.outputs.nmea) nmea_sink.emplace(out.staged("nmea.txt"));
  if (cfg.outputs.mavlink) mavlink_sink.emplace(out.staged("mavlink.bin"));

  std::optional<tvp::recording::PendingFile> video_file;
  std::optional<tvp::replay::Annotator> annotator;
  if (!o.video_out.empty()) {
    video_file.emplace(o.video_out, "tvp-replay");
    annotator.emplace(video_file->temp_path(), o.video_out, cfg, pipe.camera());
  }

  const std::size_t n = in.frames.size();
  std::vector<tvp::Fix> fixes;
  std::vector<tvp::replay::FrameFacts> facts;
  fixes.reserve(n);
  facts.reserve(n);
  Progress progress(n, o.quiet);

  // The daemon's run loop (src/runloop): a frame waits until the telemetry covers its
  // exposure time, bounded by a deadline. A daemon recording says when each sample arrived
  // and when each frame was processed, and the replay feeds exactly those samples; other
  // recordings get the model (runloop/playback.hpp).
  const tvp::runloop::LoopParams loop_params = tvp::runloop::loop_params(cfg);
  tvp::runloop::RunLoop loop(pipe, loop_params);
  tvp::runloop::TelemetryPlayback playback(in.telemetry, loop_params);
  std::size_t inconsistent = 0;
  std::int64_t unrecorded = 0;
  cv::Mat grey;
  const auto start = std::chrono::steady_clock::now();
  std::int64_t t = 0;
  tvp::recording::FrameRow row;
  for (std::size_t i = 0;; ++i) {
    const auto d0 = std::chrono::steady_clock::now();
    if (!next_frame(in, grey, row)) break;
    t = row.t_ns;
    if (row.utc_ns) utc.offer(tvp::link::UtcSource::recording, *row.utc_ns, t);
    const auto d1 = std::chrono::steady_clock::now();
    tvp::tools::InterruptGuard::check();
    // Frames are checked here, where they enter; the pipeline itself never throws.
    if (!pipe.accepts(grey)) {
      // Name the file the size came from: the calibration when there is one.
      const std::string size_from = cfg.camera.calibration_file.empty()
                                        ? "[camera] in " + cfg.path
                                        : "the calibration " + cfg.camera.resolved_calibration_path;
      throw std::runtime_error(in.video + ": " + (i == 0 ? std::string("frames are ") : "frame " + std::to_string(i) + " is ") +
                               std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                               (grey.type() == CV_8UC1 ? "" : " (not 8-bit grey)") + " but " + size_from +
                               " is " + std::to_string(pipe.camera().width_px()) + "x" +
                               std::to_string(pipe.camera().height_px()));
    }
    std::int64_t proc_ns = 0;
    if (row.proc_ns && playback.recorded()) {
      proc_ns = *row.proc_ns;
      playback.feed_until(loop, proc_ns);
      if (loop.ready(t, proc_ns) == tvp::runloop::Release::wait) ++inconsistent;
    } else {
      proc_ns = tvp::runloop::modelled_processing_time(loop, playback, t, t);
    }
    unrecorded += row.unrecorded_before.value_or(0);
    if (o.realtime) {
      std::this_thread::sleep_until(start + std::chrono::nanoseconds(t - in.frames.front().t_ns));
    }
    const tvp::pipeline::FrameResult& r = loop.process(grey, t, proc_ns);
    fixes_csv.write(r.fix);
    fixes.push_back(r.fix);
    const tvp::AttitudeSample att_at_fix{t, r.attitude.roll_rad, r.attitude.pitch_rad, r.attitude.yaw_rad};
    fc_outputs.on_fix(r.fix, att_at_fix, utc.utc_ns(t), std::nullopt, nmea_sink ? &*nmea_sink : nullptr,
                      mavlink_sink ? &*mavlink_sink : nullptr);
    tvp::replay::FrameFacts f;
    f.detected = r.detection->found;
    f.mode = r.detection->mode;
    f.detected_target = r.detection->found ? r.detection->target : tvp::TargetKind::none;
    f.decode_ms = std::chrono::duration<double, std::milli>(d1 - d0).count();
    f.detect_ms = r.timings.detect_ms;
    f.binarise_ms = r.detection->timings.binarise_ms;
    f.segment_ms = r.detection->timings.segment_ms;
    f.match_ms = r.detection->timings.match_ms;
    f.telemetry_ms = r.timings.telemetry_ms;
    f.geometry_ms = r.timings.geometry_ms;
    f.output_ms = r.timings.output_ms;
    f.beyond_detector_ms = r.timings.beyond_detector_ms();
    f.total_ms = r.timings.total_ms;
    f.wait_ms = static_cast<double>(proc_ns - t) * 1e-6;
    facts.push_back(f);
    if (annotator) annotator->write(grey, r);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    progress.update(i + 1, elapsed > 0 ? static_cast<double>(i + 1) / elapsed : 0.0);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fixes_csv.close();
  if (nmea_sink) nmea_sink->close();
  if (mavlink_sink) mavlink_sink->close();
  if (annotator) annotator->close();  // checks that every frame reached the file

  std::optional<tvp::pipeline::Evaluation> eval;
  if (reference) eval = tvp::pipeline::evaluate(fixes, *reference);
  // A renderer truth (true attitude per frame) also gives the telemetry-only floor.
  std::optional<tvp::pipeline::TelemetryFloor> floor;
  if (reference) {
    std::vector<tvp::pipeline::TruthPose> poses;
    for (const auto& r : in.truth) {
      if (!r.uav_ned_m || !r.roll_rad || !r.pitch_rad || !r.yaw_rad) continue;
      poses.push_back({r.t_ns, *r.uav_ned_m, {*r.roll_rad, *r.pitch_rad, *r.yaw_rad}});
    }
    if (!poses.empty()) floor = tvp::pipeline::telemetry_floor(cfg, in.telemetry.attitude, in.telemetry.height, poses);
  }

  tvp::replay::RunInfo info;
  info.recording = o.recording;
  info.video = in.video;
  info.decoder = in.reader ? in.reader->decoder_description() : in.source->decoder_description();
  info.config = cfg.path;
  info.reference = o.reference;
  info.width_px = grey.cols;
  info.height_px = grey.rows;
  info.wall_s = wall_s;
  info.hold_s = cfg.smoothing.hold_s;
  info.telemetry_feed = !in.frames.empty() && in.frames.front().proc_ns && playback.recorded() ? "recorded" : "model";
  info.inconsistent_frames = inconsistent;
  info.unrecorded_frames = unrecorded;
  const nlohmann::json summary = tvp::replay::make_summary(info, fixes, facts, eval, visibility, floor);
  const std::string table = tvp::replay::summary_table(summary);
  tvp::recording::write_file_atomically(out.staged("summary.json"), summary.dump(2) + "\n", "tvp-replay");
  tvp::recording::write_file_atomically(out.staged("summary.txt"), table, "tvp-replay");
  const auto plots = tvp::replay::write_plots(out.staged(""), fixes, eval, reference ? &*reference : nullptr);
  tvp::tools::InterruptGuard::check();
  out.commit(kOutputNames);
  if (video_file) video_file->commit();

  if (!o.quiet) {
    std::cout << table;
    std::cout << "outputs       " << out.final_dir() << "/ fixes.csv summary.json summary.txt";
    if (cfg.outputs.nmea) std::cout << " nmea.txt";
    if (cfg.outputs.mavlink) std::cout << " mavlink.bin";
    for (const auto& p : plots) std::cout << " " << p;
    std::cout << "\n";
    if (!o.video_out.empty()) std::cout << "annotated     " << o.video_out << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Runs the tvp pipeline over a recording (faster than real time) and reports fixes and accuracy."};
  Options o;
  app.add_option("RECORDING", o.recording, "recording directory, or a plain video file (with --telemetry)")->required();
  app.add_option("--config", o.config, "configuration (default: RECORDING/config.toml)");
  app.add_option("--set", o.sets, "override a configuration key, e.g. --set smoothing.step_h_m=0.2 (repeatable)");
  app.add_option("--out", o.out, "output directory (default: RECORDING/replay)");
  app.add_option("--reference", o.reference, "reference track (truth.csv or an RTK track) for accuracy statistics");
  app.add_option("--video-out", o.video_out, "annotated video (.mkv FFV1, .avi MJPG, .mp4)");
  app.add_option("--telemetry", o.telemetry, "telemetry CSV (plain video input; default RECORDING/telemetry.csv)");
  app.add_option("--frames", o.frames, "frame times CSV index,t_ns (plain video input; default: the video's rate)");
  app.add_flag("--realtime", o.realtime, "pace the frames at their recorded rate");
  app.add_flag("--quiet", o.quiet, "no progress and no table (errors still go to stderr)");
  // Errors are reported once, by us, naming the file; OpenCV's backend probing chatter
  // (GStreamer, image-sequence patterns) would only bury them.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  tvp::recording::quiet_libav_logging();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  tvp::tools::InterruptGuard interrupts;
  try {
    return run(o);
  } catch (const tvp::tools::Interrupted& e) {
    if (!o.quiet && ::isatty(STDERR_FILENO) == 1) std::fputc('\n', stderr);
    std::fprintf(stderr, "tvp-replay: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    if (!o.quiet && ::isatty(STDERR_FILENO) == 1) std::fputc('\n', stderr);  // end a progress line
    std::fprintf(stderr, "tvp-replay: error: %s\n", e.what());
    return 1;
  }
}
