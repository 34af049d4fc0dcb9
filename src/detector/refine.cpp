// Step 4 (README): centre and size refinement. The arrow's dark mass is centred on the
// extent's centre by design (target.hpp), so the darkness-weighted centroid of the disc
// is the centre and its mass / (white − black) the dark area = f·side²; plus the nest
// check and the dark-core centre used under a shadow band.
#include <algorithm>
#include <array>
#include <cmath>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

// Darkness-weighted centroid and area over the disc of radius kDiscRadius·s: weight =
// white − I, the levels the medians of the disc's expected dark and white populations.
bool refine_candidate(const cv::Mat& grey, const DetectorParams& p, const target::TargetSpec& spec, Eigen::Vector2d c,
                      double s, Candidate& out) noexcept {
  const double f = target::kDarkAreaFraction;
  double white = 0, black = 0;
  out.white = out.black = 0;
  for (int it = 0; it < p.refine_iterations; ++it) {
    const double rd = kDiscRadius * s;
    if (!disc_inside(c, rd, grey.cols, grey.rows)) return false;
    const int st = std::max(1, static_cast<int>(s / kRefineSamplesAcross));
    std::array<std::int32_t, 256> hist{};
    std::int64_t n = 0, sx = 0, sy = 0, si = 0, six = 0, siy = 0;
    for_each_disc_row(grey, c, rd, st, [&](int y, const std::uint8_t* row, int x_lo, int x_hi) {
      std::int64_t rn = 0, rsx = 0, rsi = 0, rsix = 0;
      for (int x = x_lo; x <= x_hi; x += st) {
        const int v = row[x];
        ++hist[static_cast<std::size_t>(v)];
        ++rn;
        rsx += x;
        rsi += v;
        rsix += static_cast<std::int64_t>(v) * x;
      }
      n += rn;
      sx += rsx;
      sy += rn * y;
      si += rsi;
      six += rsix;
      siy += rsi * y;
    });
    if (n < 16) return false;
    // Levels: medians of the expected dark and white populations of the disc.
    const double dark_frac = std::clamp(f / (kPi * kDiscRadius * kDiscRadius), 0.05, 0.95);
    const auto rank_value = [&](double rank) {
      std::int64_t acc = 0;
      for (int v = 0; v < 256; ++v) {
        acc += hist[static_cast<std::size_t>(v)];
        if (static_cast<double>(acc) > rank) return static_cast<double>(v);
      }
      return 255.0;
    };
    black = rank_value(0.5 * dark_frac * static_cast<double>(n));
    white = rank_value(static_cast<double>(n) - 0.5 * (1.0 - dark_frac) * static_cast<double>(n));
    if (white - black < p.min_target_contrast_dn) return false;
    if (it == 0) {
      // The first levels come from around the component itself and stay usable for the
      // binary fallback even if the mass below turns out contaminated.
      out.white = white;
      out.black = black;
    }
    const double mass = white * static_cast<double>(n) - static_cast<double>(si);
    if (mass <= 0) return false;
    const double mx = (white * static_cast<double>(sx) - static_cast<double>(six)) / mass;
    const double my = (white * static_cast<double>(sy) - static_cast<double>(siy)) / mass;
    const double area = mass * st * st / (white - black);
    const double s_new = std::sqrt(area / f);
    if (!std::isfinite(mx) || !std::isfinite(my) || !(s_new > 0)) return false;
    // An estimate that jumps has mixed ground or a shadow into the mass: give up (the
    // caller falls back to the binary component with the last good levels).
    if ((Eigen::Vector2d(mx, my) - c).norm() > 0.2 * s || std::abs(s_new / s - 1.0) > 0.35) return false;
    out.white = white;
    out.black = black;
    c = Eigen::Vector2d(mx, my);
    s = s_new;
  }
  if (s < p.min_size_px || s > p.max_size_px) return false;
  if (!disc_inside(c, kDiscRadius * s, grey.cols, grey.rows)) return false;
  out.centre_px = c;
  out.size_px = s;
  out.white = white;
  out.black = black;
  out.nest_visible = nest_visible(grey, spec, c, s, white, black);
  return true;
}

// Nest check: the big target carries the small one's white square at its centre; a
// genuine small target is dark there. Meaningful once the nest spans a few pixels.
bool nest_visible(const cv::Mat& grey, const target::TargetSpec& spec, const Eigen::Vector2d& c, double s,
                  double white, double black) noexcept {
  const double nest = s * spec.small_size_m / spec.big_size_m;
  if (nest < 4.0) return false;
  double acc = 0;
  int cnt = 0;
  for (int a = -2; a <= 2; ++a) {
    for (int b = -2; b <= 2; ++b) {
      acc += sample_bilinear(grey, c.x() + 0.18 * nest * b, c.y() + 0.18 * nest * a);
      ++cnt;
    }
  }
  return acc / cnt > 0.5 * (white + black);
}

// Centre of the clearly dark pixels of the disc: weight clamp((t − I)/(t − black), 0, 1)
// with t = black + kShadowLevelFraction·(white − black), iterated like refine_candidate. A
// shadowed white margin (between the levels) carries no weight; the arrow stays dark under
// a shadow and, saturated, weighs no more there. The threshold erodes a blurred arrow
// slightly and evenly, so the centre stays on the arrow's axis. Used for marginal
// candidates only (shadow band, see verify.cpp).
bool dark_core_centre(const cv::Mat& grey, const DetectorParams& p, Candidate& cand, double& core_size_px) noexcept {
  const double t = cand.black + kShadowLevelFraction * (cand.white - cand.black);
  const double s = cand.size_px;
  if (!(cand.white - cand.black >= p.min_target_contrast_dn) || !(s > 0)) return false;
  Eigen::Vector2d c = cand.centre_px;
  const double inv_ramp = 1.0 / (t - cand.black);
  const int st = std::max(1, static_cast<int>(s / kRefineSamplesAcross));
  double m = 0;
  for (int it = 0; it < p.refine_iterations; ++it) {
    const double rd = kDiscRadius * s;
    if (!disc_inside(c, rd, grey.cols, grey.rows)) return false;
    double mx = 0, my = 0;
    m = 0;
    for_each_disc_row(grey, c, rd, st, [&](int y, const std::uint8_t* row, int x_lo, int x_hi) {
      double rm = 0, rmx = 0;
      for (int x = x_lo; x <= x_hi; x += st) {
        // Saturated at black: a shadowed (darker) arrow weighs no more than a lit one.
        const double wgt = std::min(1.0, (t - row[x]) * inv_ramp);
        if (wgt <= 0) continue;
        rm += wgt;
        rmx += wgt * x;
      }
      m += rm;
      mx += rmx;
      my += rm * y;
    });
    if (!(m > 0)) return false;
    const Eigen::Vector2d c_new(mx / m, my / m);
    if ((c_new - cand.centre_px).norm() > 0.2 * s) return false;
    c = c_new;
  }
  cand.centre_px = c;
  // Dark area below t (slightly eroded by blur) → a size estimate to try.
  core_size_px = std::sqrt(m * st * st / target::kDarkAreaFraction);
  return true;
}

}  // namespace tvp::detector::internal
