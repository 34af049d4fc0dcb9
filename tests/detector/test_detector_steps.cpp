// Unit tests of the detector's steps (src/detector/detector_internal.hpp) that the
// whole-detector tests only reach indirectly: the labelling, the homography fit, and the
// big/small choice with the eq. 6 switch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "detector_internal.hpp"

namespace tvp::detector::internal {
namespace {

// ---- steps 2–3: labelling ----------------------------------------------------------------

struct Blob {
  int x0, y0, x1, y1;  // inclusive
};

std::vector<Component> label(const cv::Mat& img, const DetectorParams& p, int dec = 1) {
  Segmenter seg(p, img.cols, img.rows);
  StageTimings t;
  seg.run(img, cv::Rect(0, 0, img.cols, img.rows), dec, -1, t);
  EXPECT_EQ(t.components, seg.component_count());
  std::vector<Component> out;
  for (int i = 0; i < seg.component_count(); ++i) out.push_back(seg.component(i));
  std::sort(out.begin(), out.end(), [](const Component& a, const Component& b) {
    return a.y0 != b.y0 ? a.y0 < b.y0 : a.x0 < b.x0;
  });
  return out;
}

TEST(Segmenter, LabelsFourConnectedDarkComponentsWithAreaBoxCentroidAndDepth) {
  cv::Mat img(96, 128, CV_8UC1, cv::Scalar(200));
  const auto fill = [&](const Blob& b) { img(cv::Rect(b.x0, b.y0, b.x1 - b.x0 + 1, b.y1 - b.y0 + 1)).setTo(20); };
  fill({10, 10, 19, 15});   // 10×6 rectangle
  fill({40, 10, 47, 13});   // an L: 8×4 bar ...
  fill({40, 14, 43, 21});   // ... and 4×8 leg below it, 4-connected to the bar
  fill({70, 40, 73, 43});   // two 4×4 squares touching only at a corner:
  fill({74, 44, 77, 47});   // 8-connected, but two 4-connected components
  DetectorParams p;
  p.decimate = 1;
  const std::vector<Component> c = label(img, p);
  ASSERT_EQ(c.size(), 4u);
  // Every tile near a blob sees min 20 and max 200: threshold lround(20 + 0.35·180) = 83,
  // dark below 83 − dark_margin_dn; depth = Σ (83 − 20) over the pixels.
  EXPECT_EQ(c[0].area, 60);
  EXPECT_EQ(c[0].x0, 10);
  EXPECT_EQ(c[0].x1, 19);
  EXPECT_EQ(c[0].y0, 10);
  EXPECT_EQ(c[0].y1, 15);
  EXPECT_EQ(c[0].depth, 60 * 63);
  EXPECT_EQ(c[0].thr, 83 - p.dark_margin_dn);
  EXPECT_EQ(c[0].sx, 60 * 29 / 2);  // Σ x = 6 rows × (10 + … + 19)
  EXPECT_EQ(c[0].sy, 10 * (10 + 11 + 12 + 13 + 14 + 15));
  EXPECT_EQ(c[1].area, 32 + 32);  // the L is one component
  EXPECT_EQ(c[1].x1, 47);
  EXPECT_EQ(c[1].y1, 21);
  EXPECT_EQ(c[2].area, 16);
  EXPECT_EQ(c[3].area, 16);
  EXPECT_EQ(c[3].x0, 74);
}

TEST(Segmenter, NoContrastInReachMeansNothingIsDarkAndDecimationKeepsWhiteMargins) {
  // A uniform dark image has no contrast anywhere: no threshold, no component.
  DetectorParams p;
  p.decimate = 1;
  EXPECT_TRUE(label(cv::Mat(64, 64, CV_8UC1, cv::Scalar(10)), p).empty());
  // A 1-px white line between two dark blocks: max-decimation keeps it, so the blocks stay
  // two components at decimation 2.
  cv::Mat img(64, 64, CV_8UC1, cv::Scalar(200));
  img(cv::Rect(10, 10, 11, 12)).setTo(20);
  img(cv::Rect(22, 10, 11, 12)).setTo(20);
  p.decimate = 2;
  EXPECT_EQ(label(img, p, 2).size(), 2u);
  // Otsu: one threshold for the region; the two blocks joined by a dark bridge are one.
  img(cv::Rect(21, 15, 1, 2)).setTo(20);
  p.decimate = 1;
  p.threshold_mode = ThresholdMode::otsu;
  p.dark_margin_dn = 0;  // Otsu splits 20 | 200 at 21: dark = below 21
  const auto c = label(img, p);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].area, 11 * 12 * 2 + 2);
}

