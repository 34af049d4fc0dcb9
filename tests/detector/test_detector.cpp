// Detector tests on synthetic frames (synth.hpp: pattern warped onto textured ground, blur,
// noise). The bars on the project's renderer are measured by eval_detector.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "synth.hpp"
#include "tvp/detector/detector.hpp"

namespace {
using tvp::SearchMode;
using tvp::TargetKind;
using tvp::detector::Detector;
using tvp::detector::DetectorParams;
using tvp::testing::render_synth;
using tvp::testing::SynthScene;
using tvp::testing::SynthTarget;
constexpr double kPi = std::numbers::pi;

double angle_diff(double a, double b) {
  double d = std::fmod(a - b, 2 * kPi);
  if (d > kPi) d -= 2 * kPi;
  if (d < -kPi) d += 2 * kPi;
  return d;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

TEST(Detector, FindsTargetsFrom10To300PxAtAllRotationsWithBlurAndNoise) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  int found = 0, total = 0;
  std::vector<double> c_err, a_err;
  for (double size : {10.0, 12.0, 16.0, 24.0, 40.0, 80.0, 160.0, 300.0}) {
    for (int k = 0; k < 8; ++k) {
      SynthTarget t;
      t.size_px = size;
      t.angle_rad = (2 * U(rng) - 1) * kPi;
      t.centre_px = {w / 2 + (U(rng) - 0.5) * (w - 1.5 * size) * 0.8, h / 2 + (U(rng) - 0.5) * (h - 1.5 * size) * 0.8};
      SynthScene sc;
      sc.seed = 100 + static_cast<std::uint64_t>(k + 10 * size);
      sc.blur_px = 3 * U(rng);
      sc.blur_dir_rad = kPi * U(rng);
      render_synth(img, spec, t, sc);
      det.reset();
      const auto& d = det.detect(img, 0);
      ++total;
      EXPECT_EQ(d.mode, SearchMode::full);
      if (d.found && (d.centre_px - t.centre_px).norm() < 2.0) {
        ++found;
        c_err.push_back((d.centre_px - t.centre_px).norm());
        a_err.push_back(std::abs(angle_diff(d.angle_rad, t.angle_rad)));
        EXPECT_NEAR(d.size_px, size, 0.15 * size);
        EXPECT_GE(d.score, DetectorParams{}.min_score);
      }
    }
  }
  EXPECT_GE(found, total - 1);
  EXPECT_LT(median(c_err), 0.1);
  EXPECT_LT(median(a_err), 0.5 * kPi / 180);
}

TEST(Detector, NoDetectionWithoutTargetAmongDistractors) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  int false_det = 0;
  for (int i = 0; i < 30; ++i) {
    SynthTarget t;
    t.present = false;
    SynthScene sc;
    sc.distractors = true;
    sc.seed = 1000 + static_cast<std::uint64_t>(i);
    render_synth(img, spec, t, sc);
    det.reset();
    false_det += det.detect(img, 0).found;
  }
  EXPECT_EQ(false_det, 0);
}

TEST(Detector, RobustToShadowAcrossTargetAndGainChange) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);  // adaptive threshold (default)
  for (double gain : {1.0, 0.45, 1.1, 0.6}) {
    for (bool shadow : {false, true}) {
      SynthTarget t;
      t.size_px = 90;
      t.centre_px = {320, 240};  // the shadow edge runs through the centre
      t.angle_rad = 0.3;
      SynthScene sc;
      sc.shadow = shadow;
      sc.gain = gain;
      render_synth(img, spec, t, sc);
      const auto& d = det.detect(img, 0);
      EXPECT_TRUE(d.found) << "gain " << gain << " shadow " << shadow << " mode " << static_cast<int>(d.mode);
      EXPECT_LT((d.centre_px - t.centre_px).norm(), 1.0) << "gain " << gain << " shadow " << shadow;
    }
  }
}

// A mast's (tether's, antenna's) shadow: a straight band, 0.15 of the side wide, that
// halves the light across one side of the target, its white margin and the arrow (as
// tvp-sim --shadow-on-target). It darkens a strip of the margin to a level between black
// and white, which once biased the centre by 2–4 px and the angle by 4–5° and dropped the
// score below min_score: found now and then in full mode, lost in the next tracking frame.
void add_band_shadow(cv::Mat& img, const Eigen::Vector2d& centre_px, double size_px, double dir_rad,
                     double offset_frac = 0.25, double width_frac = 0.15, double darkness = 0.5) {
  const Eigen::Vector2d across(-std::sin(dir_rad), std::cos(dir_rad));
  const double offset = offset_frac * size_px, half_width = 0.5 * width_frac * size_px,
               penumbra = 0.02 * size_px + 1.0;
  for (int y = 0; y < img.rows; ++y) {
    std::uint8_t* row = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < img.cols; ++x) {
      const double d = std::abs((Eigen::Vector2d(x, y) - centre_px).dot(across) - offset);
      const double in = std::clamp((half_width + 0.5 * penumbra - d) / penumbra, 0.0, 1.0);
      row[x] = cv::saturate_cast<std::uint8_t>(row[x] * (1.0 - darkness * in));
    }
  }
}

