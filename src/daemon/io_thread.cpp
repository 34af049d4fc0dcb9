#include "io_thread.hpp"

#include <poll.h>
#include <pthread.h>
#include <sys/eventfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <system_error>

#include "recorder.hpp"
#include "tvp/link/kernel_clock.hpp"
#include "tvp/serial/poll_backoff.hpp"

namespace tvp::daemon {

std::int64_t mono_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

namespace {

/// The FC session's timers run at this period (TIMESYNC 2 Hz, requests, stale checks).
constexpr std::int64_t kTickNs = 100'000'000;
/// The kernel's clock state is read every this many ticks (1 s) for the UTC time line.
constexpr int kKernelClockTicks = 10;
/// STATUS shows the latency of the last window of this length.
constexpr std::int64_t kLatencyWindowNs = 10'000'000'000;
/// Fixes waiting for the I/O thread (one per frame; the thread takes them within µs).
constexpr std::size_t kMailbox = 16;
constexpr std::size_t kReadChunk = 1024;

serial::SerialLinkConfig link_config(const serial::SerialConfig& port, std::size_t max_message, std::size_t queue) {
  serial::SerialLinkConfig c;
  c.port = port;
  c.max_message_bytes = max_message;
  c.queue_messages = queue;
  return c;
}

int make_eventfd() {
  const int fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw std::system_error(err, std::generic_category(), "tvpd I/O thread: eventfd");
  }
  return fd;
}

int make_timerfd() {
  const int fd = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw std::system_error(err, std::generic_category(), "tvpd I/O thread: timerfd_create");
  }
  itimerspec its{};
  its.it_interval.tv_nsec = kTickNs;
  its.it_value.tv_nsec = kTickNs;
  ::timerfd_settime(fd, 0, &its, nullptr);
  return fd;
}

fc::SessionConfig session_config(const config::Config& cfg) {
  fc::SessionConfig c;
  c.outputs = cfg.outputs;
  c.origin = cfg.survey.origin();
  c.telemetry_stale_ns = static_cast<std::int64_t>(cfg.daemon.telemetry_stale_ms * 1e6);
  c.statustext = cfg.daemon.statustext;
  return c;
}

}  // namespace

struct IoThread::LinkPort final : fc::Port {
  explicit LinkPort(serial::SerialLink& l) : link(l) {}
  serial::SerialLink& link;
  void send(std::span<const std::uint8_t> bytes, std::int64_t tag) override { link.send(bytes, tag, mono_ns()); }
};

struct IoThread::Telemetry final : fc::TelemetrySink {
  explicit Telemetry(TelemetryQueue& q) : queue(q) {}
  TelemetryQueue& queue;
  void attitude(const AttitudeSample& s, std::int64_t rx_ns) override {
    TelemetryQueue::Item i;
    i.attitude = true;
    i.att = s;
    i.rx_ns = rx_ns;
    queue.push(i);
  }
  void height(const HeightSample& s, std::int64_t rx_ns) override {
    TelemetryQueue::Item i;
    i.attitude = false;
    i.hgt = s;
    i.rx_ns = rx_ns;
    queue.push(i);
  }
};

struct IoThread::Events final : fc::EventSink {
  explicit Events(Log& l) : log(l) {}
  Log& log;
  void event(Level level, std::string_view text) override {
    log.write(LogCategory::fc,
              level == Level::warning ? LogLevel::warning : level == Level::notice ? LogLevel::notice : LogLevel::info,
              text);
  }
};

IoThread::IoThread(const config::Config& cfg, Log& log, TelemetryQueue& telemetry, Recorder* recorder)
    : log_(log),
      telemetry_queue_(telemetry),
      recorder_(recorder),
      nmea_enabled_(cfg.outputs.nmea),
      mavlink_enabled_(cfg.outputs.mavlink),
      mailbox_(kMailbox),
      wake_fd_(make_eventfd()),
      timer_fd_(make_timerfd()) {
  // One NMEA epoch is one message (≤ 400 bytes); MAVLink frames one each. A queue of 4
  // epochs / 32 frames is more than one fix's worth: beyond, the line is too slow and the
  // oldest goes (counted).
  if (nmea_enabled_) {
    nmea_ = std::make_unique<serial::SerialLink>(link_config(cfg.outputs.nmea_port, 1024, 4));
    nmea_port_ = std::make_unique<LinkPort>(*nmea_);
  }
  if (mavlink_enabled_) {
    mavlink_ = std::make_unique<serial::SerialLink>(link_config(cfg.outputs.mavlink_port, link::kMavlinkMaxFrameBytes, 32));
    mavlink_port_ = std::make_unique<LinkPort>(*mavlink_);
  }
  telemetry_ = std::make_unique<Telemetry>(telemetry_queue_);
  events_ = std::make_unique<Events>(log_);
  session_ = std::make_unique<fc::FcSession>(session_config(cfg), nmea_port_.get(), mavlink_port_.get(), *telemetry_,
                                             events_.get());
  snapshot_.nmea_enabled = nmea_enabled_;
  snapshot_.mavlink_enabled = mavlink_enabled_;
}

