#include "tvp/serial/serial_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <poll.h>
#include <string>
#include <sys/eventfd.h>
#include <system_error>
#include <unistd.h>

#include "tvp/serial/poll_backoff.hpp"

namespace tvp::serial {

namespace {

std::int64_t mono_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Idle poll timeout: nothing needs doing without an event, but a bounded wait keeps
// shutdown and hang-up detection prompt even if a wake-up were lost.
constexpr std::int64_t kPollTimeoutMs = 200;
constexpr std::int64_t kNsPerMs = 1'000'000;

SerialLinkConfig link_config(const SerialWriterConfig& c) {
  SerialLinkConfig l;
  l.port = c.port;
  l.queue_messages = c.queue_messages;
  l.max_message_bytes = c.max_message_bytes;
  l.rx_buffer_bytes = c.rx_buffer_bytes;
  l.reopen_initial = c.reopen_initial;
  l.reopen_max = c.reopen_max;
  return l;
}

int make_eventfd() {
  const int fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw std::system_error(err, std::generic_category(), "serial writer: eventfd");
  }
  return fd;
}

}  // namespace

SerialWriter::SerialWriter(SerialWriterConfig config)
    : config_(std::move(config)), link_(link_config(config_)), wake_fd_(make_eventfd()) {
  if (config_.max_log_lines == 0) config_.max_log_lines = 1;
  thread_ = std::thread([this] { run(); });  // throws std::system_error; wake_fd_ closes itself then
}

SerialWriter::~SerialWriter() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
}

void SerialWriter::wake() noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_.get(), &one, sizeof one);
}

void SerialWriter::add_log(std::string line) {
  if (log_.size() >= config_.max_log_lines) {
    log_.pop_front();
    ++log_dropped_;
  }
  log_.push_back(std::move(line));
}

void SerialWriter::collect_events() {
  LinkEvent e;
  while (link_.next_event(e)) add_log(std::move(e.text));
  SentMessage s;
  while (link_.next_sent(s)) {
  }
}

bool SerialWriter::push(std::span<const std::uint8_t> message) {
  bool ok = false;
  {
    std::lock_guard lock(mutex_);
    ok = link_.send(message, 0, mono_ns());  // non-blocking write of what the line takes now
    collect_events();
    if (link_.idle()) idle_cv_.notify_all();
  }
  wake();  // the I/O thread polls for POLLOUT if anything is left
  return ok;
}

std::size_t SerialWriter::read(std::span<std::uint8_t> out, std::int64_t& rx_ns) {
  std::lock_guard lock(mutex_);
  return link_.read(out, rx_ns);
}

std::vector<std::string> SerialWriter::take_log() {
  std::lock_guard lock(mutex_);
  std::vector<std::string> out(std::make_move_iterator(log_.begin()), std::make_move_iterator(log_.end()));
  log_.clear();
  return out;
}

SerialWriterStats SerialWriter::stats() const {
  std::lock_guard lock(mutex_);
  SerialWriterStats s;
  static_cast<SerialLinkStats&>(s) = link_.stats();
  s.poll_failures = poll_failures_;
  s.log_lines_dropped = log_dropped_;
  return s;
}

bool SerialWriter::flush(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return idle_cv_.wait_for(lock, timeout, [this] { return link_.idle(); });
}

void SerialWriter::run() {
  PollBackoff backoff;
  while (!stop_) {
    pollfd fds[2] = {{wake_fd_.get(), POLLIN, 0}, {-1, 0, 0}};
    std::int64_t timeout_ms = kPollTimeoutMs;
    {
      std::lock_guard lock(mutex_);
      const std::int64_t now = mono_ns();
      link_.service(now);
      collect_events();
      fds[1].fd = link_.fd();
      fds[1].events = link_.events();
      if (link_.fd() < 0) timeout_ms = std::clamp<std::int64_t>((link_.retry_at_ns() - now) / kNsPerMs + 1, 0, kPollTimeoutMs);
    }
    const int pr = ::poll(fds, fds[1].fd >= 0 ? 2 : 1, static_cast<int>(timeout_ms));
    if (pr < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      const auto wait = backoff.failed();
      {
        std::lock_guard lock(mutex_);
        ++poll_failures_;
        if (backoff.first_of_event())
          add_log(std::string("serial ") + config_.port.device + ": poll failed (" + std::strerror(err) +
                  "); retrying with backoff up to " + std::to_string(PollBackoff::kMax.count()) + " ms");
      }
      const timespec ts{0, static_cast<long>(wait.count() * kNsPerMs)};
      ::nanosleep(&ts, nullptr);
      continue;
    }
    if (const std::uint64_t failures = backoff.succeeded(); failures > 0) {
      std::lock_guard lock(mutex_);
      add_log("serial " + config_.port.device + ": poll works again after " + std::to_string(failures) + " failure(s)");
    }
    if (fds[0].revents & POLLIN) {
      std::uint64_t v = 0;
      [[maybe_unused]] const ssize_t n = ::read(wake_fd_.get(), &v, sizeof v);
    }
    std::lock_guard lock(mutex_);
    if (fds[1].fd >= 0 && fds[1].fd == link_.fd()) link_.on_poll(fds[1].revents, mono_ns());
    collect_events();
    if (link_.idle()) idle_cv_.notify_all();
  }
  std::lock_guard lock(mutex_);
  link_.close();
}

}  // namespace tvp::serial
