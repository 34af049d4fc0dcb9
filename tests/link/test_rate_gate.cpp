#include "tvp/link/rate_gate.hpp"
#include "tvp/link/velocity.hpp"

#include <gtest/gtest.h>

namespace tvp::link {
namespace {

TEST(RateGate, KeepsThePhaseUnderJitterAndDoesNotBurstAfterAGap) {
  RateGate gate(5.0);  // 200 ms
  int sent = 0;
  // 30 Hz frames with ±5 ms jitter for 2 s: exactly 10 messages
  for (int i = 0; i < 60; ++i) {
    const std::int64_t t = i * 33'333'333 + ((i % 3) - 1) * 5'000'000;
    sent += gate.due(t);
  }
  EXPECT_EQ(sent, 10);
  // a 1 s gap, then frames again: one message, not five
  EXPECT_TRUE(gate.due(3'000'000'000));
  EXPECT_FALSE(gate.due(3'033'000'000));
  EXPECT_THROW(RateGate(0.0), std::invalid_argument);
}

TEST(VelocityEstimator, DifferentiatesFiltersAndRestartsAfterGaps) {
  VelocityEstimator v(VelocityConfig{0.0, 1.0});
  Fix f;
  f.valid = true;
  EXPECT_FALSE(v.update(f).valid);
  f.t_ns = 100'000'000;
  f.uav_ned_m = Eigen::Vector3d(0.3, -0.4, 0.1);
  const GroundVelocity g = v.update(f);
  ASSERT_TRUE(g.valid);
  EXPECT_NEAR(g.ned_mps.x(), 3.0, 1e-12);
  EXPECT_NEAR(g.ned_mps.y(), -4.0, 1e-12);
  f.t_ns += 2'000'000'000;  // gap longer than max_gap_s
  EXPECT_FALSE(v.update(f).valid);
  f.valid = false;
  EXPECT_FALSE(v.update(f).valid);

  VelocityEstimator smooth(VelocityConfig{1.0, 1.0});
  Fix s;
  s.valid = true;
  smooth.update(s);
  s.t_ns = 100'000'000;
  s.uav_ned_m.x() = 0.1;  // 1 m/s
  EXPECT_NEAR(smooth.update(s).ned_mps.x(), 1.0, 1e-12);  // first difference taken as is
  s.t_ns += 100'000'000;  // then stands still: the estimate decays with tau = 1 s
  EXPECT_NEAR(smooth.update(s).ned_mps.x(), 1.0 - 0.1 / 1.1, 1e-12);
}

}  // namespace
}  // namespace tvp::link
