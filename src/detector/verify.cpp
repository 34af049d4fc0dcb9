// Steps 5–7 (README): candidate verification. Geometric prefilters on the components,
// then the deepest are refined, correlated and checked, with retries for marginal scores
// (the seed's size, locally soft-binarised samples, the shadow-band path) and the
// homography fallback for strongly oblique views.
#include <algorithm>
#include <cmath>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

// Geometric prefilters on the decimated components, then refinement, correlation and
// checks; verified candidates are appended to ctx.verified (duplicates of earlier ones skipped).
void verify_components(VerifyContext& ctx, const cv::Rect& region, int dec, double s_lo, double s_hi) {
  const cv::Mat& grey = ctx.grey;
  const DetectorParams& p = ctx.p;
  const target::TargetSpec& spec = ctx.spec;
  const Segmenter& seg = ctx.seg;
  const int width = grey.cols, height = grey.rows;
  const auto t_match = Clock::now();
  int n_cand = 0;
  for (int i = 0; i < seg.component_count(); ++i) {
    const Component& c = seg.component(i);
    const int bw = c.x1 - c.x0 + 1, bh = c.y1 - c.y0 + 1;
    const double s_est = ((std::max(bw, bh) + 1) * dec + dec) * kBboxToSide;
    if (s_est < 0.7 * p.min_size_px || s_est > 1.3 * p.max_size_px) continue;
    if (s_est < s_lo || s_est > s_hi) continue;
    // Shape tests only where the decimated blob has a shape: a 10–15 px arrow erodes to a
    // sliver of a few decimated pixels.
    if (std::max(bw, bh) >= 6 && static_cast<double>(std::max(bw, bh) + 1) > p.max_aspect * (std::min(bw, bh) + 1)) {
      continue;
    }
    if (static_cast<double>(c.depth) < p.min_depth_dn * static_cast<double>(c.area)) continue;
    if (c.area >= 12) {
      const double fill = static_cast<double>(c.area) / (static_cast<double>(bw) * bh);
      if (fill < p.min_fill || fill > p.max_fill) continue;
    }
    ctx.cand_idx[static_cast<std::size_t>(n_cand++)] = i;
  }
  ctx.timings.candidates += n_cand;
  const int n_eval = std::min(n_cand, p.max_candidates);
  std::partial_sort(ctx.cand_idx.begin(), ctx.cand_idx.begin() + n_eval, ctx.cand_idx.begin() + n_cand,
                    [&](int a, int b) {
                      const Component& ca = seg.component(a);
                      const Component& cb = seg.component(b);
                      return ca.depth * cb.area > cb.depth * ca.area;  // mean depth, deepest first
                    });
  for (int q = 0; q < n_eval; ++q) {
    const Component& c = seg.component(ctx.cand_idx[static_cast<std::size_t>(q)]);
    const int bw = c.x1 - c.x0 + 1, bh = c.y1 - c.y0 + 1;
    const Eigen::Vector2d c0(region.x + 0.5 * (c.x0 + c.x1) * dec + 0.5 * (dec - 1),
                             region.y + 0.5 * (c.y0 + c.y1) * dec + 0.5 * (dec - 1));
    // Max-decimation erodes the dark arrow by about dec/2 per side: add it back.
    double s0 = ((std::max(bw, bh) + 1) * dec + dec) * kBboxToSide;
    Eigen::Vector2d c_seed = c0;
    if (s0 < p.full_res_seed_below_px && !ctx.seeder.seed(grey, c.thr, c_seed, s0)) continue;
    Candidate cand;
    const bool ok_refine = refine_candidate(grey, p, spec, c_seed, s0, cand);
    if (!ok_refine) {
      // The darkness mass assumes one white level over the target; a shadow edge across
      // it breaks that. Fall back to the binary component (decimated, or the full-
      // resolution seed), whose threshold follows the shadow.
      if (!(cand.white - cand.black >= p.min_target_contrast_dn)) continue;
      if (s0 < p.full_res_seed_below_px) {
        cand.centre_px = c_seed;
        cand.size_px = s0;
      } else {
        const double ca = static_cast<double>(c.area);
        cand.centre_px = Eigen::Vector2d(region.x + static_cast<double>(c.sx) / ca * dec + 0.5 * (dec - 1),
                                         region.y + static_cast<double>(c.sy) / ca * dec + 0.5 * (dec - 1));
        cand.size_px = std::sqrt(ca / target::kDarkAreaFraction) * dec + dec;
      }
      const double rd = kDiscRadius * cand.size_px;
      if (cand.centre_px.x() - rd < 0 || cand.centre_px.y() - rd < 0 || cand.centre_px.x() + rd > width - 1 ||
          cand.centre_px.y() + rd > height - 1) {
        continue;
      }
    }
    bool dup = false;
    for (int v = 0; v < ctx.n_verified; ++v) {
      const Candidate& o = ctx.verified[static_cast<std::size_t>(v)];
      if ((o.centre_px - cand.centre_px).norm() < 0.1 * cand.size_px &&
          std::abs(std::log(o.size_px / cand.size_px)) < 0.2) {
        dup = true;
      }
    }
    if (dup) continue;
    ctx.bank.correlate(grey, seg, cand, ok_refine ? Samples::raw : Samples::local_levels);
    bool shadowed = false;  // verified by the shadow-robust correlation
    if (cand.score < p.min_score + 0.05 && cand.score > p.min_score - 0.2) {
      // Blur and ground near the margin bias the mass-based size, uneven light the
      // normalisation: a marginal score is retried at the seed's size and with local
      // levels before the candidate is given up.
      const double s_ref = cand.size_px;
      Candidate best = cand;
      // A shadow band (mast, tether, antenna) across the target darkens a strip of the
      // white margin to a level between black and white: it pulls the darkness-weighted
      // centre towards itself (2–4 px on a 50-px target) and the correlation's angle with
      // it (4–5°), and mostly drops the score below min_score. The centre of the clearly
      // dark pixels alone is not pulled: when it differs from the mass centre (on a clean
      // target both agree to ~0.1 px), correlate there without the in-between samples
      // first; when nothing else passes, too. Not below kShadowMinSizePx, where blur
      // leaves few samples clearly black or white.
      Candidate core = cand;
      double s_core = 0;
      const bool have_core = s_ref >= kShadowMinSizePx && dark_core_centre(grey, p, core, s_core);
      const bool band_signalled =
          have_core && (core.centre_px - cand.centre_px).norm() > kShadowCentreShift * s_ref + 0.5;
      const auto try_shadow = [&]() {
        for (const double s_try : {s_ref, s0, s_core}) {
          Candidate a = core;
          a.size_px = s_try;
          ctx.bank.correlate(grey, seg, a, Samples::shadow_robust);
          if (a.score >= p.min_score && a.score > best.score) {
            best = a;
            shadowed = true;
          }
          if (a.score < p.min_score - kShadowHopeless) break;
        }
        if (shadowed) best.nest_visible = nest_visible(grey, spec, best.centre_px, best.size_px, best.white, best.black);
      };
      if (band_signalled) try_shadow();
      if (!shadowed) {
        for (const Samples mode : {Samples::raw, Samples::local_levels}) {
          for (const double s_try : {s_ref, s0}) {
            if (mode == Samples::raw && s_try == s_ref) continue;
            Candidate alt = cand;
            alt.size_px = s_try;
            ctx.bank.correlate(grey, seg, alt, mode);
            if (alt.score > best.score) best = alt;
          }
        }
        // Below ~16 px a blurred white margin never reaches the white level (the small
        // target nested in the big arrow is bordered by black), which shrinks the mass-
        // based size: try larger sizes too.
        if (s_ref < 16.0) {
          for (const double f : {1.15, 1.3}) {
            Candidate alt = cand;
            alt.size_px = f * s_ref;
            ctx.bank.correlate(grey, seg, alt, Samples::raw);
            if (alt.score > best.score) best = alt;
          }
        }
        if (have_core && !band_signalled && best.score < p.min_score) try_shadow();
      }
      cand = best;
    }
    if (cand.score < p.min_score) {
      // Strongly oblique views (near the image border at low height) are projective
      // enough that a rigid template fails: fit the homography from the edges anyway and
      // verify through it.
      if (cand.score < p.min_score - 0.2 || cand.size_px < p.homography_min_px) continue;
      Candidate alt = cand;
      if (!refine_homography(grey, p.edge_samples, alt)) continue;
      alt.score = ctx.bank.correlate_homography(grey, alt);
      if (alt.score < p.min_score) continue;
      cand = alt;
    } else if (p.homography_min_px > 0 && cand.size_px >= p.homography_min_px && !shadowed) {
      // (Not under a shadow band: the level crossings along the edges it covers would
      // land on the band's border and bias the lines.)
      refine_homography(grey, p.edge_samples, cand);
    }
    if (ctx.n_verified < static_cast<int>(ctx.verified.size())) ctx.verified[static_cast<std::size_t>(ctx.n_verified++)] = cand;
  }

  ctx.timings.match_ms += ms_since(t_match);
}

}  // namespace tvp::detector::internal
