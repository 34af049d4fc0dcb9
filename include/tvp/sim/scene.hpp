#pragma once
// What the renderer draws on the ground plane (NED z = 0, origin at the big target's
// centre): a procedural ground texture, painted shapes (platform, lines, rectangles, an
// "H" helipad), shadows and the cooperative target. All positions are NED metres
// (north, east); albedos are 0 (black) .. 1 (white). Immutable once built; evaluation is
// const and thread-safe.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tvp/target/target.hpp"

namespace tvp::sim {

/// Multi-octave value noise: octave k has wavelength largest_wavelength_m / 2^k and
/// amplitude persistence^k. Octaves finer than the pixel's ground footprint are faded
/// out (band-limited evaluation), which is the correct pixel average of a zero-mean
/// octave and keeps the texture free of aliasing at every height.
struct GroundTexture {
  std::uint64_t seed = 1;
  double mean_albedo = 0.35;
  /// Standard deviation of the full-band texture, albedo units (0 = flat ground).
  double contrast = 0.10;
  double largest_wavelength_m = 64.0;
  int octaves = 15;  ///< 64 m … 3.9 mm: texture down to the 1 m hover's pixel size
  /// Amplitude ratio of consecutive octaves; 0.7 keeps visible fine grain close up
  /// (asphalt, grass) while coarse patches dominate from high up.
  double persistence = 0.7;
};

enum class ShapeKind : std::uint8_t {
  rectangle,  ///< length_m along heading, width_m across
  disk,       ///< radius_m
  ring,       ///< inner_radius_m … radius_m
};

/// A painted (or otherwise uniform) area on the ground.
struct Shape {
  ShapeKind kind = ShapeKind::rectangle;
  Eigen::Vector2d centre_ne_m = Eigen::Vector2d::Zero();
  /// Direction of the rectangle's length axis, NED heading (0 = north, π/2 = east).
  double heading_rad = 0.0;
  double length_m = 1.0, width_m = 1.0;
  double radius_m = 0.5, inner_radius_m = 0.0;
  double albedo = 0.85;
  /// How much of the ground texture's variation shows through (worn paint, concrete).
  double texture_mix = 0.3;
};

/// A shadow: multiplies the light by 1 − darkness inside, with a linear penumbra of
/// penumbra_m across the edge (the sun is not a point).
struct Shadow {
  ShapeKind kind = ShapeKind::rectangle;  ///< rectangle or disk
  Eigen::Vector2d centre_ne_m = Eigen::Vector2d::Zero();
  double heading_rad = 0.0;
  double length_m = 1.0, width_m = 1.0, radius_m = 1.0;
  double darkness = 0.5;
  double penumbra_m = 0.05;
};

/// The cooperative target at the origin, or a test disk, or nothing.
struct TargetPlacement {
  enum class Kind : std::uint8_t { none, pattern, disk };
  Kind kind = Kind::pattern;
  target::TargetSpec spec;
  /// Surveyed NED heading of the pattern's "up" arrow ([survey] heading_deg).
  double heading_rad = 0.0;
  /// Kind::disk: a uniform disk (white_albedo) of this radius, for geometry tests.
  double disk_radius_m = 0.5;
  /// Printed black and white: ink and paper are never 0 and 1.
  double black_albedo = 0.05;
  double white_albedo = 0.85;
};

struct Scene {
  GroundTexture ground;
  TargetPlacement target;
  std::vector<Shape> shapes;    ///< later shapes paint over earlier ones
  std::vector<Shadow> shadows;  ///< multiply, in any order
  /// Albedo seen along rays that do not reach the ground (above the horizon).
  double sky_albedo = 0.9;
};

/// Options for the default scene.
struct SceneOptions {
  std::uint64_t seed = 1;
  bool target_present = true;
  bool distractors = true;  ///< lines, rectangles, H pad, tree shadows
  /// A soft shadow band (a mast's shadow) across part of the target.
  bool shadow_on_target = false;
};

/// The standard test world: textured ground, a 6 m concrete platform under the target,
/// painted lines, target-sized dark and white rectangles, an "H" helipad and tree shadows
/// scattered within ±120 m (never overlapping the target).
Scene make_default_scene(const target::TargetSpec& spec, double target_heading_rad, const SceneOptions& options);

// ---- Evaluation (used by the renderer and by tests) ----

/// Target axes (x right, y along the arrow) of a NED ground point (docs/conventions.md).
Eigen::Vector2d target_axes_from_ne(const Eigen::Vector2d& ne_m, double target_heading_rad) noexcept;
/// NED of a target-axes point: p_NE = x·r + y·u, u = (cos ψ, sin ψ), r = (−sin ψ, cos ψ).
Eigen::Vector2d ne_from_target_axes(const Eigen::Vector2d& xy_m, double target_heading_rad) noexcept;

/// The ground texture with its per-octave tables (rotation, offset, amplitude) computed
/// once. Each octave's lattice is rotated and shifted differently so that no grid axis
/// shows in the sum.
class TextureField {
 public:
  static constexpr int kMaxOctaves = 24;
  explicit TextureField(const GroundTexture& g);
  /// Band-limited albedo at a ground point for a pixel whose ground footprint is
  /// footprint_m across (0 = every octave), clamped to [0, 1].
  double albedo(const Eigen::Vector2d& ne_m, double footprint_m) const noexcept;
  double mean_albedo() const noexcept { return mean_; }
  int octaves() const noexcept { return n_; }

