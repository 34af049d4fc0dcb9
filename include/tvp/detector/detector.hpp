#pragma once
// Target detector (paper §3.2): binarise → segment → normalised correlation against a
// rotated template bank, with search modes (§3.2.4–3.2.5) and big/small switching (eq. 6).
// Pure library: OpenCV core (cv::Mat as the frame container; imgproc only to blur the
// templates in the constructor) and Eigen. All buffers are allocated in the constructor;
// detect() does not touch the heap. Not thread-safe: one Detector per camera thread.
// Design rationale and measured figures: src/detector/README.md.

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/core/params.hpp"
#include "tvp/target/target.hpp"

namespace tvp::detector {

/// How the binarisation threshold is chosen (eq. 1, "from the surroundings").
enum class ThresholdMode : std::uint8_t {
  /// Per-tile threshold = min + threshold_fraction·(max − min) over the smallest
  /// neighbourhood (of reach_tiles) whose contrast reaches min_contrast_dn. Follows
  /// shadows and gain changes; uniform areas far from any edge are "not dark".
  adaptive = 0,
  /// One Otsu threshold for the whole search region: cheapest, fails under shadows.
  otsu = 1,
  /// While tracking, the midpoint of the locked target's measured white and black levels
  /// (the search region is small then, so one value fits); adaptive before the lock and
  /// while growing after a loss. A sudden gain change or a shadow edge across the target
  /// loses the lock for a frame (then adaptive re-acquires it).
  learned = 2,
};
inline constexpr Choice<ThresholdMode> kThresholdModes[] = {
    {"adaptive", ThresholdMode::adaptive}, {"otsu", ThresholdMode::otsu}, {"learned", ThresholdMode::learned}};

struct DetectorParams {
  // ---- binarisation ----
  ThresholdMode threshold_mode = ThresholdMode::adaptive;
  /// Full-frame segmentation runs on a 2×2-max-decimated image (factor, 1/2/4/8; at 4
  /// and 8 the max is taken over a sparse 2×2 subset of each block).
  /// Max-decimation erodes dark areas, so the white margin that isolates the arrow
  /// survives down to 10-px targets; 2 = 4× fewer pixels to label. 1 = slowest, finds
  /// smaller targets; 4 loses targets below ~20 px.
  int decimate = 2;
  /// Side of a threshold tile, decimated pixels. Smaller = follows shadow edges more
  /// closely but costs more and is noisier.
  int tile_px = 8;
  /// Neighbourhood radii (tiles) tried in order for the threshold; the first whose
  /// max−min reaches min_contrast_dn is used. The largest must exceed the depth of the
  /// biggest target's uniform black interior (~0.17 of its side) in tiles.
  std::array<int, 3> reach_tiles = {1, 3, 9};
  /// Minimum local contrast (DN) for a threshold to exist. Lower = finds fainter targets
  /// and labels more ground texture (more candidates, more time).
  int min_contrast_dn = 24;
  /// Where the threshold sits between the neighbourhood's darkest and brightest value
  /// (0.5 = midpoint). Lower keeps only clearly dark pixels: the black arrow stays dark,
  /// ground texture mostly does not (far fewer components), and a target half in shadow
  /// keeps its shadowed white margin light. Too low erodes blurred small targets.
  double threshold_fraction = 0.35;
  /// A pixel is dark when it is at least this far below its threshold, DN. Larger =
  /// fewer ground-texture components to label and a safer white margin; too large
  /// erodes low-contrast targets.
  int dark_margin_dn = 6;

  // ---- segmentation prefilters ----
  /// Smallest / largest apparent target side searched, pixels. max 0 = frame height.
  double min_size_px = 8.0;
  double max_size_px = 0.0;
  /// Bounding-box aspect of a dark component (long/short). The arrow is <= 1.3 at any
  /// rotation; perspective and blur widen it.
  double max_aspect = 2.2;
  /// Dark area / bounding-box area. The arrow is 0.42 (axis-aligned) … 0.61 (45°).
  double min_fill = 0.22;
  double max_fill = 0.90;
  /// Mean depth of a component below its threshold, DN. The arrow is about
  /// threshold_fraction (0.35) of the target's white−black difference below it; ground
  /// texture mostly a few DN. Higher = fewer candidates on textured ground, but loses
  /// low-contrast (dusk, shadowed, hazy) targets: 12 lost big targets whose white was
  /// 30–35 DN at dusk (contrast ~28 DN, depth ~10 DN); 8 finds them with no detection on
  /// 1000 target-free frames and +0.1–0.5 % instructions (src/detector/README.md).
  double min_depth_dn = 8.0;
  /// At most this many components (deepest first) are matched per frame; bounds the
  /// time on heavily textured ground.
  int max_candidates = 32;

