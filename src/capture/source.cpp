// The generic half of every live source: capture thread, hand-off, stall detection and
// reopen with backoff (device.hpp). Backends only implement Device.
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>

#include "tvp/capture/device.hpp"
#include "tvp/capture/handoff.hpp"

namespace tvp::capture {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;

/// Longest single wait in the device, so that shutdown and stall checks are prompt.
constexpr milliseconds kDequeueSlice{50};
/// A consumer still holding frames this long after a loss is named in the log (once).
constexpr milliseconds kHeldWarnAfter{1000};

std::string errno_text(int negative_errno) {
  if (negative_errno == -ETIMEDOUT) return "timed out";
  return std::strerror(-negative_errno);
}

/// Driver sequence gaps, restarted on every (re)open.
class SequenceTracker {
 public:
  std::uint32_t gap(std::uint32_t sequence) noexcept {
    std::uint32_t lost = 0;
    // Sequences can repeat or step back (emulation, driver restarts); only a forward jump
    // is a loss.
    if (have_ && sequence > last_ + 1) lost = sequence - last_ - 1;
    if (!have_ || sequence > last_) last_ = sequence;
    have_ = true;
    return lost;
  }
  void reset() noexcept { have_ = false; }

 private:
  bool have_ = false;
  std::uint32_t last_ = 0;
};

class ThreadedSource final : public FrameSource, FrameOwner {
 public:
  ThreadedSource(std::unique_ptr<Device> device, const Logger& log, const SourceOptions& options)
      : device_(std::move(device)), log_(log), options_(options) {
    std::string error;
    if (const int r = device_->open(error); r != 0) throw CaptureError(error.empty() ? errno_text(r) : error);
    info_ = device_->info();
    max_held_ = std::max(1, device_->max_outstanding() - 1);  // one stays for the mailbox
    info_.max_held = max_held_;
    streaming_.store(true);
    thread_ = std::thread([this] { run(); });
  }

  ~ThreadedSource() override {
    stop_.store(true);
    {
      const std::lock_guard lock(wait_mutex_);
    }
    wait_cv_.notify_all();
    mailbox_.wake_all();
    thread_.join();
    // The consumer must have released every frame (frame_source.hpp); a frame still in the
    // mailbox goes back before the device closes.
    FrameData f;
    std::uint32_t dropped = 0;
    while (mailbox_.take(f, dropped, nanoseconds::zero()) == Status::ok) {
      device_->release(f.slot);
      mailbox_.taken_released();
    }
    device_->close();
  }

  Status next(Frame& frame, nanoseconds timeout) noexcept override {
    frame.release();
    if (mailbox_.held() >= max_held_) return Status::too_many_held;
    FrameData data;
    std::uint32_t dropped = 0;
    const Status s = mailbox_.take(data, dropped, timeout);
    if (s == Status::ok) frame = Frame(*this, data, dropped);
    return s;
  }

  const StreamInfo& info() const noexcept override { return info_; }

  SourceStats stats() const noexcept override {
    SourceStats s;
    s.frames_captured = captured_.load();
    s.frames_delivered = mailbox_.delivered();
    s.dropped_handoff = mailbox_.dropped_handoff();
    s.dropped_driver = dropped_driver_.load();
    s.frames_errored = errored_before_.load() + device_errored_.load();
    s.losses = losses_.load();
    s.reopens = reopens_.load();
    s.streaming = streaming_.load();
    s.capture_work_ns = work_ns_.load();
    return s;
  }

  std::string last_error() const override {
    const std::lock_guard lock(error_mutex_);
    return last_error_;
  }

  void release_frame(std::uint32_t slot) noexcept override {
    // Device first: the capture thread closes the device only after held() reaches 0.
    device_->release(slot);
    mailbox_.taken_released();
  }

 private:
  void log(LogLevel level, const std::string& message) const {
    log_.log(level, log_category::capture, std::string(info_.device) + ": " + message);
  }

  void set_error(std::string text) {
    const std::lock_guard lock(error_mutex_);
    last_error_ = std::move(text);
  }

  /// Sleeps up to d unless stopped; false when stopped.
  bool sleep_for(nanoseconds d) {
    std::unique_lock lock(wait_mutex_);
    return !wait_cv_.wait_for(lock, d, [this] { return stop_.load(); });
  }

