// Steps 5–7 (README): candidate verification. Geometric prefilters on the components,
// then the deepest are refined, correlated and checked, with retries for marginal scores
// (the seed's size, locally soft-binarised samples, the shadow-band path) and the
// homography fallback for strongly oblique views; when nothing verifies, the same from
// the white margin's outline (a shadow band joining the arrow to dark ground).
#include <algorithm>
#include <cmath>
#include <numbers>

#include "detector_internal.hpp"

namespace tvp::detector::internal {
namespace {

// Bright seeds (verify_bright_components): smallest target seeded from its white margin,
// px (below it the margin is 1–2 px wide and blur merges it with the ground), and the
// largest side ratio of an outline still taken for the square extent (a band along one
// side can shave a third off it).
constexpr double kBrightMinSizePx = 16.0;
constexpr double kBrightMaxAspect = 1.5;
// Accepted share of the outline's hull the white margin fills, relative to its share of a
// clean target (see verify_bright_components).
constexpr double kBrightFillLow = 0.7, kBrightFillHigh = 1.15;
// Two bright pieces (a band across the whole target cuts its margin in two): the pieces
// tried (brightest first), the smallest piece relative to the bright seeds' smallest
// target, the widest gap between their boxes (a share of the pair's box: the band) and
// the largest ratio of their mean brightness above the threshold (both are the same lit white).
constexpr int kPairPieces = 12;
constexpr double kPairMinPiece = 0.4, kPairMaxGap = 0.3, kPairMaxDepthRatio = 2.5;

/// refine: the darkness-mass refinement's centre and side; keep: the seed's (an outline
/// fit), with only the levels and the nest from the refinement.
enum class Seed : std::uint8_t { refine, keep };

/// The pose (centre, rotation, size) that maximises the correlation sampled by mode
/// (clipped, band_masked), from cand's: a 3×3 search of the centre, with the step halved
/// once the best point lies inside, each point's score at its best rotation near the
/// current one, then the size. Sets cand's pose and its score in that mode; stops at the
/// start when that score is kClipHopelessStart below min_score.
void refine_pose(VerifyContext& ctx, Candidate& cand, Samples mode);

/// Refines, correlates (with the retries for marginal scores and the homography
/// fallback) and appends one candidate to ctx.verified unless it duplicates one there.
/// c_fallback/s_fallback stand in when the refinement fails.
void verify_seed(VerifyContext& ctx, const Eigen::Vector2d& c_seed, double s0, const Eigen::Vector2d& c_fallback,
                 double s_fallback, Seed how);

/// Verifies the outline of bright component a (and b too when b ≥ 0) as a target's
/// extent, when it is about square, in [s_lo, s_hi] and filled like a white margin.
void verify_outline(VerifyContext& ctx, Segmenter& seg, int a, int b, double s_lo, double s_hi);

/// When no single bright component verified: pairs of them (a band across the whole
/// target cuts its white margin in two), each pair's union by verify_outline.
void verify_bright_pairs(VerifyContext& ctx, Segmenter& seg, double s_lo, double s_hi);

}  // namespace

// Geometric prefilters on the decimated components, then refinement, correlation and
// checks; verified candidates are appended to ctx.verified (duplicates of earlier ones skipped).
void verify_components(VerifyContext& ctx, const cv::Rect& region, int dec, double s_lo, double s_hi) {
  const cv::Mat& grey = ctx.grey;
  const DetectorParams& p = ctx.p;
  const Segmenter& seg = ctx.seg;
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
    // When the darkness mass fails (it assumes one white level over the target; a shadow
    // edge across it breaks that): the binary component (decimated, or the full-resolution
    // seed), whose threshold follows the shadow.
    Eigen::Vector2d c_fb = c_seed;
    double s_fb = s0;
    if (s0 >= p.full_res_seed_below_px) {
      const double ca = static_cast<double>(c.area);
      c_fb = Eigen::Vector2d(region.x + static_cast<double>(c.sx) / ca * dec + 0.5 * (dec - 1),
                             region.y + static_cast<double>(c.sy) / ca * dec + 0.5 * (dec - 1));
      s_fb = std::sqrt(ca / target::kDarkAreaFraction) * dec + dec;
    }
    verify_seed(ctx, c_seed, s0, c_fb, s_fb, Seed::refine);
  }

  ctx.timings.match_ms += ms_since(t_match);
}

