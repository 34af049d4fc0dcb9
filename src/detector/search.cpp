// Step 1 (README): the search region and the tracking state (§3.2.4–3.2.5). Full frame
// until a lock; then a tracking region around the constant-velocity prediction, at a
// decimation that keeps the work per frame roughly independent of the target's size; after
// a loss a growing region, until it covers the frame.
#include <algorithm>
#include <cmath>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

SearchPlan plan_search(TrackState& st, bool use_small, const DetectorParams& p, double ratio_bs, int width, int height,
                       std::size_t dec_capacity) {
  SearchPlan plan;
  plan.region = cv::Rect(0, 0, width, height);
  plan.decimation = p.decimate;
  SearchMode& mode = plan.mode;
  cv::Rect& region = plan.region;
  int& dec = plan.decimation;
  bool small_pass = false;
  double s_track = 0;  // predicted big side
  double s_roi_track = 0;
  bool want_small_too = false;
  if (st.locked) {
    const double s_big = st.last_kind == TargetKind::big ? st.last_size_px : st.last_size_px * ratio_bs;
    const double s_small = s_big / ratio_bs;
    const Eigen::Vector2d c = st.last_centre_px + st.velocity_px;
    // Keep the small target resolvable whenever the next frame may switch to it: the big
    // one near the border, or the eq. 6 ratio above the lower threshold.
    const bool big_fits = extent_inside(c, s_big, st.last_angle_rad, 0.0, width, height);
    const bool big_near_border =
        !extent_inside(c, 1.1 * s_big, st.last_angle_rad, 2.0 * st.velocity_px.norm() + 4.0, width, height);
    const bool near_switch = st.last_ratio > p.thresh_val_px2_per_m * (1 - p.switch_hysteresis);
    const double s_roi = (use_small || !big_fits) ? s_small : s_big;
    const double s_dec = s_roi;
    s_track = s_big;
    s_roi_track = s_roi;
    want_small_too = s_roi == s_big && (big_near_border || near_switch);
    // While tracking the big one, search the small one's neighbourhood too, at the small
    // one's decimation (it sits at the big one's centre).
    small_pass = s_roi == s_big && (big_near_border || near_switch) && st.frames_since_found == 0;
    double side = p.track_roi_scale * s_roi + 2.0 * p.track_motion_gain * st.velocity_px.norm() + 8.0;
    mode = SearchMode::tracking;
    if (st.frames_since_found > 0) {
      mode = SearchMode::growing;
      side *= std::pow(p.grow_factor, st.frames_since_found);
    }
    if (side >= 2.0 * std::max(width, height)) {
      st.locked = false;  // the region has grown to the whole frame: back to full search
      mode = SearchMode::full;
    } else {
      const int x0 = static_cast<int>(std::floor(c.x() - 0.5 * side));
      const int y0 = static_cast<int>(std::floor(c.y() - 0.5 * side));
      const int sd = static_cast<int>(std::ceil(side));
      region = cv::Rect(x0, y0, sd, sd) & cv::Rect(0, 0, width, height);
      dec = 1;
      while (dec * 2 <= p.max_track_decimate && s_dec / (dec * 2) >= p.track_min_dec_px) dec *= 2;
      const double cap = static_cast<double>(dec_capacity);
      while (static_cast<double>(region.width / dec + 1) * (region.height / dec + 1) > cap) dec *= 2;
      if (region.width < 4 * dec || region.height < 4 * dec) {
        region = cv::Rect(0, 0, width, height);
        dec = p.decimate;
        mode = SearchMode::full;
        st.locked = false;
      }
    }
  }
  if (small_pass && mode == SearchMode::tracking) {
    const double s_small =
        (st.last_kind == TargetKind::big ? st.last_size_px : st.last_size_px * ratio_bs) / ratio_bs;
    const Eigen::Vector2d c = st.last_centre_px + st.velocity_px;
    const double side = p.track_roi_scale * s_small + 2.0 * p.track_motion_gain * st.velocity_px.norm() + 8.0;
    plan.small_region =
        cv::Rect(static_cast<int>(std::floor(c.x() - 0.5 * side)), static_cast<int>(std::floor(c.y() - 0.5 * side)),
                 static_cast<int>(std::ceil(side)), static_cast<int>(std::ceil(side))) &
        cv::Rect(0, 0, width, height);
    int small_dec = 1;
    while (small_dec * 2 <= p.max_track_decimate && s_small / (small_dec * 2) >= p.track_min_dec_px) small_dec *= 2;
    plan.small_decimation = small_dec;
    const cv::Rect& sr = plan.small_region;
    small_pass = sr.width >= 4 * small_dec && sr.height >= 4 * small_dec &&
                 static_cast<double>(sr.width / small_dec + 1) * (sr.height / small_dec + 1) <=
                     static_cast<double>(dec_capacity);
  } else {
    small_pass = false;
  }
  plan.small_pass = small_pass;
  plan.big_side_px = s_track;
  if (mode == SearchMode::tracking) {
    // Tracking: only components near the predicted size of the target(s) searched; the
    // big region also holds the small one, kept when a switch may be near and the
    // separate small pass is not run.
    const bool small_in_main = want_small_too && !small_pass;
    const double lo_target = (s_roi_track == s_track && !small_in_main) ? s_track : s_track / ratio_bs;
    plan.size_lo_px = lo_target / p.track_size_tolerance;
    plan.size_hi_px = s_roi_track * p.track_size_tolerance;
  }
  return plan;
}

void update_track(TrackState& st, const Candidate* chosen, TargetKind kind) noexcept {
  if (chosen == nullptr) {
    st.last_found = false;
    if (st.locked) ++st.frames_since_found;
    return;
  }
  if (st.last_found && st.last_kind == kind) {
    st.velocity_px = chosen->centre_px - st.last_centre_px;
  } else if (st.last_found && st.last_kind != TargetKind::none) {
    st.velocity_px.setZero();
  }
  if (!st.last_found) st.velocity_px.setZero();
  st.last_centre_px = chosen->centre_px;
  st.last_size_px = chosen->size_px;
  st.last_angle_rad = chosen->angle_rad;
  st.last_kind = kind;
  st.last_white_dn = chosen->white;
  st.last_black_dn = chosen->black;
  st.locked = true;
  st.last_found = true;
  st.frames_since_found = 0;
}

}  // namespace tvp::detector::internal