  void run() {
    std::int64_t last_frame_ns = monotonic_now_ns();
    while (!stop_.load()) {
      if (!streaming_.load()) {
        if (!reopen()) return;
        last_frame_ns = monotonic_now_ns();
        continue;
      }
      FrameData f;
      const int r = device_->dequeue(f, std::min<nanoseconds>(kDequeueSlice, options_.stall_timeout));
      device_errored_.store(device_->errored());
      if (r == 0) {
        if (in_outage_) recovered();
        const std::uint32_t gap = sequence_.gap(f.sequence);
        dropped_driver_.fetch_add(gap);
        if (auto displaced = mailbox_.publish(f, gap)) device_->release(displaced->slot);
        const std::int64_t now = monotonic_now_ns();
        work_ns_.fetch_add(now - f.dequeue_ns);
        captured_.fetch_add(1);
        last_frame_ns = now;
        continue;
      }
      if (r == -EAGAIN) continue;  // a corrupt buffer, counted by the device
      if (r == -EPIPE || r == -ENOTRECOVERABLE) {
        streaming_.store(false);
        if (r == -ENOTRECOVERABLE) {
          set_error(device_->error_text());
          log(LogLevel::error, "failed: " + device_->error_text());
        }
        mailbox_.post_final(r == -EPIPE ? Status::end_of_stream : Status::failed);
        return;
      }
      if (r == -ETIMEDOUT) {
        const std::int64_t quiet_ns = monotonic_now_ns() - last_frame_ns;
        if (!options_.detect_stalls || quiet_ns < nanoseconds(options_.stall_timeout).count()) continue;
        lose("stalled: no frame for " + std::to_string(quiet_ns / 1'000'000) + " ms");
        continue;
      }
      lose(r == -ENODEV ? std::string("device gone (ENODEV)") : "dequeue failed: " + errno_text(r));
    }
  }

  // One outage = one event: from the loss until the first frame after a reopen. A device
  // that reopens but delivers nothing (still stalled, or gone again) continues the outage:
  // no new loss for the consumer, no new log line, and the backoff keeps growing.
  void lose(const std::string& reason) {
    if (!in_outage_) {
      in_outage_ = true;
      outage_start_ns_ = monotonic_now_ns();
      attempts_ = 0;
      backoff_ = options_.reopen.initial;
      last_reopen_error_.clear();
      losses_.fetch_add(1);
      set_error(reason);
      log(LogLevel::warning, "lost (" + reason + "); closing and reopening");
      if (auto stale = mailbox_.post_loss()) device_->release(stale->slot);
    } else {
      log(LogLevel::debug, "reopened but " + reason + "; still reopening");
    }
    // Buffers the consumer still reads must not be unmapped under it.
    if (!mailbox_.wait_all_released(kHeldWarnAfter)) {
      log(LogLevel::warning, "waiting for the consumer to release " + std::to_string(mailbox_.held()) +
                                 " frame(s) before reopening");
      while (!stop_.load() && !mailbox_.wait_all_released(kDequeueSlice)) {
      }
    }
    errored_before_.fetch_add(device_->errored());
    device_->close();
    device_errored_.store(0);
    streaming_.store(false);
    sequence_.reset();
  }

  void recovered() {
    in_outage_ = false;
    reopens_.fetch_add(1);
    const std::int64_t down_ms = (monotonic_now_ns() - outage_start_ns_) / 1'000'000;
    log(LogLevel::info, "recovered after " + std::to_string(attempts_) + " reopen attempt(s), " +
                            std::to_string(down_ms) + " ms without frames");
  }

  /// Reopens with backoff until it opens (true) or the source is stopped (false).
  bool reopen() {
    while (!stop_.load()) {
      if (!sleep_for(backoff_)) return false;
      ++attempts_;
      backoff_ = std::min(backoff_ * 2, options_.reopen.max);
      std::string error;
      const int r = device_->open(error);
      if (r == 0) {
        streaming_.store(true);
        return true;
      }
      if (error.empty()) error = errno_text(r);
      if (error != last_reopen_error_) {  // once per distinct reason, not once per attempt
        log(LogLevel::warning, "reopen failed (" + error + "); retrying every " +
                                   std::to_string(options_.reopen.max.count()) + " ms at most");
        last_reopen_error_ = error;
        set_error(error);
      }
    }
    return false;
  }

  std::unique_ptr<Device> device_;
  Logger log_;
  SourceOptions options_;
  StreamInfo info_;
  int max_held_ = 1;
  HandoffMailbox mailbox_;
  // Capture thread only.
  SequenceTracker sequence_;
  bool in_outage_ = false;
  std::int64_t outage_start_ns_ = 0;
  int attempts_ = 0;
  milliseconds backoff_{0};
  std::string last_reopen_error_;

