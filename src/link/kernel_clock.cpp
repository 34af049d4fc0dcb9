// The hardware edge of the time sources (kernel_clock.hpp): two clock_gettime calls and a
// read-only ntp_adjtime. Nothing here decides anything.
#include "tvp/link/kernel_clock.hpp"

#include <sys/timex.h>
#include <time.h>

namespace tvp::link {

namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;
constexpr std::int64_t kNsPerUs = 1000;

std::int64_t now_ns(clockid_t clock) noexcept {
  timespec ts{};
  if (::clock_gettime(clock, &ts) != 0) return 0;
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}
}  // namespace

KernelClockReading read_kernel_clock() noexcept {
  KernelClockReading r;
  timex tx{};
  tx.modes = 0;  // read only
  const int state = ::ntp_adjtime(&tx);
  r.realtime_ns = now_ns(CLOCK_REALTIME);
  r.mono_ns = now_ns(CLOCK_MONOTONIC);
  r.synchronised = state != -1 && state != TIME_ERROR && (tx.status & STA_UNSYNC) == 0 && r.realtime_ns != 0;
  r.max_error_ns = static_cast<std::int64_t>(tx.maxerror) * kNsPerUs;
  return r;
}

}  // namespace tvp::link
