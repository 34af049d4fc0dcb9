#pragma once
// The cooperative target (paper §1.2, §3.2): one definition from which the print files,
// the renderer (tvp::sim) and the detector's template bank are all derived.
//
// Design (rationale in src/target/README.md): each target is a white square (its "extent")
// holding one black arrow pointing to the pattern's "up". The small target is the same
// design, scaled, nested at the big target's centre inside the arrow's dark body, same
// orientation. The arrow's dark area has its centroid exactly at the square's centre, so
// a darkness-weighted centroid is an unbiased centre estimate at any rotation.
//
// Target axes: origin at the big target's centre, x to the pattern's right, y towards the
// arrow ("up"), metres, on the target plane.

#include <opencv2/core/mat.hpp>

#include "tvp/core/fix.hpp"
#include "tvp/core/params.hpp"

namespace tvp::target {

struct TargetSpec {             // from config [target]
  double big_size_m = 3.0;      ///< printed side of the big target's square extent, metres
  double small_size_m = 0.16;   ///< printed side of the small target nested at the centre, metres
};

/// The [target] keys (key = field name) and their allowed values.
template <class V>
void visit_params(V& v, TargetSpec& t) {
  v.number("big_size_m", t.big_size_m, above(0.0));
  v.number("small_size_m", t.small_size_m, above(0.0));  // and nested: validate()
}

/// Throws tvp::ParamError naming the [target] key when the sizes are not positive, or the
/// small target does not fit inside the big arrow's central dark area (small_size_m must
/// be <= kMaxNestedRatio * big_size_m).
void validate(const TargetSpec& spec);

/// Side of the square extent of one target, metres (0 for TargetKind::none).
double side_m(const TargetSpec& spec, TargetKind which) noexcept;

// --- The unit pattern: coordinates in units of the target's side, extent [-0.5, 0.5]². ---

/// Half side of the arrow's bounding square, in units of the target side. The white
/// margin (0.5 − kArrowHalf = 0.12) separates the arrow from the ground after binarisation.
inline constexpr double kArrowHalf = 0.38;
/// The arrow head is the triangle apex (0, a), base corners (±a, 0); the shaft is the
/// rectangle |x| <= a/3, −a <= y <= 0. With shaft half-width a/3 the dark area's centroid
/// is exactly (0, 0): head moment a²·a/3 = shaft moment (2a/3·a)·a/2.
inline constexpr double kShaftHalfWidth = kArrowHalf / 3.0;
/// Dark area of the arrow, in units of side²: a² + (2a/3)·a = 5a²/3.
inline constexpr double kDarkAreaFraction = 5.0 * kArrowHalf * kArrowHalf / 3.0;
/// Largest small/big side ratio: the small target's extent (half side r/2) must leave a
/// dark ring of at least 0.05 side inside the shaft (half width a/3 = 0.127).
inline constexpr double kMaxNestedRatio = 0.15;

/// True where the unit pattern is black (inside the arrow); (u, v) in side units, v up.
bool unit_arrow_dark(double u, double v) noexcept;

/// Reflectance of the printed pattern at target-plane point (x_m, y_m) in TARGET axes.
/// Returns 0 (black) .. 1 (white); outside the big target's extent returns −1
/// (= "not target, use ground"). Includes the nested small target.
double reflectance(const TargetSpec& spec, double x_m, double y_m) noexcept;

/// Raster of a target (big includes the nested small one) at n_px × n_px, CV_8UC1,
/// white = 255, black = 0, covering exactly the target's full extent, "up" = image up.
/// Each pixel is the mean of supersample² point samples. Throws std::invalid_argument
/// for n_px < 1, supersample < 1 or which == none.
cv::Mat render_pattern(const TargetSpec& spec, TargetKind which, int n_px, int supersample = 4);

}  // namespace tvp::target