TEST(Detector, FindsAndTracksTargetUnderAShadowBand) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  int cases = 0;
  for (const double size : {48.0, 80.0, 140.0}) {
    for (const double angle : {0.51, -2.1}) {
      for (const double band_dir : {0.2, 1.9}) {
        det.reset();
        ++cases;
        for (int frame = 0; frame < 2; ++frame) {
          SynthTarget t;
          t.size_px = size;
          t.angle_rad = angle;
          t.centre_px = Eigen::Vector2d(320.3, 240.6) + frame * Eigen::Vector2d(1.5, -1.0);
          SynthScene sc;
          sc.seed = 40 + static_cast<std::uint64_t>(cases);
          sc.blur_px = 1.0;
          render_synth(img, spec, t, sc);
          add_band_shadow(img, t.centre_px, size, band_dir);
          const auto& d = det.detect(img, 0);
          const std::string what = "size " + std::to_string(size) + " angle " + std::to_string(angle) + " band " +
                                   std::to_string(band_dir) + " frame " + std::to_string(frame);
          ASSERT_TRUE(d.found) << what << " mode " << static_cast<int>(d.mode);
          EXPECT_EQ(d.mode, frame == 0 ? SearchMode::full : SearchMode::tracking) << what;
          EXPECT_EQ(d.target, TargetKind::big) << what;
          EXPECT_LT(std::abs(angle_diff(d.angle_rad, angle)), 1.0 * kPi / 180) << what;
          EXPECT_LT((d.centre_px - t.centre_px).norm(), 1.0) << what;
          EXPECT_NEAR(d.size_px, size, 0.08 * size) << what;
        }
      }
    }
  }
}

// A mast's shadow over part of a small target (issue 10; a hover at 150–250 m), a quarter
// of the side wide and 45 % dark: the band pulled the centre and size estimates and, at
// these sizes, the rotation (before the clipped pose refinement: 2–4.6° on the first
// three 16-px cases, one of the 18 not found; after: 0.1–1.9°, median 1.0°, centre
// within 0.21 px; the same scenes without the band: <= 0.23°).
TEST(Detector, SmallTargetUnderAShadowBandKeepsItsAngle) {
  const tvp::target::TargetSpec spec;
  const int w = 320, h = 240;
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  std::vector<double> a_err;
  int cases = 0;
  for (const double size : {16.0, 19.0, 24.0}) {
    for (const double angle : {0.51, -2.1, 2.8}) {
      for (const double offset : {0.05, 0.2}) {
        ++cases;
        SynthTarget t;
        t.size_px = size;
        t.angle_rad = angle;
        t.centre_px = Eigen::Vector2d(160.3, 120.6);
        SynthScene sc;
        sc.seed = 70 + static_cast<std::uint64_t>(cases);
        sc.blur_px = 0.8;
        render_synth(img, spec, t, sc);
        add_band_shadow(img, t.centre_px, size, angle + 0.7 * cases, offset, 0.25, 0.45);
        det.reset();
        const auto& d = det.detect(img, 0);
        const std::string what = "size " + std::to_string(size) + " angle " + std::to_string(angle) + " offset " +
                                 std::to_string(offset);
        ASSERT_TRUE(d.found) << what;
        EXPECT_LT((d.centre_px - t.centre_px).norm(), 0.3) << what;
        a_err.push_back(std::abs(angle_diff(d.angle_rad, angle)) * 180 / kPi);
        EXPECT_LT(a_err.back(), 2.5) << what;
      }
    }
  }
  EXPECT_LT(median(a_err), 1.2);
}

