// The height filter: baro (bias + white noise) and vision (white noise), height rate.
#include "tvp/pipeline/height_filter.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace tvp::pipeline {
namespace {

struct Stats {
  double rms = 0.0, max = 0.0, within_3sigma = 0.0;
  void add(double err, double sigma) {
    sum2_ += err * err;
    max = std::max(max, std::abs(err));
    within_ += std::abs(err) <= 3.0 * sigma;
    ++n_;
    rms = std::sqrt(sum2_ / n_);
    within_3sigma = static_cast<double>(within_) / n_;
  }

 private:
  double sum2_ = 0.0;
  int n_ = 0, within_ = 0;
};

TEST(HeightFilter, LearnsTheBaroBiasFromVisionAndKeepsItWhenTheTargetIsLost) {
  // 50 m: baro 1.5 m off (drifting 1 cm/s) with 0.2 m white noise; vision 0.06 m white.
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  HeightFilter f(HeightFilterParams{});
  Stats seen, lost;
  double baro_only_sum2 = 0.0;
  int baro_only_n = 0;
  for (int k = 0; k < 30 * 40; ++k) {
    const double t = k / 30.0;
    const double h = 50.0 + 0.3 * std::sin(t / 3.0);
    const double baro = h + 1.5 + 0.01 * t + 0.2 * n01(rng);
    const double vision = h + 0.06 * n01(rng);
    const bool target = t < 20.0;  // lost after 20 s
    const HeightEstimate e = f.update(k * 33'333'333LL, &baro, target ? &vision : nullptr, 0.06);
    if (t > 5.0 && target) seen.add(e.height_m - h, e.sigma_m);
    if (t > 20.0) {
      lost.add(e.height_m - h, e.sigma_m);
      baro_only_sum2 += (baro - h) * (baro - h);
      ++baro_only_n;
    }
  }
  EXPECT_LT(seen.rms, 0.03);
  EXPECT_GT(seen.within_3sigma, 0.98);
  // 20 s after the loss the bias has drifted by 0.2 m: still far better than the baro.
  EXPECT_LT(lost.rms, 0.35);
  EXPECT_LT(lost.rms, 0.25 * std::sqrt(baro_only_sum2 / baro_only_n));
  EXPECT_GT(lost.within_3sigma, 0.98);
}

TEST(HeightFilter, ClimbsAndDescentsAt8MetresPerSecondAreNotLagged) {
  // 20 → 60 m and back at 8 m/s with 2 m/s² (the climb scenario), at 15 and 30 fps.
  for (double fps : {15.0, 30.0}) {
    std::mt19937 rng(9);
    std::normal_distribution<double> n01(0.0, 1.0);
    HeightFilter f(HeightFilterParams{});
    Stats st;
    const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
    double h = 20.0, v = 0.0;
    for (int k = 0; k < static_cast<int>(30 * fps); ++k) {
      const double t = k / fps;
      // Trapezoid: accelerate 4 s, cruise 1 s, brake 4 s, up at t = 3 s, down at t = 16 s.
      const double tt = t < 16.0 ? t - 3.0 : t - 16.0;
      const double dir = t < 16.0 ? 1.0 : -1.0;
      const double a = (tt >= 0 && tt < 4) ? 2.0 : (tt >= 5 && tt < 9) ? -2.0 : 0.0;
      v += dir * a / fps;
      h += v / fps;
      const double sigma_v = h * 0.15 / (914.0 * 3.0 / h);  // 0.15 px on the big target at 1280 px
      const double baro = h + 0.5 + 0.1 * n01(rng);
      const double vision = h + sigma_v * n01(rng);
      const HeightEstimate e = f.update(k * dt_ns, &baro, &vision, sigma_v);
      if (t > 2.0) st.add(e.height_m - h, e.sigma_m);
    }
    // The vision height's noise at 60 m is 0.2 m per frame: not lagged means well within it.
    EXPECT_LT(st.rms, 0.1) << fps;
    EXPECT_LT(st.max, 0.35) << fps;
    EXPECT_GT(st.within_3sigma, 0.97) << fps;
  }
}

TEST(HeightFilter, BaroOnlyFollowsTheBaroWithItsSigma) {
  HeightFilterParams p;
  HeightFilter f(p);
  HeightEstimate e;
  for (int k = 0; k < 300; ++k) {
    const double baro = 220.0 + 3.0;  // 3 m bias, unknown without vision
    e = f.update(k * 33'333'333LL, &baro, nullptr, 0.0);
  }
  EXPECT_NEAR(e.height_m, 223.0, 0.01);
  EXPECT_NEAR(e.sigma_m, p.baro_sigma_m(220.0), 0.1 * p.baro_sigma_m(220.0));
}

TEST(HeightFilter, OneBadVisionHeightMovesItByAtMostTheCorrectionRatePerSecondAtAnyFrameRate) {
  HeightFilterParams p;
  for (double fps : {15.0, 30.0}) {
    HeightFilter f(p);
    const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
    const double baro = 30.2;
    HeightEstimate before;
    int k = 0;
    // Precise vision (1 cm): the physical rate is the limit (max(rate · Δt, 3 σ_prediction)).
    for (; k < static_cast<int>(3 * fps); ++k) {
      const double vision = 30.0;
      before = f.update(k * dt_ns, &baro, &vision, 0.01);
    }
    const double bad = 34.0;
    const HeightEstimate e = f.update(k * dt_ns, &baro, &bad, 0.01);
    const double moved = std::abs(e.height_m - before.height_m);
    // m/s, not m per frame: half the step at twice the frame rate.
    const double dt_s = static_cast<double>(dt_ns) * 1e-9;
    EXPECT_LE(moved, p.max_correction_m_s * dt_s + 1e-6) << fps;
    EXPECT_GT(moved, 0.99 * p.max_correction_m_s * dt_s) << fps;
    EXPECT_GT(e.sigma_m, 3.0) << fps;  // this frame cannot tell which is wrong
  }
}

TEST(HeightFilter, AWrongVisionHeightLastingSeveralFramesNeverShowsAsAConfidentHeight) {
  // The detector's size says 4 m higher for 1–4 frames (a wrong target size, a partial
  // target): followed after two agreeing frames, but the true height stays within 3 σ at
  // every frame, and half a second after the wrong heights stop σ is small again.
  for (double fps : {15.0, 30.0}) {
    for (int burst = 1; burst <= 4; ++burst) {
      HeightFilter f(HeightFilterParams{});
      const auto dt_ns = static_cast<std::int64_t>(std::llround(1e9 / fps));
      const double h = 30.0, baro = 30.5;
      int k = 0;
      for (; k < static_cast<int>(3 * fps); ++k) f.update(k * dt_ns, &baro, &h, 0.02);
      double worst_ratio = 0.0;
      const double wrong = h + 4.0;
      for (int j = 0; j < burst; ++j, ++k) {
        const HeightEstimate e = f.update(k * dt_ns, &baro, &wrong, 0.02);
        worst_ratio = std::max(worst_ratio, std::abs(e.height_m - h) / e.sigma_m);
      }
      HeightEstimate e;
      for (int j = 0; j < static_cast<int>(fps); ++j, ++k) {
        e = f.update(k * dt_ns, &baro, &h, 0.02);
        worst_ratio = std::max(worst_ratio, std::abs(e.height_m - h) / e.sigma_m);
      }
      EXPECT_LT(worst_ratio, 3.0) << fps << " fps, " << burst << " wrong frames";
      EXPECT_LT(std::abs(e.height_m - h), 0.05) << fps << " fps, " << burst;
      EXPECT_LT(e.sigma_m, 0.2) << fps << " fps, " << burst;
    }
  }
}

TEST(HeightFilter, PredictDoesNotChangeTheState) {
  HeightFilter f(HeightFilterParams{});
  EXPECT_FALSE(f.predict(0).valid);
  for (int k = 0; k < 30; ++k) {
    const double baro = 10.0 + 0.1 * k, vision = 10.0 + 0.1 * k;
    f.update(k * 33'333'333LL, &baro, &vision, 0.01);
  }
  const HeightEstimate a = f.predict(40 * 33'333'333LL);
  const HeightEstimate b = f.predict(40 * 33'333'333LL);
  EXPECT_EQ(a.height_m, b.height_m);
  EXPECT_NEAR(a.height_m, 14.0, 0.05);  // 3 m/s for 10 more frames
}

}  // namespace
}  // namespace tvp::pipeline
