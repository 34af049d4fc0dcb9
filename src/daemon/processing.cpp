#include "processing.hpp"

#include <pthread.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "io_thread.hpp"
#include "recorder.hpp"
#include "tvp/capture/open.hpp"

namespace tvp::daemon {

namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;
/// Reopening a source that failed or could not be opened: 100 ms doubling to 5 s (as the
/// capture library reopens a lost device).
constexpr std::int64_t kOpenBackoffFirstNs = 100'000'000;
constexpr std::int64_t kOpenBackoffMaxNs = 5'000'000'000;
/// A frame rate to assume when neither [capture] fps nor the device gives one, Hz.
constexpr double kDefaultFps = 30.0;
/// A run of faults (frames dropped before the pipeline, frames released at their deadline)
/// ends after this long without one; it is logged at its start and, with its count, at its end.
constexpr std::int64_t kEpisodeGapNs = 5'000'000'000;

capture::LogLevel capture_threshold(const daemon::LoggingParams& p) {
  switch (p.level_of(LogCategory::capture)) {
    case LogLevel::debug: return capture::LogLevel::debug;
    case LogLevel::info:
    case LogLevel::notice: return capture::LogLevel::info;
    case LogLevel::warning: return capture::LogLevel::warning;
    case LogLevel::error: return capture::LogLevel::error;
  }
  return capture::LogLevel::info;
}

std::int64_t period_ns(double fps) { return static_cast<std::int64_t>(std::llround(1e9 / (fps > 0.0 ? fps : kDefaultFps))); }

}  // namespace

bool Episode::hit(std::int64_t now_ns, std::uint64_t n) {
  const bool start = !active;
  active = true;
  count += n;
  last_ns = now_ns;
  return start;
}

std::uint64_t Episode::ended(std::int64_t now_ns) {
  if (!active || now_ns - last_ns < kEpisodeGapNs) return 0;
  active = false;
  return std::exchange(count, 0);
}

Processing::Processing(const config::Config& cfg, Log& log, TelemetryQueue& telemetry, IoThread& io, Recorder* recorder)
    : cfg_(cfg),
      log_(log),
      telemetry_(telemetry),
      io_(io),
      recorder_(recorder),
      capture_log_(log.capture_sink(), capture_threshold(cfg.logging)),
      pipeline_(std::make_unique<pipeline::Pipeline>(cfg)),
      loop_(*pipeline_, runloop::loop_params(cfg)),
      health_(static_cast<std::int64_t>(cfg.daemon.target_lost_s * 1e9)),
      open_backoff_ns_(kOpenBackoffFirstNs),
      file_source_(cfg.capture.source == capture::SourceKind::file),
      frame_period_ns_(period_ns(cfg.capture.fps)),
      idle_after_ns_(frame_period_ns_ + static_cast<std::int64_t>(cfg.smoothing.hold_s * 1e9)) {
  drained_.reserve(1024);
  events_.reserve(8);
}

Processing::~Processing() { stop(); }

void Processing::start() {
  thread_ = std::thread([this] {
    ::pthread_setname_np(::pthread_self(), "tvp-proc");
    run();
  });
}

void Processing::stop() {
  stop_ = true;
  telemetry_.wake();
  if (thread_.joinable()) thread_.join();
  source_.reset();  // joins the capture thread
}

void Processing::reload(std::unique_ptr<ReloadPackage> package) {
  std::lock_guard lock(mutex_);
  reload_ = std::move(package);
}

ProcessingSnapshot Processing::snapshot() const {
  std::lock_guard lock(mutex_);
  return snap_;
}

