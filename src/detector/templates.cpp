// Step 5 (README): the template bank and the normalised correlation (eq. 2–4).
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "detector_internal.hpp"
#include "tvp/core/rotation.hpp"

namespace tvp::detector::internal {

TemplateBank::TemplateBank(const DetectorParams& p, const target::TargetSpec& spec)
    : template_px_(p.template_px),
      angle_step_deg_(p.angle_step_deg),
      coarse_step_deg_(p.coarse_step_deg),
      min_score_(p.min_score) {
  // Template bank (eq. 3–4). Mask: the annulus between the nested small target (half
  // diagonal of its extent plus one template pixel of blur) and kMaskOuter, so that one
  // bank serves both targets and never sees the ground.
  const int n = p.template_px;
  const double r_in = std::sqrt(0.5) * spec.small_size_m / spec.big_size_m + 1.0 / n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = (j + 0.5) / n - 0.5, v = (i + 0.5) / n - 0.5;
      const double r = std::hypot(u, v);
      if (r >= r_in && r <= kMaskOuter) {
        mask_u_.push_back(static_cast<float>(u));
        mask_v_.push_back(static_cast<float>(v));
      }
    }
  }
  mask_n_ = static_cast<int>(mask_u_.size());
  n_angles_ = static_cast<int>(std::lround(360.0 / p.angle_step_deg));
  bank_.resize(static_cast<std::size_t>(n_angles_) * static_cast<std::size_t>(mask_n_));
  bank_clipped_.resize(bank_.size());
  sample_.resize(static_cast<std::size_t>(mask_n_));
  keep_.resize(static_cast<std::size_t>(mask_n_));
  band_keep_.assign(static_cast<std::size_t>(mask_n_), 1.0f);
  scores_.resize(static_cast<std::size_t>(n_angles_));
  cv::Mat raster(n, n, CV_32F);
  constexpr int ss = 4;
  for (int k = 0; k < n_angles_; ++k) {
    const double th = 2 * kPi * k / n_angles_;
    const double ct = std::cos(th), st = std::sin(th);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        double acc = 0;
        for (int a = 0; a < ss; ++a) {
          for (int b = 0; b < ss; ++b) {
            const double dx = (j + (b + 0.5) / ss) / n - 0.5;
            const double dy = (i + (a + 0.5) / ss) / n - 0.5;
            // Image offset (dx right, dy down) → pattern coordinates for an arrow whose
            // up points at angle th clockwise from image up.
            const double pu = dx * ct + dy * st;
            const double pv = dx * st - dy * ct;
            acc += target::unit_arrow_dark(pu, pv) ? 0.0 : 1.0;
          }
        }
        raster.at<float>(i, j) = static_cast<float>(acc / (ss * ss));
      }
    }
    if (p.template_blur_px > 0) cv::GaussianBlur(raster, raster, cv::Size(0, 0), p.template_blur_px);
    // The raster is the blurred whiteness (black 0, white 1); the clipped bank sees it
    // as Samples::clipped sees the image.
    for (const bool clip : {false, true}) {
      float* t = &(clip ? bank_clipped_ : bank_)[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
      double mean = 0;
      for (int m = 0; m < mask_n_; ++m) {
        const int j = static_cast<int>(std::lround((mask_u_[m] + 0.5) * n - 0.5));
        const int i = static_cast<int>(std::lround((mask_v_[m] + 0.5) * n - 0.5));
        const float w = raster.at<float>(i, j);
        t[m] = clip ? std::min(w, static_cast<float>(kClipLevel)) : w;
        mean += t[m];
      }
      mean /= mask_n_;
      double var = 0;
      for (int m = 0; m < mask_n_; ++m) var += (t[m] - mean) * (t[m] - mean);
      const double sd = std::sqrt(var / mask_n_);
      for (int m = 0; m < mask_n_; ++m) t[m] = static_cast<float>((t[m] - mean) / sd);
    }
  }
}

