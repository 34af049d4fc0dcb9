#include "tvp/link/time_sync.hpp"

#include <cstdlib>
#include <random>

#include <gtest/gtest.h>

namespace tvp::link {
namespace {

// FC clock: t_fc = t_mono − offset (the FC booted `offset` after our clock's zero).
struct FcClock {
  std::int64_t offset_ns;
  [[nodiscard]] std::int64_t fc(std::int64_t mono) const { return mono - offset_ns; }
};

TEST(TimeSync, RoundTripsWithAsymmetricDelaysConvergeToTheTruth) {
  const FcClock fc{123'456'789'012};
  TimeSync sync;
  std::mt19937 rng(5);
  std::exponential_distribution<double> queueing(1.0 / 3e6);  // mean 3 ms serial queueing
  std::int64_t t = 200'000'000'000;
  for (int i = 0; i < 40; ++i) {
    const std::int64_t ts1 = t;
    const auto up = static_cast<std::int64_t>(300'000 + queueing(rng));  // ≥ 0.3 ms on the wire
    const auto down = static_cast<std::int64_t>(300'000 + queueing(rng));
    ASSERT_TRUE(sync.add_round_trip(ts1, fc.fc(ts1 + up), ts1 + up + down));
    t += 500'000'000;
  }
  ASSERT_TRUE(sync.round_trip_synced());
  EXPECT_LT(std::llabs(*sync.offset_ns() - fc.offset_ns), 1'000'000);  // < 1 ms
  EXPECT_LE(std::llabs(*sync.offset_ns() - fc.offset_ns), sync.uncertainty_ns());
  EXPECT_EQ(*sync.to_mono_ns(5'000), 5'000 + *sync.offset_ns());
}

TEST(TimeSync, OneWayStampsGiveAnUpperBoundUntilTimesyncArrives) {
  const FcClock fc{50'000'000'000};
  TimeSync sync;
  EXPECT_FALSE(sync.synced());
  std::int64_t t = 60'000'000'000;
  for (int i = 0; i < 50; ++i) {
    const std::int64_t latency = 1'000'000 + (i % 7) * 2'000'000;  // 1 … 13 ms
    sync.add_one_way(fc.fc(t), t + latency);
    t += 20'000'000;
  }
  ASSERT_TRUE(sync.synced());
  EXPECT_FALSE(sync.round_trip_synced());
  EXPECT_EQ(*sync.offset_ns() - fc.offset_ns, 1'000'000);  // the least-delayed sample
  // a round trip takes over
  ASSERT_TRUE(sync.add_round_trip(t, fc.fc(t + 400'000), t + 800'000));
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
  // one-way samples no longer move it
  sync.add_one_way(fc.fc(t), t + 5'000'000);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
}

TEST(TimeSync, RejectsSlowAndNegativeRoundTrips) {
  TimeSync sync;
  EXPECT_FALSE(sync.add_round_trip(1'000'000'000, 5, 1'000'000'000 + 80'000'000));  // RTT 80 ms
  EXPECT_FALSE(sync.add_round_trip(1'000'000'000, 5, 999'000'000));
  EXPECT_FALSE(sync.synced());
}

TEST(TimeSync, FcRebootResetsTheEstimate) {
  FcClock fc{10'000'000'000};
  TimeSync sync;
  std::int64_t t = 100'000'000'000;
  for (int i = 0; i < 10; ++i, t += 100'000'000) sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
  fc.offset_ns = t - 1'000'000'000;  // the FC rebooted 1 s ago: its clock restarts near zero
  for (int i = 0; i < 3; ++i, t += 100'000'000) sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000);
  EXPECT_EQ(sync.resets(), 1);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
}

TEST(TimeSync, SingleOutlierDoesNotResetButAClockStepDoes) {
  FcClock fc{10'000'000'000};
  TimeSync sync;
  std::int64_t t = 100'000'000'000;
  for (int i = 0; i < 5; ++i, t += 100'000'000) sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000);
  EXPECT_FALSE(sync.add_round_trip(t, fc.fc(t) + 900'000'000, t + 200'000));  // one wild tc1
  t += 100'000'000;
  EXPECT_TRUE(sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000));
  EXPECT_EQ(sync.resets(), 0);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
  fc.offset_ns -= 2'000'000'000;  // FC clock stepped forward by 2 s (no reboot)
  for (int i = 0; i < 3; ++i, t += 100'000'000) sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000);
  EXPECT_EQ(sync.resets(), 1);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
}

TEST(TimeSync, ABurstOfDelayedMessagesAfterAStallIsLatencyNotAJump) {
  // The reader was descheduled for 400 ms (a loaded board): the FC's messages of that time
  // arrive together, all far later than the estimate. That is latency, not a clock jump,
  // and must not reset the round-trip estimate onto a one-way bound 400 ms off.
  const FcClock fc{10'000'000'000};
  TimeSync sync;
  std::int64_t t = 100'000'000'000;
  for (int i = 0; i < 5; ++i, t += 100'000'000) sync.add_round_trip(t, fc.fc(t + 100'000), t + 200'000);
  ASSERT_EQ(*sync.offset_ns(), fc.offset_ns);
  const std::int64_t wake = t + 400'000'000;
  for (int i = 0; i < 20; ++i) sync.add_one_way(fc.fc(t + i * 20'000'000), wake + i * 10'000);
  EXPECT_EQ(sync.resets(), 0);
  EXPECT_EQ(*sync.offset_ns(), fc.offset_ns);
  // An FC clock that jumps EARLIER than any latency allows is still detected from one-way
  // samples alone (e.g. while TIMESYNC replies are not coming through).
  const std::int64_t stepped = fc.offset_ns - 2'000'000'000;
  for (int i = 0; i < 3; ++i) sync.add_one_way(wake + 100'000'000 + i * 20'000'000 - stepped, wake + 100'000'000 + i * 20'000'000 + 1'000'000);
  EXPECT_EQ(sync.resets(), 1);
}

}  // namespace
}  // namespace tvp::link
