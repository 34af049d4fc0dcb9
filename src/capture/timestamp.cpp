#include "tvp/capture/timestamp.hpp"

#include <time.h>

namespace tvp::capture {

const char* to_string(StampEvent e) noexcept {
  switch (e) {
    case StampEvent::start_of_exposure: return "start of exposure";
    case StampEvent::end_of_frame: return "end of frame";
    case StampEvent::dequeue: return "dequeue time";
  }
  return "?";
}

std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace tvp::capture