void Processing::apply_reload() {
  std::unique_ptr<ReloadPackage> pkg;
  {
    std::lock_guard lock(mutex_);
    pkg = std::move(reload_);
  }
  if (!pkg) return;
  std::vector<runloop::FedSample> history = loop_.replace_pipeline(*pkg->pipeline, runloop::loop_params(pkg->config));
  pipeline_ = std::move(pkg->pipeline);  // the old pipeline is freed here, on this thread
  cfg_ = pkg->config;
  health_.set_target_lost_ns(static_cast<std::int64_t>(cfg_.daemon.target_lost_s * 1e9));
  idle_after_ns_ = frame_period_ns_ + static_cast<std::int64_t>(cfg_.smoothing.hold_s * 1e9);
  capture_log_.set_threshold(capture_threshold(cfg_.logging));
  if (recorder_ != nullptr)
    recorder_->reload(pkg->effective_toml, cfg_.camera.resolved_calibration_path, std::move(history));
  log_.write(LogCategory::daemon, LogLevel::notice,
             "configuration reloaded: in force from frame " + std::to_string(loop_.frames() + 1));
  std::lock_guard lock(mutex_);
  ++snap_.reloads;
}

bool Processing::ensure_source(std::int64_t now_ns) {
  if (source_) return true;
  if (source_ended_ || now_ns < next_open_ns_) return false;
  try {
    // The capture thread the source starts takes this thread's name: call it what it is.
    ::pthread_setname_np(::pthread_self(), "tvp-capture");
    source_ = capture::open_source(cfg_.capture, capture_log_);
    ::pthread_setname_np(::pthread_self(), "tvp-proc");
  } catch (const std::exception& e) {
    ::pthread_setname_np(::pthread_self(), "tvp-proc");
    ++open_failures_;
    if (open_error_ != e.what()) {  // once per distinct reason, not per attempt
      open_error_ = e.what();
      log_.write(LogCategory::capture, LogLevel::error,
                 open_error_ + " (retrying every " + std::to_string(kOpenBackoffMaxNs / kNsPerS) + " s at most)");
    }
    health_.on_camera(false, now_ns, open_error_, events_);
    {
      std::lock_guard lock(mutex_);
      snap_.camera_ok = false;
      snap_.camera_problem = open_error_;
    }
    next_open_ns_ = now_ns + open_backoff_ns_;
    open_backoff_ns_ = std::min(open_backoff_ns_ * 2, kOpenBackoffMaxNs);
    return false;
  }
  if (open_failures_ > 0)
    log_.write(LogCategory::capture, LogLevel::notice,
               "camera opened after " + std::to_string(open_failures_) + " failed attempt(s)");
  open_failures_ = 0;
  open_error_.clear();
  open_backoff_ns_ = kOpenBackoffFirstNs;
  file_offset_ns_.reset();
  if (cfg_.capture.fps <= 0.0 && source_->info().fps > 0.0) {
    frame_period_ns_ = period_ns(source_->info().fps);
    idle_after_ns_ = frame_period_ns_ + static_cast<std::int64_t>(cfg_.smoothing.hold_s * 1e9);
  }
  return true;
}

void Processing::drain_telemetry() {
  drained_.clear();
  telemetry_.drain(drained_);
  for (const TelemetryQueue::Item& it : drained_) {
    const std::optional<runloop::FedSample> fed = it.attitude ? loop_.feed(it.att, it.rx_ns) : loop_.feed(it.hgt, it.rx_ns);
    if (fed && recorder_ != nullptr) recorder_->telemetry(*fed);
  }
}

std::optional<std::int64_t> Processing::frame_time(const capture::Frame& frame, std::int64_t now_ns) {
  std::int64_t t = frame.t_ns();
  if (file_source_) {
    if (cfg_.daemon.file_clock == FileClock::start) {
      // The first frame after an open was "exposed" when the source handed it over (its
      // pacing instant): later frames then never arrive before their own time.
      if (!file_offset_ns_) file_offset_ns_ = (frame.dequeue_ns() > 0 ? frame.dequeue_ns() : now_ns) - t;
      t += *file_offset_ns_;
    } else {
      const std::optional<std::int64_t> off = io_.fc_offset_ns();
      if (!off) {
        if (!waiting_for_fc_clock_reported_)
          log_.write(LogCategory::daemon, LogLevel::notice,
                     "file_clock = \"fc\": frames wait for the FC's clock (TIMESYNC) before they are processed");
        waiting_for_fc_clock_reported_ = true;
        return std::nullopt;
      }
      t += *off;
    }
  }
  if (t <= last_t_ns_) return std::nullopt;  // the pipeline takes frames in time order
  last_t_ns_ = t;
  return t;
}

