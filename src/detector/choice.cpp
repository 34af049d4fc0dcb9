// Steps 8–9 (README): which target each verified candidate is, the eq. 6 switch with
// hysteresis, and the border fallback.
#include <algorithm>
#include <cmath>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

bool corners_inside(const Candidate& cand, double margin_px, int width, int height) noexcept {
  if (!cand.has_corners) return extent_inside(cand.centre_px, cand.size_px, cand.angle_rad, margin_px, width, height);
  for (const auto& q : cand.corners) {
    if (q.x() < margin_px || q.y() < margin_px || q.x() > width - 1 - margin_px || q.y() > height - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

TargetChoice choose_target(const Candidate* verified, int n_verified, const DetectorParams& p,
                           const target::TargetSpec& spec, double height_hint_m, const TrackState& track,
                           TargetSwitch& sw, int width, int height) noexcept {
  const double ratio_bs = spec.big_size_m / spec.small_size_m;
  const bool have_h = height_hint_m > 0 && p.fx_px > 0;

  // ---- classification: which target is each verified candidate ----
  int best_big = -1, best_small = -1;
  for (int v = 0; v < n_verified; ++v) {
    const Candidate& cd = verified[v];
    TargetKind kind = TargetKind::big;
    if (have_h) {
      const double lb = std::abs(std::log(cd.size_px * height_hint_m / (p.fx_px * spec.big_size_m)));
      const double ls = std::abs(std::log(cd.size_px * height_hint_m / (p.fx_px * spec.small_size_m)));
      if (p.size_height_tolerance > 0 && std::min(lb, ls) > std::log(p.size_height_tolerance)) continue;
      kind = lb <= ls ? TargetKind::big : TargetKind::small;
    } else if (cd.nest_visible) {
      kind = TargetKind::big;
    } else if (cd.size_px * spec.small_size_m / spec.big_size_m >= 4.0) {
      kind = TargetKind::small;  // the nest would be visible if this were the big target
    } else {
      // Concentric partner ~B/S times larger → this is the small one.
      for (int o = 0; o < n_verified; ++o) {
        const Candidate& oc = verified[o];
        if (o != v && (oc.centre_px - cd.centre_px).norm() < 0.1 * oc.size_px &&
            std::abs(std::log(oc.size_px / (cd.size_px * ratio_bs))) < 0.4) {
          kind = TargetKind::small;
        }
      }
      if (kind == TargetKind::big && track.locked && track.last_size_px > 0) {
        const double pb = track.last_kind == TargetKind::big ? track.last_size_px : track.last_size_px * ratio_bs;
        if (std::abs(std::log(cd.size_px / (pb / ratio_bs))) < std::abs(std::log(cd.size_px / pb))) {
          kind = TargetKind::small;
        }
      }
    }
    int& slot = kind == TargetKind::big ? best_big : best_small;
    if (slot < 0 || cd.score > verified[slot].score) slot = v;
  }
  // Prefer a small detection concentric with the chosen big one.
  if (best_big >= 0 && best_small >= 0) {
    const Candidate& b = verified[best_big];
    for (int v = 0; v < n_verified; ++v) {
      const Candidate& cd = verified[v];
      if (v != best_big && (cd.centre_px - b.centre_px).norm() < 0.1 * b.size_px &&
          std::abs(std::log(b.size_px / (cd.size_px * ratio_bs))) < 0.4) {
        best_small = v;
        break;
      }
    }
  }

  // ---- eq. 6 switching with hysteresis, border fallback ----
  TargetChoice out;
  double s_big_est = 0;
  Eigen::Vector2d c_big_est = Eigen::Vector2d::Zero();
  if (best_big >= 0) {
    s_big_est = verified[best_big].size_px;
    c_big_est = verified[best_big].centre_px;
  } else if (best_small >= 0) {
    s_big_est = verified[best_small].size_px * ratio_bs;
    c_big_est = verified[best_small].centre_px;
  }
  if (s_big_est > 0) {
    const double h = have_h ? height_hint_m : p.fx_px * spec.big_size_m / s_big_est;
    const double ratio = s_big_est * s_big_est / h;
    out.switch_ratio = ratio;
    sw.update(ratio, p.thresh_val_px2_per_m, p.switch_hysteresis);
    const double ang = best_big >= 0 ? verified[best_big].angle_rad : verified[best_small].angle_rad;
    out.big_cut_by_border = best_big >= 0 ? !corners_inside(verified[best_big], p.border_margin_px, width, height)
                                          : !extent_inside(c_big_est, s_big_est, ang, p.border_margin_px, width, height);
  }
  const bool want_small = sw.use_small() || out.big_cut_by_border;
  if (want_small && best_small >= 0) {
    out.chosen = best_small;
    out.kind = TargetKind::small;
  } else if (best_big >= 0) {
    out.chosen = best_big;
    out.kind = TargetKind::big;
  } else if (best_small >= 0) {
    out.chosen = best_small;
    out.kind = TargetKind::small;
  }
  return out;
}

}  // namespace tvp::detector::internal
