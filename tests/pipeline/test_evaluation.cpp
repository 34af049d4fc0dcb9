#include "tvp/pipeline/evaluation.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace tvp::pipeline {
namespace {

TEST(Evaluation, ErrorStatsNearestRank) {
  const ErrorStats s = error_stats({3, 1, 2, 4, 5, 6, 7, 8, 9, 10});
  EXPECT_EQ(s.count, 10u);
  EXPECT_DOUBLE_EQ(s.p50, 5.0);
  EXPECT_DOUBLE_EQ(s.p95, 10.0);
  EXPECT_DOUBLE_EQ(s.max, 10.0);
  EXPECT_DOUBLE_EQ(s.mean, 5.5);
  EXPECT_NEAR(s.rms, std::sqrt(38.5), 1e-12);
  EXPECT_EQ(error_stats({}).count, 0u);
}

TEST(Evaluation, ReferenceInterpolatesAndRefusesGaps) {
  ReferenceTrack ref({{0, {0, 0, -10}, 0.0}, {100, {1, 2, -12}, std::numbers::pi * 0.9},
                      {10'000'000'000, {0, 0, 0}, std::nullopt}},
                     1'000'000'000);
  const auto r = ref.at(50);
  ASSERT_TRUE(r);
  EXPECT_NEAR(r->uav_ned_m.x(), 0.5, 1e-12);
  EXPECT_NEAR(r->uav_ned_m.z(), -11.0, 1e-12);
  ASSERT_TRUE(r->yaw_rad);
  EXPECT_NEAR(*r->yaw_rad, std::numbers::pi * 0.45, 1e-12);
  EXPECT_FALSE(ref.at(-1));
  EXPECT_FALSE(ref.at(5'000'000'000));  // between points 9.9 s apart
}

TEST(Evaluation, ErrorsOfValidFixesOnlyPerHeightBand) {
  ReferenceTrack ref({{0, {0, 0, -3}, 0.0}, {1000, {0, 0, -3}, 0.0}, {2000, {0, 0, -100}, 0.0}, {3000, {0, 0, -100}, 0.0}});
  std::vector<Fix> fixes(4);
  fixes[0].t_ns = 0;
  fixes[0].valid = true;
  fixes[0].uav_ned_m = {0.03, 0.04, -3.0};  // 5 cm
  fixes[0].yaw_valid = true;
  fixes[0].yaw_rad = -0.01;
  fixes[0].sigma_h_m = 0.1;
  fixes[1].t_ns = 1000;  // invalid: ignored
  fixes[1].uav_ned_m = {50, 0, 0};
  fixes[2].t_ns = 2000;
  fixes[2].valid = true;
  fixes[2].uav_ned_m = {3.0, 4.0, -101.0};  // 5 m
  fixes[2].sigma_h_m = 0.5;
  fixes[3].t_ns = 9999;  // no reference
  fixes[3].valid = true;
  const Evaluation ev = evaluate(fixes, ref, {0.0, 5.0, 40.0});
  EXPECT_EQ(ev.fixes, 4u);
  EXPECT_EQ(ev.valid, 3u);
  EXPECT_EQ(ev.matched, 2u);
  EXPECT_NEAR(ev.horizontal_m.max, 5.0, 1e-12);
  EXPECT_NEAR(ev.vertical_m.max, 1.0, 1e-12);
  EXPECT_EQ(ev.heading_deg.count, 1u);
  EXPECT_NEAR(ev.heading_deg.max, 0.01 * 180.0 / std::numbers::pi, 1e-9);
  EXPECT_NEAR(ev.within_3sigma, 0.5, 1e-12);
  ASSERT_EQ(ev.bands.size(), 3u);
  EXPECT_EQ(ev.bands[0].horizontal_m.count, 1u);
  EXPECT_NEAR(ev.bands[0].horizontal_m.rms, 0.05, 1e-12);
  EXPECT_EQ(ev.bands[1].horizontal_m.count, 0u);
  EXPECT_EQ(ev.bands[2].horizontal_m.count, 1u);
  EXPECT_TRUE(std::isinf(ev.bands[2].hi_m));
}

}  // namespace
}  // namespace tvp::pipeline
