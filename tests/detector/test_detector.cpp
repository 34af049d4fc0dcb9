#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include "synth.hpp"
#include "tvp/detector/detector.hpp"

namespace {
using tvp::detector::Detector;
using tvp::detector::DetectorParams;
using tvp::testing::render_synth;
using tvp::testing::SynthScene;
using tvp::testing::SynthTarget;

double angle_diff(double a, double b) {
  double d = std::fmod(a - b, 2 * std::numbers::pi);
  if (d > std::numbers::pi) d -= 2 * std::numbers::pi;
  if (d < -std::numbers::pi) d += 2 * std::numbers::pi;
  return d;
}

TEST(Detector, SweepSizesAndRotations) {
  tvp::target::TargetSpec spec;
  const int w = 640, h = 480;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  cv::Mat img(h, w, CV_8UC1);
  int found = 0, total = 0;
  for (double size : {10.0, 12.0, 16.0, 24.0, 40.0, 80.0, 160.0, 300.0}) {
    for (int k = 0; k < 12; ++k) {
      SynthTarget t;
      t.size_px = size;
      t.angle_rad = U(rng) * 2 * std::numbers::pi - std::numbers::pi;
      t.center_px = Eigen::Vector2d(w / 2 + (U(rng) - 0.5) * (w - 1.5 * size) * 0.8,
                                    h / 2 + (U(rng) - 0.5) * (h - 1.5 * size) * 0.8);
      SynthScene sc;
      sc.seed = 100 + k + static_cast<int>(size);
      sc.blur_px = 3 * U(rng);
      sc.blur_dir_rad = U(rng) * 3.14;
      render_synth(img, spec, t, sc);
      Detector det(spec, DetectorParams{}, w, h);
      std::fprintf(stderr, "TRUTH %.1f %.1f\n", t.center_px.x(), t.center_px.y());
      const auto& d = det.detect(img, 0);
      ++total;
      if (!d.found || (d.center_px - t.center_px).norm() > 2.0) {
        DetectorParams p1; p1.decimate = 1;
        Detector d1(spec, p1, w, h);
        const auto& e = d1.detect(img, 0);
        std::fprintf(stderr, "  dec1: found %d c_err %.3f score %.3f\n", e.found, (e.center_px - t.center_px).norm(), e.score);
        DetectorParams p2; p2.min_depth_dn = 0; p2.max_candidates=1000; p2.min_fill=0; p2.max_fill=1; p2.max_aspect=10;
        Detector d2(spec, p2, w, h);
        const auto& e2 = d2.detect(img, 0);
        std::fprintf(stderr, "  nofilter: found %d c_err %.3f score %.3f\n", e2.found, (e2.center_px - t.center_px).norm(), e2.score);
        cv::imwrite("/tmp/miss_" + std::to_string(total) + ".png", img(cv::Rect(std::clamp((int)t.center_px.x()-20,0,w-41), std::clamp((int)t.center_px.y()-20,0,h-41), 40,40)));
      }
      if (d.found && (d.center_px - t.center_px).norm() < 2.0) ++found;
      std::fprintf(stderr, "blur %.2f size %6.1f ang %7.2f found %d kind %d c_err %.3f ang_err %.3f s %.2f score %.3f cands %d comps %d\n", sc.blur_px, size,
                  t.angle_rad * 180 / 3.14159, d.found, static_cast<int>(d.target),
                  (d.center_px - t.center_px).norm(), angle_diff(d.angle_rad, t.angle_rad) * 180 / 3.14159,
                  d.size_px, d.score, d.timings.candidates, d.timings.components);
    }
  }
  EXPECT_GE(found, total * 95 / 100);
}
}  // namespace
namespace {
TEST(Detector, TimingFullHd) {
  tvp::target::TargetSpec spec;
  const int w = 1920, h = 1080;
  cv::Mat img(h, w, CV_8UC1);
  SynthTarget t;
  t.size_px = 40;
  t.center_px = {700, 400};
  SynthScene sc;
  sc.distractors = true;
  render_synth(img, spec, t, sc);
  Detector det(spec, DetectorParams{}, w, h);
  for (int i = 0; i < 5; ++i) {
    det.reset();
    const auto& d = det.detect(img, 0);
    std::fprintf(stderr, "full: found %d total %.3f ms bin %.3f seg %.3f match %.3f cands %d comps %d\n", d.found, d.timings.total_ms,
                 d.timings.binarise_ms, d.timings.segment_ms, d.timings.match_ms, d.timings.candidates, d.timings.components);
  }
  for (int i = 0; i < 5; ++i) {
    const auto& d = det.detect(img, 0);
    std::fprintf(stderr, "track: mode %d found %d total %.3f ms region %dx%d dec %d\n", static_cast<int>(d.mode), d.found, d.timings.total_ms,
                 d.search_region.width, d.search_region.height, d.timings.decimation);
  }
}
}  // namespace
