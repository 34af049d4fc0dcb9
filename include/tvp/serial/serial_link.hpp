#pragma once
// One serial line as a non-blocking state machine, driven by the poll loop of the thread
// that owns it (the daemon's I/O thread, or SerialWriter's own thread). It never blocks and
// calls no user code: received bytes go into a bounded buffer that the owner takes with
// read(), state changes (opened, lost, open failed) into a bounded event queue the owner
// logs from, so nothing the owner's consumers do can stop the line's output.
//
//  * Messages (one NMEA epoch, one MAVLink frame) are queued whole, at most queue_messages;
//    when the line is slower than the messages the OLDEST is dropped and counted (a GPS
//    consumer wants the newest fix, not a backlog). send() writes at once when the line is
//    idle, so a message normally reaches the kernel in the calling iteration.
//  * A port that fails (EIO/ENXIO, POLLHUP, POLLERR: USB unplug, closed pty) is closed and
//    reopened with exponential backoff; messages queued when it fails are discarded (stale
//    fixes must not be delivered late). A 0-byte read after POLLIN is not a hang-up (the
//    kernel reports those as POLLHUP/POLLERR/EIO); only kMaxEmptyReads of them in a row,
//    which would spin the loop, count as a dead line.
//  * Closing never waits for unsent output (SerialPort::close()).
//
// Threads: every method from the owning thread only.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tvp/serial/serial_port.hpp"