// Dusk (issue 10): white ~45 DN, black ~3 DN, the ground around as dark as the black, JPEG,
// and a pole's shadow (~7 % of the side wide) across the target and the whole frame. The
// band joins the arrow to the dark ground through the white margin, so the dark component
// is not target-shaped; the white margin's outline still finds it. At 60 % dark the
// margin under the band stays bright; at 85 % it reads as black too, which cuts the margin
// in two (their union's outline) and takes a strip's share out of every correlation (the
// band-masked one).
TEST(Detector, FindsTheTargetAtDuskWithAShadowJoiningItToDarkGround) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  DetectorParams p;
  p.fx_px = 500.0;  // with the barometric height, as the pipeline runs it
  Detector det(spec, p, w, h);
  int cases = 0;
  for (const double darkness : {0.6, 0.85}) {
    for (const double size : {50.0, 70.0, 110.0}) {
      for (const double angle : {0.3, 2.4}) {
        for (const double band_dir : {0.7, 2.3}) {
          ++cases;
          SynthTarget t;
          t.size_px = size;
          t.angle_rad = angle;
          t.centre_px = Eigen::Vector2d(300.4, 250.7);
          SynthScene sc;
          sc.seed = 90 + static_cast<std::uint64_t>(cases);
          sc.ground_mean_dn = 6;
          sc.ground_contrast_dn = 2;
          sc.black_dn = 3;
          sc.white_dn = 45;
          sc.noise_sigma_dn = 3;
          sc.blur_px = 1.0;
          render_synth(img, spec, t, sc);
          add_band_shadow(img, t.centre_px, size, band_dir, 0.1, 0.07, darkness);
          std::vector<unsigned char> jpeg;
          cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80});
          cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE).copyTo(img);
          det.reset();
          const auto& d = det.detect(img, p.fx_px * spec.big_size_m / size);
          const std::string what = "darkness " + std::to_string(darkness) + " size " + std::to_string(size) +
                                   " angle " + std::to_string(angle) + " band " + std::to_string(band_dir);
          EXPECT_TRUE(d.found) << what;
          if (!d.found) continue;
          EXPECT_EQ(d.target, TargetKind::big) << what;
          EXPECT_LT((d.centre_px - t.centre_px).norm(), 1.5) << what;
          EXPECT_LT(std::abs(angle_diff(d.angle_rad, angle)), 2.0 * kPi / 180) << what;
        }
      }
    }
    // The same dark scene and band without the target: nothing.
    SynthTarget none;
    none.present = false;
    none.centre_px = Eigen::Vector2d(300.4, 250.7);
    SynthScene sc;
    sc.ground_mean_dn = 6;
    sc.ground_contrast_dn = 2;
    sc.noise_sigma_dn = 3;
    render_synth(img, spec, none, sc);
    add_band_shadow(img, none.centre_px, 70.0, 0.7, 0.1, 0.07, darkness);
    det.reset();
    EXPECT_FALSE(det.detect(img, p.fx_px * spec.big_size_m / 70.0).found) << "darkness " << darkness;
  }
}

// The learned threshold tracks with the locked target's levels; a sudden gain step may
// lose one frame, after which the (adaptive) growing search re-acquires the target.
TEST(Detector, LearnedThresholdTracksAndRecoversFromGainStep) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  DetectorParams p;
  p.threshold_mode = tvp::detector::ThresholdMode::learned;
  Detector det(spec, p, w, h);
  int found = 0, lost_in_a_row = 0, max_lost = 0;
  for (int i = 0; i < 12; ++i) {
    SynthTarget t;
    t.size_px = 60;
    t.centre_px = {300 + 2.0 * i, 220};
    SynthScene sc;
    sc.gain = i < 6 ? 1.0 : 0.4;
    sc.seed = 3 + static_cast<std::uint64_t>(i);
    render_synth(img, spec, t, sc);
    const auto& d = det.detect(img, 0);
    found += d.found;
    lost_in_a_row = d.found ? 0 : lost_in_a_row + 1;
    max_lost = std::max(max_lost, lost_in_a_row);
    if (i > 0 && i < 6) {
      EXPECT_TRUE(d.found);
      EXPECT_EQ(d.mode, SearchMode::tracking);
    }
  }
  EXPECT_GE(found, 11);
  EXPECT_LE(max_lost, 1);
}

