// tvp-capture: what an engineer runs first on a new board or camera.
//
//   tvp-capture --list [--device /dev/video0]
//       every V4L2 node (formats, sizes, rates, controls, stable /dev/v4l links) and every
//       libcamera camera;
//   tvp-capture --seconds 10 [--out DIR] [--config tvpd.toml] [--set capture.key=value …]
//               [--source v4l2|libcamera|file] [--device D] [--format F] [--size WxH] [--fps F]
//               [--exposure-us N] [--gain G]
//       captures through the same capture library as the daemon and prints the measured rate,
//       the timestamp jitter, the drops (camera vs. this program), the per-frame capture cost
//       and the hand-off latency; with --out, writes a recording directory (conventions.md:
//       video as tvp::recording writes it, frames.csv index,t_ns, an empty telemetry.csv,
//       config.toml with the [camera] and [capture] in force).
//
// Errors are one line, exit code 1; a recording that fails is not left half-written (it is
// staged beside DIR and renamed into place when complete).

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>
#include <toml++/toml.h>

#include "tvp/capture/open.hpp"
#include "tvp/capture/v4l2.hpp"
#include "tvp/config/config.hpp"
#include "tvp/recording/recording.hpp"
#if TVP_CAPTURE_HAVE_LIBCAMERA
#include "tvp/capture/libcamera.hpp"
#endif