  std::atomic<bool> stop_{false};
  std::atomic<bool> streaming_{false};
  std::atomic<std::uint64_t> captured_{0}, dropped_driver_{0}, losses_{0}, reopens_{0};
  std::atomic<std::uint64_t> errored_before_{0}, device_errored_{0};
  std::atomic<std::int64_t> work_ns_{0};

  mutable std::mutex error_mutex_;
  std::string last_error_;
  std::mutex wait_mutex_;
  std::condition_variable wait_cv_;
  std::thread thread_;
};

class DirectSource final : public FrameSource, FrameOwner {
 public:
  DirectSource(std::unique_ptr<Device> device, const Logger& log) : device_(std::move(device)), log_(log) {
    std::string error;
    if (const int r = device_->open(error); r != 0) throw CaptureError(error.empty() ? errno_text(r) : error);
    info_ = device_->info();
    max_held_ = std::max(1, device_->max_outstanding());
    info_.max_held = max_held_;
  }
  ~DirectSource() override { device_->close(); }

  Status next(Frame& frame, nanoseconds timeout) noexcept override {
    frame.release();
    if (final_ != Status::ok) return final_;
    if (held_.load() >= max_held_) return Status::too_many_held;
    const std::int64_t deadline = monotonic_now_ns() + timeout.count();
    for (;;) {
      FrameData f;
      const int r = device_->dequeue(f, nanoseconds(std::max<std::int64_t>(0, deadline - monotonic_now_ns())));
      if (r == 0) {
        const std::uint32_t gap = sequence_.gap(f.sequence);
        dropped_driver_ += gap;
        ++captured_;
        work_ns_ += monotonic_now_ns() - f.dequeue_ns;
        held_.fetch_add(1);
        frame = Frame(*this, f, gap);
        return Status::ok;
      }
      if (r == -EAGAIN && monotonic_now_ns() < deadline) continue;
      if (r == -ETIMEDOUT || r == -EAGAIN) return Status::timeout;
      if (r == -EPIPE) return final_ = Status::end_of_stream;
      error_ = r == -ENOTRECOVERABLE ? device_->error_text() : "dequeue failed: " + errno_text(r);
      log_.log(LogLevel::error, log_category::capture, info_.device + ": " + error_);
      return final_ = Status::failed;
    }
  }

  const StreamInfo& info() const noexcept override { return info_; }

  SourceStats stats() const noexcept override {
    SourceStats s;
    s.frames_captured = captured_;
    s.frames_delivered = captured_;
    s.dropped_driver = dropped_driver_;
    s.frames_errored = device_->errored();
    s.streaming = final_ == Status::ok;
    s.capture_work_ns = work_ns_;
    return s;
  }

  std::string last_error() const override { return error_; }

  void release_frame(std::uint32_t slot) noexcept override {
    device_->release(slot);
    held_.fetch_sub(1);
  }

 private:
  std::unique_ptr<Device> device_;
  Logger log_;
  StreamInfo info_;
  int max_held_ = 1;
  std::atomic<int> held_{0};
  Status final_ = Status::ok;
  std::string error_;
  SequenceTracker sequence_;
  std::uint64_t captured_ = 0, dropped_driver_ = 0;
  std::int64_t work_ns_ = 0;
};

}  // namespace

const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok: return "ok";
    case Status::timeout: return "timeout";
    case Status::device_lost: return "device lost";
    case Status::end_of_stream: return "end of stream";
    case Status::too_many_held: return "too many frames held";
    case Status::failed: return "failed";
  }
  return "?";
}

std::unique_ptr<FrameSource> make_threaded_source(std::unique_ptr<Device> device, const Logger& log,
                                                  const SourceOptions& options) {
  return std::make_unique<ThreadedSource>(std::move(device), log, options);
}

std::unique_ptr<FrameSource> make_direct_source(std::unique_ptr<Device> device, const Logger& log) {
  return std::make_unique<DirectSource>(std::move(device), log);
}

void require_valid(const CaptureParams& params) {
  try {
    validate(params);
  } catch (const tvp::ParamError& e) {
    throw CaptureError("capture: " + e.key() + ": " + e.message());
  }
}

SourceOptions source_options(const CaptureParams& params) {
  SourceOptions o;
  o.stall_timeout = milliseconds(params.stall_timeout_ms);
  return o;
}

}  // namespace tvp::capture