IoThread::~IoThread() { stop(); }

void IoThread::start() {
  thread_ = std::thread([this] {
    ::pthread_setname_np(::pthread_self(), "tvp-io");
    run();
  });
}

void IoThread::stop() {
  stop_ = true;
  wake();
  if (thread_.joinable()) thread_.join();
}

void IoThread::wake() noexcept {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_fd_.get(), &one, sizeof one);
}

void IoThread::submit(const fc::FixEvent& event, bool frame) {
  {
    std::lock_guard lock(mutex_);
    if (size_ == mailbox_.size()) {  // the I/O thread is stalled: the newest fix matters most
      head_ = (head_ + 1) % mailbox_.size();
      --size_;
      ++fixes_dropped_;
    }
    Message& m = mailbox_[(head_ + size_) % mailbox_.size()];
    m.kind = Message::Kind::fix;
    m.fix = event;
    m.frame = frame;
    ++size_;
  }
  wake();
}

void IoThread::status_text(link::StatusSeverity severity, std::string_view text) {
  {
    std::lock_guard lock(mutex_);
    if (size_ == mailbox_.size()) return;  // health texts are not worth a fix
    Message& m = mailbox_[(head_ + size_) % mailbox_.size()];
    m.kind = Message::Kind::text;
    m.severity = severity;
    const std::size_t n = std::min(text.size(), link::kStatusTextMaxChars);
    std::memcpy(m.text.data(), text.data(), n);
    m.text[n] = '\0';
    ++size_;
  }
  wake();
}

void IoThread::reconfigure(const output::OutputsConfig& outputs) {
  {
    std::lock_guard lock(mutex_);
    reconfigure_ = outputs;
  }
  wake();
}

IoSnapshot IoThread::snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

LatencyHistogram IoThread::latency_total() const {
  std::lock_guard lock(mutex_);
  return latency_total_;
}

void IoThread::take_messages() {
  std::optional<output::OutputsConfig> reconf;
  for (;;) {
    Message m;
    {
      std::lock_guard lock(mutex_);
      if (reconfigure_) reconf = std::exchange(reconfigure_, std::nullopt);
      if (size_ == 0) break;
      m = mailbox_[head_];
      head_ = (head_ + 1) % mailbox_.size();
      --size_;
    }
    if (m.kind == Message::Kind::text) {
      session_->status_text(m.severity, m.text.data());
      continue;
    }
    fc::FixEvent e = m.fix;
    e.measure_latency = m.frame;
    const std::int64_t utc = session_->on_fix(e);
    if (m.frame && recorder_ != nullptr) recorder_->utc(e.fix.t_ns, utc);
  }
  if (reconf) {
    try {
      session_->reconfigure(*reconf);
      log_.write(LogCategory::fc, LogLevel::notice, "outputs reconfigured (rates and settings reloaded)");
    } catch (const std::exception& e) {
      log_.write(LogCategory::fc, LogLevel::error, std::string("outputs not reconfigured: ") + e.what());
    }
  }
}

void IoThread::link_events(serial::SerialLink& link) {
  serial::LinkEvent e;
  while (link.next_event(e)) {
    const LogLevel level = e.kind == serial::LinkEvent::Kind::opened ? LogLevel::notice : LogLevel::warning;
    log_.write(LogCategory::serial, level, e.text);
  }
}

void IoThread::sent(serial::SerialLink& link, std::int64_t now_ns) {
  serial::SentMessage s;
  while (link.next_sent(s)) {
    // A fix's first message handed to the kernel: exposure → serial latency (tag = the
    // exposure time; 0 = no frame behind it). Both ports' messages of one fix carry the
    // same tag; the first counts.
    if (s.tag <= 0 || s.tag == last_latency_tag_) continue;
    last_latency_tag_ = s.tag;
    std::lock_guard lock(mutex_);
    latency_total_.add(s.done_ns - s.tag);
    latency_recent_.add(s.done_ns - s.tag);
  }
  if (now_ns - recent_started_ns_ >= kLatencyWindowNs) {
    std::lock_guard lock(mutex_);
    latency_shown_ = latency_recent_;
    latency_recent_.reset();
    recent_started_ns_ = now_ns;
  }
}