namespace {

namespace fs = std::filesystem;
namespace cap = tvp::capture;
using namespace std::chrono_literals;

/// Set by SIGINT/SIGTERM: stop capturing and finish the recording normally.
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

/// Frames copied for the encoder, at most: beyond it a frame is timed but not recorded.
constexpr int kDefaultQueueFrames = 16;
/// next() waits this long per call, so that Ctrl-C and the end of the capture are prompt.
constexpr auto kPollTimeout = 500ms;

struct Args {
  bool list = false;
  double seconds = 0.0;
  std::string out;
  std::string config;
  std::vector<std::string> sets;
  std::string source, device, format, size;
  double fps = -1.0;
  int exposure_us = -1;
  double gain = -1.0;
  int queue_frames = kDefaultQueueFrames;
  bool verbose = false;
};

std::string ms(double ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f ms", ns / 1e6);
  return b;
}

// ------------------------------------------------------------------------------ --list
void print_node(const std::string& path) {
  cap::v4l2::NodeReport r;
  try {
    r = cap::v4l2::describe(path);
  } catch (const cap::CaptureError& e) {
    std::printf("%s\n", e.what());
    return;
  }
  std::printf("%s  %s (%s), %s\n", path.c_str(), r.card.c_str(), r.driver.c_str(), r.bus_info.c_str());
  for (const auto& l : cap::v4l2::stable_links(path)) std::printf("  link: %s\n", l.c_str());
  if (!r.video_capture) {
    std::printf("  not a streaming video capture node (metadata, output or codec node): not usable by tvp\n");
    return;
  }
  std::printf("  API: %s-planar; current format %s\n", r.multiplanar ? "multi" : "single", r.current.c_str());
  for (const auto& in : r.inputs) std::printf("  input %s\n", in.c_str());
  std::printf("  formats:\n");
  for (const auto& f : r.formats) {
    std::printf("    %-4s %-28s %s\n", cap::v4l2::fourcc_text(f.fourcc).c_str(), f.description.c_str(),
                f.format ? ("tvp: pixel_format = \"" + std::string(cap::to_string(*f.format)) + "\"").c_str()
                         : "(tvp does not read it)");
    if (!f.format) continue;
    for (const auto& s : f.sizes) {
      std::string rates;
      for (double fps : s.fps) {
        char b[16];
        std::snprintf(b, sizeof b, "%s%g", rates.empty() ? "" : " ", fps);
        rates += b;
      }
      if (s.discrete())
        std::printf("         %5dx%-5d  Hz: %s\n", s.max_width_px, s.max_height_px, rates.c_str());
      else
        std::printf("         %dx%d to %dx%d step %dx%d  Hz at the largest: %s\n", s.min_width_px, s.min_height_px,
                    s.max_width_px, s.max_height_px, s.step_width_px, s.step_height_px, rates.c_str());
    }
  }
  std::printf("  controls:\n");
  for (const auto& c : r.controls) {
    std::string value = c.value ? std::to_string(*c.value) : "-";
    std::printf("    %-32s %-7s %lld..%lld step %lld default %lld = %s%s%s\n", c.name.c_str(), c.type.c_str(),
                static_cast<long long>(c.minimum), static_cast<long long>(c.maximum), static_cast<long long>(c.step),
                static_cast<long long>(c.default_value), value.c_str(), c.inactive ? " (inactive)" : "",
                c.read_only ? " (read-only)" : "");
    for (const auto& m : c.menu) std::printf("        %s\n", m.c_str());
  }
}

int list(const Args& a, const cap::Logger& log) {
  const std::vector<std::string> nodes = a.device.empty() ? cap::v4l2::list_nodes() : std::vector{a.device};
  std::printf("V4L2 video nodes:%s\n", nodes.empty() ? " none (no camera driver loaded?)" : "");
  for (const auto& n : nodes) print_node(n);
#if TVP_CAPTURE_HAVE_LIBCAMERA
  if (!a.device.empty()) return 0;
  try {
    const auto cams = cap::libcamera::list_cameras(log);
    std::printf("\nlibcamera %s cameras:%s\n", cap::libcamera::version().c_str(), cams.empty() ? " none" : "");
    for (std::size_t i = 0; i < cams.size(); ++i) {
      const auto& c = cams[i];
      std::printf("%zu: %s%s%s%s\n", i, c.id.c_str(), c.model.empty() ? "" : ("  model " + c.model).c_str(),
                  c.location.empty() ? "" : ("  location " + c.location).c_str(), "");
      for (const auto& f : c.formats) std::printf("  format %s\n", f.c_str());
      for (const auto& k : c.controls) std::printf("  control %s\n", k.c_str());
    }
  } catch (const cap::CaptureError& e) {
    std::printf("\n%s\n", e.what());
  }
#else
  (void)log;
  std::printf("\nlibcamera: not built into this program (configure with -DTVP_LIBCAMERA=ON)\n");
#endif
  return 0;
}

// --------------------------------------------------------------------------- recording
/// Recording staged beside DIR and renamed into place by commit(); removed otherwise.
class StagedDir {
 public:
  explicit StagedDir(const std::string& dir) : dir_(fs::absolute(dir).lexically_normal()) {
    if (dir_.filename().empty()) dir_ = dir_.parent_path();
    if (fs::exists(dir_) && !(fs::is_directory(dir_) && fs::is_empty(dir_)))
      throw std::runtime_error(dir_.string() + ": exists and is not empty; choose a new directory");
    tmp_ = dir_.parent_path() / ("." + dir_.filename().string() + ".tvp-capture-" + std::to_string(::getpid()));
    fs::remove_all(tmp_);
  }
  ~StagedDir() {
    std::error_code ec;
    if (!committed_) fs::remove_all(tmp_, ec);
  }
  std::string path() const { return tmp_.string(); }
  void commit() {
    std::error_code ec;
    fs::remove(dir_, ec);  // an empty DIR given by the user
    fs::rename(tmp_, dir_);
    committed_ = true;
  }
  const fs::path& final_path() const { return dir_; }

