#pragma once
// tvpd's processing thread: frames from the capture source through the run loop (src/runloop)
// and the pipeline; fixes to the I/O thread, frames and fixes to the recorder, health
// changes to the log and the FC. It alone owns the pipeline.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "queues.hpp"
#include "tvp/capture/frame_source.hpp"
#include "tvp/config/config.hpp"
#include "tvp/daemon/health.hpp"
#include "tvp/daemon/log.hpp"
#include "tvp/pipeline/pipeline.hpp"
#include "tvp/runloop/run_loop.hpp"

namespace tvp::daemon {

class IoThread;
class Recorder;

/// A repeating fault (frames dropped before the pipeline, frames released at their
/// deadline): logged once when it starts and once, with its count, when it ends.
struct Episode {
  bool active = false;
  std::uint64_t count = 0;
  std::int64_t last_ns = 0;
  /// Returns true when this occurrence starts an episode (log it).
  bool hit(std::int64_t now_ns, std::uint64_t n = 1);
  /// The count of an episode that ended (none for 5 s), else 0.
  std::uint64_t ended(std::int64_t now_ns);
};

/// What the processing thread reports (copied under a lock once per frame).
struct ProcessingSnapshot {
  bool camera_ok = false;
  std::string camera_problem;
  std::uint64_t iterations = 0;      ///< loop turns (frames, timeouts, losses): the watchdog's "alive"
  std::uint64_t frames = 0;          ///< processed
  std::uint64_t valid_fixes = 0;
  std::uint64_t frames_dropped_capture = 0;  ///< lost before the pipeline (hand-off: the pipeline was busy; driver gaps)
  std::uint64_t frames_skipped = 0;  ///< delivered but not processed (time not after the previous, FC clock unknown)
  std::uint64_t released_covered = 0, released_stale = 0, released_deadline = 0;
  std::uint64_t idle_epochs = 0;     ///< no-fix epochs sent while no frame arrived
  double fps = 0.0;                  ///< processed, over the last second
  double pipeline_ms_max = 0.0;
  bool detected = false;
  SearchMode mode = SearchMode::full;
  TargetKind target = TargetKind::none;
  Fix last_fix;
  std::uint64_t reloads = 0;
};

/// A reloaded configuration ready to take over at the next frame.
struct ReloadPackage {
  config::Config config;
  std::string effective_toml;
  std::unique_ptr<pipeline::Pipeline> pipeline;
};

class Processing {
 public:
  Processing(const config::Config& cfg, Log& log, TelemetryQueue& telemetry, IoThread& io, Recorder* recorder);
  ~Processing();
  Processing(const Processing&) = delete;
  Processing& operator=(const Processing&) = delete;

  void start();
  void stop();
  /// Takes over at the next frame (control thread).
  void reload(std::unique_ptr<ReloadPackage> package);
  [[nodiscard]] ProcessingSnapshot snapshot() const;

 private:
  void run();
  bool ensure_source(std::int64_t now_ns);
  void drain_telemetry();
  void process_frame(capture::Frame& frame);
  void idle(std::int64_t now_ns);
  void apply_reload();
  void health_events();
  std::optional<std::int64_t> frame_time(const capture::Frame& frame, std::int64_t now_ns);

  config::Config cfg_;
  Log& log_;
  TelemetryQueue& telemetry_;
  IoThread& io_;
  Recorder* recorder_;
  capture::Logger capture_log_;
  std::unique_ptr<pipeline::Pipeline> pipeline_;
  runloop::RunLoop loop_;
  HealthMonitor health_;
  std::vector<HealthEvent> events_;
  std::vector<TelemetryQueue::Item> drained_;

  std::unique_ptr<capture::FrameSource> source_;
  std::int64_t next_open_ns_ = 0;
  std::int64_t open_backoff_ns_;
  bool source_ended_ = false;
  std::string open_error_;
  std::uint64_t open_failures_ = 0;
  bool file_source_;
  std::optional<std::int64_t> file_offset_ns_;  // file_clock = start: t_live = t_rec + offset
  std::int64_t last_t_ns_ = 0;
  std::int64_t frame_period_ns_;
  std::int64_t idle_after_ns_;  // no frame for this long: no-fix epochs
  std::int64_t last_output_ns_ = 0;
  std::int64_t frame_delay_ns_ = 0;  // processing time − exposure time of the last frame
  std::int64_t fps_window_start_ = 0;
  std::uint64_t fps_window_frames_ = 0;
  bool waiting_for_fc_clock_reported_ = false;
  Episode drop_episode_, deadline_episode_;
  bool in_idle_ = false;  // sending no-fix epochs: no frame for a while
  bool recording_ok_ = true;

  mutable std::mutex mutex_;
  ProcessingSnapshot snap_;
  std::unique_ptr<ReloadPackage> reload_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tvp::daemon
