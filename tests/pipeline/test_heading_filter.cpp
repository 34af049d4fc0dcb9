// The heading filter: FC yaw change as prediction, vision heading as correction.
#include "tvp/pipeline/heading_filter.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A flight's heading: sweeps of `sweep_deg` at `rate_deg_s` (instant turns at the ends:
/// harder than a real yaw controller), crossing ±180°.
double true_yaw(double t, double rate_deg_s, double sweep_deg) {
  const double period = 2.0 * sweep_deg / rate_deg_s;
  const double ph = std::fmod(t, period);
  const double rel = ph < period / 2 ? rate_deg_s * ph : 2.0 * sweep_deg - rate_deg_s * ph;
  return geometry::wrap_pi((150.0 + rel) * kDeg);
}

struct Flown {
  double rms_deg = 0.0, max_deg = 0.0;
  double within_3sigma = 0.0;
};

/// FC yaw = truth + a 4° compass error drifting by fc_drift_deg_s (0.5°/min) + white
/// 0.02°; vision = truth + white vision_sigma_deg.
Flown fly(double fps, double rate_deg_s, double vision_sigma_deg, double seconds = 20.0, unsigned seed = 3,
          double fc_drift_deg_s = 0.5 / 60.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  HeadingFilter f(HeadingFilterParams{});
  const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
  double sum2 = 0.0;
  Flown r;
  int n = 0, within = 0;
  for (int k = 0; k < static_cast<int>(seconds * fps); ++k) {
    const double t = k / fps;
    const double yaw = true_yaw(t, rate_deg_s, 124.0);
    const double fc = yaw + (4.0 + fc_drift_deg_s * t + 0.02 * n01(rng)) * kDeg;
    const double vision = yaw + vision_sigma_deg * kDeg * n01(rng);
    const HeadingEstimate e = f.update(k * dt_ns, fc, vision, vision_sigma_deg * kDeg);
    if (t < 3.0) continue;  // converging from the first vision heading
    const double err = std::abs(geometry::wrap_pi(e.yaw_rad - yaw)) / kDeg;
    sum2 += err * err;
    r.max_deg = std::max(r.max_deg, err);
    within += err <= 3.0 * e.sigma_rad / kDeg;
    ++n;
  }
  r.rms_deg = std::sqrt(sum2 / n);
  r.within_3sigma = static_cast<double>(within) / n;
  return r;
}

TEST(HeadingFilter, FollowsA200DegPerSecondYawWithoutLagAtAnyFrameRate) {
  for (double fps : {15.0, 30.0}) {
    // 150°/s: the landing (124° in 1.4 s), where the paper's 3° per frame lagged by 38°.
    for (double rate : {30.0, 90.0, 150.0, 200.0}) {
      const Flown r = fly(fps, rate, 0.2);
      EXPECT_LT(r.max_deg, 1.0) << fps << " fps, " << rate << " deg/s";
      // Half the vision noise or better; at 200°/s and 15 fps (13° per frame) the gyro-scale
      // allowance (1 % of the turn) gives the vision heading more weight.
      EXPECT_LT(r.rms_deg, 0.15) << fps << " fps, " << rate << " deg/s";
      EXPECT_GT(r.within_3sigma, 0.98) << fps << " fps, " << rate << " deg/s";
    }
  }
}

TEST(HeadingFilter, AveragesTheNoiseOfASmallTargetsAngle) {
  // 19 px at 220 m: σ ≈ 0.6° per frame; the FC's yaw change is far better over a frame.
  for (double fps : {15.0, 30.0}) {
    const Flown hover = fly(fps, 1e-6, 0.6, 30.0);
    EXPECT_LT(hover.rms_deg, 0.6 / 4.0) << fps;
    EXPECT_GT(hover.within_3sigma, 0.98) << fps;
    const Flown sweeping = fly(fps, 150.0, 0.6, 30.0);
    EXPECT_LT(sweeping.rms_deg, 0.3) << fps;
    EXPECT_GT(sweeping.within_3sigma, 0.98) << fps;
  }
}