  // ---- matching (eq. 2–4) ----
  /// Template side, pixels. 32 keeps a 10-px target's shape and costs ~700 MACs per
  /// rotation; larger improves angle precision on big targets at linear cost.
  int template_px = 32;
  /// Angular resolution of the template bank, degrees; the peak is refined by a parabola
  /// through the neighbouring rotations.
  double angle_step_deg = 1.0;
  /// First pass over 360° uses every coarse_step_deg; then the bank around the best.
  /// Larger = faster, but a too coarse pass can miss the true peak (>= 10° is risky).
  double coarse_step_deg = 5.0;
  /// Gaussian blur of the templates, template pixels: matches the blur of resampled
  /// small targets; 0 = sharp templates (higher scores on large targets only).
  double template_blur_px = 0.7;
  /// Minimum normalised correlation [−1, 1] for a detection. Lower = more detections of
  /// blurred/tilted targets, but ground markings get closer (see README figures).
  double min_score = 0.88;
  /// Minimum white−black difference (DN) measured on the candidate.
  int min_target_contrast_dn = 24;
  /// Candidates whose decimated estimate is below this side (px) are re-segmented at full
  /// resolution (flood fill in a small window) before refinement: decimation erodes them
  /// too much to trust their size. Larger = more robust sizes, slightly more time.
  double full_res_seed_below_px = 48.0;
  /// Targets at least this large (px) get a perspective refinement: sub-pixel points on
  /// the arrow's 7 edges, line fits, vertices, homography; centre = H(0,0) and angle =
  /// H's image of the arrow axis at the centre. Needed under tilt, where the dark mass
  /// centroid drifts from the projected centre (grows with size × tilt) and a rigid
  /// template cannot follow the shear. 0 disables.
  double homography_min_px = 10.0;
  /// Edge samples per arrow edge for the perspective refinement.
  int edge_samples = 10;
  /// Centre/size refinement passes (darkness-weighted centroid over the target disc).
  int refine_iterations = 3;

  // ---- search modes (§3.2.4–3.2.5) ----
  /// Tracking region side = track_roi_scale × predicted target side + motion allowance.
  double track_roi_scale = 2.0;
  /// Motion allowance = track_motion_gain × |predicted motion per frame| on each side, px.
  double track_motion_gain = 2.0;
  /// In tracking, decimate so that the target spans at least this many decimated pixels;
  /// keeps the work per frame roughly constant whatever the target's size.
  int track_min_dec_px = 24;
  int max_track_decimate = 8;
  /// In tracking, only components whose estimated side is within this factor of the
  /// predicted side are matched (ground texture of other sizes is skipped).
  double track_size_tolerance = 2.0;
  /// After a loss the region side is multiplied by this per frame until it covers the frame.
  double grow_factor = 2.0;

