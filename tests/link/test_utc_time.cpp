#include "tvp/link/utc_time.hpp"

#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "tvp/link/kernel_clock.hpp"
#include "tvp/link/mavlink.hpp"

namespace tvp::link {
namespace {

constexpr std::int64_t kS = 1'000'000'000;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kUtc2026 = 1'797'154'215'000'000'000;  // 2026-12-13 09:30:15 UTC

// Queries every 200 ms (5 Hz epochs) from mono t0 for n epochs; checks strict increase.
std::vector<std::int64_t> run(UtcTimeline& tl, std::int64_t t0, int n) {
  std::vector<std::int64_t> out;
  for (int i = 0; i < n; ++i) {
    out.push_back(tl.utc_ns(t0 + i * 200 * kMs));
    if (i > 0) {
      EXPECT_GT(out.back(), out[out.size() - 2]) << "epoch " << i;
    }
  }
  return out;
}

TEST(UtcTimeline, FallbackIsTheFixedEpochPlusMonotonic) {
  UtcTimeline tl;
  EXPECT_EQ(tl.source(), UtcSource::fallback);
  EXPECT_EQ(tl.utc_ns(42 * kS), kFallbackUtcUnixNs + 42 * kS);
  EXPECT_EQ(tl.utc_ns(42 * kS), kFallbackUtcUnixNs + 42 * kS) << "same instant, same time";
  EXPECT_EQ(tl.utc_ns(41 * kS), kFallbackUtcUnixNs + 42 * kS) << "never earlier than already given";
}

TEST(UtcTimeline, ABetterSourceAheadIsTakenAtOnce) {
  UtcTimeline tl;
  run(tl, 10 * kS, 5);
  EXPECT_TRUE(tl.offer(UtcSource::flight_controller, kUtc2026, 11 * kS));
  const std::int64_t t = tl.utc_ns(11 * kS);
  EXPECT_EQ(t, kUtc2026);
  EXPECT_EQ(tl.source(), UtcSource::flight_controller);
  EXPECT_EQ(tl.counters().steps_forward, 1u);
  EXPECT_EQ(tl.ahead_ns(), 0);
}

TEST(UtcTimeline, ABetterSourceBehindIsReachedBySlewingNeverBySteppingBack) {
  UtcTimelineConfig cfg;
  cfg.max_slew_ppm = 500.0;
  UtcTimeline tl(cfg);
  ASSERT_TRUE(tl.offer(UtcSource::system_clock, kUtc2026, 10 * kS));
  const std::vector<std::int64_t> before = run(tl, 10 * kS, 10);
  // The FC's SYSTEM_TIME says it is 300 ms earlier than our system clock.
  ASSERT_TRUE(tl.offer(UtcSource::flight_controller, kUtc2026 + 2 * kS - 300 * kMs, 12 * kS));
  const std::int64_t at_switch = tl.utc_ns(12 * kS);
  EXPECT_GT(at_switch, before.back());
  EXPECT_GT(tl.ahead_ns(), 299 * kMs);
  // At 500 ppm the 300 ms are gone after 600 s; epochs stay ≥ 199.9 ms apart meanwhile.
  std::int64_t prev = at_switch;
  for (std::int64_t t = 12 * kS + 200 * kMs; t <= 700 * kS; t += 200 * kMs) {
    const std::int64_t u = tl.utc_ns(t);
    ASSERT_GE(u - prev, 200 * kMs - 100'000) << "t " << t;
    ASSERT_LE(u - prev, 200 * kMs);
    prev = u;
  }
  EXPECT_EQ(tl.ahead_ns(), 0);
  EXPECT_EQ(tl.utc_ns(700 * kS), kUtc2026 - 300 * kMs + 690 * kS);
  EXPECT_EQ(tl.counters().slews, 1u);
}

TEST(UtcTimeline, WorseSourcesAndImplausibleReadingsAreIgnored) {
  UtcTimeline tl;
  ASSERT_TRUE(tl.offer(UtcSource::flight_controller, kUtc2026, 0));
  EXPECT_FALSE(tl.offer(UtcSource::system_clock, kUtc2026 + kS, 0));
  EXPECT_EQ(tl.utc_ns(kS), kUtc2026 + kS);
  // An FC without a set clock counts from 1970: ignored.
  EXPECT_FALSE(tl.offer(UtcSource::flight_controller, 5 * kS, kS));
  EXPECT_EQ(tl.counters().implausible, 1u);
  EXPECT_EQ(tl.utc_ns(2 * kS), kUtc2026 + 2 * kS);
}

TEST(UtcTimeline, SystemClockCountsOnlyWhenTheKernelSaysSynchronised) {
  UtcTimelineConfig cfg;
  cfg.system_clock_max_error_ns = 100 * kMs;
  UtcTimeline tl(cfg);
  KernelClockReading r{kUtc2026, 5 * kS, false, 1 * kMs};
  EXPECT_FALSE(tl.offer(r)) << "STA_UNSYNC / TIME_ERROR";
  r.synchronised = true;
  r.max_error_ns = 16 * kS;  // the kernel's maxerror after hours without NTP
  EXPECT_FALSE(tl.offer(r));
  r.max_error_ns = 20 * kMs;
  EXPECT_TRUE(tl.offer(r));
  EXPECT_EQ(tl.source(), UtcSource::system_clock);
  EXPECT_EQ(tl.utc_ns(6 * kS), kUtc2026 + kS);
}

TEST(UtcTimeline, RejectsSlewRatesThatCouldStopTheClock) {
  UtcTimelineConfig cfg;
  cfg.max_slew_ppm = 200'000.0;
  EXPECT_THROW(UtcTimeline{cfg}, std::invalid_argument);
  cfg.max_slew_ppm = 0.0;
  EXPECT_THROW(UtcTimeline{cfg}, std::invalid_argument);
}

TEST(KernelClock, ReadsPlausibleClocks) {
  const KernelClockReading r = read_kernel_clock();
  EXPECT_GT(r.realtime_ns, kFallbackUtcUnixNs) << "this machine's clock is before 2020";
  EXPECT_GT(r.mono_ns, 0);
  EXPECT_GE(r.max_error_ns, 0);
}

// SYSTEM_TIME from an emulated FC through our MAVLink reader into the time line: the UTC of
// consecutive epochs keeps increasing across its arrival (first the fallback, then the FC).
TEST(UtcTimeline, AcrossASystemTimeArrivalThroughTheMavlinkReader) {
  MavlinkConfig cfg;
  MavlinkReader reader(cfg);
  FcEmulator fc;
  UtcTimeline tl;
  struct Sink : MavlinkSink {
    UtcTimeline* tl = nullptr;
    int n = 0;
    void on_system_time(const FcSystemTime& t) override {
      ++n;
      tl->offer(UtcSource::flight_controller, t.unix_ns, t.t_ns);
    }
  } sink;
  sink.tl = &tl;
  std::array<std::uint8_t, kMavlinkMaxFrameBytes> buf{};
  const std::int64_t fc_boot_offset_ns = 3 * kS;  // our mono = FC boot time + 3 s
  std::vector<std::int64_t> utc;
  for (int i = 0; i < 30; ++i) {
    const std::int64_t mono = 10 * kS + i * 200 * kMs;
    if (i == 12) {  // the FC's UTC arrives (mapped one-way: ≤ the transport delay late)
      const auto boot_ms = static_cast<std::uint32_t>((mono - fc_boot_offset_ns) / kMs);
      const std::size_t n = fc.system_time(static_cast<std::uint64_t>(kUtc2026 / 1000), boot_ms, buf);
      reader.feed(std::span(buf.data(), n), mono + 2 * kMs, sink);
    }
    utc.push_back(tl.utc_ns(mono));
    if (i > 0) {
      EXPECT_GT(utc[i], utc[i - 1]);
    }
  }
  EXPECT_EQ(sink.n, 1);
  EXPECT_EQ(tl.source(), UtcSource::flight_controller);
  EXPECT_LT(utc[11], kFallbackUtcUnixNs + 20 * kS);
  EXPECT_NEAR(static_cast<double>(utc[12] - kUtc2026), 0.0, 3e6) << "within the 2 ms transport delay";
}

}  // namespace
}  // namespace tvp::link