// A white (45 DN) square ring of the given side, its hole 0.6 of it and black (3 DN),
// rotated by angle_rad about c; po: the outer corners.
void draw_ring(cv::Mat& img, cv::Point2f c, float side, double angle_rad, cv::Point2f (&po)[4]) {
  const auto deg = static_cast<float>(angle_rad * 180.0 / M_PI);
  cv::Point2f pi[4];
  cv::RotatedRect(c, {side, side}, deg).points(po);
  cv::RotatedRect(c, {0.6f * side, 0.6f * side}, deg).points(pi);
  std::vector<cv::Point> vo(po, po + 4), vi(pi, pi + 4);
  for (auto& p : vo) p = cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  for (auto& p : vi) p = cv::Point(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  cv::fillConvexPoly(img, vo, cv::Scalar(45));
  cv::fillConvexPoly(img, vi, cv::Scalar(3));
}

// The bright retry (a shadow band joining the arrow to dark ground): the white margin's
// components, and the square enclosing the larger piece when a dark band cuts the ring.
TEST(Segmenter, BrightRelabelAndTheEnclosingSquareOfACutRing) {
  for (const double angle : {0.0, 0.35, 0.785}) {
    for (const int dec : {1, 2}) {
      cv::Mat img(240, 320, CV_8UC1, cv::Scalar(6));  // dark ground
      const cv::Point2f c(161.3f, 118.6f);
      const float side = 90.0f;
      cv::Point2f po[4];
      draw_ring(img, c, side, angle, po);
      // A dark band 6 px wide across one corner of the ring, cutting it off.
      const cv::Point2f corner = po[0];
      const cv::Point2f towards = c - corner;
      const cv::Point2f mid = corner + 0.25f * towards;
      const cv::Point2f along(-towards.y, towards.x);
      cv::line(img, mid - along, mid + along, cv::Scalar(3), 6);
      DetectorParams p;
      p.decimate = dec;
      Segmenter seg(p, img.cols, img.rows);
      StageTimings t;
      seg.run(img, cv::Rect(0, 0, img.cols, img.rows), dec, -1, t);
      seg.relabel(Polarity::bright, t);
      // The ring's larger piece and the cut-off corner (both 45 DN against ~3–6 DN).
      int largest = -1;
      for (int i = 0; i < seg.component_count(); ++i) {
        if (largest < 0 || seg.component(i).area > seg.component(largest).area) largest = i;
      }
      ASSERT_GE(largest, 0);
      EXPECT_GE(seg.component_count(), 2) << "angle " << angle << " dec " << dec;
      EXPECT_GT(seg.component(largest).depth, 0);
      Eigen::Vector2d centre;
      double s = 0, fill = 0;
      ASSERT_TRUE(seg.enclosing_square(largest, -1, 1.5, centre, s, fill)) << "angle " << angle << " dec " << dec;
      // The ring is 1 − 0.6² = 64 % of the square; the band and the cut corner take ~6 %.
      EXPECT_NEAR(fill, 0.60, 0.06) << "angle " << angle << " dec " << dec;
      EXPECT_LT((centre - Eigen::Vector2d(c.x, c.y)).norm(), 1.0 + dec) << "angle " << angle << " dec " << dec;
      EXPECT_NEAR(s, side, 1.5 + dec) << "angle " << angle << " dec " << dec;
    }
  }
}

// A band through the centre cuts the ring in two halves: neither half's outline is the
// square, the union of the two is (verify_bright_pairs).
TEST(Segmenter, TheEnclosingSquareOfARingCutInTwoIsTheUnionsOfItsHalves) {
  for (const double angle : {0.0, 0.35, 0.785}) {
    for (const int dec : {1, 2}) {
      cv::Mat img(240, 320, CV_8UC1, cv::Scalar(6));  // dark ground
      const cv::Point2f c(161.3f, 118.6f);
      const float side = 90.0f;
      cv::Point2f po[4];
      draw_ring(img, c, side, angle, po);
      // A dark band 6 px wide through the centre, from one corner to the opposite one.
      cv::line(img, po[0] + 0.2f * (po[0] - c), po[2] + 0.2f * (po[2] - c), cv::Scalar(3), 6);
      DetectorParams p;
      p.decimate = dec;
      Segmenter seg(p, img.cols, img.rows);
      StageTimings t;
      seg.run(img, cv::Rect(0, 0, img.cols, img.rows), dec, -1, t);
      seg.relabel(Polarity::bright, t);
      // The two halves: the two largest bright components.
      int a = -1, b = -1;
      for (int i = 0; i < seg.component_count(); ++i) {
        if (a < 0 || seg.component(i).area > seg.component(a).area) {
          b = a;
          a = i;
        } else if (b < 0 || seg.component(i).area > seg.component(b).area) {
          b = i;
        }
      }
      const std::string what = "angle " + std::to_string(angle) + " dec " + std::to_string(dec);
      ASSERT_GE(b, 0) << what;
      EXPECT_GT(seg.component(b).area, seg.component(a).area / 2) << what;  // halves, not a corner
      Eigen::Vector2d centre;
      double s = 0, fill = 0;
      for (const int half : {a, b}) {
        const bool square = seg.enclosing_square(half, -1, 1.5, centre, s, fill);
        EXPECT_FALSE(square && (centre - Eigen::Vector2d(c.x, c.y)).norm() < 2.0 + dec && std::abs(s - side) < 2.0 + dec)
            << what;
      }
      ASSERT_TRUE(seg.enclosing_square(a, b, 1.5, centre, s, fill)) << what;
      EXPECT_LT((centre - Eigen::Vector2d(c.x, c.y)).norm(), 1.0 + dec) << what;
      EXPECT_NEAR(s, side, 1.5 + dec) << what;
      // The ring is 64 % of the square; the band takes ~6 %.
      EXPECT_NEAR(fill, 0.58, 0.06) << what;
    }
  }
}

// ---- step 7: the homography fit ------------------------------------------------------------

TEST(Homography, FitRecoversAProjectiveMapFromTheSevenArrowVertices) {
  constexpr double a = target::kArrowHalf, w = target::kShaftHalfWidth;
  constexpr double V[7][2] = {{0, a}, {-a, 0}, {-w, 0}, {-w, -a}, {w, -a}, {w, 0}, {a, 0}};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    // pattern → image: rotation, scale 30–400 px, translation, and a perspective row.
    const double th = 3.0 * U(rng), sc = 215 + 185 * U(rng);
    Eigen::Matrix3d H;
    H << sc * std::cos(th), -sc * std::sin(th), 640 + 300 * U(rng),  //
        sc * std::sin(th), sc * std::cos(th), 360 + 200 * U(rng),    //
        0.3 * U(rng), 0.3 * U(rng), 1.0;
    Eigen::Vector2d img[7];
    for (int i = 0; i < 7; ++i) img[i] = (H * Eigen::Vector3d(V[i][0], V[i][1], 1)).hnormalized();
    NormalisedHomography nh;
    ASSERT_TRUE(fit_homography(V, img, nh));
    for (int i = 0; i < 7; ++i) EXPECT_LT((nh.map(V[i][0], V[i][1]) - img[i]).norm(), 1e-8);
    // Points that were not fitted: the centre and the extent's corners.
    for (const auto& q : {Eigen::Vector2d(0, 0), Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, 0.5)}) {
      const Eigen::Vector2d truth = (H * q.homogeneous()).hnormalized();
      EXPECT_LT((nh.map(q.x(), q.y()) - truth).norm(), 1e-7);
      const Eigen::Vector2d via_matrix = (nh.pattern_to_image() * q.homogeneous()).hnormalized();
      EXPECT_LT((via_matrix - truth).norm(), 1e-7);
    }
  }
  Eigen::Vector2d same[7];
  for (auto& p : same) p = Eigen::Vector2d(5, 5);
  NormalisedHomography nh;
  EXPECT_FALSE(fit_homography(V, same, nh));
}

