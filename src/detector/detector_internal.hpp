#pragma once
// The detector's steps behind the Detector façade (include/tvp/detector/detector.hpp),
// in the order of src/detector/README.md:
//
//   search.cpp        1    search region and tracking state (§3.2.4–3.2.5)
//   segmentation.cpp  2–3  max-decimation, tile thresholds (eq. 1), dark runs, union-find,
//                          components; the full-resolution seed of small candidates
//   refine.cpp        4    centre and size: darkness-weighted disc centroid, the nest,
//                          the dark core (shadow band)
//   templates.cpp     5    the rotated template bank and the normalised correlation (eq. 2–4)
//   homography.cpp    7    the perspective refinement: edge points, line fits, vertices,
//                          normalised DLT
//   verify.cpp        5–7  candidate verification: prefilters, refinement, correlation with
//                          its retries (size, local levels, shadow band), homography fallback
//   choice.cpp        8–9  which target each candidate is, the eq. 6 switch with hysteresis,
//                          the border fallback
//   detector.cpp           the façade: buffers, detect() calling the steps in order
//
// Internal: only the detector's sources and its unit tests include this header. Every
// buffer is sized in a constructor; nothing here allocates per frame.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "tvp/detector/detector.hpp"

namespace tvp::detector::internal {

using Clock = std::chrono::steady_clock;
inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

inline constexpr double kPi = std::numbers::pi;

// Radius (units of the target side) of the disc over which centre, size and correlation
// are measured. The arrow reaches 0.40 (shaft corners), the extent 0.5 (edge midpoints):
// 0.44 keeps the disc on the white margin under blur and ±30° tilt.
inline constexpr double kDiscRadius = 0.44;
// Outer radius of the correlation mask, units of the side (inside the extent).
inline constexpr double kMaskOuter = 0.46;
// Largest side/decimated-bbox ratio of the arrow: its bounding box is 0.76 of the side
// axis-aligned and 0.63 at 45°; 0.70 is the middle, refinement fixes the rest.
inline constexpr double kBboxToSide = 1.0 / 0.70;
// Flood-fill window side for full-resolution seeding, px (covers 1.5× a 48-px target at
// the default full_res_seed_below_px; larger seeds are clipped to it).
inline constexpr int kSeedWindow = 160;
// Step of the centroid pass for large targets: about this many samples across the side.
inline constexpr double kRefineSamplesAcross = 120.0;
// Shadow-robust correlation: samples within this fraction of the contrast of neither the
// black nor the white level are left out (a 50 % shadow puts the white margin at ~0.45 of
// the contrast, its black arrow stays black) ...
inline constexpr double kShadowLevelFraction = 0.3;
// ... as long as at least this fraction of the mask remains.
inline constexpr double kShadowMinKept = 0.6;
// Smallest side (px) for the shadow-band path, and the centre shift (fraction of the side,
// plus 0.5 px) between the mass centre and the dark-core centre that signals a band.
inline constexpr double kShadowMinSizePx = 24.0;
inline constexpr double kShadowCentreShift = 0.015;
// A first shadow-robust score this far below min_score ends the path (ground blobs;
// the full frame's time): under a 50 % band the big target scored 0.96–0.98 there on the
// replayed shadow landing (46–480 px).
inline constexpr double kShadowHopeless = 0.1;
// Clipped correlation (Samples::clipped): image and templates are clipped at this share
// of the contrast above black, so a white margin shadowed by up to 1 − kClipLevel reads
// as lit white and only the lower half of each edge's ramp carries the pose.
inline constexpr double kClipLevel = 0.5;
// Band-masked correlation (Samples::band_masked, TemplateBank::mask_band): a template-
// white sample reading below kBandDarkLevel of the contrast lies under the band; the band
// is taken when such samples are between kBandMinShare and kBandMaxShare of the template's
// white ones and lie along a strip at most kBandMaxWidth wide (side units; a pole's shadow
// is a few px, ≲ 0.15 of a 60-px target) that crosses at least kBandMinSpan of the disc,
// inside which (without its margins) at least kBandMinInside of the template's white reads
// dark (under a band: 0.72–1.0; dark ground texture and dark squares that scored near
// min_score: 0.10–0.35). Tried for candidates from kShadowMinSizePx up whose
// score is at most kBandHopeless below min_score and kBandDeficit below a clean target's;
// taken at kBandExtraScore above min_score (the strip is three more free parameters: under
// a band the rest scored 0.925–0.984, target-free candidates that reached min_score
// 0.881–0.903) and kBandGain above the score with the strip.
inline constexpr double kBandDarkLevel = 0.4;
inline constexpr double kBandMinShare = 0.015, kBandMaxShare = 0.35;
inline constexpr double kBandMaxWidth = 0.3;
inline constexpr double kBandMinSpan = 0.5;
inline constexpr double kBandMinInside = 0.6;
inline constexpr double kBandHopeless = 0.12;
inline constexpr double kBandExtraScore = 0.03;
inline constexpr double kBandDeficit = 0.01;
inline constexpr double kBandGain = 0.02;
// Pose refinement by the clipped correlation (refine_pose, Samples::clipped): for candidates whose
// score falls more than kClipDeficit below a clean target's (detector::clean_score),
// below kClipMaxSizePx (larger ones have the shadow-band path and the homography) and no
// more than kClipHopeless below min_score ...
inline constexpr double kClipDeficit = 0.004;
inline constexpr double kClipMaxSizePx = 64.0;
inline constexpr double kClipHopeless = 0.1;
// ... and the search stops when the clipped score at the starting pose is this far below
// min_score.
inline constexpr double kClipHopelessStart = 0.05;
// The clipped centre and rotation are taken when their score exceeds the raw one by
// kClipGainPose (under a band: +0.009–0.12; a clean target blurred by a climb: at most
// +0.004), the clipped size only beyond kClipGainSize ...
inline constexpr double kClipGainPose = 0.006;
inline constexpr double kClipGainSize = 0.02;
// ... and its size moves by at most about this share of the seed's.
inline constexpr double kClipMaxSizeChange = 0.06;
// Below this side (px) the size is left alone: blur as wide as the white margin makes the
// clipped templates' scale unreliable (a 12-px target with 3 px of blur shrank by 16 %).
inline constexpr double kClipMinSizeSearchPx = 16.0;

// ---- pixel access (used by every step) ------------------------------------------------

/// Grey level at a sub-pixel point by bilinear interpolation, the point clamped into the
/// image. grey: CV_8UC1.
inline double sample_bilinear(const cv::Mat& grey, double x, double y) noexcept {
  x = std::clamp(x, 0.0, grey.cols - 1.001);
  y = std::clamp(y, 0.0, grey.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = grey.ptr<std::uint8_t>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

/// The disc of radius rd (px) around c lies inside a width × height image.
inline bool disc_inside(const Eigen::Vector2d& c, double rd, int width, int height) noexcept {
  return c.x() - rd >= 0 && c.y() - rd >= 0 && c.x() + rd <= width - 1 && c.y() + rd <= height - 1;
}

/// Visits the pixels of the disc of radius rd around c on a grid of step st, row by row:
/// row_fn(y, row pointer, x_lo, x_hi) for every non-empty row span (x_hi inclusive). The
/// disc must be inside the image (disc_inside).
template <class RowFn>
void for_each_disc_row(const cv::Mat& grey, const Eigen::Vector2d& c, double rd, int st, RowFn&& row_fn) {
  const int y_lo = static_cast<int>(std::ceil(c.y() - rd)), y_hi = static_cast<int>(std::floor(c.y() + rd));
  for (int y = y_lo; y <= y_hi; y += st) {
    const double dy = y - c.y();
    const double hc = std::sqrt(std::max(0.0, rd * rd - dy * dy));
    const int x_lo = static_cast<int>(std::ceil(c.x() - hc)), x_hi = static_cast<int>(std::floor(c.x() + hc));
    if (x_hi < x_lo) continue;
    row_fn(y, grey.ptr<std::uint8_t>(y), x_lo, x_hi);
  }
}

/// Whether a square of side s centred at c, rotated by angle, lies inside a width × height
/// image with margin_px to spare.
inline bool extent_inside(const Eigen::Vector2d& c, double s, double angle, double margin_px, int width,
                          int height) noexcept {
  const double h = 0.5 * s * (std::abs(std::cos(angle)) + std::abs(std::sin(angle))) + margin_px;
  return c.x() - h >= 0 && c.y() - h >= 0 && c.x() + h <= width - 1 && c.y() + h <= height - 1;
}

/// A verified (or being verified) target hypothesis.
struct Candidate {
  Eigen::Vector2d centre_px;
  double size_px = 0, angle_rad = 0, score = 0, white = 0, black = 0;
  bool nest_visible = false;  ///< bright nested square seen at the centre
  bool has_corners = false;   ///< corners (and homography) from the perspective refinement
  /// Unit pattern (side units, y up) → image pixels, when has_corners.
  Eigen::Matrix3d homography = Eigen::Matrix3d::Identity();
  Eigen::Vector2d corners[4];  ///< the extent's corners in the image (homography)
};

/// Whether a candidate's square extent lies inside the image: the homography's corners
/// when the perspective refinement ran, else the rotated square.
bool corners_inside(const Candidate& cand, double margin_px, int width, int height) noexcept;

// ---- step 1: search region and tracking state (search.cpp) ----------------------------

/// What the detector remembers between frames.
struct TrackState {
  bool locked = false;      ///< a target was found recently: track or grow around it
  bool last_found = false;  ///< found in the previous frame
  TargetKind last_kind = TargetKind::none;
  Eigen::Vector2d last_centre_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_px = Eigen::Vector2d::Zero();  ///< centre motion per frame
  double last_size_px = 0;    ///< side of last_kind
  double last_angle_rad = 0;
  double last_ratio = 0;      ///< eq. 6 ratio of the last detection
  double last_white_dn = 0, last_black_dn = 0;
  int frames_since_found = 0;
};

/// Where and how one frame is searched.
struct SearchPlan {
  SearchMode mode = SearchMode::full;
  cv::Rect region;           ///< main pass
  int decimation = 1;
  /// Components of the main pass outside [size_lo_px, size_hi_px] (estimated side) are
  /// skipped: the tracked target's neighbourhood of sizes.
  double size_lo_px = 0, size_hi_px = 1e30;
  double big_side_px = 0;    ///< predicted side of the big target (tracking)
  /// Second pass around the small target at its own decimation.
  bool small_pass = false;
  cv::Rect small_region;
  int small_decimation = 1;
};

/// The plan for the next frame from the tracking state: full frame without a lock, else a
/// tracking (or, after a loss, growing) region around the predicted centre. May drop the
/// lock (state.locked = false) when the region would cover the frame. use_small: the eq. 6
/// state; dec_capacity: the decimated pixels the segmentation buffers hold.
SearchPlan plan_search(TrackState& state, bool use_small, const DetectorParams& p, double big_over_small, int width,
                       int height, std::size_t dec_capacity);

/// After the frame: the chosen candidate (null when none) updates the lock and the
/// constant-velocity prediction.
void update_track(TrackState& state, const Candidate* chosen, TargetKind kind) noexcept;

// ---- steps 2–3: binarisation and segmentation (segmentation.cpp) ----------------------

/// Which pixels the segmenter joins into components: dark (the arrow, the normal pass) or
/// bright (the white margin: the retry when a shadow band joins the arrow to dark ground).
enum class Polarity : std::uint8_t { dark, bright };

/// A connected component (4-connected) of dark (or bright) pixels, decimated coordinates.
struct Component {
  std::int64_t area = 0;
  std::int64_t depth = 0;  ///< Σ (threshold − value), DN; bright: Σ (value − threshold)
  int thr = 0;             ///< binarisation threshold at its first run, DN
  std::int64_t sx = 0, sy = 0;         ///< Σ column, Σ row of its pixels
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< inclusive bounding box
};

/// Max-decimation, tile thresholds, dark runs and their components over a search region.
class Segmenter {
 public:
  Segmenter(const DetectorParams& p, int width_px, int height_px);

  /// Labels the dark components of grey's region roi at decimation dec. Decimated pixel
  /// (xd, yd) covers full-resolution pixels roi.x + xd·dec … + dec − 1. learned_threshold
  /// (DN, >= 0, clamped to [1, 255]) replaces the per-tile thresholds with one value
  /// (threshold_mode learned, while locked); −1 = the mode's own. Adds its time to timings
  /// (binarise_ms, segment_ms, components).
  void run(const cv::Mat& grey, const cv::Rect& roi, int dec, int learned_threshold, StageTimings& timings);
  /// Labels the last run's region again, with the same decimation and thresholds, as
  /// components of the given polarity (bright: at least dark_margin_dn above the threshold).
  void relabel(Polarity polarity, StageTimings& timings);
  /// The region and decimation of the last run.
  const cv::Rect& region() const noexcept { return region_; }
  int decimation() const noexcept { return dec_; }

  /// Smallest-area rectangle round the pixels of component i, and of component i2 too when
  /// i2 ≥ 0 (rotating calipers over their convex hull), full-resolution px: its centre and
  /// mean side, less the max-decimation's dilation of bright areas, and the share of the
  /// convex hull the component(s) fill. False when degenerate or when its sides differ by
  /// more than max_aspect.
  bool enclosing_square(int i, int i2, double max_aspect, Eigen::Vector2d& centre, double& side,
                        double& fill) noexcept;

  int component_count() const noexcept { return n_comps_; }
  const Component& component(int i) const noexcept { return comps_[static_cast<std::size_t>(i)]; }
  /// Decimated pixels the buffers hold (a region is never decimated less than that allows).
  std::size_t capacity() const noexcept { return decimated_.size(); }
  /// The most runs, hence components, one region can have.
  std::size_t max_components() const noexcept { return runs_.size(); }

  /// Binarisation threshold of the tile holding full-resolution point (x, y) of the last
  /// run's region; 0 = none.
  double threshold_at(double x, double y) const noexcept {
    const int T = tile_px_;
    const int tx = std::clamp(static_cast<int>((x - region_.x) / dec_) / T, 0, tiles_w_ - 1);
    const int ty = std::clamp(static_cast<int>((y - region_.y) / dec_) / T, 0, tiles_h_ - 1);
    return tile_threshold_[static_cast<std::size_t>(ty * tiles_w_ + tx)];
  }

 private:
  struct Run {
    std::int32_t row, c0, c1;  // c1 exclusive, decimated coordinates
    std::int32_t depth;        // Σ (threshold − value) over the run, DN
    std::int32_t thr;          // dark threshold at the run's first pixel, DN
  };
  void decimate(const cv::Mat& grey, const cv::Rect& roi, int dec);
  void tile_extremes();
  void tile_thresholds(int learned_threshold);
  void label(Polarity polarity);
  int find(int i) noexcept;

  ThresholdMode mode_;
  int tile_px_;
  std::array<int, 3> reach_tiles_;
  int min_contrast_dn_;
  double threshold_fraction_;
  int dark_margin_dn_;

  // The region being labelled and its decimated copy (row-major, stride dec_w_).
  cv::Rect region_;
  int dec_ = 1, dec_w_ = 0, dec_h_ = 0;
  std::vector<std::uint8_t> decimated_;
  // Tile maps, tiles_w_ × tiles_h_ tiles of tile_px decimated pixels.
  int tiles_w_ = 0, tiles_h_ = 0;
  std::vector<std::uint8_t> tile_min_, tile_max_;    // extremes of each tile
  std::vector<std::uint8_t> reach_min_, reach_max_;  // ... over ±r tiles along the row
  std::vector<std::uint8_t> tile_threshold_;         // 0 = no contrast in reach: nothing dark
  std::vector<std::uint8_t> tile_decided_;           // threshold found at a smaller reach
  // Per-row scratch.
  std::vector<std::uint8_t> column_min_, column_max_;  // vertical extremes over a tile's rows
  std::vector<std::uint8_t> row_threshold_;            // the row's tile thresholds, per pixel
  std::vector<std::uint8_t> row_dark_below_;           // ... minus dark_margin_dn
  std::vector<std::uint8_t> row_dark_;                 // 1 = dark pixel
  // Runs and components.
  std::vector<Run> runs_;
  std::vector<std::int32_t> parent_, row_start_, comp_of_root_;
  std::vector<std::int32_t> run_comp_;  // component of each run
  std::vector<Component> comps_;
  std::vector<Eigen::Vector2d> outline_, hull_;  // enclosing_square(): block corners, hull
  int n_runs_ = 0, n_comps_ = 0;
  bool runs_truncated_ = false;
};

/// Full-resolution re-segmentation of a small candidate (flood fill in a small window).
class Seeder {
 public:
  Seeder();
  /// From the darkest pixel within ±0.2 s of c, the 4-connected pixels below thr inside a
  /// window of 1.6 s; a fill that reaches the window's edge (merged with the ground, or cut
  /// by the image border) fails. On success c and s are the fill's centroid and side.
  bool seed(const cv::Mat& grey, int thr, Eigen::Vector2d& c, double& s) noexcept;

 private:
  std::vector<std::uint8_t> mask_;
  std::vector<std::int32_t> stack_;
};

// ---- step 4: centre and size refinement (refine.cpp) ----------------------------------

/// refine_iterations passes of the darkness-weighted centroid over the disc of radius
/// kDiscRadius·s from (c, s); out gets centre, size, levels and the nest. false when the
/// estimate jumps or leaves the image (out.white/black then keep the first levels, for the
/// binary fallback).
bool refine_candidate(const cv::Mat& grey, const DetectorParams& p, const target::TargetSpec& spec, Eigen::Vector2d c,
                      double s, Candidate& out) noexcept;
/// The big target's nested white square is visible at c (a small target is dark there).
bool nest_visible(const cv::Mat& grey, const target::TargetSpec& spec, const Eigen::Vector2d& c, double s,
                  double white, double black) noexcept;
/// Centre of the clearly dark pixels of the disc (shadow band); core_size_px: the size
/// their area gives. Moves cand.centre_px on success.
bool dark_core_centre(const cv::Mat& grey, const DetectorParams& p, Candidate& cand, double& core_size_px) noexcept;

// ---- step 5: template bank and correlation (templates.cpp) ----------------------------

/// How correlate() samples the disc: raw grey levels; soft-binarised against the tile
/// thresholds (a shadow edge); leaving out samples between the black and white levels
/// (a shadow band that darkens part of the white margin); or clipped at kClipLevel of the
/// contrast and correlated with templates clipped alike (a band over a small target); or
/// leaving out the straight strip TemplateBank::mask_band() found (a band dark enough to
/// read as black).
enum class Samples : std::uint8_t { raw, local_levels, shadow_robust, clipped, band_masked };

class TemplateBank {
 public:
  TemplateBank(const DetectorParams& p, const target::TargetSpec& spec);

  int count() const noexcept { return n_angles_; }
  /// Template k as an 8-bit image, grey outside the mask.
  cv::Mat image(int k) const;

  /// Resamples the candidate's disc to the template grid and correlates it with the bank:
  /// sets cand.score and cand.angle_rad. seg gives the tile thresholds for local_levels.
  /// near: search only the rotations around cand.angle_rad (a pose being refined).
  void correlate(const cv::Mat& grey, const Segmenter& seg, Candidate& cand, Samples mode, bool near = false) noexcept;
  /// Correlation of the unrotated template with the image sampled through the candidate's
  /// homography (an oblique view).
  double correlate_homography(const cv::Mat& grey, const Candidate& cand) noexcept;
  /// A band across the target dark enough to read as black: at cand's pose, the samples
  /// the template has white that read darker than kBandDarkLevel of the contrast. When
  /// they lie along one straight strip (kBandMaxWidth wide at most, crossing kBandMinSpan
  /// of the disc), the strip (in template coordinates) is what Samples::band_masked
  /// leaves out, and true. False (and no strip) when they do not.
  bool mask_band(const cv::Mat& grey, const Candidate& cand) noexcept;

 private:
  int template_px_;
  double angle_step_deg_, coarse_step_deg_, min_score_;
  int n_angles_ = 0, mask_n_ = 0;
  std::vector<float> mask_u_, mask_v_;  // template pixel centres in units of the side
  std::vector<float> bank_;             // n_angles_ × mask_n_ normalised templates
  std::vector<float> bank_clipped_;     // the same, clipped at kClipLevel before normalising
  std::vector<float> sample_;
  std::vector<float> keep_;       // 1 = sample used by the shadow-robust correlation
  std::vector<float> band_keep_;  // 1 = sample outside mask_band()'s strip
  std::vector<double> scores_;
};

// ---- step 7: perspective refinement (homography.cpp) ----------------------------------

/// Total-least-squares line a·x + b·y + c = 0 (a² + b² = 1) through n points; false when
/// they scatter more than 1 px rms off it.
bool fit_line(const double (*pts)[2], int n, Eigen::Vector3d& line) noexcept;
/// A pattern → image homography in the normalised coordinates of the DLT: H maps pattern
/// points (side units, y up) to image points shifted by −mean and scaled by k.
struct NormalisedHomography {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  double k = 1.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  /// Image point of pattern point (X, Y), px.
  Eigen::Vector2d map(double X, double Y) const noexcept;
  /// The same map as one matrix on homogeneous image pixels.
  Eigen::Matrix3d pattern_to_image() const noexcept;
};
/// Homography from 7 pattern points to their image points by the normalised DLT (the
/// image points centred and scaled to unit mean distance, the eigenvector of the smallest
/// eigenvalue of MᵀM). false when the image points coincide.
bool fit_homography(const double (&pattern)[7][2], const Eigen::Vector2d (&image)[7], NormalisedHomography& out) noexcept;
/// From the similarity pose of cand: points on the arrow's 7 edges, line fits, vertices,
/// the homography; sets centre, angle, size, corners and homography. false (cand
/// unchanged) when an edge or the fit is not where the pose predicts.
bool refine_homography(const cv::Mat& grey, int edge_samples, Candidate& cand) noexcept;

// ---- steps 5–7: candidate verification (verify.cpp) -----------------------------------

/// Everything verification reads and writes for one frame.
struct VerifyContext {
  const cv::Mat& grey;
  const DetectorParams& p;
  const target::TargetSpec& spec;
  const Segmenter& seg;
  Seeder& seeder;
  TemplateBank& bank;
  std::vector<std::int32_t>& cand_idx;  // scratch, one per component
  std::vector<Candidate>& verified;     // capacity max_candidates
  int& n_verified;
  StageTimings& timings;
};

/// Prefilters on the segmenter's components (size within [s_lo, s_hi] and the
/// parameters'), then the max_candidates deepest are refined, correlated and checked;
/// verified ones are appended to ctx.verified (duplicates of earlier ones skipped).
void verify_components(VerifyContext& ctx, const cv::Rect& region, int dec, double s_lo, double s_hi);
/// The retry from the white margin on the segmenter's bright components (it must have been
/// relabelled Polarity::bright): squarish blobs with a hole, seeded at their enclosing
/// square and verified like the dark ones. seg is non-const for the outline's scratch.
void verify_bright_components(VerifyContext& ctx, Segmenter& seg, double s_lo, double s_hi);

// ---- steps 8–9: which target, the eq. 6 switch (choice.cpp) ---------------------------

/// The eq. 6 switch with hysteresis: small above (1 + h)·thresh_val, big below (1 − h)·thresh_val.
class TargetSwitch {
 public:
  void reset() noexcept { use_small_ = false; }
  /// ratio: the big target's pixel area / height (px²/m).
  void update(double ratio, double thresh_val_px2_per_m, double hysteresis) noexcept {
    if (!use_small_ && ratio > thresh_val_px2_per_m * (1 + hysteresis)) use_small_ = true;
    if (use_small_ && ratio < thresh_val_px2_per_m * (1 - hysteresis)) use_small_ = false;
  }
  bool use_small() const noexcept { return use_small_; }

 private:
  bool use_small_ = false;
};

/// The frame's result of steps 8–9.
struct TargetChoice {
  int chosen = -1;  ///< index into the verified candidates; −1 = none
  TargetKind kind = TargetKind::none;
  double switch_ratio = 0;  ///< eq. 6 ratio this frame (0 = no target)
  bool big_cut_by_border = false;
};

/// Classifies the verified candidates as big or small (size against the height hint; else
/// the nest, a concentric pair, continuity with the lock), updates the switch with this
/// frame's eq. 6 ratio and chooses the target: the small one when the switch or the
/// border fallback wants it and it was found, else the big one, else whichever was found.
TargetChoice choose_target(const Candidate* verified, int n_verified, const DetectorParams& p,
                           const target::TargetSpec& spec, double height_hint_m, const TrackState& track,
                           TargetSwitch& sw, int width, int height) noexcept;

}  // namespace tvp::detector::internal