TEST(Detector, SearchModesTrackThenGrowThenFullFrame) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1), empty(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  SynthTarget t;
  t.size_px = 30;
  t.centre_px = {200, 150};
  SynthScene sc;
  render_synth(img, spec, t, sc);
  t.present = false;
  render_synth(empty, spec, t, sc);

  const auto& d0 = det.detect(img, 0);
  ASSERT_TRUE(d0.found);
  EXPECT_EQ(d0.mode, SearchMode::full);
  EXPECT_EQ(d0.search_region, cv::Rect(0, 0, w, h));
  const auto& d1 = det.detect(img, 0);
  ASSERT_TRUE(d1.found);
  EXPECT_EQ(d1.mode, SearchMode::tracking);
  // Region sized from the target: ~track_roi_scale × size around it, not the frame.
  EXPECT_LT(d1.search_region.area(), 4 * 30 * 30 + 100 * 100);
  EXPECT_TRUE(d1.search_region.contains(cv::Point(200, 150)));
  // Lost: the frame that loses it was searched in tracking mode; then the region grows
  // step by step, then the full frame.
  EXPECT_EQ(det.detect(empty, 0).mode, SearchMode::tracking);
  int prev_area = d1.search_region.area();
  bool reached_full = false;
  int growing = 0;
  for (int i = 0; i < 10 && !reached_full; ++i) {
    const auto& d = det.detect(empty, 0);
    EXPECT_FALSE(d.found);
    if (d.mode == SearchMode::growing) {
      ++growing;
      EXPECT_GE(d.search_region.area(), prev_area);
      prev_area = d.search_region.area();
    } else {
      EXPECT_EQ(d.mode, SearchMode::full);
      reached_full = true;
    }
  }
  EXPECT_TRUE(reached_full);
  EXPECT_GE(growing, 2);
  const auto& d2 = det.detect(img, 0);
  EXPECT_TRUE(d2.found);
  EXPECT_EQ(d2.mode, SearchMode::full);
}

TEST(Detector, TracksAMovingTarget) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  Detector det(spec, DetectorParams{}, w, h);
  for (int i = 0; i < 20; ++i) {
    SynthTarget t;
    t.size_px = 40 + i;
    t.centre_px = {150 + 12.0 * i, 120 + 7.0 * i};
    t.angle_rad = 0.05 * i;
    SynthScene sc;
    sc.seed = 7 + static_cast<std::uint64_t>(i);
    render_synth(img, spec, t, sc);
    const auto& d = det.detect(img, 0);
    ASSERT_TRUE(d.found) << "frame " << i;
    EXPECT_LT((d.centre_px - t.centre_px).norm(), 0.5);
    if (i > 0) {
      EXPECT_EQ(d.mode, SearchMode::tracking) << "frame " << i;
    }
  }
}

// eq. 6 with hysteresis on a descent and a climb; a spec whose small target is large
// enough to be resolved in a 640×480 frame while the big one still fits.
TEST(Detector, BigSmallSwitchingWithHysteresis) {
  const tvp::target::TargetSpec spec{1.0, 0.15};
  const int w = 640, h = 480;
  DetectorParams p;
  p.fx_px = 500;
  p.thresh_val_px2_per_m = 31250;  // ratio at 2 m: (500·1/2)² / 2
  p.switch_hysteresis = 0.3;
  Detector det(spec, p, w, h);
  // to small when s³/(fx·B) > 1.3·thresh (h < 1.83 m); to big when < 0.7·thresh (h > 2.25 m)
  cv::Mat img(h, w, CV_8UC1);
  std::vector<double> heights;
  for (double hh = 5.0; hh >= 1.25; hh -= 0.07) heights.push_back(hh);
  for (double hh = 1.25; hh <= 5.0; hh += 0.07) heights.push_back(hh);
  int switches = 0;
  TargetKind prev = TargetKind::none;
  bool descending = true;
  for (std::size_t i = 0; i < heights.size(); ++i) {
    const double hh = heights[i];
    if (i > 0 && hh > heights[i - 1]) descending = false;
    SynthTarget t;
    t.size_px = p.fx_px * spec.big_size_m / hh;
    t.centre_px = {320.3, 240.6};
    t.angle_rad = 1.0;
    SynthScene sc;
    sc.seed = 50 + i;
    render_synth(img, spec, t, sc);
    const auto& d = det.detect(img, hh);
    ASSERT_TRUE(d.found) << "h " << hh;
    if (hh > 2.3) {
      EXPECT_EQ(d.target, TargetKind::big) << "h " << hh;
    }
    if (hh < 1.8) {
      EXPECT_EQ(d.target, TargetKind::small) << "h " << hh;
    }
    // Inside the band the previous choice holds.
    if (hh > 1.85 && hh < 2.2) {
      EXPECT_EQ(d.target, descending ? TargetKind::big : TargetKind::small) << "h " << hh;
    }
    const double expect_size = d.target == TargetKind::big ? t.size_px : t.size_px * spec.small_size_m;
    EXPECT_NEAR(d.size_px, expect_size, 0.05 * expect_size) << "h " << hh;
    EXPECT_LT((d.centre_px - t.centre_px).norm(), 0.5) << "h " << hh;
    if (prev != TargetKind::none && d.target != prev) ++switches;
    prev = d.target;
  }
  EXPECT_EQ(switches, 2);
}

