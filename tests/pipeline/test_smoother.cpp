#include "tvp/pipeline/smoother.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace tvp::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::int64_t kFrameNs = 33'333'333;

Measurement meas(int frame, double n, double e, double d, double yaw_deg = 0.0, bool yaw_valid = true) {
  Measurement m;
  m.t_ns = frame * kFrameNs;
  m.ned_m = Eigen::Vector3d(n, e, d);
  m.yaw_valid = yaw_valid;
  m.yaw_rad = yaw_deg * kDeg;
  return m;
}

SmootherParams paper() {
  SmootherParams p;
  p.mode = SmoothingMode::paper_step;
  return p;
}

TEST(Smoother, FirstMeasurementIsTakenAsIs) {
  Smoother s(paper());
  const Measurement m = meas(0, 3, 4, -50, 30);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_TRUE(o.reset);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
  EXPECT_NEAR(o.yaw_rad, 30 * kDeg, 1e-12);
}

TEST(Smoother, HorizontalStepIsLimitedAlongTheDirectionOfTheJump) {
  SmootherParams p = paper();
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
  Smoother s(paper());
  Measurement m = meas(0, 0, 0, -50, 10);
  s.update(m.t_ns, &m);
  m = meas(1, 0.1, -0.2, -50.3, 11);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_TRUE(o.ned_m.isApprox(m.ned_m));
  EXPECT_NEAR(o.yaw_rad, 11 * kDeg, 1e-12);
}

TEST(Smoother, VerticalStepIsLimited) {
  Smoother s(paper());
  Measurement m = meas(0, 0, 0, -50);
  s.update(m.t_ns, &m);
  m = meas(1, 0, 0, -45);
  const SmoothedState o = s.update(m.t_ns, &m);
  EXPECT_NEAR(o.ned_m.z(), -49.6, 1e-12);
}

