#include "tvp/serial/serial_link.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <poll.h>
#include <stdexcept>
#include <string>

namespace tvp::serial {

namespace {
constexpr std::size_t kReadChunk = 512;
/// Read chunks remembered with their times; more small reads than this between two of the
/// owner's read() calls merge into the oldest being dropped (counted as overflow).
constexpr std::size_t kRxChunks = 256;
constexpr std::size_t kMaxEvents = 16;
constexpr std::size_t kMaxSent = 64;
constexpr std::int64_t kNsPerMs = 1'000'000;
}  // namespace

SerialLink::SerialLink(SerialLinkConfig config)
    : config_(std::move(config)), rx_chunks_(kRxChunks), sent_(kMaxSent), backoff_(config_.reopen_initial) {
  if (config_.queue_messages == 0) throw std::invalid_argument("serial link: queue_messages must be ≥ 1");
  if (config_.max_message_bytes == 0) throw std::invalid_argument("serial link: max_message_bytes must be ≥ 1");
  if (config_.rx_buffer_bytes == 0) throw std::invalid_argument("serial link: rx_buffer_bytes must be ≥ 1");
  slots_.resize(config_.queue_messages * config_.max_message_bytes);
  lengths_.resize(config_.queue_messages);
  tags_.resize(config_.queue_messages);
  current_.resize(config_.max_message_bytes);
  rx_ring_.resize(config_.rx_buffer_bytes);
  read_buf_.resize(kReadChunk);
}

SerialLink::~SerialLink() = default;

int SerialLink::fd() const noexcept { return port_ ? port_->fd() : -1; }

short SerialLink::events() const noexcept {
  if (!port_) return 0;
  return static_cast<short>(POLLIN | (current_len_ > 0 || count_ > 0 ? POLLOUT : 0));
}

void SerialLink::push_event(LinkEvent event) {
  if (events_.size() >= kMaxEvents) events_.pop_front();
  events_.push_back(std::move(event));
}

bool SerialLink::next_event(LinkEvent& event) {
  if (events_.empty()) return false;
  event = std::move(events_.front());
  events_.pop_front();
  return true;
}

bool SerialLink::next_sent(SentMessage& sent) { return sent_.pop(sent); }

void SerialLink::service(std::int64_t now_ns) {
  if (port_ || now_ns < retry_at_ns_) return;
  ++attempts_;
  try {
    port_ = std::make_unique<SerialPort>(config_.port);
  } catch (const std::exception& e) {
    if (!failure_reported_) {
      push_event({LinkEvent::Kind::open_failed, 0, attempts_,
                  std::string(e.what()) + "; retrying with backoff up to " + std::to_string(config_.reopen_max.count()) +
                      " ms"});
      failure_reported_ = true;
    }
    retry_at_ns_ = now_ns + backoff_.count() * kNsPerMs;
    backoff_ = std::min(backoff_ * 2, config_.reopen_max);
    return;
  }
  stats_.connected = true;
  ++stats_.opens;
  if (stats_.opens > 1 || failure_reported_)
    push_event({LinkEvent::Kind::opened, 0, attempts_,
                "serial " + config_.port.device + ": open after " + std::to_string(attempts_) + " attempt(s)"});
  backoff_ = config_.reopen_initial;
  failure_reported_ = false;
  attempts_ = 0;
  empty_reads_in_row_ = 0;
}

void SerialLink::lose(int err, std::int64_t now_ns) {
  port_.reset();  // SerialPort's close never waits for unsent output
  stats_.messages_discarded += count_ + (current_len_ > 0 ? 1 : 0);
  count_ = 0;
  current_len_ = current_off_ = 0;
  stats_.connected = false;
  ++stats_.failures;
  push_event({LinkEvent::Kind::lost, err, 0,
              "serial " + config_.port.device + ": lost (" + std::strerror(err) + "); reopening with backoff"});
  retry_at_ns_ = now_ns;  // the first reopen attempt at once, then with backoff
  backoff_ = config_.reopen_initial;
}

void SerialLink::close() {
  if (!port_) return;
  port_.reset();
  stats_.messages_discarded += count_ + (current_len_ > 0 ? 1 : 0);
  count_ = 0;
  current_len_ = current_off_ = 0;
  stats_.connected = false;
  retry_at_ns_ = 0;
}

bool SerialLink::send(std::span<const std::uint8_t> message, std::int64_t tag, std::int64_t now_ns) {
  if (message.size() > config_.max_message_bytes) {
    ++stats_.messages_too_big;
    return false;
  }
  if (!port_) {
    ++stats_.messages_discarded;
    return false;
  }
  if (count_ == config_.queue_messages) {  // line too slow: drop the oldest
    head_ = (head_ + 1) % config_.queue_messages;
    --count_;
    ++stats_.messages_dropped;
  }
  const std::size_t slot = (head_ + count_) % config_.queue_messages;
  std::copy(message.begin(), message.end(),
            slots_.begin() + static_cast<std::ptrdiff_t>(slot * config_.max_message_bytes));
  lengths_[slot] = message.size();
  tags_[slot] = tag;
  ++count_;
  write_pending(now_ns);
  return true;
}

bool SerialLink::take_next_message() {
  if (count_ == 0) return false;
  const std::size_t slot = head_;
  current_len_ = lengths_[slot];
  current_tag_ = tags_[slot];
  std::copy_n(slots_.begin() + static_cast<std::ptrdiff_t>(slot * config_.max_message_bytes), current_len_,
              current_.begin());
  current_off_ = 0;
  head_ = (head_ + 1) % config_.queue_messages;
  --count_;
  return true;
}

void SerialLink::write_pending(std::int64_t now_ns) {
  while (port_) {
    if (current_len_ == 0 && !take_next_message()) return;
    const ssize_t n =
        port_->write_some(std::span<const std::uint8_t>(current_.data() + current_off_, current_len_ - current_off_));
    if (n < 0) {
      lose(static_cast<int>(-n), now_ns);
      return;
    }
    if (n == 0) return;  // the kernel's buffer is full: continue on POLLOUT
    current_off_ += static_cast<std::size_t>(n);
    stats_.bytes_written += static_cast<std::uint64_t>(n);
    if (current_off_ < current_len_) return;
    ++stats_.messages_sent;
    sent_.push(SentMessage{current_tag_, now_ns});
    current_len_ = current_off_ = 0;
  }
}

void SerialLink::store_received(const std::uint8_t* data, std::size_t n, std::int64_t rx_ns) {
  const std::size_t cap = rx_ring_.size();
  if (n > cap) {  // more than the whole buffer at once: keep the newest bytes
    stats_.rx_overflow_bytes += n - cap;
    data += n - cap;
    n = cap;
  }
  // Make room: drop the oldest chunk when every chunk slot is taken, and the oldest bytes
  // (part of a chunk if that is enough) when the byte ring is full.
  while (!rx_chunks_.empty() && (rx_size_ + n > cap || rx_chunks_.size() == kRxChunks)) {
    Chunk& c = rx_chunks_.front();
    const std::size_t drop = rx_chunks_.size() == kRxChunks ? c.bytes : std::min(c.bytes, rx_size_ + n - cap);
    rx_head_ = (rx_head_ + drop) % cap;
    rx_size_ -= drop;
    stats_.rx_overflow_bytes += drop;
    c.bytes -= drop;
    if (c.bytes == 0) {
      Chunk gone{};
      rx_chunks_.pop(gone);
    }
  }
  const std::size_t tail = (rx_head_ + rx_size_) % cap;
  const std::size_t first = std::min(n, cap - tail);
  std::memcpy(rx_ring_.data() + tail, data, first);
  std::memcpy(rx_ring_.data(), data + first, n - first);
  rx_size_ += n;
  rx_chunks_.push(Chunk{n, rx_ns});
}

std::size_t SerialLink::read(std::span<std::uint8_t> out, std::int64_t& rx_ns) {
  if (rx_chunks_.empty() || out.empty()) return 0;
  Chunk& c = rx_chunks_.front();
  const std::size_t cap = rx_ring_.size();
  const std::size_t n = std::min(c.bytes, out.size());
  const std::size_t first = std::min(n, cap - rx_head_);
  std::memcpy(out.data(), rx_ring_.data() + rx_head_, first);
  std::memcpy(out.data() + first, rx_ring_.data(), n - first);
  rx_head_ = (rx_head_ + n) % cap;
  rx_size_ -= n;
  rx_ns = c.rx_ns;
  c.bytes -= n;
  if (c.bytes == 0) {
    Chunk gone{};
    rx_chunks_.pop(gone);
  }
  return n;
}

void SerialLink::on_poll(short revents, std::int64_t now_ns) {
  if (!port_ || revents == 0) return;
  if (revents & POLLNVAL) {
    lose(EBADF, now_ns);
    return;
  }
  if (revents & (POLLIN | POLLHUP | POLLERR)) {
    int err = 0;
    for (bool first = true;; first = false) {
      const ssize_t n = port_->read_some(read_buf_);
      if (n < 0) {
        err = static_cast<int>(-n);
        break;
      }
      if (n == 0) {
        // Readable but empty. Not a hang-up by itself: a hung-up tty reports POLLHUP or
        // POLLERR and its reads fail with EIO, handled below. Only an endless run of these
        // (the loop would spin on a line that keeps saying "readable") is treated as dead.
        if (first && (revents & POLLIN) && !(revents & (POLLHUP | POLLERR))) {
          ++stats_.empty_reads;
          if (++empty_reads_in_row_ >= kMaxEmptyReads) err = EIO;
        }
        break;
      }
      empty_reads_in_row_ = 0;
      stats_.bytes_read += static_cast<std::uint64_t>(n);
      store_received(read_buf_.data(), static_cast<std::size_t>(n), now_ns);
    }
    if (err != 0 || (revents & (POLLHUP | POLLERR))) {
      lose(err != 0 ? err : EIO, now_ns);
      return;
    }
  }
  if (revents & POLLOUT) write_pending(now_ns);
}

}  // namespace tvp::serial
