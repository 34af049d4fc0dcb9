#pragma once
// One serial line on its own I/O thread, for programs that have no poll loop of their own
// (tools, peer tests). The line itself is a SerialLink (serial_link.hpp: bounded queue that
// drops the oldest message, reopen with backoff, closing without waiting for unsent output);
// this class adds the thread and makes it thread-safe. The daemon runs its links on its own
// I/O thread instead (src/daemon/README.md).
//
// Nothing runs on the I/O thread but the line: received bytes wait in a bounded buffer for
// read(), log lines in a bounded list for take_log(), so a slow or stuck consumer can never
// stop the output (a consumer that does not read loses the oldest received bytes, counted).
// A failing poll() is retried with backoff (PollBackoff), logged once per event with a count.
//
// Threads: every public method from any thread.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "tvp/serial/serial_link.hpp"
#include "tvp/serial/unique_fd.hpp"

namespace tvp::serial {

struct SerialWriterConfig {
  SerialConfig port;
  std::size_t queue_messages = 4;        ///< queued messages before the oldest is dropped
  std::size_t max_message_bytes = 1024;  ///< larger messages are rejected (counted)
  std::size_t rx_buffer_bytes = 16384;   ///< received bytes kept for read()
  std::chrono::milliseconds reopen_initial{100};
  std::chrono::milliseconds reopen_max{5000};
  std::size_t max_log_lines = 64;        ///< kept for take_log(); beyond, the oldest are dropped
};

struct SerialWriterStats : SerialLinkStats {
  std::uint64_t poll_failures = 0;      ///< poll() calls that failed (not EINTR)
  std::uint64_t log_lines_dropped = 0;  ///< not taken by take_log() in time
};

class SerialWriter {
 public:
  /// Starts the I/O thread, which opens the port (retrying with backoff). Throws
  /// std::system_error if the thread or its wake-up descriptor cannot be created (nothing
  /// is leaked then).
  explicit SerialWriter(SerialWriterConfig config);
  ~SerialWriter();
  SerialWriter(const SerialWriter&) = delete;
  SerialWriter& operator=(const SerialWriter&) = delete;

  /// Queues one message; never blocks on the line. Returns false if it was not queued
  /// (too big, or the port is down).
  bool push(std::span<const std::uint8_t> message);
  /// Received bytes (all read at rx_ns, CLOCK_MONOTONIC); 0 when none are waiting. Never blocks.
  std::size_t read(std::span<std::uint8_t> out, std::int64_t& rx_ns);
  /// Log lines since the last call (losses, reopens, poll failures: one per event).
  std::vector<std::string> take_log();
  [[nodiscard]] SerialWriterStats stats() const;
  /// Waits until the queue is empty and the last message written, or timeout. For tests
  /// and orderly shutdown.
  bool flush(std::chrono::milliseconds timeout);

 private:
  void run();
  void wake() noexcept;
  void collect_events();  // with mutex_ held
  void add_log(std::string line);

  SerialWriterConfig config_;
  mutable std::mutex mutex_;  // guards link_, log_, stats; never held across a blocking call
  std::condition_variable idle_cv_;
  SerialLink link_;
  std::deque<std::string> log_;
  std::uint64_t poll_failures_ = 0;
  std::uint64_t log_dropped_ = 0;

  UniqueFd wake_fd_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started when everything above exists
};

}  // namespace tvp::serial
