#pragma once
// What a poll loop does when poll() itself fails with something other than EINTR (EINVAL
// when nfds exceeds RLIMIT_NOFILE, ENOMEM, EFAULT): polling again at once would spin a core
// and flood the log with the same line. Instead the loop waits, doubling from kFirst to
// kMax, and logs the event once when it starts and once, with the count, when poll()
// works again. kMax is short so that the loop still notices a stop request promptly.

#include <algorithm>
#include <chrono>
#include <cstdint>

namespace tvp::serial {

class PollBackoff {
 public:
  static constexpr std::chrono::milliseconds kFirst{1};
  static constexpr std::chrono::milliseconds kMax{100};

  /// poll() failed (not EINTR). Returns how long to wait before polling again.
  std::chrono::milliseconds failed() noexcept {
    ++failures_;
    const auto wait = delay_;
    delay_ = std::min(delay_ * 2, kMax);
    return wait;
  }
  /// True for the first failure of an event (the one to log).
  [[nodiscard]] bool first_of_event() const noexcept { return failures_ == 1; }
  /// poll() worked: the failures of the event that just ended (0 if there was none).
  std::uint64_t succeeded() noexcept {
    const std::uint64_t n = failures_;
    failures_ = 0;
    delay_ = kFirst;
    return n;
  }

 private:
  std::uint64_t failures_ = 0;
  std::chrono::milliseconds delay_ = kFirst;
};

}  // namespace tvp::serial
