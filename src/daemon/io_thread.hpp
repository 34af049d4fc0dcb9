#pragma once
// tvpd's I/O thread: one poll loop over the serial lines (SerialLink), a wake-up eventfd and
// a 100-ms timerfd, running the FC session (src/fc). Everything on it is non-blocking by
// construction: the lines are non-blocking state machines, the session is pure, telemetry
// leaves through a bounded queue, log lines through the non-blocking Log.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "queues.hpp"
#include "tvp/config/config.hpp"
#include "tvp/daemon/latency.hpp"
#include "tvp/daemon/log.hpp"
#include "tvp/fc/session.hpp"
#include "tvp/serial/serial_link.hpp"
#include "tvp/serial/unique_fd.hpp"

namespace tvp::daemon {

class Recorder;

struct IoSnapshot {
  fc::SessionState session;
  bool nmea_enabled = false, mavlink_enabled = false;
  serial::SerialLinkStats nmea, mavlink;
  std::uint64_t latency_count = 0;  ///< recent window (10 s)
  double latency_p50_ms = 0, latency_p99_ms = 0, latency_max_ms = 0;
  std::uint64_t fixes_dropped = 0;  ///< fix mailbox overflows (the I/O thread was stalled)
  std::uint64_t poll_failures = 0;
};

class IoThread {
 public:
  IoThread(const config::Config& cfg, Log& log, TelemetryQueue& telemetry, Recorder* recorder);
  ~IoThread();
  IoThread(const IoThread&) = delete;
  IoThread& operator=(const IoThread&) = delete;

  void start();
  void stop();

  /// A fix for the FC (processing thread). frame: it is a frame's (its UTC is recorded and its
  /// bytes timed); false for the no-fix epochs sent while no frame arrives.
  void submit(const fc::FixEvent& event, bool frame);
  /// A health change for the ground station (any thread).
  void status_text(link::StatusSeverity severity, std::string_view text);
  /// Reloaded output settings (control thread).
  void reconfigure(const output::OutputsConfig& outputs);

  [[nodiscard]] IoSnapshot snapshot() const;
  /// The whole run's latency histogram (exit summary).
  [[nodiscard]] LatencyHistogram latency_total() const;
  /// The FC clock offset (t_mono = t_fc + offset) when known; for [daemon] file_clock = "fc".
  [[nodiscard]] std::optional<std::int64_t> fc_offset_ns() const noexcept {
    if (!offset_known_.load(std::memory_order_acquire)) return std::nullopt;
    return offset_ns_.load(std::memory_order_relaxed);
  }

 private:
  struct LinkPort;
  struct Telemetry;
  struct Events;
  struct Message {
    enum class Kind : std::uint8_t { fix, text } kind = Kind::fix;
    fc::FixEvent fix;
    bool frame = false;
    link::StatusSeverity severity = link::StatusSeverity::info;
    std::array<char, link::kStatusTextMaxChars + 1> text{};
  };

  void run();
  void wake() noexcept;
  void take_messages();
  void link_events(serial::SerialLink& link);
  void sent(serial::SerialLink& link, std::int64_t now_ns);
  void publish(std::int64_t now_ns);

  Log& log_;
  TelemetryQueue& telemetry_queue_;
  Recorder* recorder_;
  bool nmea_enabled_, mavlink_enabled_;
  std::unique_ptr<serial::SerialLink> nmea_, mavlink_;
  std::unique_ptr<LinkPort> nmea_port_, mavlink_port_;
  std::unique_ptr<Telemetry> telemetry_;
  std::unique_ptr<Events> events_;
  std::unique_ptr<fc::FcSession> session_;

  // processing / control → I/O
  mutable std::mutex mutex_;
  std::vector<Message> mailbox_;  // ring
  std::size_t head_ = 0, size_ = 0;
  std::uint64_t fixes_dropped_ = 0;
  std::optional<output::OutputsConfig> reconfigure_;

  // I/O → others
  IoSnapshot snapshot_;
  LatencyHistogram latency_total_, latency_recent_, latency_shown_;
  std::int64_t recent_started_ns_ = 0;
  std::int64_t last_latency_tag_ = 0;
  std::uint64_t poll_failures_ = 0;
  std::atomic<bool> offset_known_{false};
  std::atomic<std::int64_t> offset_ns_{0};

  serial::UniqueFd wake_fd_, timer_fd_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace tvp::daemon