TEST(Detector, FallsBackToSmallWhenBigIsCutByTheBorder) {
  const tvp::target::TargetSpec spec{1.0, 0.15};
  const int w = 640, h = 480;
  DetectorParams p;
  p.fx_px = 500;
  Detector det(spec, p, w, h);
  cv::Mat img(h, w, CV_8UC1);
  SynthTarget t;
  t.size_px = 400;  // 1.25 m: eq. 6 alone would still choose... the big, but it is cut
  t.centre_px = {90, 300};
  t.angle_rad = -0.4;
  SynthScene sc;
  render_synth(img, spec, t, sc);
  p.thresh_val_px2_per_m = 1e9;  // eq. 6 would always choose the big target
  Detector det2(spec, p, w, h);
  for (Detector* dp : {&det, &det2}) {
    const auto& d = dp->detect(img, 500 * 1.0 / 400);
    ASSERT_TRUE(d.found);
    EXPECT_EQ(d.target, TargetKind::small);
    EXPECT_TRUE(d.big_cut_by_border);
    EXPECT_LT((d.centre_px - t.centre_px).norm(), 0.5);
    EXPECT_NEAR(d.size_px, 60, 3);
  }
}

TEST(Detector, RejectsInconsistentSizeForTheHeight) {
  const tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  cv::Mat img(h, w, CV_8UC1);
  SynthTarget t;
  t.size_px = 60;
  SynthScene sc;
  t.centre_px = {300, 200};
  render_synth(img, spec, t, sc);
  DetectorParams p;
  Detector det(spec, p, w, h);
  // 60 px is the big target at 68.5 m or the small one at 3.7 m; at 400 m it is neither.
  EXPECT_TRUE(det.detect(img, 68.5).found);
  det.reset();
  EXPECT_EQ(det.detect(img, 3.7).target, TargetKind::small);
  det.reset();
  EXPECT_FALSE(det.detect(img, 400.0).found);
}

TEST(Detector, ValidatesParametersAndFrames) {
  const tvp::target::TargetSpec spec;
  DetectorParams p;
  p.decimate = 3;
  try {
    Detector det(spec, p, 640, 480);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("decimate"), std::string::npos);
  }
  p = DetectorParams{};
  p.min_score = 1.5;
  EXPECT_THROW(Detector(spec, p, 640, 480), std::invalid_argument);
  Detector det(spec, DetectorParams{}, 640, 480);
  // A frame detect() cannot search is no target, never an exception inside the frame loop.
  const cv::Mat wrong(480, 600, CV_8UC1, cv::Scalar(0)), colour(480, 640, CV_8UC3, cv::Scalar(0));
  EXPECT_FALSE(det.accepts(wrong));
  EXPECT_FALSE(det.accepts(colour));
  EXPECT_FALSE(det.accepts(cv::Mat()));
  for (const cv::Mat* bad : {&wrong, &colour}) {
    const auto& r = det.detect(*bad, 0);
    EXPECT_FALSE(r.found);
    EXPECT_FALSE(r.frame_ok);
    EXPECT_EQ(r.target, TargetKind::none);
    EXPECT_TRUE(r.search_region.empty());
  }
  EXPECT_FALSE(det.detect(cv::Mat(), 0).frame_ok);
  // A flat frame: nothing, and per-stage timings are filled in.
  cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(90));
  EXPECT_TRUE(det.accepts(flat));
  const auto& d = det.detect(flat, 0);
  EXPECT_TRUE(d.frame_ok);
  EXPECT_FALSE(d.found);
  EXPECT_EQ(d.target, TargetKind::none);
  EXPECT_GT(d.timings.total_ms, 0.0);
  EXPECT_EQ(d.timings.decimation, 2);
}

TEST(Detector, TemplateBankCoversTheCircle) {
  const tvp::target::TargetSpec spec;
  DetectorParams p;
  p.angle_step_deg = 2.0;
  Detector det(spec, p, 64, 64);
  EXPECT_EQ(det.template_count(), 180);
  const cv::Mat t0 = det.template_image(0), t90 = det.template_image(45);
  ASSERT_EQ(t0.rows, p.template_px);
  // Rotating template 0 by 90° clockwise gives template 90° (angles grow clockwise).
  cv::Mat r;
  cv::rotate(t0, r, cv::ROTATE_90_CLOCKWISE);
  EXPECT_LT(cv::norm(r, t90, cv::NORM_L1) / (t0.rows * t0.cols), 3.0);
}
}  // namespace
