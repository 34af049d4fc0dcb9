#include "tvp/core/rotation.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace tvp {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(WrapPi, MapsOntoTheHalfOpenInterval) {
  EXPECT_EQ(wrap_pi(kPi), kPi);
  EXPECT_EQ(wrap_pi(-kPi), kPi);  // (−π, π]: −π is π
  EXPECT_EQ(wrap_pi(0.25), 0.25);
  EXPECT_DOUBLE_EQ(wrap_pi(2 * kPi + 0.25), 0.25);
  EXPECT_DOUBLE_EQ(wrap_pi(-2 * kPi - 0.25), -0.25);
  EXPECT_NEAR(wrap_pi(1000.0), 1000.0 - 159 * 2 * kPi, 1e-12);
  // Just above π wraps to just above −π, exactly (no rounding from repeated subtraction).
  const double a = std::nextafter(kPi, 4.0);
  EXPECT_EQ(wrap_pi(a), a - 2 * kPi);
  EXPECT_GT(wrap_pi(a), -kPi);
}

TEST(BodyToNed, IsZyxTaitBryan) {
  // Yaw 90°: the nose (body x) points east.
  const Eigen::Vector3d nose = body_to_ned(0, 0, kPi / 2) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((nose - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  // Pitch up 90°: the nose points up (−down).
  EXPECT_NEAR((body_to_ned(0, kPi / 2, 0) * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  // Roll right 90°: the right wing (body y) points down.
  EXPECT_NEAR((body_to_ned(kPi / 2, 0, 0) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  // The order: R = Rz(ψ)·Ry(θ)·Rx(φ).
  const double r = 0.1, p = -0.2, y = 2.5;
  const Eigen::Matrix3d R = body_to_ned(r, p, y);
  const Eigen::Matrix3d expect = body_to_ned(0, 0, y) * body_to_ned(0, p, 0) * body_to_ned(r, 0, 0);
  EXPECT_LT((R - expect).norm(), 1e-15);
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
}

}  // namespace
}  // namespace tvp
