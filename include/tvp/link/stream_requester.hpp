#pragma once
// Asks the FC for the telemetry streams we need with MAV_CMD_SET_MESSAGE_INTERVAL, one
// request at a time: COMMAND_ACK does not say which message id it acknowledges, so a second
// request is only sent after the first was answered or timed out. Unanswered requests are
// retried; a rejected one (MAV_RESULT ≠ accepted) is not repeated. After an FC reboot
// (TimeSync::resets() changed) call restart().
// Pure logic: the caller encodes with MavlinkEncoder::set_message_interval and feeds acks.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "tvp/link/mavlink.hpp"

namespace tvp::link {

struct StreamRequest {
  FcStream stream;
  double rate_hz;  ///< > 0
};

/// What the pipeline needs by default: attitude at 50 Hz for interpolation to the exposure
/// time, heights at 10 Hz, UTC at 1 Hz.
std::vector<StreamRequest> default_stream_requests();

class StreamRequester {
 public:
  static constexpr std::int64_t kAckTimeoutNs = 1'000'000'000;
  static constexpr int kMaxAttempts = 5;

  explicit StreamRequester(std::vector<StreamRequest> requests);

  /// The request to send now, if any (at most one outstanding).
  std::optional<StreamRequest> due(std::int64_t now_ns);
  /// Feed every COMMAND_ACK from the FC.
  void on_ack(const FcCommandAck& ack);
  /// Ask again for everything (after an FC reboot).
  void restart();
  /// Ask again for one stream that was accepted (or went unanswered) but is not arriving: an
  /// FC may acknowledge and still not send, or forget the rate (ArduPilot re-applies its
  /// SRn_ stream rates when a GCS connects). A rejected stream is not asked for again until
  /// restart(). Returns whether the stream is pending again.
  bool request_again(FcStream stream);

  enum class State : std::uint8_t { pending, sent, accepted, rejected, gave_up };
  [[nodiscard]] State state(std::size_t i) const { return entries_.at(i).state; }
  [[nodiscard]] const StreamRequest& request(std::size_t i) const { return entries_.at(i).request; }
  [[nodiscard]] std::size_t size() const noexcept { return entries_.size(); }
  [[nodiscard]] bool done() const noexcept;

 private:
  struct Entry {
    StreamRequest request;
    State state = State::pending;
    int attempts = 0;
    std::int64_t sent_ns = 0;
  };
  std::vector<Entry> entries_;
};

}  // namespace tvp::link
