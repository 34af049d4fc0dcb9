#pragma once
// The daemon's log: every thread writes without blocking, one writer thread writes stderr.
// A line is copied into a bounded ring (the caller's only cost: a short lock and a copy);
// when the ring is full (stderr blocked: journald stuck, a paused terminal) lines are dropped
// and counted, and the count is written when the writer catches up. So a stuck journal can
// never stop the I/O thread's output to the FC or delay a frame.
//
// Lines go to stderr with sd-daemon priority prefixes ("<3>" error … "<7>" debug), which
// journald turns into levels, then the category: "<4>fc: FC attitude stale: …". Each
// category's level comes from [logging] and can change on reload.

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>

#include "tvp/capture/log.hpp"
#include "tvp/daemon/params.hpp"

namespace tvp::daemon {

class Log {
 public:
  static constexpr std::size_t kRecords = 512;
  static constexpr std::size_t kTextBytes = 480;  ///< longer lines are cut

  /// fd: where lines go (stderr). Starts the writer thread.
  explicit Log(const LoggingParams& levels, int fd = 2);
  ~Log();  ///< writes what is queued, then stops the writer
  Log(const Log&) = delete;
  Log& operator=(const Log&) = delete;

  [[nodiscard]] bool enabled(LogCategory category, LogLevel level) const noexcept {
    return static_cast<std::uint8_t>(level) >= levels_[static_cast<std::size_t>(category)].load(std::memory_order_relaxed);
  }
  /// Never blocks on the output; drops (counted) when the ring is full.
  void write(LogCategory category, LogLevel level, std::string_view text) noexcept;
  void set_levels(const LoggingParams& levels) noexcept;
  /// Waits until every queued line is written (exit summary, tests).
  bool flush(std::chrono::milliseconds timeout);
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_total_.load(); }

  /// A capture::Logger sink writing into this log (category capture, the library's
  /// sub-category in the text).
  capture::LogSink capture_sink();

  /// sd-daemon's priority for a level (7 debug … 3 error).
  static int priority(LogLevel level) noexcept;

 private:
  struct Record {
    LogCategory category;
    LogLevel level;
    std::uint16_t length;
    std::array<char, kTextBytes> text;
  };
  void run();

  int fd_;
  std::array<std::atomic<std::uint8_t>, kLogCategoryNames.size()> levels_{};
  std::mutex mutex_;
  std::condition_variable cv_, idle_cv_;
  std::vector<Record> ring_;
  std::size_t head_ = 0, size_ = 0;
  bool writing_ = false;
  std::uint64_t dropped_pending_ = 0;
  std::atomic<std::uint64_t> dropped_total_{0};
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace tvp::daemon
