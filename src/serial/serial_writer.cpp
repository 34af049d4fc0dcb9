#include "tvp/serial/serial_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <iostream>
#include <memory>
#include <optional>
#include <poll.h>
#include <string>
#include <sys/eventfd.h>
#include <system_error>
#include <unistd.h>

namespace tvp::serial {

namespace {

std::int64_t mono_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Idle poll timeout: nothing needs doing without an event, but a bounded wait keeps
// shutdown and hang-up detection prompt even if a wake-up were lost.
constexpr int kPollTimeoutMs = 200;
constexpr std::size_t kReadChunk = 512;

}  // namespace

SerialWriter::SerialWriter(SerialWriterConfig config, ReadHandler on_read, LogHandler log)
    : config_(std::move(config)), on_read_(std::move(on_read)), log_(std::move(log)) {
  if (config_.queue_messages == 0) throw std::invalid_argument("serial writer: queue_messages must be ≥ 1");
  if (config_.max_message_bytes == 0) throw std::invalid_argument("serial writer: max_message_bytes must be ≥ 1");
  if (!log_) log_ = [](std::string_view line) { std::cerr << line << '\n'; };
  slots_.resize(config_.queue_messages * config_.max_message_bytes);
  lengths_.resize(config_.queue_messages);
  current_.resize(config_.max_message_bytes);
  read_buf_.resize(kReadChunk);
  wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wake_fd_ < 0) throw std::system_error(errno, std::generic_category(), "serial writer: eventfd");
  thread_ = std::thread([this] { run(); });
}

SerialWriter::~SerialWriter() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
  ::close(wake_fd_);
}

void SerialWriter::wake() noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
}

bool SerialWriter::push(std::span<const std::uint8_t> message) {
  {
    std::lock_guard lock(mutex_);
    if (message.size() > config_.max_message_bytes) {
      ++stats_.messages_too_big;
      return false;
    }
    if (!stats_.connected) {
      ++stats_.messages_discarded;
      return false;
    }
    if (count_ == config_.queue_messages) {  // line too slow: drop the oldest
      head_ = (head_ + 1) % config_.queue_messages;
      --count_;
      ++stats_.messages_dropped;
    }
    const std::size_t slot = (head_ + count_) % config_.queue_messages;
    std::copy(message.begin(), message.end(), slots_.begin() + static_cast<std::ptrdiff_t>(slot * config_.max_message_bytes));
    lengths_[slot] = message.size();
    ++count_;
  }
  wake();
  return true;
}

SerialWriterStats SerialWriter::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

bool SerialWriter::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return idle_cv_.wait_for(lock, timeout, [this] { return count_ == 0 && !writing_; });
}

void SerialWriter::close_port(int err) {
  const std::string device = config_.port.device;
  port_.reset();
  current_len_ = current_off_ = 0;
  {
    std::lock_guard lock(mutex_);
    stats_.messages_discarded += count_ + (writing_ ? 1 : 0);
    count_ = 0;
    writing_ = false;
    stats_.connected = false;
    ++stats_.failures;
  }
  idle_cv_.notify_all();
  log_("serial " + device + ": lost (" + std::strerror(err) + "); reopening with backoff");
}

void SerialWriter::run() {
  auto backoff = config_.reopen_initial;
  bool open_failure_logged = false;
  std::uint64_t attempts = 0;
  while (!stop_) {
    if (port_ == nullptr) {
      ++attempts;
      try {
        port_ = std::make_unique<SerialPort>(config_.port);
      } catch (const std::exception& e) {
        if (!open_failure_logged) {
          log_(std::string(e.what()) + "; retrying with backoff up to " + std::to_string(config_.reopen_max.count()) + " ms");
          open_failure_logged = true;
        }
        pollfd pfd{wake_fd_, POLLIN, 0};
        ::poll(&pfd, 1, static_cast<int>(backoff.count()));
        std::uint64_t v = 0;
        [[maybe_unused]] const ssize_t n = ::read(wake_fd_, &v, sizeof v);
        backoff = std::min(backoff * 2, config_.reopen_max);
        continue;
      }
      bool reconnect = false;
      {
        std::lock_guard lock(mutex_);
        stats_.connected = true;
        ++stats_.opens;
        reconnect = stats_.opens > 1;
      }
      // the log handler runs without our lock held (it may call stats())
      if (reconnect || open_failure_logged)
        log_("serial " + config_.port.device + ": open after " + std::to_string(attempts) + " attempt(s)");
      backoff = config_.reopen_initial;
      open_failure_logged = false;
      attempts = 0;
    }

    if (current_len_ == 0) {  // take the next message
      std::lock_guard lock(mutex_);
      if (count_ > 0) {
        const std::size_t slot = head_;
        current_len_ = lengths_[slot];
        std::copy_n(slots_.begin() + static_cast<std::ptrdiff_t>(slot * config_.max_message_bytes), current_len_, current_.begin());
        current_off_ = 0;
        head_ = (head_ + 1) % config_.queue_messages;
        --count_;
        writing_ = true;
      }
    }

    pollfd fds[2] = {{wake_fd_, POLLIN, 0}, {port_->fd(), static_cast<short>(POLLIN | (current_len_ > 0 ? POLLOUT : 0)), 0}};
    const int pr = ::poll(fds, 2, kPollTimeoutMs);
    if (pr < 0) {
      if (errno == EINTR) continue;
      log_(std::string("serial writer: poll: ") + std::strerror(errno));
      continue;
    }
    if (fds[0].revents & POLLIN) {
      std::uint64_t v = 0;
      [[maybe_unused]] const ssize_t n = ::read(wake_fd_, &v, sizeof v);
    }
    const short rev = fds[1].revents;
    if (rev & POLLNVAL) {
      close_port(EBADF);
      continue;
    }
    if (rev & (POLLIN | POLLHUP | POLLERR)) {
      int err = 0;
      for (bool first = true;; first = false) {
        const ssize_t n = port_->read_some(read_buf_);
        if (n < 0) {
          err = static_cast<int>(-n);
          break;
        }
        if (n == 0) {
          if (first && (rev & POLLIN)) err = EIO;  // readable but empty: end of file, the line hung up
          break;
        }
        {
          std::lock_guard lock(mutex_);
          stats_.bytes_read += static_cast<std::uint64_t>(n);
        }
        if (on_read_) on_read_(std::span<const std::uint8_t>(read_buf_.data(), static_cast<std::size_t>(n)), mono_ns());
      }
      if (err != 0 || (rev & (POLLHUP | POLLERR))) {
        close_port(err != 0 ? err : EIO);
        continue;
      }
    }
    if ((rev & POLLOUT) && current_len_ > 0) {
      const ssize_t n = port_->write_some(std::span<const std::uint8_t>(current_.data() + current_off_, current_len_ - current_off_));
      if (n < 0) {
        close_port(static_cast<int>(-n));
        continue;
      }
      current_off_ += static_cast<std::size_t>(n);
      if (current_off_ == current_len_) {
        current_len_ = current_off_ = 0;
        {
          std::lock_guard lock(mutex_);
          stats_.bytes_written += static_cast<std::uint64_t>(n);
          ++stats_.messages_sent;
          writing_ = false;
        }
        idle_cv_.notify_all();
      } else {
        std::lock_guard lock(mutex_);
        stats_.bytes_written += static_cast<std::uint64_t>(n);
      }
    }
  }
  port_.reset();
}

}  // namespace tvp::serial