void IoThread::publish(std::int64_t now_ns) {
  const std::optional<std::int64_t> off = session_->fc_offset_ns();
  if (off) {
    offset_ns_.store(*off, std::memory_order_relaxed);
    offset_known_.store(true, std::memory_order_release);
  }
  std::lock_guard lock(mutex_);
  snapshot_.session = session_->state();
  if (nmea_) snapshot_.nmea = nmea_->stats();
  if (mavlink_) snapshot_.mavlink = mavlink_->stats();
  // Until the first 10-s window is complete, STATUS shows the one filling.
  const LatencyHistogram& h = latency_shown_.count() > 0 ? latency_shown_ : latency_recent_;
  snapshot_.latency_count = h.count();
  snapshot_.latency_p50_ms = h.percentile_ms(0.50);
  snapshot_.latency_p99_ms = h.percentile_ms(0.99);
  snapshot_.latency_max_ms = h.max_ms();
  snapshot_.fixes_dropped = fixes_dropped_;
  snapshot_.poll_failures = poll_failures_;
  (void)now_ns;
}

void IoThread::run() {
  serial::PollBackoff backoff;
  std::array<std::uint8_t, kReadChunk> rx{};
  int ticks = 0;
  recent_started_ns_ = mono_ns();
  while (!stop_) {
    std::int64_t now = mono_ns();
    for (serial::SerialLink* l : {nmea_.get(), mavlink_.get()}) {
      if (l == nullptr) continue;
      l->service(now);
      link_events(*l);
    }
    pollfd fds[4] = {{wake_fd_.get(), POLLIN, 0}, {timer_fd_.get(), POLLIN, 0}, {-1, 0, 0}, {-1, 0, 0}};
    if (nmea_) fds[2] = {nmea_->fd(), nmea_->events(), 0};
    if (mavlink_) fds[3] = {mavlink_->fd(), mavlink_->events(), 0};
    // A closed line is reopened on its own schedule; the 100-ms timer wakes us for it.
    const int pr = ::poll(fds, 4, 1000);
    if (pr < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      const auto wait = backoff.failed();
      ++poll_failures_;
      if (backoff.first_of_event())
        log_.write(LogCategory::serial, LogLevel::error,
                   std::string("I/O loop: poll failed (") + std::strerror(err) + "); retrying with backoff");
      const timespec ts{0, static_cast<long>(wait.count() * 1'000'000)};
      ::nanosleep(&ts, nullptr);
      continue;
    }
    if (const std::uint64_t n = backoff.succeeded(); n > 0)
      log_.write(LogCategory::serial, LogLevel::notice, "I/O loop: poll works again after " + std::to_string(n) + " failure(s)");
    now = mono_ns();
    if (fds[0].revents & POLLIN) {
      std::uint64_t v = 0;
      [[maybe_unused]] const ssize_t n = ::read(wake_fd_.get(), &v, sizeof v);
    }
    take_messages();
    if (nmea_ && fds[2].fd >= 0 && fds[2].fd == nmea_->fd()) nmea_->on_poll(fds[2].revents, now);
    if (mavlink_ && fds[3].fd >= 0 && fds[3].fd == mavlink_->fd()) {
      mavlink_->on_poll(fds[3].revents, now);
      std::int64_t rx_ns = 0;
      for (std::size_t n; (n = mavlink_->read(rx, rx_ns)) > 0;) session_->on_bytes({rx.data(), n}, rx_ns);
    }
    if (fds[1].revents & POLLIN) {
      std::uint64_t expirations = 0;
      [[maybe_unused]] const ssize_t n = ::read(timer_fd_.get(), &expirations, sizeof expirations);
      session_->tick(now);
      if (++ticks % kKernelClockTicks == 0) session_->offer_kernel_clock(link::read_kernel_clock());
      publish(now);
    }
    for (serial::SerialLink* l : {nmea_.get(), mavlink_.get()}) {
      if (l == nullptr) continue;
      sent(*l, now);
      link_events(*l);
    }
  }
  for (serial::SerialLink* l : {nmea_.get(), mavlink_.get()})
    if (l != nullptr) l->close();  // never waits for unsent output
}

}  // namespace tvp::daemon