void verify_bright_components(VerifyContext& ctx, Segmenter& seg, double s_lo, double s_hi) {
  // A shadow band a few pixels wide across the white margin that runs on over ground as
  // dark as the arrow (dusk, a dark apron) joins the arrow to the ground: the dark
  // component is no longer target-shaped and the prefilters drop it (issue 10: 0 of 300
  // frames at dusk). The white margin is still one bright blob, or two with the smaller
  // cut off, and its outline is the target's extent. The same verification decides, so
  // nothing is accepted that a dark seed would not be.
  const DetectorParams& p = ctx.p;
  const int dec = seg.decimation();
  const auto t_match = Clock::now();
  int n_cand = 0;
  for (int i = 0; i < seg.component_count(); ++i) {
    const Component& c = seg.component(i);
    const int bw = c.x1 - c.x0 + 1, bh = c.y1 - c.y0 + 1;
    // A square's box is s·(|cos θ| + |sin θ|): s … √2·s.
    const double box = std::max(bw, bh) * dec;
    if (box < std::max(p.min_size_px, kBrightMinSizePx) || box / std::numbers::sqrt2 > 1.3 * p.max_size_px) continue;
    if (box < s_lo || box / std::numbers::sqrt2 > s_hi) continue;
    if (static_cast<double>(std::max(bw, bh) + 1) > p.max_aspect * (std::min(bw, bh) + 1)) continue;
    if (static_cast<double>(c.depth) < p.min_depth_dn * static_cast<double>(c.area)) continue;
    // A uniform white patch fills its box; the target's margin has the arrow as a hole.
    const double fill = static_cast<double>(c.area) / (static_cast<double>(bw) * bh);
    if (fill > p.max_fill) continue;
    ctx.cand_idx[static_cast<std::size_t>(n_cand++)] = i;
  }
  ctx.timings.candidates += n_cand;
  const int n_eval = std::min(n_cand, p.max_candidates);
  std::partial_sort(ctx.cand_idx.begin(), ctx.cand_idx.begin() + n_eval, ctx.cand_idx.begin() + n_cand,
                    [&](int a, int b) {
                      const Component& ca = seg.component(a);
                      const Component& cb = seg.component(b);
                      return ca.depth * cb.area > cb.depth * ca.area;  // brightest first
                    });
  for (int q = 0; q < n_eval; ++q) verify_outline(ctx, seg, ctx.cand_idx[static_cast<std::size_t>(q)], -1, s_lo, s_hi);
  if (ctx.n_verified == 0) verify_bright_pairs(ctx, seg, s_lo, s_hi);
  ctx.timings.match_ms += ms_since(t_match);
}

