#pragma once
// Hardware edge of the time sources: the one place tvp::link asks the operating system
// anything. Everything that decides what the reading means is pure and takes it as a
// value (UtcTimeline::offer(const KernelClockReading&), utc_time.hpp), so it is tested
// with injected readings.

#include "tvp/link/utc_time.hpp"

namespace tvp::link {

/// CLOCK_REALTIME and CLOCK_MONOTONIC back to back, and the kernel's synchronisation state
/// and maximum error from ntp_adjtime() (read only: modes = 0). Never fails: if a call
/// fails the reading says "not synchronised".
KernelClockReading read_kernel_clock() noexcept;

}  // namespace tvp::link