TEST(Homography, LineFitIsTotalLeastSquaresAndRejectsScatter) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(-1, 1);
  double pts[32][2];
  // y = 0.5·x + 3 with ±0.2 px of noise across the line.
  const Eigen::Vector2d n = Eigen::Vector2d(-0.5, 1.0).normalized();
  for (int i = 0; i < 20; ++i) {
    const double x = 10.0 * i;
    const double off = 0.2 * U(rng);
    pts[i][0] = x + off * n.x();
    pts[i][1] = 0.5 * x + 3 + off * n.y();
  }
  Eigen::Vector3d line;
  ASSERT_TRUE(fit_line(pts, 20, line));
  const Eigen::Vector2d fitted(line.x(), line.y());
  EXPECT_NEAR(std::abs(fitted.dot(n)), 1.0, 1e-4);
  EXPECT_NEAR(line.x() * 50 + line.y() * 28 + line.z(), 0.0, 0.1);  // (50, 28) is on the line
  // A cloud 10 px across is no line.
  for (int i = 0; i < 20; ++i) {
    pts[i][0] = 10 * U(rng);
    pts[i][1] = 10 * U(rng);
  }
  EXPECT_FALSE(fit_line(pts, 20, line));
}

// ---- steps 8–9: which target, the eq. 6 switch -----------------------------------------------

