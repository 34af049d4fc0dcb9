#include "tvp/pipeline/telemetry_buffer.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace tvp::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kMs = 1'000'000;

AttitudeSample att(std::int64_t t_ms, double roll_deg, double pitch_deg, double yaw_deg) {
  return AttitudeSample{t_ms * kMs, roll_deg * kDeg, pitch_deg * kDeg, yaw_deg * kDeg};
}

TEST(TelemetryBuffer, EmptyBufferGivesTelemetryMissing) {
  TelemetryBuffer buf(TelemetryParams{});
  EXPECT_EQ(buf.attitude_at(0).status, FixStatus::telemetry_missing);
  EXPECT_FALSE(buf.height_at(0).available);
}

TEST(TelemetryBuffer, ExactSampleIsReturnedUnchanged) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(0, 1, 2, 3));
  buf.push(att(20, 4, 5, 6));
  const AttitudeAt a = buf.attitude_at(20 * kMs);
  ASSERT_EQ(a.status, FixStatus::ok);
  EXPECT_DOUBLE_EQ(a.attitude.roll_rad, 4 * kDeg);
  EXPECT_DOUBLE_EQ(a.attitude.yaw_rad, 6 * kDeg);
}

TEST(TelemetryBuffer, InterpolatesSmallAnglesAlmostLinearly) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(0, 0, 0, 10));
  buf.push(att(20, 2, -1, 12));
  const AttitudeAt a = buf.attitude_at(5 * kMs);
  ASSERT_EQ(a.status, FixStatus::ok);
  // Slerp of small rotations is linear in the angles to second order.
  EXPECT_NEAR(a.attitude.roll_rad, 0.5 * kDeg, 1e-3 * kDeg * 10);
  EXPECT_NEAR(a.attitude.pitch_rad, -0.25 * kDeg, 1e-3 * kDeg * 10);
  EXPECT_NEAR(a.attitude.yaw_rad, 10.5 * kDeg, 1e-3 * kDeg * 10);
}

TEST(TelemetryBuffer, SlerpIsTheRotationHalfwayForLargeAngles) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(0, 0, 0, 0));
  buf.push(att(10, 40, 0, 0));
  const AttitudeAt a = buf.attitude_at(5 * kMs);
  ASSERT_EQ(a.status, FixStatus::ok);
  EXPECT_NEAR(a.attitude.roll_rad, 20 * kDeg, 1e-9);
  EXPECT_NEAR(a.attitude.pitch_rad, 0.0, 1e-9);
  EXPECT_NEAR(a.attitude.yaw_rad, 0.0, 1e-9);
}

TEST(TelemetryBuffer, YawInterpolationIsWrapSafeAcross180) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(0, 0, 0, 178));
  buf.push(att(20, 0, 0, -178));  // 4° clockwise through 180°, not 356° back through 0°
  const AttitudeAt mid = buf.attitude_at(10 * kMs);
  ASSERT_EQ(mid.status, FixStatus::ok);
  EXPECT_NEAR(std::abs(mid.attitude.yaw_rad), std::numbers::pi, 1e-9);
  const AttitudeAt q = buf.attitude_at(15 * kMs);
  EXPECT_NEAR(q.attitude.yaw_rad, -179 * kDeg, 1e-9);
}

TEST(TelemetryBuffer, FramesOutsideTheCoveredSpanAreMissing) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(100, 0, 0, 0));
  buf.push(att(120, 0, 0, 0));
  EXPECT_EQ(buf.attitude_at(99 * kMs).status, FixStatus::telemetry_missing);
  EXPECT_EQ(buf.attitude_at(121 * kMs).status, FixStatus::telemetry_missing);
  EXPECT_EQ(buf.attitude_at(110 * kMs).status, FixStatus::ok);
}

TEST(TelemetryBuffer, CoversOnceANewerSampleArrived) {
  TelemetryParams p;
  p.latency_ns = 5 * kMs;
  TelemetryBuffer buf(p);
  EXPECT_FALSE(buf.covers(0));
  buf.push(att(0, 0, 0, 0));
  EXPECT_FALSE(buf.covers(0));  // needs t + 5 ms
  buf.push(att(20, 0, 0, 0));
  EXPECT_TRUE(buf.covers(15 * kMs));
  EXPECT_FALSE(buf.covers(16 * kMs));
}

TEST(TelemetryBuffer, GapOverTheLimitGivesTelemetryGap) {
  TelemetryParams p;
  p.max_gap_ns = 50 * kMs;
  TelemetryBuffer buf(p);
  buf.push(att(0, 0, 0, 0));
  buf.push(att(50, 0, 0, 0));
  buf.push(att(101, 0, 0, 0));
  EXPECT_EQ(buf.attitude_at(25 * kMs).status, FixStatus::ok);
  EXPECT_EQ(buf.attitude_at(75 * kMs).status, FixStatus::telemetry_gap);
}