TEST(HeadingFilter, AnFcYawErrorDriftingFasterThanExpectedIsFollowedAndShowsInSigma) {
  // 0.3°/s: six times the random walk fc_yaw_drift expects over a second, steady. Each
  // innovation stays within its spread at altitude (σ 0.6° per frame), but their mean
  // does not: the filter must neither lag by ~1° behind a confident σ nor give up the
  // averaging where the drift is slow (the 0.5°/min of the other tests).
  for (double fps : {15.0, 30.0}) {
    for (double drift : {0.3, -0.3, 1.0}) {
      const Flown r = fly(fps, 1e-6, 0.6, 30.0, 5, drift);
      EXPECT_GT(r.within_3sigma, 0.98) << fps << " fps, " << drift << " deg/s";
      EXPECT_LT(r.rms_deg, 0.35) << fps << " fps, " << drift << " deg/s";
    }
    const Flown slow = fly(fps, 1e-6, 0.6, 30.0, 5);
    EXPECT_LT(slow.rms_deg, 0.6 / 4.0) << fps;
  }
}

TEST(HeadingFilter, WrapsAt180) {
  HeadingFilter f(HeadingFilterParams{});
  // FC and vision agree, the heading crosses ±180° at 100°/s.
  for (int k = 0; k < 60; ++k) {
    const double yaw = geometry::wrap_pi((170.0 + 100.0 * k / 30.0) * kDeg);
    const HeadingEstimate e = f.update(k * 33'333'333LL, yaw, yaw, 0.3 * kDeg);
    EXPECT_LT(std::abs(geometry::wrap_pi(e.yaw_rad - yaw)), 1e-9) << k;
    EXPECT_GT(e.yaw_rad, -std::numbers::pi);
    EXPECT_LE(e.yaw_rad, std::numbers::pi);
  }
}

TEST(HeadingFilter, OneFalseAngleMovesTheOutputByAtMostTheCorrectionRatePerSecondAtAnyFrameRate) {
  HeadingFilterParams p;
  double rate_at_fps[2] = {0.0, 0.0};
  int i = 0;
  for (double fps : {15.0, 30.0}) {
    HeadingFilter f(p);
    const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
    const int n = static_cast<int>(3 * fps);
    HeadingEstimate before;
    for (int k = 0; k < n; ++k) before = f.update(k * dt_ns, 0.3, 0.3 + 0.1 * kDeg, 0.1 * kDeg);
    const HeadingEstimate bad = f.update(n * dt_ns, 0.3, 0.3 + 30.0 * kDeg, 0.1 * kDeg);
    const double moved = std::abs(bad.yaw_rad - before.yaw_rad);
    const double dt_s = static_cast<double>(dt_ns) * 1e-9;
    EXPECT_LE(moved, p.max_correction_rad_s * dt_s + 1e-12) << fps;
    EXPECT_GT(moved, 0.99 * p.max_correction_rad_s * dt_s) << fps;  // the limit bound, not the gain
    rate_at_fps[i++] = moved / dt_s;
    // The frame cannot tell which is wrong: σ says so.
    EXPECT_GT(bad.sigma_rad, 20.0 * kDeg) << fps;
    const HeadingEstimate next = f.update((n + 1) * dt_ns, 0.3, 0.3 + 0.1 * kDeg, 0.1 * kDeg);
    EXPECT_LT(std::abs(next.yaw_rad - (0.3 + 0.1 * kDeg)), 0.5 * kDeg) << fps;
    EXPECT_LT(next.sigma_rad, 1.0 * kDeg) << fps;
  }
  // The limit is a rate: the same degrees per second at 15 and at 30 fps (half the step per
  // frame at twice the frame rate), not the same step per frame as the paper's.
  EXPECT_NEAR(rate_at_fps[0], rate_at_fps[1], 1e-3 * rate_at_fps[1]);
}