 private:
  fs::path dir_, tmp_;
  bool committed_ = false;
};

/// The configuration in force, as the recording's config.toml: the input file's sections,
/// with [camera] at the captured size (and its calibration copied beside it) and [capture]
/// as negotiated.
std::string recording_config(const std::string& input_path, const tvp::config::Config& cfg, const cap::StreamInfo& info,
                             const std::string& calibration_name) {
  toml::table root = input_path.empty() ? toml::table{} : toml::parse_file(input_path);
  if (!root.contains("camera")) root.insert("camera", toml::table{});
  toml::table& camera = *root["camera"].as_table();
  camera.insert_or_assign("width_px", info.width_px);
  camera.insert_or_assign("height_px", info.height_px);
  if (!calibration_name.empty()) camera.insert_or_assign("calibration_file", calibration_name);
  const cap::CaptureParams& p = cfg.capture;
  toml::table c;
  c.insert("source", std::string(cap::to_string(p.source)));
  c.insert("device", p.device_or_default());
  c.insert("pixel_format", std::string(cap::to_string(info.format)));
  c.insert("width_px", 0);
  c.insert("height_px", 0);
  c.insert("fps", info.fps > 0.0 ? info.fps : p.fps);
  c.insert("exposure_us", p.exposure_us);
  c.insert("max_exposure_us", p.max_exposure_us);
  c.insert("gain", p.gain);
  c.insert("buffers", p.buffers);
  c.insert("stall_timeout_ms", p.stall_timeout_ms);
  c.insert("readout_us", p.readout_us);
  c.insert("file_pace", std::string(cap::to_string(p.file_pace)));
  root.insert_or_assign("capture", std::move(c));
  std::ostringstream o;
  o << "# Written by tvp-capture: the configuration in force for this recording ("
    << info.device_format << " " << info.width_px << "x" << info.height_px << " from " << info.description << ").\n\n"
    << root << "\n";
  return o.str();
}

/// Copies of frames on their way to the encoder thread; allocated once.
class EncoderQueue {
 public:
  EncoderQueue(int frames, int width_px, int height_px)
      : w_(width_px), h_(height_px), store_(static_cast<std::size_t>(frames) * width_px * height_px) {
    for (int i = 0; i < frames; ++i) free_.push_back(i);
  }
  /// Copies the frame if a slot is free; false = the encoder is behind (not recorded). With
  /// wait, waits for a slot instead (a file read as fast as possible: nothing to lose).
  bool push(const cap::LumaView& v, std::int64_t t_ns, bool wait) {
    int slot;
    {
      std::unique_lock lock(m_);
      if (wait) freed_cv_.wait(lock, [this] { return !free_.empty(); });
      if (free_.empty()) return false;
      slot = free_.front();
      free_.pop_front();
    }
    std::uint8_t* dst = slot_data(slot);
    for (int r = 0; r < h_; ++r) std::memcpy(dst + static_cast<std::size_t>(r) * w_, v.row(r), static_cast<std::size_t>(w_));
    {
      const std::lock_guard lock(m_);
      ready_.push_back({slot, t_ns});
    }
    cv_.notify_one();
    return true;
  }
  void finish() {
    {
      const std::lock_guard lock(m_);
      done_ = true;
    }
    cv_.notify_one();
  }
  /// Encoder thread: writes frames until finish() and the queue is empty.
  void drain(tvp::recording::RecordingWriter& writer) {
    for (;;) {
      Item item;
      {
        std::unique_lock lock(m_);
        cv_.wait(lock, [this] { return !ready_.empty() || done_; });
        if (ready_.empty()) return;
        item = ready_.front();
        ready_.pop_front();
      }
      const cv::Mat m(h_, w_, CV_8UC1, slot_data(item.slot));
      writer.write_frame(m, item.t_ns);
      {
        const std::lock_guard lock(m_);
        free_.push_back(item.slot);
      }
      freed_cv_.notify_one();
    }
  }