namespace tvp::serial {

/// A fixed-capacity FIFO (storage allocated once); push() on a full ring drops the oldest.
template <class T>
class FixedRing {
 public:
  explicit FixedRing(std::size_t capacity) : items_(capacity == 0 ? 1 : capacity) {}
  /// Returns false when the oldest element had to be dropped.
  bool push(const T& v) noexcept {
    bool kept = true;
    if (size_ == items_.size()) {
      head_ = (head_ + 1) % items_.size();
      --size_;
      kept = false;
    }
    items_[(head_ + size_) % items_.size()] = v;
    ++size_;
    return kept;
  }
  bool pop(T& out) noexcept {
    if (size_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % items_.size();
    --size_;
    return true;
  }
  T& front() noexcept { return items_[head_]; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  void clear() noexcept { head_ = size_ = 0; }

 private:
  std::vector<T> items_;
  std::size_t head_ = 0, size_ = 0;
};

struct SerialLinkConfig {
  SerialConfig port;
  std::size_t queue_messages = 4;        ///< queued messages before the oldest is dropped
  std::size_t max_message_bytes = 1024;  ///< larger messages are rejected (counted)
  /// Received bytes kept until the owner reads them; beyond, the oldest are dropped (counted).
  std::size_t rx_buffer_bytes = 16384;
  std::chrono::milliseconds reopen_initial{100};
  std::chrono::milliseconds reopen_max{5000};
};

struct SerialLinkStats {
  std::uint64_t messages_sent = 0;
  std::uint64_t messages_dropped = 0;    ///< oldest dropped because the queue was full
  std::uint64_t messages_discarded = 0;  ///< pushed or queued while the port was down
  std::uint64_t messages_too_big = 0;
  std::uint64_t bytes_written = 0;
  std::uint64_t bytes_read = 0;
  std::uint64_t rx_overflow_bytes = 0;   ///< received but dropped: the owner did not read them in time
  std::uint64_t empty_reads = 0;         ///< POLLIN followed by a 0-byte read (not a hang-up)
  std::uint64_t opens = 0;               ///< successful opens (1 + reconnects)
  std::uint64_t failures = 0;            ///< times the open port failed
  bool connected = false;
};

/// A state change of the line, for the owner's log (one per event, never per message).
struct LinkEvent {
  enum class Kind : std::uint8_t {
    opened,       ///< the port is open (attempts: how many tries it took)
    open_failed,  ///< the first failed attempt of an outage (later ones are only counted)
    lost,         ///< the open port failed (error: errno)
  };
  Kind kind = Kind::opened;
  int error = 0;
  std::uint64_t attempts = 0;
  std::string text;  ///< one line naming the device and the reason
};

/// A message completely handed to the kernel: its send() tag and CLOCK_MONOTONIC time.
struct SentMessage {
  std::int64_t tag = 0;
  std::int64_t done_ns = 0;
};

class SerialLink {
 public:
  /// 0-byte reads after POLLIN in a row that mean the line is dead (an EOF the kernel did
  /// not flag): a live line never gives more than a few, a dead one would spin the loop.
  static constexpr int kMaxEmptyReads = 64;

  /// Nothing is opened until the first service().
  explicit SerialLink(SerialLinkConfig config);
  ~SerialLink();
  SerialLink(const SerialLink&) = delete;
  SerialLink& operator=(const SerialLink&) = delete;

  /// Opens the port when it is closed and the backoff has passed (now_ns: CLOCK_MONOTONIC).
  void service(std::int64_t now_ns);
  /// The descriptor to poll, −1 while closed.
  [[nodiscard]] int fd() const noexcept;
  /// poll() events for fd(): POLLIN, plus POLLOUT while a message is being written.
  [[nodiscard]] short events() const noexcept;
  /// While closed: when service() tries to open again (CLOCK_MONOTONIC ns); else 0.
  [[nodiscard]] std::int64_t retry_at_ns() const noexcept { return port_ ? 0 : retry_at_ns_; }
  /// poll() reported revents for fd(): reads into the receive buffer, continues writing,
  /// closes the port on a failure.
  void on_poll(short revents, std::int64_t now_ns);

  /// Queues one message and writes it at once when the line is idle; tag is returned in
  /// next_sent() when its last byte was handed to the kernel. False if it was not queued
  /// (too big, or the port is down: discarded, counted).
  bool send(std::span<const std::uint8_t> message, std::int64_t tag, std::int64_t now_ns);

  /// Takes received bytes (at most out.size(), all read at one time); rx_ns: CLOCK_MONOTONIC
  /// when they were read. Returns 0 when nothing is buffered.
  std::size_t read(std::span<std::uint8_t> out, std::int64_t& rx_ns);
  /// The next state change, if any (bounded: the oldest are dropped beyond 16).
  bool next_event(LinkEvent& event);
  /// The next completed message, if any (bounded: the oldest are dropped beyond 64).
  bool next_sent(SentMessage& sent);

  /// Nothing queued and nothing being written.
  [[nodiscard]] bool idle() const noexcept { return count_ == 0 && current_len_ == 0; }
  [[nodiscard]] const SerialLinkStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const SerialLinkConfig& config() const noexcept { return config_; }

  /// Closes the port without waiting for unsent output (SerialPort::close()); not counted as
  /// a failure. The next service() reopens it.
  void close();

 private:
  void lose(int err, std::int64_t now_ns);
  void write_pending(std::int64_t now_ns);
  bool take_next_message();
  void push_event(LinkEvent event);
  void store_received(const std::uint8_t* data, std::size_t n, std::int64_t rx_ns);

  SerialLinkConfig config_;
  std::unique_ptr<SerialPort> port_;
  SerialLinkStats stats_;

  // transmit: queue_messages slots of max_message_bytes, allocated once
  std::vector<std::uint8_t> slots_;
  std::vector<std::size_t> lengths_;
  std::vector<std::int64_t> tags_;
  std::size_t head_ = 0, count_ = 0;
  std::vector<std::uint8_t> current_;  // the message being written
  std::size_t current_len_ = 0, current_off_ = 0;
  std::int64_t current_tag_ = 0;

  // receive: a byte ring and the chunks read into it (each with its read time)
  struct Chunk {
    std::size_t bytes;
    std::int64_t rx_ns;
  };
  std::vector<std::uint8_t> rx_ring_;
  std::size_t rx_head_ = 0, rx_size_ = 0;
  FixedRing<Chunk> rx_chunks_;
  std::vector<std::uint8_t> read_buf_;
  int empty_reads_in_row_ = 0;

  std::deque<LinkEvent> events_;  // only on state changes: may allocate
  FixedRing<SentMessage> sent_;

  // reopening
  std::chrono::milliseconds backoff_;
  std::int64_t retry_at_ns_ = 0;
  std::uint64_t attempts_ = 0;
  bool failure_reported_ = false;
};

}  // namespace tvp::serial
