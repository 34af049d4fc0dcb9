#include "tvp/pipeline/smoother.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace tvp::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kFrameNs = 33'333'333;

Measurement meas(int frame, double n, double e, double d, double yaw_deg = 0.0, bool yaw_valid = true) {
  return Measurement{frame * kFrameNs, Eigen::Vector3d(n, e, d), yaw_valid, yaw_deg * kDeg};
}

TEST(Smoother, FirstMeasurementIsTakenAsIs) {
  Smoother s(SmootherParams{});
  const Measurement m = meas(0, 3, 4, -50, 30);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_TRUE(o.reset);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
  EXPECT_NEAR(o.yaw_rad, 30 * kDeg, 1e-12);
}

TEST(Smoother, HorizontalStepIsLimitedAlongTheDirectionOfTheJump) {
  SmootherParams p;
  p.gate_margin_m = 10.0;
  Smoother s(p);
  Measurement m = meas(0, 0, 0, -50);
  s.update(m.t_ns, &m);
  m = meas(1, 3, 4, -50);  // 5 m away: step of 0.4 m along (0.6, 0.8)
  SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_NEAR(o.ned_m.x(), 0.24, 1e-12);
  EXPECT_NEAR(o.ned_m.y(), 0.32, 1e-12);
  // Approaches by one step per frame, reaches it and stays.
  for (int f = 2; f < 20; ++f) {
    m = meas(f, 3, 4, -50);
    o = s.update(m.t_ns, &m);
  }
  EXPECT_NEAR(o.ned_m.x(), 3.0, 1e-12);
  EXPECT_NEAR(o.ned_m.y(), 4.0, 1e-12);
}

TEST(Smoother, SmallChangesPassUnchanged) {
  Smoother s(SmootherParams{});
  Measurement m = meas(0, 0, 0, -50, 10);
  s.update(m.t_ns, &m);
  m = meas(1, 0.1, -0.2, -50.3, 11);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
  EXPECT_NEAR(o.yaw_rad, 11 * kDeg, 1e-12);
}

TEST(Smoother, VerticalStepIsLimited) {
  Smoother s(SmootherParams{});
  Measurement m = meas(0, 0, 0, -50);
  s.update(m.t_ns, &m);
  m = meas(1, 0, 0, -45);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_NEAR(o.ned_m.z(), -49.6, 1e-12);
}

TEST(Smoother, YawStepIsWrapSafeAt180) {
  Smoother s(SmootherParams{});
  Measurement m = meas(0, 0, 0, -50, 179);
  s.update(m.t_ns, &m);
  m = meas(1, 0, 0, -50, -170);  // 11° clockwise through 180°
  SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_NEAR(o.yaw_rad, -178 * kDeg, 1e-12);  // 179 + 3 = 182 = −178
  m = meas(2, 0, 0, -50, -170);
  o = s.update(m.t_ns, &m);
  EXPECT_NEAR(o.yaw_rad, -175 * kDeg, 1e-12);
}

TEST(Smoother, HoldsForTheHoldTimeThenGivesUp) {
  SmootherParams p;
  p.hold_ns = 100'000'000;
  Smoother s(p);
  Measurement m = meas(0, 1, 2, -30);
  s.update(m.t_ns, &m);
  SmoothedState o = s.update(1 * kFrameNs, nullptr);
  EXPECT_EQ(o.kind, SmoothedState::Kind::held);
  EXPECT_TRUE(o.valid());
  EXPECT_EQ(o.age_ns, kFrameNs);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
  o = s.update(3 * kFrameNs, nullptr);  // 100 ms − 1 ns: still held
  EXPECT_TRUE(o.valid());
  o = s.update(4 * kFrameNs, nullptr);
  EXPECT_EQ(o.kind, SmoothedState::Kind::none);
  EXPECT_FALSE(o.valid());
}

TEST(Smoother, ResetsAfterALongLoss) {
  SmootherParams p;
  p.reset_after_loss_ns = 500'000'000;
  Smoother s(p);
  Measurement m = meas(0, 0, 0, -30);
  s.update(m.t_ns, &m);
  m = meas(30, 8, 0, -30);  // 1 s later, 8 m away (under the gate: 20 m/s)
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_TRUE(o.reset);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
}

TEST(Smoother, ImplausibleJumpIsNotValidUntilConfirmed) {
  SmootherParams p;
  p.confirm_frames = 3;
  Smoother s(p);
  for (int f = 0; f < 5; ++f) {
    Measurement m = meas(f, 0, 0, -100);
    s.update(m.t_ns, &m);
  }
  // A single false detection 60 m away: rejected, the smoother keeps its state.
  Measurement bad = meas(5, 60, 0, -100);
  SmoothedState o = s.update(bad.t_ns, &bad);
  EXPECT_EQ(o.kind, SmoothedState::Kind::implausible);
  EXPECT_FALSE(o.valid());
  Measurement good = meas(6, 0.1, 0, -100);
  o = s.update(good.t_ns, &good);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_FALSE(o.reset);
  // Three consistent measurements at the new place: a re-acquisition.
  for (int f = 7; f < 9; ++f) {
    Measurement m = meas(f, 60, 0, -100);
    EXPECT_EQ(s.update(m.t_ns, &m).kind, SmoothedState::Kind::implausible);
  }
  Measurement m = meas(9, 60, 0, -100);
  o = s.update(m.t_ns, &m);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_TRUE(o.reset);
  EXPECT_NEAR(o.ned_m.x(), 60.0, 1e-12);
}

TEST(Smoother, AcquireFramesDelaysTheFirstValidOutput) {
  SmootherParams p;
  p.acquire_frames = 3;
  Smoother s(p);
  Measurement m = meas(0, 1, 1, -20);
  EXPECT_EQ(s.update(m.t_ns, &m).kind, SmoothedState::Kind::acquiring);
  EXPECT_EQ(s.update(1 * kFrameNs, nullptr).kind, SmoothedState::Kind::none);  // nothing valid to hold
  m = meas(2, 1, 1, -20);
  EXPECT_EQ(s.update(m.t_ns, &m).kind, SmoothedState::Kind::acquiring);
  m = meas(3, 1, 1, -20);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_TRUE(o.valid());
  EXPECT_EQ(s.update(4 * kFrameNs, nullptr).kind, SmoothedState::Kind::held);
}

TEST(Smoother, MissingYawMakesOutputYawInvalidWithoutTouchingPosition) {
  Smoother s(SmootherParams{});
  Measurement m = meas(0, 0, 0, -10, 45);
  s.update(m.t_ns, &m);
  m = meas(1, 0, 0, -10, 0, false);
  SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_FALSE(o.yaw_valid);
  m = meas(2, 0, 0, -10, 50);
  o = s.update(m.t_ns, &m);
  EXPECT_TRUE(o.yaw_valid);
  EXPECT_NEAR(o.yaw_rad, 50 * kDeg, 1e-12);  // restarts from the measurement
}

}  // namespace
}  // namespace tvp::pipeline
