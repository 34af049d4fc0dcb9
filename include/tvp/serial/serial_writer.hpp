#pragma once
// A serial link that never blocks the pipeline: messages (one NMEA epoch, one MAVLink frame)
// go into a bounded queue that an I/O thread drains with poll(). When the line is slower
// than the messages, the OLDEST queued message is dropped and counted (a GPS consumer wants
// the newest fix, not a backlog). A port that fails (EIO/ENXIO/hang-up: USB unplug, closed
// pty) is closed and reopened with exponential backoff; loss and recovery are logged once
// each, not per message. Messages queued when the port fails are discarded (stale fixes
// must not be delivered late).
//
// Threads: push()/stats() from any thread; the read and log handlers run on the I/O thread.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string_view>
#include <thread>
#include <vector>

#include "tvp/serial/serial_port.hpp"

namespace tvp::serial {

struct SerialWriterConfig {
  SerialConfig port;
  std::size_t queue_messages = 4;       ///< queued messages before the oldest is dropped
  std::size_t max_message_bytes = 1024; ///< larger messages are rejected (counted)
  std::chrono::milliseconds reopen_initial{100};
  std::chrono::milliseconds reopen_max{5000};
};

struct SerialWriterStats {
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_dropped = 0;       ///< oldest dropped because the queue was full
  std::uint64_t messages_discarded = 0;     ///< pushed or queued while the port was down
  std::uint64_t messages_too_big = 0;
  std::uint64_t bytes_written = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t opens = 0;                  ///< successful opens (1 + reconnects)
  std::uint64_t failures = 0;               ///< times the open port failed
  bool connected = false;
};

class SerialWriter {
 public:
  /// bytes received and the CLOCK_MONOTONIC time (ns) they were read at.
  using ReadHandler = std::function<void(std::span<const std::uint8_t>, std::int64_t)>;
  using LogHandler = std::function<void(std::string_view)>;

  /// Starts the I/O thread, which opens the port (retrying with backoff). log defaults to stderr.
  explicit SerialWriter(SerialWriterConfig config, ReadHandler on_read = {}, LogHandler log = {});
  ~SerialWriter();
  SerialWriter(const SerialWriter&) = delete;
  SerialWriter& operator=(const SerialWriter&) = delete;

  /// Queues one message; never blocks on the line. Returns false if it was not queued
  /// (too big, or the port is down).
  bool push(std::span<const std::uint8_t> message);
  [[nodiscard]] SerialWriterStats stats() const;
  /// Waits until the queue is empty and the last message written, or timeout. For tests
  /// and orderly shutdown.
  bool flush(std::chrono::milliseconds timeout);

 private:
  void run();
  void close_port(int err);
  void wake() noexcept;

  SerialWriterConfig config_;
  ReadHandler on_read_;
  LogHandler log_;

  mutable std::mutex mutex_;
  std::condition_variable idle_cv_;
  std::vector<std::uint8_t> slots_;  // queue_messages × max_message_bytes, allocated once
  std::vector<std::size_t> lengths_;
  std::size_t head_ = 0, count_ = 0;
  bool writing_ = false;  // a message is in current_ (I/O thread)
  SerialWriterStats stats_;

  // I/O thread only
  std::vector<std::uint8_t> current_;
  std::size_t current_len_ = 0, current_off_ = 0;
  std::vector<std::uint8_t> read_buf_;
  std::unique_ptr<SerialPort> port_;

  int wake_fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tvp::serial
