#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>

#include "tvp/target/target.hpp"

namespace {
using tvp::TargetKind;
using tvp::target::TargetSpec;

TEST(Target, ValidateRejectsBadSizes) {
  EXPECT_NO_THROW(tvp::target::validate(TargetSpec{}));
  EXPECT_THROW(tvp::target::validate(TargetSpec{0.0, 0.1}), std::invalid_argument);
  EXPECT_THROW(tvp::target::validate(TargetSpec{3.0, -1.0}), std::invalid_argument);
  // Too big to nest inside the arrow's shaft.
  EXPECT_THROW(tvp::target::validate(TargetSpec{1.0, 0.2}), std::invalid_argument);
  try {
    tvp::target::validate(TargetSpec{1.0, 0.2});
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("small_size_m"), std::string::npos);
  }
}

TEST(Target, ReflectanceLayout) {
  const TargetSpec spec;
  // Outside the extent: ground.
  EXPECT_LT(tvp::target::reflectance(spec, 1.6, 0.0), 0.0);
  EXPECT_LT(tvp::target::reflectance(spec, 0.0, -1.51), 0.0);
  // White margin at the edges, black arrow head above the centre, shaft below it.
  EXPECT_EQ(tvp::target::reflectance(spec, 1.45, 1.45), 1.0);
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, 0.8), 0.0);      // head
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, -0.8), 0.0);     // shaft
  EXPECT_EQ(tvp::target::reflectance(spec, 0.8, -0.8), 1.0);     // beside the shaft
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, 1.2), 1.0);      // above the apex
  // The nested small target at the centre: its white margin, then its own arrow.
  EXPECT_EQ(tvp::target::reflectance(spec, 0.075, 0.075), 1.0);
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, 0.03), 0.0);
  // Around the nest the big arrow is dark (the nest is isolated by it).
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, 0.15), 0.0);
  EXPECT_EQ(tvp::target::reflectance(spec, 0.0, -0.15), 0.0);
}

// The design property the detector relies on: the dark mass is centred on the extent's
// centre (so a darkness centroid is the centre at any rotation), its area is
// kDarkAreaFraction, and it is not symmetric under rotation (heading is unambiguous).
TEST(Target, DarkMassCentredAndAreaAsDocumented) {
  const int n = 2000;
  double area = 0, mx = 0, my = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = (j + 0.5) / n - 0.5, v = (i + 0.5) / n - 0.5;
      if (tvp::target::unit_arrow_dark(u, v)) {
        area += 1;
        mx += u;
        my += v;
      }
    }
  }
  area /= static_cast<double>(n) * n;
  mx /= static_cast<double>(n) * n;
  my /= static_cast<double>(n) * n;
  EXPECT_NEAR(area, tvp::target::kDarkAreaFraction, 1e-3);
  EXPECT_NEAR(mx / area, 0.0, 1e-4);
  EXPECT_NEAR(my / area, 0.0, 1e-3);
  // Rotating by 90°, 180°, 270° overlaps well under the full area.
  for (int q = 1; q < 4; ++q) {
    double overlap = 0;
    for (int i = 0; i < 400; ++i) {
      for (int j = 0; j < 400; ++j) {
        const double u = (j + 0.5) / 400 - 0.5, v = (i + 0.5) / 400 - 0.5;
        const double a = q * M_PI / 2;
        const double ru = u * std::cos(a) - v * std::sin(a), rv = u * std::sin(a) + v * std::cos(a);
        overlap += tvp::target::unit_arrow_dark(u, v) && tvp::target::unit_arrow_dark(ru, rv);
      }
    }
    overlap /= 400.0 * 400.0;
    EXPECT_LT(overlap, 0.75 * tvp::target::kDarkAreaFraction) << "rotation " << q * 90;
  }
}

TEST(Target, RenderPattern) {
  const TargetSpec spec;
  const cv::Mat big = tvp::target::render_pattern(spec, TargetKind::big, 375, 4);
  ASSERT_EQ(big.rows, 375);
  ASSERT_EQ(big.cols, 375);
  ASSERT_EQ(big.type(), CV_8UC1);
  EXPECT_EQ(big.at<std::uint8_t>(0, 0), 255);         // white corner
  EXPECT_EQ(big.at<std::uint8_t>(60, 187), 0);        // head, image up = arrow
  EXPECT_EQ(big.at<std::uint8_t>(300, 187), 0);       // shaft below
  EXPECT_EQ(big.at<std::uint8_t>(300, 60), 255);
  // The nest: 375 px / 18.75 = 20 px square at the centre, white at its margin.
  EXPECT_EQ(big.at<std::uint8_t>(187 - 9, 187 - 9), 255);
  const cv::Mat small = tvp::target::render_pattern(spec, TargetKind::small, 100, 2);
  EXPECT_EQ(small.at<std::uint8_t>(50, 50), 0);  // no nest in the small one
  EXPECT_EQ(small.at<std::uint8_t>(2, 2), 255);
  // Mean darkness matches the dark area fraction.
  EXPECT_NEAR(1.0 - cv::mean(small)[0] / 255.0, tvp::target::kDarkAreaFraction, 0.01);
  EXPECT_THROW(tvp::target::render_pattern(spec, TargetKind::none, 10), std::invalid_argument);
  EXPECT_THROW(tvp::target::render_pattern(spec, TargetKind::big, 0), std::invalid_argument);
}

TEST(Target, SideOfKind) {
  const TargetSpec spec{2.5, 0.2};
  EXPECT_EQ(tvp::target::side_m(spec, TargetKind::big), 2.5);
  EXPECT_EQ(tvp::target::side_m(spec, TargetKind::small), 0.2);
  EXPECT_EQ(tvp::target::side_m(spec, TargetKind::none), 0.0);
}
}  // namespace