  // ---- big/small switching (eq. 6) ----
  /// Focal length, pixels, to compare sizes with height_hint_m; set from the camera model.
  double fx_px = 1371.02;
  /// eq. 6: ratio = big target's pixel area / height (px²/m). Above thresh_val the small
  /// target is used. 80 000 ≈ 6 m with the default camera and a 3 m big target.
  double thresh_val_px2_per_m = 80000.0;
  /// Hysteresis, fraction of thresh_val: switch to small above (1+h)·thresh_val, back to
  /// big below (1−h)·thresh_val. Prevents flapping with a noisy height.
  double switch_hysteresis = 0.3;
  /// A detection whose size disagrees with fx·side/height_hint by more than this factor
  /// for both targets is rejected (consistency check); 0 disables.
  double size_height_tolerance = 2.5;
  /// A dark component this close to the image border (px) counts as cut by the border.
  double border_margin_px = 1.0;
};

/// The [detector] keys (key = field name) and their allowed values; fx_px is not a key (it
/// comes from the camera). validate() and the configuration both use this list.
template <class V>
void visit_params(V& v, DetectorParams& p) {
  v.choice("threshold_mode", p.threshold_mode, kThresholdModes);
  v.integer("decimate", p.decimate, IntRange{1, 8});  // and a power of two: validate()
  v.integer("tile_px", p.tile_px, IntRange{2, 64});
  v.int_array("reach_tiles", p.reach_tiles, IntRange{1, 64});
  v.integer("min_contrast_dn", p.min_contrast_dn, IntRange{1, 255});
  v.number("threshold_fraction", p.threshold_fraction, Range{0.05, 0.95, true, true});
  v.integer("dark_margin_dn", p.dark_margin_dn, IntRange{0, 255});
  v.number("min_size_px", p.min_size_px, at_least(4.0));
  v.number("max_size_px", p.max_size_px, at_least(0.0));
  v.number("max_aspect", p.max_aspect, at_least(1.0));
  v.number("min_fill", p.min_fill, between(0.0, 1.0));  // below max_fill: validate()
  v.number("max_fill", p.max_fill, between(0.0, 1.0));
  v.number("min_depth_dn", p.min_depth_dn, between(0.0, 255.0));
  v.integer("max_candidates", p.max_candidates, IntRange{1, 1024});
  v.integer("template_px", p.template_px, IntRange{8, 128});
  v.number("angle_step_deg", p.angle_step_deg, Range{0.05, 30.0, true, false});
  v.number("coarse_step_deg", p.coarse_step_deg, Range{0.05, 45.0, true, false});  // >= angle_step_deg
  v.number("template_blur_px", p.template_blur_px, at_least(0.0));
  v.number("min_score", p.min_score, Range{0.0, 1.0, true, true});
  v.integer("min_target_contrast_dn", p.min_target_contrast_dn, IntRange{0, 255});
  v.number("full_res_seed_below_px", p.full_res_seed_below_px, at_least(0.0));
  v.number("homography_min_px", p.homography_min_px, at_least(0.0));
  v.integer("edge_samples", p.edge_samples, IntRange{1, 1000});
  v.integer("refine_iterations", p.refine_iterations, IntRange{1, 10});
  v.number("track_roi_scale", p.track_roi_scale, at_least(1.0));
  v.number("track_motion_gain", p.track_motion_gain, at_least(0.0));
  v.integer("track_min_dec_px", p.track_min_dec_px, IntRange{8, 10000});
  v.integer("max_track_decimate", p.max_track_decimate, IntRange{1, 16});
  v.number("track_size_tolerance", p.track_size_tolerance, at_least(1.0));
  v.number("grow_factor", p.grow_factor, above(1.0));
  v.number("thresh_val_px2_per_m", p.thresh_val_px2_per_m, above(0.0));
  v.number("switch_hysteresis", p.switch_hysteresis, Range{0.0, 1.0, false, true});
  v.number("size_height_tolerance", p.size_height_tolerance, at_least(0.0));
  v.number("border_margin_px", p.border_margin_px, at_least(0.0));
}

/// Throws tvp::ParamError naming the key of the first parameter out of range.
void validate(const DetectorParams& params);

struct StageTimings {
  double binarise_ms = 0, segment_ms = 0, match_ms = 0, total_ms = 0;
  int candidates = 0;  ///< components that passed the geometric prefilters
  int matched = 0;     ///< candidates that passed correlation and consistency checks
  int components = 0;  ///< all dark components labelled
  int decimation = 1;  ///< decimation factor used this frame
};

/// The correlation score of a clean, sharp target of this apparent side: 0.98–1.0 on the
/// renderer, a little less below ~16 px where blur takes the white margin's contrast. How
/// far a detection falls below it measures what is wrong with the view (a shadow band
/// over the target, a worn print, ground in the disc): the detector refines such poses
/// by the clipped correlation, the pipeline widens the heading's σ by it.
inline double clean_score(double size_px) noexcept {
  return size_px > 0 ? std::min(0.99, 0.995 - 0.18 / size_px) : 0.99;
}

struct Detection {
  bool found = false;
  TargetKind target = TargetKind::none;  ///< which target this result is
  SearchMode mode = SearchMode::full;    ///< mode used for THIS frame
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  ///< sub-pixel centre, distorted px
  /// Direction of the target's "up" arrow in the image, from image up (−v) towards image
  /// right (+u), (−π, π].
  double angle_rad = 0;
  double size_px = 0;   ///< apparent side of the detected target's square extent, px
  double score = 0;     ///< normalised correlation [−1, 1] (clipped, when the clipped correlation refined the pose)
  double area_px2 = 0;  ///< apparent area of the detected target's extent, px² (size²)
  /// eq. 6 ratio used this frame: the big target's pixel area / height, px²/m (0 = unknown).
  double switch_ratio = 0;
  /// The big target's square extent (measured, or predicted from the small one) is not
  /// entirely inside the image: the small target is then preferred.
  bool big_cut_by_border = false;
  double white_dn = 0, black_dn = 0;  ///< levels measured on the target
  cv::Rect search_region;             ///< region searched this frame (empty: frame not accepted)
  /// false: the frame was not one detect() accepts (accepts()); nothing was searched.
  bool frame_ok = true;
  StageTimings timings;
};

class Detector {
 public:
  /// Throws tvp::ParamError (a std::invalid_argument) naming the parameter when a value is
  /// out of range (validate()), std::invalid_argument for a frame smaller than 16×16 px.
  Detector(const target::TargetSpec& spec, const DetectorParams& params, int width_px, int height_px);
  ~Detector();
  Detector(const Detector& other);
  Detector& operator=(const Detector& other);
  Detector(Detector&& other) noexcept;
  Detector& operator=(Detector&& other) noexcept;

  /// Whether detect() can search this frame: CV_8UC1 of the constructor's size. Check it
  /// once where frames enter (the capture or the file reader), not per frame.
  bool accepts(const cv::Mat& grey) const noexcept;

  /// Never fails: a frame it does not accept gives found = false, frame_ok = false (and
  /// counts as a frame without the target for the tracking state). height_hint_m: current
  /// height above the target (<= 0: unknown), used for the big/small choice (eq. 6) and the
  /// size consistency check. No heap allocation.
  const Detection& detect(const cv::Mat& grey, double height_hint_m) noexcept;
  void reset();  ///< forget the lock and the big/small state

  const DetectorParams& params() const noexcept;
  /// Template k of the bank (rotation k·angle_step_deg) as an 8-bit image, grey outside
  /// the correlation mask; for documentation (tvp-target) and tests.
  cv::Mat template_image(int k) const;
  int template_count() const noexcept;

 private:
  struct Impl;  // src/detector/detector.cpp; the steps in src/detector/detector_internal.hpp
  std::unique_ptr<Impl> impl_;
};

}  // namespace tvp::detector