namespace {

void verify_outline(VerifyContext& ctx, Segmenter& seg, int a, int b, double s_lo, double s_hi) {
  Eigen::Vector2d centre;
  double side = 0, fill = 0;
  if (!seg.enclosing_square(a, b, kBrightMaxAspect, centre, side, fill)) return;
  if (side < s_lo || side > s_hi) return;
  // The margin fills 1 − kDarkAreaFraction (0.76) of the extent; a band takes up to a
  // fifth of that, decimation and blur add a little. Solid white (roofs, signs) fills ~1.
  const double white_share = 1.0 - target::kDarkAreaFraction;
  if (fill < kBrightFillLow * white_share || fill > kBrightFillHigh * white_share) return;
  // The darkness mass usually sharpens the outline's estimate; a dark apron pulls it off
  // the target, and then the outline's own is tried.
  const int before = ctx.n_verified;
  verify_seed(ctx, centre, side, centre, side, Seed::refine);
  if (ctx.n_verified == before) verify_seed(ctx, centre, side, centre, side, Seed::keep);
}

void verify_bright_pairs(VerifyContext& ctx, Segmenter& seg, double s_lo, double s_hi) {
  // A band across the whole target (a pole's shadow at dusk, dark enough that the white
  // under it falls below the threshold) cuts the white margin into two pieces, each half
  // a square with half the arrow as a notch: neither outline is square. Their union's is.
  // Pieces: bright components that could be part of a target in the size range; pairs:
  // boxes at most a band apart, of about the same brightness, together about square.
  const DetectorParams& p = ctx.p;
  const int dec = seg.decimation();
  const double piece_min = kPairMinPiece * std::max(p.min_size_px, kBrightMinSizePx);
  int n_pieces = 0;
  for (int i = 0; i < seg.component_count(); ++i) {
    const Component& c = seg.component(i);
    const double box = std::max(c.x1 - c.x0 + 1, c.y1 - c.y0 + 1) * dec;
    if (box < piece_min || box / std::numbers::sqrt2 > std::min(s_hi, 1.3 * p.max_size_px)) continue;
    if (c.area < 6 || static_cast<double>(c.depth) < p.min_depth_dn * static_cast<double>(c.area)) continue;
    ctx.cand_idx[static_cast<std::size_t>(n_pieces++)] = i;
  }
  const int n_eval = std::min(n_pieces, kPairPieces);
  std::partial_sort(ctx.cand_idx.begin(), ctx.cand_idx.begin() + n_eval, ctx.cand_idx.begin() + n_pieces,
                    [&](int a, int b) {
                      const Component& ca = seg.component(a);
                      const Component& cb = seg.component(b);
                      return ca.depth * cb.area > cb.depth * ca.area;  // brightest first
                    });
  for (int qa = 0; qa < n_eval; ++qa) {
    const int ia = ctx.cand_idx[static_cast<std::size_t>(qa)];
    const Component& a = seg.component(ia);
    for (int qb = qa + 1; qb < n_eval; ++qb) {
      const int ib = ctx.cand_idx[static_cast<std::size_t>(qb)];
      const Component& b = seg.component(ib);
      // Decimated px: the pair's box, and the gap between the two boxes along each axis.
      const int ux = std::max(a.x1, b.x1) - std::min(a.x0, b.x0) + 1;
      const int uy = std::max(a.y1, b.y1) - std::min(a.y0, b.y0) + 1;
      if (std::max(ux, uy) > kBrightMaxAspect * std::min(ux, uy)) continue;
      const int gap = std::max({a.x0 - b.x1, b.x0 - a.x1, a.y0 - b.y1, b.y0 - a.y1, 0});
      if (gap > kPairMaxGap * std::max(ux, uy) + 1) continue;
      // Mean brightness above the threshold, DN (depth/area), within a factor of each other.
      const double ma = static_cast<double>(a.depth) / static_cast<double>(a.area);
      const double mb = static_cast<double>(b.depth) / static_cast<double>(b.area);
      if (std::max(ma, mb) > kPairMaxDepthRatio * std::min(ma, mb)) continue;
      verify_outline(ctx, seg, ia, ib, s_lo, s_hi);
    }
  }
}

void verify_seed(VerifyContext& ctx, const Eigen::Vector2d& c_seed, double s0, const Eigen::Vector2d& c_fallback,
                 double s_fallback, Seed how) {
  const cv::Mat& grey = ctx.grey;
  const DetectorParams& p = ctx.p;
  const target::TargetSpec& spec = ctx.spec;
  const Segmenter& seg = ctx.seg;
  const int width = grey.cols, height = grey.rows;
  {
    Candidate cand;
    const bool ok_refine = refine_candidate(grey, p, spec, c_seed, s0, cand);
    if (ok_refine && how == Seed::keep) {
      cand.centre_px = c_seed;  // the levels and the nest from the refinement, not its pose
      cand.size_px = s0;
    }
    if (!ok_refine) {
      if (!(cand.white - cand.black >= p.min_target_contrast_dn)) return;
      cand.centre_px = c_fallback;
      cand.size_px = s_fallback;
      const double rd = kDiscRadius * cand.size_px;
      if (cand.centre_px.x() - rd < 0 || cand.centre_px.y() - rd < 0 || cand.centre_px.x() + rd > width - 1 ||
          cand.centre_px.y() + rd > height - 1) {
        return;
      }
    }
    for (int v = 0; v < ctx.n_verified; ++v) {
      const Candidate& o = ctx.verified[static_cast<std::size_t>(v)];
      if ((o.centre_px - cand.centre_px).norm() < 0.1 * cand.size_px &&
          std::abs(std::log(o.size_px / cand.size_px)) < 0.2) {
        return;
      }
    }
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
    // A shadow band over part of a small target (a mast, the tether) pulls the centre and
    // size estimates and with them the rotation (a 0.3-px shift turns a 17-px arrow's
    // best rotation by ~3°); the score shows it. The clipped correlation does not see a
    // band up to 1 − kClipLevel dark: refine the pose by it, and take that centre and
    // rotation when its score gains kClipGainPose, the size only when it gains
    // kClipGainSize (a clean but blurred target gains less, and the clipped templates
    // model its blur, and so its scale, less well than the raw ones). From kClipHopeless below
    // min_score (a band can take a small target's score there, where only the perspective
    // fallback below would pass it, its edges pulled by the band); it passes when the
    // clipped score reaches min_score.
    bool clipped_pose = false;
    if (cand.score >= p.min_score - kClipHopeless && cand.size_px < kClipMaxSizePx &&
        cand.score < clean_score(cand.size_px) - kClipDeficit) {
      Candidate alt = cand;
      refine_pose(ctx, alt, Samples::clipped);
      if (alt.score >= cand.score + kClipGainPose && alt.score >= p.min_score) {
        if (alt.score < cand.score + kClipGainSize) alt.size_px = cand.size_px;
        cand = alt;
        clipped_pose = true;
      }
    }
    // A band dark enough to read as black (a pole's shadow at dusk, 80–90 % dark) takes
    // its strip's share out of eq. 2–4 in every mode above, pulls the centre (1–2 px on a
    // 110-px target) and, through the edges it covers, the homography. When the template's
    // white that reads dark lies along one strip, correlate without the strip and refine
    // the pose so (the strip moves with the centre: a few px leave it on the band).
    if (!shadowed && !clipped_pose && cand.size_px >= kShadowMinSizePx && cand.score >= p.min_score - kBandHopeless &&
        cand.score < clean_score(cand.size_px) - kBandDeficit && ctx.bank.mask_band(grey, cand)) {
      Candidate best;
      best.score = -1;
      for (const double s_try : {cand.size_px, s0}) {
        Candidate a = cand;
        a.size_px = s_try;
        ctx.bank.correlate(grey, seg, a, Samples::band_masked);
        if (a.score > best.score) best = a;
      }
      if (best.score >= p.min_score) refine_pose(ctx, best, Samples::band_masked);
      if (best.score >= p.min_score + kBandExtraScore && best.score >= cand.score + kBandGain) {
        best.nest_visible = nest_visible(grey, spec, best.centre_px, best.size_px, best.white, best.black);
        cand = best;
        shadowed = true;
      }
    }
    if (cand.score < p.min_score) {
      // Strongly oblique views (near the image border at low height) are projective
      // enough that a rigid template fails: fit the homography from the edges anyway and
      // verify through it.
      if (cand.score < p.min_score - 0.2 || cand.size_px < p.homography_min_px) return;
      Candidate alt = cand;
      if (!refine_homography(grey, p.edge_samples, alt)) return;
      alt.score = ctx.bank.correlate_homography(grey, alt);
      if (alt.score < p.min_score) return;
      cand = alt;
    } else if (p.homography_min_px > 0 && cand.size_px >= p.homography_min_px && !shadowed && !clipped_pose) {
      // (Not under a shadow band: the level crossings along the edges it covers would
      // land on the band's border and bias the lines.)
      refine_homography(grey, p.edge_samples, cand);
    }
    if (ctx.n_verified < static_cast<int>(ctx.verified.size())) ctx.verified[static_cast<std::size_t>(ctx.n_verified++)] = cand;
  }
}

void refine_pose(VerifyContext& ctx, Candidate& cand, Samples mode) {
  const Segmenter& seg = ctx.seg;
  const cv::Mat& grey = ctx.grey;
  ctx.bank.correlate(grey, seg, cand, mode);
  // Ground blobs in the marginal range gain nothing from clipping: stop before the search.
  if (cand.score < ctx.p.min_score - kClipHopelessStart) return;
  const auto score_at = [&](Candidate t, const Eigen::Vector2d& shift, double scale) {
    t.centre_px += shift;
    t.size_px *= scale;
    ctx.bank.correlate(grey, seg, t, mode, true);
    return t;
  };
  // Vertex of the parabola through (−1, a), (0, b), (+1, c), within ±1.
  const auto vertex = [](double a, double b, double c) {
    const double curv = a - 2 * b + c;
    return curv < 0 ? std::clamp(0.5 * (a - c) / curv, -1.0, 1.0) : (c > a ? 1.0 : -1.0);
  };
  // Steps of the centre (px) and the size (fraction): kept while the best point lies at
  // the edge of the searched square (the seed can be a pixel off), halved once inside.
  double step = std::max(0.15, 0.02 * cand.size_px), size_step = 0.04;
  const double size0 = cand.size_px;
  const double last_step = std::max(0.03, 0.0025 * cand.size_px);
  for (int it = 0; it < 8 && step >= last_step; ++it) {
    double sc[3][3];
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        sc[a][b] = (a == 1 && b == 1) ? cand.score
                                      : score_at(cand, Eigen::Vector2d((b - 1) * step, (a - 1) * step), 1.0).score;
      }
    }
    const double vx = vertex(sc[1][0], sc[1][1], sc[1][2]), vy = vertex(sc[0][1], sc[1][1], sc[2][1]);
    Candidate t = score_at(cand, Eigen::Vector2d(vx * step, vy * step), 1.0);
    if (t.score >= cand.score) cand = t;
    if (std::max(std::abs(vx), std::abs(vy)) < 1.0) step *= 0.5;
    if (size0 < kClipMinSizeSearchPx) continue;
    const double lo = score_at(cand, Eigen::Vector2d::Zero(), 1.0 - size_step).score;
    const double hi = score_at(cand, Eigen::Vector2d::Zero(), 1.0 + size_step).score;
    const double vs = vertex(lo, cand.score, hi);
    t = score_at(cand, Eigen::Vector2d::Zero(), 1.0 + size_step * vs);
    if (t.score >= cand.score) cand = t;
    if (std::abs(vs) < 1.0 || std::abs(cand.size_px / size0 - 1.0) > kClipMaxSizeChange) size_step *= 0.5;
  }
}

}  // namespace

}  // namespace tvp::detector::internal