  // The renderer splits the sum: octaves much longer than a pixel vary so slowly along a
  // row that it interpolates them between every few pixels (coarse), the rest it
  // evaluates per pixel (band). albedo = clamp(mean + coarse(k) + band(k)).
  /// Zero-mean sum of octaves [k_begin, n), band-limited for footprint_m.
  double band(const Eigen::Vector2d& ne_m, double footprint_m, int k_begin) const noexcept;
  /// Zero-mean sum of octaves [0, k_end), no band limit (the caller knows they are resolved).
  double coarse(const Eigen::Vector2d& ne_m, int k_end) const noexcept { return range(ne_m, 0, k_end); }
  /// Zero-mean sum of octaves [k_begin, k_end), no band limit.
  double range(const Eigen::Vector2d& ne_m, int k_begin, int k_end) const noexcept;
  /// Number of leading octaves with wavelength >= min_wavelength_m.
  int octaves_longer_than(double min_wavelength_m) const noexcept;

 private:
  struct Octave {
    double cos_a, sin_a;   // lattice rotation
    double off_x, off_y;   // lattice offset, lattice units
    double inv_wavelength; // 1/m
    double wavelength_m;
    double amplitude;      // normalised so the full band has std = contrast
    std::uint32_t key;
  };
  static constexpr int kLatticeTable = 4096;  // random lattice values, 16 KB: stays in L1
  static_assert((kLatticeTable & (kLatticeTable - 1)) == 0, "power of two");
  double octave_value(const Octave& o, const Eigen::Vector2d& ne_m) const noexcept;
  Octave oct_[kMaxOctaves];
  float lattice_[kLatticeTable];
  std::uint16_t perm_[512];
  int n_ = 0;
  double mean_ = 0.0;
};

/// Signed distance (metres, negative inside) from a point to a shape's boundary. Exact
/// for disks and rings; for rectangles it is the Chebyshev-style bound max(|x|−L/2, |y|−W/2),
/// exact inside and a lower bound of the Euclidean distance outside, which is what the
/// renderer's "near an edge" test needs.
double signed_distance(const Shape& s, const Eigen::Vector2d& ne_m) noexcept;
double signed_distance(const Shadow& s, const Eigen::Vector2d& ne_m) noexcept;
/// Signed distance to the target's outline (its square extent, or the disk).
double target_signed_distance(const TargetPlacement& t, const Eigen::Vector2d& ne_m) noexcept;

/// Target albedo at a ground point, or a negative value outside the target.
double target_albedo(const TargetPlacement& t, const Eigen::Vector2d& ne_m) noexcept;
/// Light factor (1 = unshadowed) of all shadows at a point.
double light_factor(const Scene& scene, const Eigen::Vector2d& ne_m) noexcept;
/// Albedo of the scene at a point (target over shapes over ground), shadows excluded;
/// ground_albedo_here is the texture value (computed once per pixel by the renderer).
double surface_albedo(const Scene& scene, const Eigen::Vector2d& ne_m, double ground_albedo_here) noexcept;

/// Ground-plane outline (NED metres) enclosing an object, for image bounding boxes.
std::vector<Eigen::Vector2d> outline_ne(const Shape& s);
std::vector<Eigen::Vector2d> outline_ne(const Shadow& s);
std::vector<Eigen::Vector2d> outline_ne(const TargetPlacement& t);

}  // namespace tvp::sim