TEST(TargetSwitch, SwitchesWithHysteresisAroundThreshVal) {
  TargetSwitch sw;
  const double t = 80000.0, h = 0.3;  // to small above 104 000, back to big below 56 000
  for (const auto& [ratio, small] : std::vector<std::pair<double, bool>>{
           {50000, false}, {100000, false}, {104000, false}, {104001, true}, {60000, true}, {56000, true},
           {55999, false}, {90000, false}}) {
    sw.update(ratio, t, h);
    EXPECT_EQ(sw.use_small(), small) << ratio;
  }
  sw.update(200000, t, h);
  sw.reset();
  EXPECT_FALSE(sw.use_small());
}

Candidate candidate(Eigen::Vector2d c, double size_px, double score, bool nest) {
  Candidate cd;
  cd.centre_px = c;
  cd.size_px = size_px;
  cd.score = score;
  cd.nest_visible = nest;
  return cd;
}

TEST(ChooseTarget, ConcentricPairIsBigPlusSmallAndEq6PicksOne) {
  const target::TargetSpec spec;  // 3 m / 0.16 m: the small one is 18.75× smaller
  DetectorParams p;
  p.fx_px = 1371.0;
  const int w = 8000, h = 8000;
  const TrackState none;
  const Eigen::Vector2d c(4000, 4000);
  // Far away: the big one spans 200 px (height fx·B/s = 20.6 m from its size), ratio
  // 200²/20.6 = 1945 px²/m ≪ 80 000: the big target.
  {
    const Candidate v[2] = {candidate(c, 200.0, 0.95, true), candidate(c, 200.0 / 18.75, 0.93, false)};
    TargetSwitch sw;
    const TargetChoice ch = choose_target(v, 2, p, spec, -1.0, none, sw, w, h);
    EXPECT_EQ(ch.chosen, 0);
    EXPECT_EQ(ch.kind, TargetKind::big);
    EXPECT_NEAR(ch.switch_ratio, 200.0 * 200.0 / (1371.0 * 3.0 / 200.0), 1e-6);
    EXPECT_FALSE(ch.big_cut_by_border);
    EXPECT_FALSE(sw.use_small());
  }
  // Close: the big one spans 1500 px (2.7 m), ratio 8.2e5 > 1.3 × 80 000: the small one,
  // listed first or not.
  {
    const Candidate v[2] = {candidate(c, 1500.0 / 18.75, 0.90, false), candidate(c, 1500.0, 0.97, true)};
    TargetSwitch sw;
    const TargetChoice ch = choose_target(v, 2, p, spec, -1.0, none, sw, w, h);
    EXPECT_EQ(ch.chosen, 0);
    EXPECT_EQ(ch.kind, TargetKind::small);
    EXPECT_TRUE(sw.use_small());
  }
  // With a height hint the sizes decide: at 20 m a 10.3-px target is the small one
  // (fx·0.16/20 = 11 px), a 40-px one is neither (2.5× off both) and is dropped.
  {
    const Candidate v[2] = {candidate(c, 10.3, 0.95, false), candidate(Eigen::Vector2d(1000, 1000), 40.0, 0.99, false)};
    TargetSwitch sw;
    const TargetChoice ch = choose_target(v, 2, p, spec, 20.0, none, sw, w, h);
    EXPECT_EQ(ch.chosen, 0);
    EXPECT_EQ(ch.kind, TargetKind::small);
  }
  // Border fallback: the big one's square reaches out of the image, the small one is used
  // although eq. 6 says big.
  {
    const Eigen::Vector2d edge(120, 4000);
    const Candidate v[2] = {candidate(edge, 300.0, 0.95, true), candidate(edge, 300.0 / 18.75, 0.91, false)};
    TargetSwitch sw;
    const TargetChoice ch = choose_target(v, 2, p, spec, -1.0, none, sw, w, h);
    EXPECT_TRUE(ch.big_cut_by_border);
    EXPECT_FALSE(sw.use_small());
    EXPECT_EQ(ch.chosen, 1);
    EXPECT_EQ(ch.kind, TargetKind::small);
  }
  // Nothing verified: nothing chosen, no ratio.
  {
    TargetSwitch sw;
    const TargetChoice ch = choose_target(nullptr, 0, p, spec, 50.0, none, sw, w, h);
    EXPECT_EQ(ch.chosen, -1);
    EXPECT_EQ(ch.kind, TargetKind::none);
    EXPECT_EQ(ch.switch_ratio, 0.0);
  }
}

}  // namespace
}  // namespace tvp::detector::internal
