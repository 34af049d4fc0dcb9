#pragma once
// Test-only synthetic frames: the pattern of tvp::target mapped onto textured ground by an
// affine (or, with tilt, projective) map, then motion blur and Gaussian noise. Independent
// of the detector's code so that it can check it; the evaluation bars are measured on
// frames from tvp::sim (tools/tvp-eval-detector).

#include <cmath>
#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tvp/target/target.hpp"

namespace tvp::testing {

struct SynthTarget {
  Eigen::Vector2d centre_px{960, 540};
  double size_px = 100;     ///< side of the big target's extent, px
  double angle_rad = 0;     ///< "up" arrow from image up towards image right
  double tilt_rad = 0;      ///< foreshortening along the image x axis (1/cos-free approx.)
  double perspective = 0;   ///< projective term: scale varies by (1 + perspective·x_unit)
  bool present = true;
};

struct SynthScene {
  double ground_mean_dn = 110, ground_contrast_dn = 25;
  double black_dn = 15, white_dn = 220;
  double noise_sigma_dn = 3;
  double blur_px = 0;          ///< motion blur length, px
  double blur_dir_rad = 0;
  double gain = 1.0;           ///< global gain applied before noise
  bool shadow = false;         ///< a half-plane shadow through the frame centre
  bool distractors = false;    ///< lines, rectangles and an "H" painted on the ground
  std::uint64_t seed = 1;
};

// Renders the big target (with its nested small one) into `img` (CV_8UC1, pre-sized).
inline void render_synth(cv::Mat& img, const tvp::target::TargetSpec& spec, const SynthTarget& t,
                         const SynthScene& sc) {
  std::mt19937_64 rng(sc.seed);
  const int w = img.cols, h = img.rows;
  // Ground: smooth random texture at two scales.
  cv::Mat g(h, w, CV_32F);
  {
    cv::Mat coarse(h / 32 + 2, w / 32 + 2, CV_32F), fine(h / 4 + 2, w / 4 + 2, CV_32F);
    cv::theRNG().state = sc.seed * 7919 + 1;
    cv::randn(coarse, 0, 1);
    cv::randn(fine, 0, 1);
    cv::Mat c2, f2;
    cv::resize(coarse, c2, img.size(), 0, 0, cv::INTER_CUBIC);
    cv::resize(fine, f2, img.size(), 0, 0, cv::INTER_LINEAR);
    g = sc.ground_mean_dn + sc.ground_contrast_dn * (0.8 * c2 + 0.6 * f2);
  }
  if (sc.distractors) {
    std::uniform_real_distribution<double> U(0, 1);
    for (int k = 0; k < 6; ++k) {
      const cv::Point2f c(static_cast<float>(U(rng) * w), static_cast<float>(U(rng) * h));
      const float L = static_cast<float>(20 + U(rng) * 300), W = static_cast<float>(3 + U(rng) * 60);
      const float ang = static_cast<float>(U(rng) * 180);
      const double val = U(rng) < 0.5 ? sc.black_dn + 10 : sc.white_dn - 10;
      cv::RotatedRect rr(c, cv::Size2f(L, (k % 2) ? W : L * static_cast<float>(0.6 + 0.4 * U(rng))), ang);
      cv::Point2f pts[4];
      rr.points(pts);
      std::vector<cv::Point> poly(pts, pts + 4);
      cv::fillConvexPoly(g, poly, cv::Scalar(val), cv::LINE_AA);
    }
    // An "H" pad: white disc, black H.
    const cv::Point c(static_cast<int>(U(rng) * w), static_cast<int>(U(rng) * h));
    const int r = static_cast<int>(15 + U(rng) * 120);
    cv::circle(g, c, r, cv::Scalar(sc.white_dn), cv::FILLED, cv::LINE_AA);
    const int bw = std::max(2, r / 5);
    cv::rectangle(g, cv::Rect(c.x - r / 2, c.y - r / 2, bw, r), cv::Scalar(sc.black_dn), cv::FILLED);
    cv::rectangle(g, cv::Rect(c.x + r / 2 - bw, c.y - r / 2, bw, r), cv::Scalar(sc.black_dn), cv::FILLED);
    cv::rectangle(g, cv::Rect(c.x - r / 2, c.y - bw / 2, r, bw), cv::Scalar(sc.black_dn), cv::FILLED);
  }
  if (t.present) {
    const double ct = std::cos(t.angle_rad), st = std::sin(t.angle_rad);
    const Eigen::Vector2d r_hat(ct, st), u_hat(st, -ct);
    const double half = 0.75 * t.size_px * (1 + std::abs(t.perspective)) + 4;
    const int x0 = std::max(0, static_cast<int>(t.centre_px.x() - half));
    const int x1 = std::min(w - 1, static_cast<int>(t.centre_px.x() + half));
    const int y0 = std::max(0, static_cast<int>(t.centre_px.y() - half));
    const int y1 = std::min(h - 1, static_cast<int>(t.centre_px.y() + half));
    const int ss = t.size_px < 120 ? 4 : 2;
    const double cos_tilt = std::cos(t.tilt_rad);
    for (int y = y0; y <= y1; ++y) {
      float* row = g.ptr<float>(y);
      for (int x = x0; x <= x1; ++x) {
        double acc = 0;
        int cnt = 0;
        for (int a = 0; a < ss; ++a) {
          for (int b = 0; b < ss; ++b) {
            Eigen::Vector2d d(x + (b + 0.5) / ss - 0.5 - t.centre_px.x(), y + (a + 0.5) / ss - 0.5 - t.centre_px.y());
            d.x() /= cos_tilt;  // image x compressed by cos(tilt)
            // Projective: image scale grows with image x (nearer side bigger).
            const double k = 1.0 + t.perspective * d.x() / t.size_px;
            d /= k;
            const double ux = d.dot(r_hat) / t.size_px, uy = d.dot(u_hat) / t.size_px;
            const double refl = tvp::target::reflectance(spec, ux * spec.big_size_m, uy * spec.big_size_m);
            if (refl >= 0) {
              acc += sc.black_dn + refl * (sc.white_dn - sc.black_dn);
              ++cnt;
            }
          }
        }
        if (cnt > 0) row[x] = static_cast<float>((acc + (ss * ss - cnt) * row[x]) / (ss * ss));
      }
    }
  }
  if (sc.shadow) {
    for (int y = 0; y < h; ++y) {
      float* row = g.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        const double d = (x - 0.5 * w) * 0.8 + (y - 0.5 * h) * 0.6;
        const double k = d < -3 ? 0.45 : d > 3 ? 1.0 : 0.45 + 0.55 * (d + 3) / 6;
        row[x] = static_cast<float>(row[x] * k);
      }
    }
  }
  g *= sc.gain;
  if (sc.blur_px >= 1.0) {
    const int n = static_cast<int>(std::ceil(sc.blur_px)) | 1;
    cv::Mat k = cv::Mat::zeros(n + 2, n + 2, CV_32F);
    const cv::Point2f c(0.5f * (n + 1), 0.5f * (n + 1));
    const cv::Point2f d(static_cast<float>(0.5 * sc.blur_px * std::cos(sc.blur_dir_rad)),
                        static_cast<float>(0.5 * sc.blur_px * std::sin(sc.blur_dir_rad)));
    // Sample the blur segment densely for a sub-pixel line kernel.
    for (int i = 0; i <= 64; ++i) {
      const cv::Point2f p = c - d + (2.0f * i / 64.0f) * d;
      const int px = static_cast<int>(std::floor(p.x)), py = static_cast<int>(std::floor(p.y));
      const float fx = p.x - px, fy = p.y - py;
      k.at<float>(py, px) += (1 - fx) * (1 - fy);
      k.at<float>(py, px + 1) += fx * (1 - fy);
      k.at<float>(py + 1, px) += (1 - fx) * fy;
      k.at<float>(py + 1, px + 1) += fx * fy;
    }
    k /= cv::sum(k)[0];
    cv::filter2D(g, g, -1, k, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  cv::Mat noise(h, w, CV_32F);
  cv::randn(noise, 0, sc.noise_sigma_dn);
  g += noise;
  g.convertTo(img, CV_8U);
}

/// The benchmark frame (bench_detector, callgrind_detect): textured ground with distractors,
/// 1.5 px blur, the target at (0.37, 0.41) of the frame, rotated 0.7 rad.
inline cv::Mat make_bench_frame(int width_px, int height_px, double size_px) {
  cv::Mat img(height_px, width_px, CV_8UC1);
  SynthTarget t;
  t.size_px = size_px;
  t.centre_px = {0.37 * width_px, 0.41 * height_px};
  t.angle_rad = 0.7;
  SynthScene sc;
  sc.distractors = true;
  sc.blur_px = 1.5;
  render_synth(img, tvp::target::TargetSpec{}, t, sc);
  return img;
}

}  // namespace tvp::testing