void Processing::idle(std::int64_t now_ns) {
  // No frame: the FC still gets an epoch every frame interval, as no fix, from one frame
  // interval plus the hold time after the last output (the fix went invalid then).
  if (now_ns - last_output_ns_ < (in_idle_ ? frame_period_ns_ : idle_after_ns_)) return;
  in_idle_ = true;
  // Stamped on the frames' time base (the exposure a frame processed now would have), so
  // that the UTC of the first frame after the outage is not behind the epochs before it.
  const std::int64_t t = std::max(now_ns - frame_delay_ns_, last_t_ns_ + 1);
  Fix f;
  f.t_ns = t;
  f.valid = false;
  f.status = FixStatus::no_target;
  io_.submit(fc::FixEvent{f, AttitudeSample{t, 0.0, 0.0, 0.0}, false}, false);
  last_output_ns_ = now_ns;
  std::lock_guard lock(mutex_);
  ++snap_.idle_epochs;
}

void Processing::process_frame(capture::Frame& frame) {
  Episode& drops = drop_episode_;
  Episode& deadlines = deadline_episode_;
  std::int64_t now = mono_ns();
  const std::optional<std::int64_t> t = frame_time(frame, now);
  if (!t) {
    drain_telemetry();
    std::lock_guard lock(mutex_);
    ++snap_.frames_skipped;
    return;
  }
  if (!health_.camera_ok()) health_.on_camera(true, now, "", events_);
  if (frame.dropped_before() > 0 && drops.hit(now, frame.dropped_before()))
    log_.write(LogCategory::capture, LogLevel::warning,
               "frames dropped before the pipeline (the pipeline was busy, or the driver lost them); counting");
  if (const std::uint64_t n = drops.ended(now); n > 0)
    log_.write(LogCategory::capture, LogLevel::notice, std::to_string(n) + " frame(s) dropped before the pipeline in that episode");

  // Wait until the telemetry covers the exposure time, or waiting cannot help, or the deadline.
  runloop::Release rel = runloop::Release::wait;
  for (;;) {
    drain_telemetry();
    now = mono_ns();
    rel = loop_.ready(*t, now);
    if (rel != runloop::Release::wait || stop_) break;
    telemetry_.wait_until(loop_.deadline_ns(*t));
  }
  if (rel == runloop::Release::wait) return;  // stopping

  const capture::LumaView& v = frame.luma();
  const cv::Mat grey(v.height_px, v.width_px, CV_8UC1, const_cast<std::uint8_t*>(v.data),
                     static_cast<std::size_t>(v.stride_bytes));
  if (grey.cols != pipeline_->camera().width_px() || grey.rows != pipeline_->camera().height_px()) {
    std::lock_guard lock(mutex_);
    ++snap_.frames_skipped;
    return;
  }
  const pipeline::FrameResult& r = loop_.process(grey, *t, now);
  const std::int64_t proc = loop_.last_proc_ns();
  in_idle_ = false;
  frame_delay_ns_ = std::max<std::int64_t>(proc - *t, 0);
  io_.submit(fc::FixEvent{r.fix, AttitudeSample{*t, r.attitude.roll_rad, r.attitude.pitch_rad, r.attitude.yaw_rad}, true},
             true);
  last_output_ns_ = proc;
  if (recorder_ != nullptr) {
    recording::FrameRow row;
    row.t_ns = *t;
    row.sequence = frame.sequence();
    row.proc_ns = proc;
    recorder_->frame(grey, row, r.fix, r.detection->search_region);
  }
  const bool detected = r.detection->found;
  const SearchMode mode = r.detection->mode;
  const TargetKind target = r.detection->found ? r.detection->target : TargetKind::none;
  const Fix fix = r.fix;
  const double pipeline_ms = r.timings.total_ms;
  frame.release();  // the buffer goes back to the driver now

  health_.on_frame(proc, detected, events_);
  if (rel == runloop::Release::deadline && deadlines.hit(proc))
    log_.write(LogCategory::fc, LogLevel::warning,
               "telemetry late: frames processed at their deadline without the attitude after their exposure (no fix); counting");
  if (const std::uint64_t n = deadlines.ended(proc); n > 0)
    log_.write(LogCategory::fc, LogLevel::notice, std::to_string(n) + " frame(s) released at their deadline in that episode");

  ++fps_window_frames_;
  std::lock_guard lock(mutex_);
  ++snap_.frames;
  snap_.valid_fixes += fix.valid;
  snap_.frames_dropped_capture += frame.dropped_before();
  snap_.released_covered += rel == runloop::Release::covered;
  snap_.released_stale += rel == runloop::Release::stale;
  snap_.released_deadline += rel == runloop::Release::deadline;
  snap_.pipeline_ms_max = std::max(snap_.pipeline_ms_max, pipeline_ms);
  snap_.detected = detected;
  snap_.mode = mode;
  snap_.target = target;
  snap_.last_fix = fix;
  snap_.camera_ok = true;
  snap_.camera_problem.clear();
}

