#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tvp/geometry/uncertainty.hpp"

using namespace tvp::geometry;

namespace {
constexpr double kDeg = M_PI / 180.0;

// Monte-Carlo of the same error model: Gaussian inputs through the full non-linear locate().
std::pair<double, double> monte_carlo(const CameraModel& cam, const Mount& mount, const LocateInput& in,
                                      const ErrorSources& s, int n) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d nominal = locate(cam, mount, in, 0.0)->uav_from_target_ned_m;
  double sum_h2 = 0, sum_v2 = 0;
  for (int i = 0; i < n; ++i) {
    LocateInput p = in;
    p.attitude.roll_rad += s.attitude_rad * g(rng);
    p.attitude.pitch_rad += s.attitude_rad * g(rng);
    p.attitude.yaw_rad += s.yaw_rad * g(rng);
    p.height_m += s.height_m * g(rng);
    p.target_px += s.pixel_px * Eigen::Vector2d(g(rng), g(rng));
    Mount m = mount;
    m.misalignment.roll_rad += s.mount_rad * g(rng);
    m.misalignment.pitch_rad += s.mount_rad * g(rng);
    m.misalignment.yaw_rad += s.mount_rad * g(rng);
    const Eigen::Vector3d d = locate(cam, m, p, 0.0)->uav_from_target_ned_m - nominal;
    sum_h2 += (d.x() * d.x() + d.y() * d.y()) / 2.0;
    sum_v2 += d.z() * d.z();
  }
  return {std::sqrt(sum_h2 / n), std::sqrt(sum_v2 / n)};
}
}  // namespace

TEST(Uncertainty, AnalyticSigmaMatchesMonteCarlo) {
  const auto cam = CameraModel::from_fov(1920, 1080, 70.0 * kDeg);
  const ErrorSources s{0.2 * kDeg, 1.0 * kDeg, 10.0, 2.0, 0.2 * kDeg};
  struct Case {
    Attitude att;
    Eigen::Vector2d px;
    double h;
  };
  for (const Case& c : {Case{{0, 0, 0}, {959.5, 539.5}, 220.0}, Case{{4 * kDeg, -6 * kDeg, 2.0}, {1300, 200}, 220.0},
                        Case{{-8 * kDeg, 3 * kDeg, -1.0}, {400, 900}, 320.0}}) {
    const LocateInput in{c.px, c.att, c.h};
    const auto sigma = propagate(cam, {}, in, s);
    ASSERT_TRUE(sigma);
    const auto [mc_h, mc_v] = monte_carlo(cam, {}, in, s, 20000);
    EXPECT_NEAR(sigma->horizontal_m / mc_h, 1.0, 0.10) << "analytic " << sigma->horizontal_m << " MC " << mc_h;
    EXPECT_NEAR(sigma->vertical_m / mc_v, 1.0, 0.10) << "analytic " << sigma->vertical_m << " MC " << mc_v;
  }
}

TEST(Uncertainty, NadirAttitudeTermIsHeightTimesAngle) {
  // At nadir, a roll/pitch error δ moves the ground point by h·δ in each axis.
  const auto cam = CameraModel::from_fov(1920, 1080, 70.0 * kDeg);
  const auto sigma = propagate(cam, {}, {{959.5, 539.5}, {}, 220.0}, {0.2 * kDeg, 0, 0, 0, 0});
  ASSERT_TRUE(sigma);
  EXPECT_NEAR(sigma->horizontal_m, 220.0 * 0.2 * kDeg, 1e-4);
  EXPECT_NEAR(sigma->vertical_m, 0.0, 1e-6);
}