 private:
  struct Item {
    int slot = 0;
    std::int64_t t_ns = 0;
  };
  std::uint8_t* slot_data(int slot) { return store_.data() + static_cast<std::size_t>(slot) * w_ * h_; }
  int w_, h_;
  std::vector<std::uint8_t> store_;
  std::mutex m_;
  std::condition_variable cv_, freed_cv_;
  std::deque<int> free_;
  std::deque<Item> ready_;
  bool done_ = false;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

// ----------------------------------------------------------------------------- capture
int capture(const Args& a, const cap::Logger& log) {
  using namespace tvp;
  std::vector<config::Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(config::Override::parse(s));
  auto set = [&](const std::string& key, const std::string& value) {
    overrides.push_back(config::Override::parse(key + "=" + value));
  };
  auto quoted = [](const std::string& s) { return "\"" + s + "\""; };
  if (!a.source.empty()) set("capture.source", quoted(a.source));
  if (!a.device.empty()) set("capture.device", quoted(a.device));
  if (!a.format.empty()) set("capture.pixel_format", quoted(a.format));
  if (!a.size.empty()) {
    int w = 0, h = 0;
    char x = 0;
    std::istringstream in(a.size);
    if (!(in >> w >> x >> h) || x != 'x' || w <= 0 || h <= 0 || !in.eof())
      throw std::runtime_error("--size " + a.size + ": expected WIDTHxHEIGHT, e.g. 1280x720");
    // The size is the camera model's too ([capture] follows [camera]).
    set("camera.width_px", std::to_string(w));
    set("camera.height_px", std::to_string(h));
  }
  if (a.fps >= 0) set("capture.fps", std::to_string(a.fps));
  if (a.exposure_us >= 0) set("capture.exposure_us", std::to_string(a.exposure_us));
  if (a.gain >= 0) set("capture.gain", std::to_string(a.gain));
  const config::Config cfg = a.config.empty()
                                 ? config::load_string("", "built-in defaults", fs::current_path().string(), overrides)
                                 : config::load_file(a.config, overrides);

  std::optional<StagedDir> staged;
  bool ffv1 = false;
  if (!a.out.empty()) {
    staged.emplace(a.out);  // refuses a non-empty DIR before opening the camera
    // The encoder probe takes a moment: before streaming starts, not while frames queue up.
    fs::create_directories(staged->path());
    ffv1 = recording::ffv1_round_trip_works(staged->path());
  }

  auto source = cap::open_source(cfg.capture, log);
  const cap::StreamInfo info = source->info();
  std::printf("tvp-capture: %s %s: %s %dx%d (%s) @%g Hz nominal, %d buffers; exposure %s, gain %s\n",
              std::string(cap::to_string(info.source)).c_str(), info.device.c_str(), info.device_format.c_str(),
              info.width_px, info.height_px, info.description.c_str(), info.fps, info.buffers,
              info.exposure_auto ? "automatic" : (std::to_string(info.exposure_us) + " µs").c_str(),
              info.gain_auto ? "automatic" : std::to_string(info.gain).c_str());

  std::unique_ptr<recording::RecordingWriter> writer;
  std::unique_ptr<EncoderQueue> queue;
  std::thread encoder;
  std::exception_ptr encoder_error;
  if (staged) {
    recording::RecordingWriterOptions o;
    o.format = ffv1 ? recording::VideoFormat::ffv1_mkv : recording::VideoFormat::png_sequence;
    o.width_px = info.width_px;
    o.height_px = info.height_px;
    o.fps = info.fps > 0 ? info.fps : 30.0;
    writer = std::make_unique<recording::RecordingWriter>(staged->path(), o);
    queue = std::make_unique<EncoderQueue>(a.queue_frames, info.width_px, info.height_px);
    encoder = std::thread([&] {
      try {
        queue->drain(*writer);
      } catch (...) {
        encoder_error = std::current_exception();
      }
    });
  }

  // A camera does not wait for the encoder (frames it cannot keep up with are timed, not
  // recorded); a file read as fast as possible does.
  const bool wait_for_encoder = info.source == cap::SourceKind::file && cfg.capture.file_pace == cap::FilePace::fast;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::vector<double> intervals_ns, handoff_ns;
  intervals_ns.reserve(static_cast<std::size_t>(a.seconds * 1000));
  handoff_ns.reserve(static_cast<std::size_t>(a.seconds * 1000));
  std::int64_t first_t = 0, last_t = 0, start_ns = cap::monotonic_now_ns();
  std::uint64_t frames = 0, skipped_encoder = 0, not_increasing = 0, losses = 0;
  std::int64_t exposure_min_us = 0, exposure_max_us = 0;  // E of the timestamp model
  std::uint32_t dropped = 0;
  cap::Status final_status = cap::Status::ok;
  cap::SourceStats at_first;
  cap::Frame f;
  while (!g_stop && cap::monotonic_now_ns() - start_ns < static_cast<std::int64_t>(a.seconds * 1e9)) {
    const cap::Status s = source->next(f, kPollTimeout);
    if (s == cap::Status::timeout) continue;
    if (s == cap::Status::device_lost) {
      ++losses;
      std::printf("tvp-capture: device lost (%s); reopening\n", source->last_error().c_str());
      continue;
    }
    if (s != cap::Status::ok) {
      final_status = s;
      break;
    }
    handoff_ns.push_back(static_cast<double>(cap::monotonic_now_ns() - f.dequeue_ns()));
    if (frames > 0 && f.t_ns() <= last_t) {
      ++not_increasing;  // a clock fault of the device: reported, and not recorded
      continue;
    }
    // Intervals between consecutive frames only; across a drop they span several frames.
    if (frames > 0 && f.dropped_before() == 0) intervals_ns.push_back(static_cast<double>(f.t_ns() - last_t));
    if (frames == 0) {
      at_first = source->stats();  // drops before the first frame are not the camera's
      first_t = f.t_ns();
      exposure_min_us = exposure_max_us = f.exposure_us();
    }
    exposure_min_us = std::min(exposure_min_us, f.exposure_us());
    exposure_max_us = std::max(exposure_max_us, f.exposure_us());
    if (frames > 0) dropped += f.dropped_before();
    last_t = f.t_ns();
    ++frames;
    if (queue && !queue->push(f.luma(), f.t_ns(), wait_for_encoder)) ++skipped_encoder;
  }
  f.release();
  const cap::SourceStats st = source->stats();
  const std::string last_error = source->last_error();
  source.reset();
  if (queue) {
    queue->finish();
    encoder.join();
    if (encoder_error) std::rethrow_exception(encoder_error);
  }
  if (final_status == cap::Status::failed) throw std::runtime_error(info.device + ": " + last_error);
  if (frames == 0) throw std::runtime_error(info.device + ": no frame within " + std::to_string(a.seconds) + " s");

  // ------------------------------------------------------------------------- report
  const double span_s = static_cast<double>(last_t - first_t) / 1e9;
  const double rate = frames > 1 && span_s > 0 ? static_cast<double>(frames - 1 + dropped) / span_s : 0.0;
  double mean = 0, var = 0;
  for (double d : intervals_ns) mean += d;
  mean /= std::max<std::size_t>(1, intervals_ns.size());
  for (double d : intervals_ns) var += (d - mean) * (d - mean);
  const double sigma = intervals_ns.size() > 1 ? std::sqrt(var / static_cast<double>(intervals_ns.size() - 1)) : 0.0;
  std::vector<double> deviation;
  for (double d : intervals_ns) deviation.push_back(std::abs(d - mean));
  std::printf("frames: %llu in %.2f s (frame times)%s\n", static_cast<unsigned long long>(frames), span_s,
              final_status == cap::Status::end_of_stream ? ", end of stream" : (g_stop ? ", stopped" : ""));
  std::printf("rate: %.3f Hz measured from the timestamps (nominal %g Hz)\n", rate, info.fps);
  if (!intervals_ns.empty())
    std::printf("interval: mean %s, jitter σ %s, min %s, max %s, p99 |Δ − mean| %s (%zu intervals)\n", ms(mean).c_str(),
                ms(sigma).c_str(), ms(*std::min_element(intervals_ns.begin(), intervals_ns.end())).c_str(),
                ms(*std::max_element(intervals_ns.begin(), intervals_ns.end())).c_str(),
                ms(percentile(deviation, 0.99)).c_str(), intervals_ns.size());
  std::printf("drops: %llu by the camera/driver (sequence gaps), %llu in the hand-off (this program too slow), %llu "
              "corrupt buffers, %llu device loss(es), %llu non-increasing timestamps\n",
              static_cast<unsigned long long>(st.dropped_driver - at_first.dropped_driver),
              static_cast<unsigned long long>(st.dropped_handoff - at_first.dropped_handoff),
              static_cast<unsigned long long>(st.frames_errored - at_first.frames_errored),
              static_cast<unsigned long long>(losses),
              static_cast<unsigned long long>(not_increasing));
  if (exposure_max_us > 0)
    std::printf("exposure in the timestamp model: %lld–%lld µs\n", static_cast<long long>(exposure_min_us),
                static_cast<long long>(exposure_max_us));
  else
    std::printf("exposure in the timestamp model: unknown (automatic, not reported by the device): frame times are "
                "the device's stamps ± half an exposure\n");
  std::printf("capture thread, dequeue → luma view: %s per frame (mean of %llu); hand-off to this program: median %s, "
              "p99 %s\n",
              ms(static_cast<double>(st.capture_work_ns) / std::max<double>(1, static_cast<double>(st.frames_captured)))
                  .c_str(),
              static_cast<unsigned long long>(st.frames_captured), ms(percentile(handoff_ns, 0.5)).c_str(),
              ms(percentile(handoff_ns, 0.99)).c_str());
  if (staged) {
    std::string calibration_name;
    if (!cfg.camera.resolved_calibration_path.empty()) {
      calibration_name = fs::path(cfg.camera.resolved_calibration_path).filename().string();
      fs::copy_file(cfg.camera.resolved_calibration_path, fs::path(staged->path()) / calibration_name);
    }
    writer->write_config(recording_config(a.config, cfg, info, calibration_name));
    const int written = writer->frames_written();
    writer->close();
    staged->commit();
    std::printf("recorded: %d frames to %s (%s, frames.csv, telemetry.csv, config.toml); %llu timed but not recorded "
                "(the encoder was slower than the camera)\n",
                written, staged->final_path().c_str(), ffv1 ? "video.mkv FFV1" : "frames/*.png",
                static_cast<unsigned long long>(skipped_encoder));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"tvp-capture: list cameras, or capture through tvp's capture library and measure rate, jitter and "
               "drops (optionally into a recording directory)"};
  app.add_flag("--list", a.list, "list V4L2 nodes (formats, sizes, rates, controls) and libcamera cameras");
  app.add_option("--seconds", a.seconds, "capture this long, s")->check(CLI::PositiveNumber);
  app.add_option("--out", a.out, "write a recording directory (must not exist, or be empty)");
  app.add_option("--config", a.config, "tvpd.toml for [camera] and [capture] (default: built-in defaults)");
  app.add_option("--set", a.sets, "override a config key: section.key=value (repeatable)");
  app.add_option("--source", a.source, "capture.source: v4l2 | libcamera | file");
  app.add_option("--device", a.device, "capture.device: /dev/videoN, /dev/v4l/by-id/…, a camera id/index, a recording");
  app.add_option("--format", a.format, "capture.pixel_format: auto | grey | nv12 | nv16 | yuv420 | yuyv | uyvy");
  app.add_option("--size", a.size, "WIDTHxHEIGHT (sets [camera] width_px/height_px)");
  app.add_option("--fps", a.fps, "capture.fps, Hz (0 = the device's rate)");
  app.add_option("--exposure-us", a.exposure_us, "capture.exposure_us (0 = automatic)");
  app.add_option("--gain", a.gain, "capture.gain (0 = automatic)");
  app.add_option("--queue-frames", a.queue_frames, "frames buffered for the encoder")->check(CLI::Range(1, 1024))
      ->capture_default_str();
  app.add_flag("--verbose", a.verbose, "debug messages of the capture library");
  CLI11_PARSE(app, argc, argv);
  const cap::Logger log({}, a.verbose ? cap::LogLevel::debug : cap::LogLevel::info);
  try {
    if (a.list) return list(a, log);
    if (a.seconds <= 0) throw std::runtime_error("give --list, or --seconds N (with --out DIR to record)");
    return capture(a, log);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tvp-capture: %s\n", e.what());
    return 1;
  }
}