void Processing::health_events() {
  for (const HealthEvent& e : events_) {
    log_.write(e.category, e.level, e.log_text);
    if (!e.status_text.empty()) io_.status_text(e.severity, e.status_text);
  }
  events_.clear();
}

void Processing::run() {
  fps_window_start_ = mono_ns();
  while (!stop_) {
    apply_reload();
    std::int64_t now = mono_ns();
    if (!ensure_source(now)) {
      drain_telemetry();
      idle(now);
      health_events();
      telemetry_.wait_until(std::min(now + frame_period_ns_, std::max(next_open_ns_, now)));
    } else {
      capture::Frame frame;
      const capture::Status st = source_->next(frame, std::chrono::nanoseconds(frame_period_ns_));
      now = mono_ns();
      switch (st) {
        case capture::Status::ok:
          process_frame(frame);
          break;
        case capture::Status::timeout:
          drain_telemetry();
          idle(now);
          break;
        case capture::Status::device_lost:
          health_.on_camera(false, now, source_->last_error(), events_);
          {
            std::lock_guard lock(mutex_);
            snap_.camera_ok = false;
            snap_.camera_problem = source_->last_error();
          }
          drain_telemetry();
          idle(now);
          break;
        case capture::Status::end_of_stream:
          log_.write(LogCategory::capture, LogLevel::notice, "the recording ended: no more frames (the daemon keeps running)");
          health_.on_camera(false, now, "end of the recording", events_);
          {
            std::lock_guard lock(mutex_);
            snap_.camera_ok = false;
            snap_.camera_problem = "end of the recording";
          }
          source_.reset();
          source_ended_ = true;
          break;
        case capture::Status::failed: {
          const std::string why = source_->last_error();
          log_.write(LogCategory::capture, LogLevel::error, "capture failed: " + why + " (reopening)");
          health_.on_camera(false, now, why, events_);
          {
            std::lock_guard lock(mutex_);
            snap_.camera_ok = false;
            snap_.camera_problem = why;
          }
          source_.reset();
          next_open_ns_ = now + open_backoff_ns_;
          break;
        }
        case capture::Status::too_many_held:
          break;  // we hold one frame at a time: cannot happen
      }
    }
    health_events();
    if (recorder_ != nullptr) {
      const RecorderStatus rs = recorder_->status();
      const bool ok = rs.recording || (rs.parts == 0 && rs.problem.empty());
      if (ok != recording_ok_) {
        recording_ok_ = ok;
        health_.on_recording(ok, ok ? "part " + std::to_string(rs.part) : rs.problem, events_);
        health_events();
      }
    }
    std::lock_guard lock(mutex_);
    ++snap_.iterations;
    if (now - fps_window_start_ >= kNsPerS) {
      snap_.fps = static_cast<double>(fps_window_frames_) * 1e9 / static_cast<double>(now - fps_window_start_);
      fps_window_frames_ = 0;
      fps_window_start_ = now;
    }
  }
}

}  // namespace tvp::daemon