TEST(HeadingFilter, AFalseAngleLastingSeveralFramesNeverShowsAsAConfidentHeading) {
  // A detector that reports an angle 30° off for 1–4 frames in a row: the filter follows
  // two frames that agree with each other (an FC yaw reset looks the same), but at every
  // frame the true heading stays within 3 σ of the output, and once the false angles stop
  // the output comes back and, half a second later, is confident again.
  for (double fps : {15.0, 30.0}) {
    for (int burst = 1; burst <= 4; ++burst) {
      HeadingFilter f(HeadingFilterParams{});
      const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
      const double yaw = 0.3;
      int k = 0;
      for (; k < static_cast<int>(3 * fps); ++k) f.update(k * dt_ns, yaw, yaw, 0.1 * kDeg);
      double worst_ratio = 0.0;
      for (int j = 0; j < burst; ++j, ++k) {
        const HeadingEstimate e = f.update(k * dt_ns, yaw, yaw + 30.0 * kDeg, 0.1 * kDeg);
        worst_ratio = std::max(worst_ratio, std::abs(geometry::wrap_pi(e.yaw_rad - yaw)) / e.sigma_rad);
      }
      HeadingEstimate e;
      for (int j = 0; j < static_cast<int>(fps); ++j, ++k) {
        e = f.update(k * dt_ns, yaw, yaw, 0.1 * kDeg);
        worst_ratio = std::max(worst_ratio, std::abs(geometry::wrap_pi(e.yaw_rad - yaw)) / e.sigma_rad);
      }
      EXPECT_LT(worst_ratio, 3.0) << fps << " fps, " << burst << " false frames";
      EXPECT_LT(std::abs(geometry::wrap_pi(e.yaw_rad - yaw)), 0.05 * kDeg) << fps << " fps, " << burst;
      EXPECT_LT(e.sigma_rad, 0.5 * kDeg) << fps << " fps, " << burst;
    }
  }
}

TEST(HeadingFilter, AnFcYawResetIsFollowedWithinAFewFramesAndSigmaCoversIt) {
  HeadingFilter f(HeadingFilterParams{});
  const std::int64_t dt_ns = 33'333'333;
  const double yaw = 1.0;
  int k = 0;
  for (; k < 90; ++k) f.update(k * dt_ns, yaw + 2.0 * kDeg, yaw, 0.3 * kDeg);
  // The FC's EKF resets its yaw by 25°: its yaw change says the UAV turned; it did not.
  double worst_ratio = 0.0;
  HeadingEstimate e;
  for (int j = 0; j < 10; ++j, ++k) {
    e = f.update(k * dt_ns, yaw + 27.0 * kDeg, yaw, 0.3 * kDeg);
    worst_ratio = std::max(worst_ratio, std::abs(geometry::wrap_pi(e.yaw_rad - yaw)) / e.sigma_rad);
  }
  EXPECT_LT(std::abs(geometry::wrap_pi(e.yaw_rad - yaw)), 0.5 * kDeg);
  EXPECT_LT(worst_ratio, 3.0);
}

TEST(HeadingFilter, PredictCarriesTheOffsetWithTheFcYaw) {
  HeadingFilter f(HeadingFilterParams{});
  EXPECT_FALSE(f.predict(0, 0.0).valid);
  for (int k = 0; k < 30; ++k) f.update(k * 33'333'333LL, 0.5 + 3.0 * kDeg, 0.5, 0.2 * kDeg);
  // Target lost for 1 s while the UAV turns 90°: the heading follows the FC, 3° corrected.
  const HeadingEstimate p = f.predict(2'000'000'000LL, 0.5 + 93.0 * kDeg);
  ASSERT_TRUE(p.valid);
  EXPECT_NEAR(p.yaw_rad, 0.5 + 90.0 * kDeg, 0.2 * kDeg);
  // σ grew with the drift and the gyro-scale error of the 90° turn (1 % · 90° ≈ 0.9°).
  EXPECT_GT(p.sigma_rad, 0.8 * kDeg);
}

TEST(HeadingFilter, InvalidParamsAreNamed) {
  HeadingFilterParams p;
  p.max_correction_rad_s = -1.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = HeadingFilterParams{};
  p.fc_scale_error = 2.0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace tvp::pipeline