TEST(Smoother, YawStepIsWrapSafeAt180) {
  Smoother s(paper());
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
  Smoother s(paper());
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


// ---- mode predict: constant-velocity Kalman filter, limit on the innovation ----

Measurement meas_at(std::int64_t t_ns, const Eigen::Vector3d& ned, double white_h = 0.05, double white_v = 0.05) {
  Measurement m;
  m.t_ns = t_ns;
  m.ned_m = ned;
  m.yaw_valid = true;
  m.white_sigma_h_m = white_h;
  m.white_sigma_v_m = white_v;
  return m;
}

TEST(SmootherPredict, ConstantVelocityIsFollowedWithoutLag) {
  // 6 m/s north-east and 8 m/s down (a fast climb... downwards): the paper's 0.4 m step at
  // 30 fps would allow 12 m/s; the prediction follows any speed without lag.
  for (double fps : {15.0, 30.0}) {
    Smoother s(SmootherParams{});
    const auto dt_ns = static_cast<std::int64_t>(1e9 / fps);
    SmoothedState o;
    Eigen::Vector3d truth = Eigen::Vector3d::Zero();
    for (int k = 0; k < static_cast<int>(4 * fps); ++k) {
      const double t = k / fps;
      truth = Eigen::Vector3d(4.0 * t, 4.5 * t, -100.0 + 8.0 * t);
      const Measurement m = meas_at(k * dt_ns, truth);
      o = s.update(m.t_ns, &m);
    }
    EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
    EXPECT_LT((o.ned_m - truth).norm(), 0.005) << fps;
    EXPECT_NEAR(o.velocity_ned_m_s.z(), 8.0, 0.01) << fps;
  }
}

TEST(SmootherPredict, OneBadMeasurementMovesTheOutputByAtMostTheCorrectionRate) {
  for (double fps : {15.0, 30.0}) {
    SmootherParams p;
    p.max_correction_h_m_s = 3.0;
    Smoother s(p);
    const auto dt_ns = static_cast<std::int64_t>(1e9 / fps);
    int k = 0;
    SmoothedState before;
    // A precise track (2 cm per frame): 3 σ of the prediction is below 3 m/s · Δt, so the
    // physical rate is the limit (it is max(rate · Δt, 3 σ_prediction)).
    for (; k < 60; ++k) {
      const Measurement m = meas_at(k * dt_ns, {1.0, 2.0, -50.0}, 0.02);
      before = s.update(m.t_ns, &m);
    }
    // 1.8 m off: inside the consistency gate (2 m + 20 m/s · Δt), so it is not rejected.
    const Measurement bad = meas_at(k * dt_ns, {2.8, 2.0, -50.0}, 0.02);
    const SmoothedState o = s.update(bad.t_ns, &bad);
    EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
    const double moved = (o.ned_m - before.ned_m).norm();
    EXPECT_LE(moved, 3.0 / fps + 1e-9) << fps;
    EXPECT_GT(moved, 0.99 * 3.0 / fps) << fps;  // the limit bound, the Kalman gain wanted more
    // The withheld correction is reported: σ covers the distance to the measurement.
    EXPECT_GT(o.sigma_h_m, 0.3) << fps;
    // And the next good measurements bring it back.
    SmoothedState back;
    for (int j = 1; j <= 10; ++j) {
      const Measurement m = meas_at((k + j) * dt_ns, {1.0, 2.0, -50.0}, 0.02);
      back = s.update(m.t_ns, &m);
    }
    EXPECT_LT((back.ned_m - Eigen::Vector3d(1.0, 2.0, -50.0)).norm(), 0.1) << fps;
  }
}

TEST(SmootherPredict, AJumpLastingSeveralFramesInsideTheGateNeverShowsAsAConfidentPosition) {
  // 1.8 m off (inside the gate) for 1–4 frames: followed after two agreeing frames, but the
  // true position stays within 3 σ at every frame; half a second later σ is small again.
  for (double fps : {15.0, 30.0}) {
    for (int burst = 1; burst <= 4; ++burst) {
      Smoother s(SmootherParams{});
      const auto dt_ns = static_cast<std::int64_t>(1e9 / fps);
      const Eigen::Vector3d truth(1.0, 2.0, -50.0);
      int k = 0;
      for (; k < static_cast<int>(3 * fps); ++k) {
        const Measurement m = meas_at(k * dt_ns, truth, 0.02);
        s.update(m.t_ns, &m);
      }
      double worst_ratio = 0.0;
      SmoothedState o;
      for (int j = 0; j < burst + static_cast<int>(fps); ++j, ++k) {
        const Measurement m = meas_at(k * dt_ns, j < burst ? Eigen::Vector3d(2.8, 2.0, -50.0) : truth, 0.02);
        o = s.update(m.t_ns, &m);
        ASSERT_EQ(o.kind, SmoothedState::Kind::fresh) << fps << " fps, frame " << j;
        worst_ratio = std::max(worst_ratio, (o.ned_m.head<2>() - truth.head<2>()).norm() / o.sigma_h_m);
      }
      EXPECT_LT(worst_ratio, 3.0) << fps << " fps, " << burst << " wrong frames";
      EXPECT_LT((o.ned_m - truth).norm(), 0.05) << fps << " fps, " << burst;
      EXPECT_LT(o.sigma_h_m, 0.1) << fps << " fps, " << burst;
    }
  }
}

TEST(SmootherPredict, NoiseIsAveragedAndTheSigmaIsHonestAtAnyFrameRate) {
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (double fps : {15.0, 30.0}) {
    SmootherParams p;
    p.velocity_change_h_m_s = 1.0;  // a calm hover
    Smoother s(p);
    const auto dt_ns = static_cast<std::int64_t>(1e9 / fps);
    double sum2 = 0.0, sum_sigma2 = 0.0;
    int n = 0, within = 0;
    for (int k = 0; k < static_cast<int>(60 * fps); ++k) {
      const double t = k / fps;
      // A slow drift like a hover's (0.5 m amplitude, 30 s period).
      const Eigen::Vector3d truth(0.5 * std::sin(2 * M_PI * t / 30.0), 0.5 * std::cos(2 * M_PI * t / 30.0), -200.0);
      const Measurement m = meas_at(k * dt_ns, truth + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)), 0.2, 0.2);
      const SmoothedState o = s.update(m.t_ns, &m);
      if (t < 5.0) continue;
      const double e = (o.ned_m.head<2>() - truth.head<2>()).norm() / std::numbers::sqrt2;  // per axis
      sum2 += e * e;
      sum_sigma2 += o.sigma_h_m * o.sigma_h_m;
      within += e <= 3.0 * o.sigma_h_m;
      ++n;
    }
    const double rms = std::sqrt(sum2 / n), sigma = std::sqrt(sum_sigma2 / n);
    EXPECT_LT(rms, 0.55 * 0.2) << fps;     // about half one measurement's noise (velocity_change 1 m/s)
    EXPECT_GT(sigma, 0.7 * rms) << fps;    // σ honest: neither much too small ...
    EXPECT_LT(sigma, 2.0 * rms) << fps;    // ... nor much too large
    EXPECT_GT(within, 0.98 * n) << fps;
  }
}

