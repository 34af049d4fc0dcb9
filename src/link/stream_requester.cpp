#include "tvp/link/stream_requester.hpp"

#include <algorithm>
#include <stdexcept>

namespace tvp::link {

namespace {
// MAV_CMD_SET_MESSAGE_INTERVAL and MAV_RESULT_ACCEPTED / MAV_RESULT_IN_PROGRESS (common.xml).
// Checked against the generated headers in mavlink.cpp's static_asserts.
constexpr std::uint16_t kCmdSetMessageInterval = 511;
constexpr std::uint8_t kResultAccepted = 0;
constexpr std::uint8_t kResultInProgress = 5;
}  // namespace

std::vector<StreamRequest> default_stream_requests() {
  return {{FcStream::attitude, 50.0},     {FcStream::global_position_int, 10.0}, {FcStream::altitude, 10.0},
          {FcStream::system_time, 1.0},   {FcStream::scaled_pressure, 10.0}};
}

StreamRequester::StreamRequester(std::vector<StreamRequest> requests) {
  for (const auto& r : requests) {
    if (!(r.rate_hz > 0.0)) throw std::invalid_argument("stream request rate must be > 0 Hz");
    entries_.push_back(Entry{r});
  }
}

std::optional<StreamRequest> StreamRequester::due(std::int64_t now_ns) {
  for (auto& e : entries_) {
    if (e.state == State::sent) {
      if (now_ns - e.sent_ns < kAckTimeoutNs) return std::nullopt;  // still waiting for its ack
      e.state = e.attempts >= kMaxAttempts ? State::gave_up : State::pending;
    }
  }
  for (auto& e : entries_) {
    if (e.state == State::pending) {
      e.state = State::sent;
      e.sent_ns = now_ns;
      ++e.attempts;
      return e.request;
    }
  }
  return std::nullopt;
}

void StreamRequester::on_ack(const FcCommandAck& ack) {
  if (ack.command != kCmdSetMessageInterval || ack.result == kResultInProgress) return;
  for (auto& e : entries_) {
    if (e.state == State::sent) {
      e.state = ack.result == kResultAccepted ? State::accepted : State::rejected;
      return;
    }
  }
}

void StreamRequester::restart() {
  for (auto& e : entries_) {
    e.state = State::pending;
    e.attempts = 0;
  }
}

bool StreamRequester::request_again(FcStream stream) {
  for (auto& e : entries_) {
    if (e.request.stream != stream) continue;
    if (e.state == State::accepted || e.state == State::gave_up) {
      e.state = State::pending;
      e.attempts = 0;
    }
    return e.state == State::pending || e.state == State::sent;
  }
  return false;
}

bool StreamRequester::done() const noexcept {
  return std::none_of(entries_.begin(), entries_.end(),
                      [](const Entry& e) { return e.state == State::pending || e.state == State::sent; });
}

}  // namespace tvp::link