cv::Mat TemplateBank::image(int k) const {
  const int n = template_px_;
  cv::Mat img(n, n, CV_8UC1, cv::Scalar(128));
  k = ((k % n_angles_) + n_angles_) % n_angles_;
  const float* t = &bank_[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
  for (int m = 0; m < mask_n_; ++m) {
    const int j = static_cast<int>(std::lround((mask_u_[static_cast<std::size_t>(m)] + 0.5) * n - 0.5));
    const int i = static_cast<int>(std::lround((mask_v_[static_cast<std::size_t>(m)] + 0.5) * n - 0.5));
    img.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(128.0 + 60.0 * t[m]);
  }
  return img;
}

// Normalised correlation (eq. 2–4) of the unrotated template with the image sampled
// through the candidate's homography (pattern → image): verifies an oblique view.
double TemplateBank::correlate_homography(const cv::Mat& grey, const Candidate& cand) noexcept {
  const Eigen::Matrix3d& H = cand.homography;
  double sum = 0, sum2 = 0;
  for (int m = 0; m < mask_n_; ++m) {
    // Template grid offsets are image axes (y down) for rotation 0 = pattern (x, −y).
    const Eigen::Vector3d q = H * Eigen::Vector3d(mask_u_[static_cast<std::size_t>(m)], -mask_v_[static_cast<std::size_t>(m)], 1.0);
    const double v = sample_bilinear(grey, q.x() / q.z(), q.y() / q.z());
    sample_[static_cast<std::size_t>(m)] = static_cast<float>(v);
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / mask_n_;
  const double var = sum2 / mask_n_ - mean * mean;
  if (var <= 1e-6) return -1.0;
  const double inv_sd = 1.0 / std::sqrt(var);
  double acc = 0;
  for (int m = 0; m < mask_n_; ++m) acc += (sample_[static_cast<std::size_t>(m)] - mean) * inv_sd * bank_[static_cast<std::size_t>(m)];
  return acc / mask_n_;
}

// The band's samples (template white, read dark) as points (u, v) of the template grid:
// their principal axes give the strip's direction, its width (a uniform strip of width w
// has σ = w/√12 across) and how far it runs. The strip left out is that width plus a
// template pixel each side (the band's blurred edges). Inside it, most of the template's
// white must read dark: dark samples scattered over the disc (ground texture, a dark
// square whose corners stick out of the arrow) have a wide principal axis across which
// the strip holds mostly lit white.
bool TemplateBank::mask_band(const cv::Mat& grey, const Candidate& cand) noexcept {
  const int k = ((static_cast<int>(std::lround(cand.angle_rad * n_angles_ / (2 * kPi))) % n_angles_) + n_angles_) %
                n_angles_;
  const float* t = &bank_[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
  const double s = cand.size_px, cx = cand.centre_px.x(), cy = cand.centre_px.y();
  const double dark_below = cand.black + kBandDarkLevel * (cand.white - cand.black);
  // A normalised template sample is ≈ +0.56 on white, −1.8 on black (24 % dark): > 0.4 is
  // white away from the blurred edges.
  constexpr float kWhite = 0.4f;
  // sample_ as scratch: 0 = template not white, 1 = white read lit, 2 = white read dark.
  int n_white = 0, n_dark = 0;
  double su = 0, sv = 0, suu = 0, suv = 0, svv = 0;
  for (int m = 0; m < mask_n_; ++m) {
    float& state = sample_[static_cast<std::size_t>(m)];
    state = 0;
    if (t[m] < kWhite) continue;
    ++n_white;
    const double u = mask_u_[static_cast<std::size_t>(m)], v = mask_v_[static_cast<std::size_t>(m)];
    state = 1;
    if (sample_bilinear(grey, cx + u * s, cy + v * s) >= dark_below) continue;
    state = 2;
    ++n_dark;
    su += u;
    sv += v;
    suu += u * u;
    suv += u * v;
    svv += v * v;
  }
  if (n_dark < kBandMinShare * n_white || n_dark > kBandMaxShare * n_white) return false;
  const double mu = su / n_dark, mv = sv / n_dark;
  const double cuu = suu / n_dark - mu * mu, cuv = suv / n_dark - mu * mv, cvv = svv / n_dark - mv * mv;
  const double phi = 0.5 * std::atan2(2 * cuv, cuu - cvv);  // the strip's direction
  const double du = std::cos(phi), dv = std::sin(phi);
  const double half_sum = 0.5 * (cuu + cvv), half_diff = std::hypot(0.5 * (cuu - cvv), cuv);
  const double var_along = half_sum + half_diff, var_across = std::max(0.0, half_sum - half_diff);
  const double width = std::sqrt(12.0 * var_across), span = std::sqrt(12.0 * var_along);
  if (width > kBandMaxWidth || span < kBandMinSpan) return false;
  const double d0 = -dv * mu + du * mv;  // the strip's offset across it
  const double half = 0.5 * width + 1.0 / template_px_;
  int n_keep = 0, white_inside = 0, dark_inside = 0;
  for (int m = 0; m < mask_n_; ++m) {
    const double d = -dv * mask_u_[static_cast<std::size_t>(m)] + du * mask_v_[static_cast<std::size_t>(m)];
    const bool keep = std::abs(d - d0) > half;
    band_keep_[static_cast<std::size_t>(m)] = keep ? 1.0f : 0.0f;
    n_keep += keep ? 1 : 0;
    if (std::abs(d - d0) <= 0.5 * width) {  // the strip without its margins
      const float state = sample_[static_cast<std::size_t>(m)];
      white_inside += state > 0 ? 1 : 0;
      dark_inside += state > 1 ? 1 : 0;
    }
  }
  return n_keep >= kShadowMinKept * mask_n_ && dark_inside >= kBandMinInside * white_inside;
}

// Resample the candidate's disc to the template grid, normalise (eq. 2) and correlate with
// the rotated bank (eq. 3–4): coarse pass, then the neighbouring rotations, then a parabola.
// With local_levels, each sample is first soft-binarised against its tile's threshold,
// clamp((I − thr)/Δ, −1, 1), Δ = a quarter of the target's contrast: a shadow edge
// across the target then no longer breaks the normalisation of eq. 2. With shadow_robust,
// samples between the black and white levels are left out and the template is
// renormalised over the rest (a shadow band across the white margin).
void TemplateBank::correlate(const cv::Mat& grey, const Segmenter& seg, Candidate& cand, Samples mode,
                             bool near) noexcept {
  const bool local_levels = mode == Samples::local_levels;
  const bool shadow_robust = mode == Samples::shadow_robust;
  const bool band_masked = mode == Samples::band_masked;
  const bool masked = shadow_robust || band_masked;  // eq. 2–4 over a subset of the samples
  const bool clipped = mode == Samples::clipped;
  const float* bank = clipped ? bank_clipped_.data() : bank_.data();
  const double clip_dn = cand.black + kClipLevel * (cand.white - cand.black);
  const double s = cand.size_px;
  const int n = template_px_;
  const double px = s / n;
  // Supersampling per template pixel: enough to average a large target's cell (anti-
  // aliasing); capped at 2×2 since the templates are blurred by template_blur_px (0.7 cell)
  // anyway: 3×3 takes 2.25× the samples for a negligible gain in score (src/detector/
  // README.md, Measured, has the figures).
  const int ss = std::clamp(static_cast<int>(std::ceil(px / 3.0)), 1, 2);
  const double sub = px / ss;
  const double off0 = -0.5 * px + 0.5 * sub;
  const double cx = cand.centre_px.x(), cy = cand.centre_px.y();
  const double soft_delta = std::max(4.0, 0.25 * (cand.white - cand.black));
  const double keep_lo = cand.black + kShadowLevelFraction * (cand.white - cand.black);
  const double keep_hi = cand.white - kShadowLevelFraction * (cand.white - cand.black);
  int n_keep = 0;
  double sum = 0, sum2 = 0;
  for (int m = 0; m < mask_n_; ++m) {
    const double bx = cx + mask_u_[static_cast<std::size_t>(m)] * s + off0;
    const double by = cy + mask_v_[static_cast<std::size_t>(m)] * s + off0;
    double acc = 0;
    for (int a = 0; a < ss; ++a) {
      for (int b = 0; b < ss; ++b) acc += sample_bilinear(grey, bx + b * sub, by + a * sub);
    }
    double v = acc / (ss * ss);
    if (clipped) v = std::min(v, clip_dn);
    if (local_levels) {
      double t = seg.threshold_at(bx, by);
      if (t <= 0) t = 0.5 * (cand.white + cand.black);
      v = std::clamp((v - t) / soft_delta, -1.0, 1.0);
    }
    sample_[static_cast<std::size_t>(m)] = static_cast<float>(v);
    if (masked) {
      // Neither clearly black nor clearly white: a shadowed white (or a blurred edge,
      // dropped symmetrically on both sides of it); or inside the band's strip. Left out
      // of eq. 2–4.
      const bool keep = band_masked ? band_keep_[static_cast<std::size_t>(m)] > 0 : v <= keep_lo || v >= keep_hi;
      keep_[static_cast<std::size_t>(m)] = keep ? 1.0f : 0.0f;
      if (!keep) continue;
      ++n_keep;
    }
    sum += v;
    sum2 += v * v;
  }
  cand.score = -1;
  if (masked && n_keep < kShadowMinKept * mask_n_) return;
  const double n_used = masked ? static_cast<double>(n_keep) : static_cast<double>(mask_n_);
  const double mean = sum / n_used;
  const double var = sum2 / n_used - mean * mean;
  if (var <= 1e-6) return;
  const float inv_sd = static_cast<float>(1.0 / std::sqrt(var));
  const float fmean = static_cast<float>(mean);
  for (int m = 0; m < mask_n_; ++m) {
    float& f = sample_[static_cast<std::size_t>(m)];
    f = (f - fmean) * inv_sd;
    if (masked) f *= keep_[static_cast<std::size_t>(m)];
  }
  const auto score_at = [&](int k) {
    k = ((k % n_angles_) + n_angles_) % n_angles_;
    const float* t = bank + static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_);
    const float* f = sample_.data();
    if (masked) {
      // Normalised correlation over the kept samples only: the template's mean and
      // variance over that subset differ per rotation.
      const float* w = keep_.data();
      float ft = 0, wt = 0, wt2 = 0;
      for (int m = 0; m < mask_n_; ++m) {
        ft += f[m] * t[m];
        wt += w[m] * t[m];
        wt2 += w[m] * t[m] * t[m];
      }
      const double mt = wt / n_used;
      const double vt = wt2 / n_used - mt * mt;
      const double r = vt > 1e-6 ? ft / (n_used * std::sqrt(vt)) : -1.0;
      scores_[static_cast<std::size_t>(k)] = r;
      return r;
    }
    float a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0;
    int m = 0;
    for (; m + 8 <= mask_n_; m += 8) {
      a0 += f[m] * t[m];
      a1 += f[m + 1] * t[m + 1];
      a2 += f[m + 2] * t[m + 2];
      a3 += f[m + 3] * t[m + 3];
      a4 += f[m + 4] * t[m + 4];
      a5 += f[m + 5] * t[m + 5];
      a6 += f[m + 6] * t[m + 6];
      a7 += f[m + 7] * t[m + 7];
    }
    for (; m < mask_n_; ++m) a0 += f[m] * t[m];
    const double r = static_cast<double>((a0 + a1) + (a2 + a3) + (a4 + a5) + (a6 + a7)) / mask_n_;
    scores_[static_cast<std::size_t>(k)] = r;
    return r;
  };
  const int coarse = std::max(1, static_cast<int>(std::lround(coarse_step_deg_ / angle_step_deg_)));
  int best_k = 0;
  double best = -2;
  if (near) {
    best_k = static_cast<int>(std::lround(cand.angle_rad * n_angles_ / (2 * kPi)));
    best = score_at(best_k);
  } else {
    for (int k = 0; k < n_angles_; k += coarse) {
      const double r = score_at(k);
      if (r > best) {
        best = r;
        best_k = k;
      }
    }
    // Hopeless candidates (ground texture) stop after the coarse pass.
    if (best < min_score_ - 0.25) {
      cand.score = best;
      return;
    }
  }
  const int centre_k = best_k;
  const int reach = near ? 3 : coarse;
  for (int d = -reach + 1; d < reach; ++d) {
    if (d == 0) continue;
    const double r = score_at(centre_k + d);
    if (r > best) {
      best = r;
      best_k = centre_k + d;
    }
  }
  const double sm = score_at(best_k - 1), sp = score_at(best_k + 1);
  const double denom = sm - 2 * best + sp;
  const double delta = denom < 0 ? std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5) : 0.0;
  cand.angle_rad = wrap_pi((best_k + delta) * 2 * kPi / n_angles_);
  cand.score = std::min(1.0, best - 0.25 * (sm - sp) * delta);
}

}  // namespace tvp::detector::internal