TEST(SmootherPredict, AManoeuvreTheModelDidNotPredictIsFollowedWithAnHonestSigma) {
  // 6 m/s² for 1.5 s (far beyond velocity_change 1 m/s per second), measured precisely.
  Smoother s(SmootherParams{});
  double max_err = 0.0, max_ratio = 0.0;
  for (int k = 0; k < 120; ++k) {
    const double t = k / 30.0;
    const double a = std::clamp(t - 1.0, 0.0, 1.5);
    const double north = 0.5 * 6.0 * a * a + (t > 2.5 ? 9.0 * (t - 2.5) : 0.0);
    const Measurement m = meas_at(k * kFrameNs, {north, 0.0, -20.0}, 0.01);
    const SmoothedState o = s.update(m.t_ns, &m);
    const double e = std::abs(o.ned_m.x() - north);
    max_err = std::max(max_err, e);
    max_ratio = std::max(max_ratio, e / o.sigma_h_m);
  }
  EXPECT_LT(max_err, 0.3);
  EXPECT_LT(max_ratio, 3.0);
}

TEST(SmootherPredict, HoldMovesOnAtTheEstimatedVelocity) {
  Smoother s(SmootherParams{});
  for (int k = 0; k < 60; ++k) {
    const Measurement m = meas_at(k * kFrameNs, {2.0 * k / 30.0, 0.0, -20.0}, 0.01);
    s.update(m.t_ns, &m);
  }
  const SmoothedState h = s.update(63 * kFrameNs, nullptr);  // 0.1 s without a measurement
  EXPECT_EQ(h.kind, SmoothedState::Kind::held);
  EXPECT_NEAR(h.ned_m.x(), 2.0 * 63 / 30.0, 0.01);
}

TEST(SmootherPredict, AFilteredDownAxisPassesThrough) {
  Smoother s(SmootherParams{});
  for (int k = 0; k < 10; ++k) {
    Measurement m = meas_at(k * kFrameNs, {0.0, 0.0, k % 2 ? -50.0 : -51.0});
    m.down_filtered = true;
    const SmoothedState o = s.update(m.t_ns, &m);
    EXPECT_EQ(o.ned_m.z(), m.ned_m.z());
  }
}

TEST(SmootherPredict, TheGateStillRejectsJumpsFasterThanTheUav) {
  Smoother s(SmootherParams{});
  for (int k = 0; k < 5; ++k) {
    const Measurement m = meas_at(k * kFrameNs, {0.0, 0.0, -100.0});
    s.update(m.t_ns, &m);
  }
  const Measurement bad = meas_at(5 * kFrameNs, {60.0, 0.0, -100.0});
  EXPECT_EQ(s.update(bad.t_ns, &bad).kind, SmoothedState::Kind::implausible);
  const Measurement good = meas_at(6 * kFrameNs, {0.0, 0.0, -100.0});
  const SmoothedState o = s.update(good.t_ns, &good);
  EXPECT_EQ(o.kind, SmoothedState::Kind::fresh);
  EXPECT_LT(o.ned_m.norm() - 100.0, 0.01);
}

TEST(SmootherPredict, InvalidParamsAreNamed) {
  SmootherParams p;
  p.max_correction_h_m_s = 0.0;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_correction_h_m_s"), std::string::npos);
  }
}

}  // namespace
}  // namespace tvp::pipeline