TEST(TelemetryBuffer, OutOfOrderSamplesAreSorted) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(20, 2, 0, 0));
  buf.push(att(0, 0, 0, 0));
  buf.push(att(10, 1, 0, 0));
  EXPECT_EQ(buf.attitude_count(), 3u);
  const AttitudeAt a = buf.attitude_at(15 * kMs);
  ASSERT_EQ(a.status, FixStatus::ok);
  EXPECT_NEAR(a.attitude.roll_rad, 1.5 * kDeg, 1e-9);
}

TEST(TelemetryBuffer, DuplicateTimeReplaces) {
  TelemetryBuffer buf(TelemetryParams{});
  buf.push(att(0, 1, 0, 0));
  buf.push(att(0, 3, 0, 0));
  EXPECT_EQ(buf.attitude_count(), 1u);
  EXPECT_NEAR(buf.attitude_at(0).attitude.roll_rad, 3 * kDeg, 1e-12);
}

TEST(TelemetryBuffer, CapacityDropsTheOldest) {
  TelemetryBuffer buf(TelemetryParams{}, 4);
  for (int i = 0; i < 10; ++i) buf.push(att(i * 10, i, 0, 0));
  EXPECT_EQ(buf.attitude_count(), 4u);
  EXPECT_EQ(buf.attitude_at(55 * kMs).status, FixStatus::telemetry_missing);
  EXPECT_EQ(buf.attitude_at(65 * kMs).status, FixStatus::ok);
  buf.push(att(5, 0, 0, 0));  // older than everything kept: dropped
  EXPECT_EQ(buf.attitude_count(), 4u);
  EXPECT_EQ(buf.attitude_at(55 * kMs).status, FixStatus::telemetry_missing);
}

TEST(TelemetryBuffer, LatencyShiftsTheQueryTime) {
  TelemetryParams p;
  p.latency_ns = 10 * kMs;
  TelemetryBuffer buf(p);
  buf.push(att(0, 0, 0, 0));
  buf.push(att(20, 2, 0, 0));
  EXPECT_NEAR(buf.attitude_at(0).attitude.roll_rad, 1 * kDeg, 1e-9);
}

TEST(TelemetryBuffer, LatestModeTakesTheSampleBefore) {
  TelemetryParams p;
  p.attitude_mode = AttitudeMode::latest;
  TelemetryBuffer buf(p);
  buf.push(att(0, 0, 0, 0));
  buf.push(att(20, 2, 0, 0));
  EXPECT_NEAR(buf.attitude_at(15 * kMs).attitude.roll_rad, 0.0, 1e-12);
  EXPECT_EQ(buf.attitude_at(25 * kMs).status, FixStatus::ok);  // no newer sample needed
}

TEST(TelemetryBuffer, HeightIsLinearAndStaleWhenFarFromSamples) {
  TelemetryParams p;
  p.baro_stale_ns = 100 * kMs;
  TelemetryBuffer buf(p);
  buf.push(HeightSample{0, 10.0});
  buf.push(HeightSample{100 * kMs, 20.0});
  HeightAt h = buf.height_at(25 * kMs);
  EXPECT_TRUE(h.fresh);
  EXPECT_NEAR(h.height_m, 12.5, 1e-12);
  h = buf.height_at(250 * kMs);
  EXPECT_FALSE(h.fresh);
  EXPECT_TRUE(h.available);
  EXPECT_NEAR(h.height_m, 20.0, 1e-12);
  h = buf.height_at(150 * kMs);
  EXPECT_TRUE(h.fresh);
  buf.push(HeightSample{1000 * kMs, 30.0});
  EXPECT_FALSE(buf.height_at(500 * kMs).fresh);  // 400 ms from either sample
}

TEST(TelemetryBuffer, ImplausibleSamplesAreDroppedAndCounted) {
  TelemetryBuffer buf(TelemetryParams{});
  EXPECT_TRUE(buf.push(att(0, 1, 2, 3)));
  EXPECT_FALSE(buf.push(att(10, 720, 0, 0)));       // beyond ±180° roll: corrupt, not wrapped
  EXPECT_FALSE(buf.push(att(10, 0, 95, 0)));        // beyond ±90° pitch
  EXPECT_FALSE(buf.push(AttitudeSample{10 * kMs, std::nan(""), 0.0, 0.0}));
  EXPECT_FALSE(buf.push(HeightSample{10 * kMs, 1e308}));
  EXPECT_FALSE(buf.push(HeightSample{10 * kMs, std::nan("")}));
  EXPECT_TRUE(buf.push(att(20, 4, 5, 6)));
  EXPECT_TRUE(buf.push(HeightSample{20 * kMs, 50.0}));
  EXPECT_EQ(buf.rejected_count(), 5u);
  EXPECT_EQ(buf.attitude_count(), 2u);
  EXPECT_EQ(buf.height_count(), 1u);
  // The frame between the two good samples interpolates between them only.
  const AttitudeAt a = buf.attitude_at(10 * kMs);
  ASSERT_EQ(a.status, FixStatus::ok);
  EXPECT_NEAR(a.attitude.roll_rad / kDeg, 2.5, 0.05);
}

}  // namespace
}  // namespace tvp::pipeline
