#include "tvp/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tvp/sim/random.hpp"

namespace tvp::sim {

namespace {

// Mean over a cell of the squared value noise with lattice values uniform in [−1, 1]:
// (1/3)·(∫₀¹ (1 − f)² + f² dt)² with the quintic fade f = 6t⁵ − 15t⁴ + 10t³, whose
// integral is 181/231. Used to normalise the octaves so `contrast` is a true std.
constexpr double kValueNoiseVariance = (181.0 / 231.0) * (181.0 / 231.0) / 3.0;

inline double fade(double t) noexcept { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }

inline double smoothstep(double e0, double e1, double x) noexcept {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Shape-local coordinates: along the heading and across it (to the right).
inline Eigen::Vector2d local(const Eigen::Vector2d& ne, const Eigen::Vector2d& centre, double heading) noexcept {
  const Eigen::Vector2d d = ne - centre;
  const double c = std::cos(heading), s = std::sin(heading);
  return {d.x() * c + d.y() * s, -d.x() * s + d.y() * c};
}

double sd_rect(const Eigen::Vector2d& l, double length, double width) noexcept {
  return std::max(std::abs(l.x()) - 0.5 * length, std::abs(l.y()) - 0.5 * width);
}

std::vector<Eigen::Vector2d> rect_outline(const Eigen::Vector2d& c, double heading, double length, double width) {
  const Eigen::Vector2d along(std::cos(heading), std::sin(heading));
  const Eigen::Vector2d across(-std::sin(heading), std::cos(heading));
  const double a = 0.5 * length, b = 0.5 * width;
  return {c + a * along + b * across, c - a * along + b * across, c - a * along - b * across,
          c + a * along - b * across};
}

// The signed-distance helpers take the shape's precomputed cos/sin on the hot path in
// the renderer; here the plain version is fine.
}  // namespace

Eigen::Vector2d target_axes_from_ne(const Eigen::Vector2d& ne, double psi) noexcept {
  const double c = std::cos(psi), s = std::sin(psi);
  // x = p·r with r = (−sin ψ, cos ψ); y = p·u with u = (cos ψ, sin ψ).
  return {-ne.x() * s + ne.y() * c, ne.x() * c + ne.y() * s};
}

Eigen::Vector2d ne_from_target_axes(const Eigen::Vector2d& xy, double psi) noexcept {
  const double c = std::cos(psi), s = std::sin(psi);
  return {xy.x() * -s + xy.y() * c, xy.x() * c + xy.y() * s};
}

TextureField::TextureField(const GroundTexture& g) : mean_(g.mean_albedo) {
  if (g.octaves < 0 || g.octaves > kMaxOctaves)
    throw std::invalid_argument("ground texture: octaves must be 0.." + std::to_string(kMaxOctaves));
  if (!(g.largest_wavelength_m > 0.0)) throw std::invalid_argument("ground texture: largest_wavelength_m must be > 0");
  n_ = g.octaves;
  Rng rng(Rng::derive(g.seed, 0x7e7));
  for (float& v : lattice_) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  // A random permutation of 0..255 (Fisher–Yates), repeated so perm[a + j] needs no mask.
  for (int k = 0; k < 256; ++k) perm_[k] = static_cast<std::uint16_t>(k);
  for (int k = 255; k > 0; --k) std::swap(perm_[k], perm_[static_cast<int>(rng.uniform() * (k + 1))]);
  for (int k = 0; k < 256; ++k) perm_[256 + k] = perm_[k];
  double sum_a2 = 0.0;
  double a = 1.0;
  for (int k = 0; k < n_; ++k) {
    Octave& o = oct_[k];
    const double angle = rng.uniform(0.0, 2.0 * M_PI);
    o.cos_a = std::cos(angle);
    o.sin_a = std::sin(angle);
    o.off_x = rng.uniform(0.0, 1024.0);
    o.off_y = rng.uniform(0.0, 1024.0);
    o.wavelength_m = g.largest_wavelength_m / std::ldexp(1.0, k);
    o.inv_wavelength = 1.0 / o.wavelength_m;
    o.key = static_cast<std::uint32_t>(rng.next_u64() % kLatticeTable);
    o.amplitude = a;
    sum_a2 += a * a;
    a *= g.persistence;
  }
  const double norm = sum_a2 > 0.0 ? g.contrast / std::sqrt(sum_a2 * kValueNoiseVariance) : 0.0;
  for (int k = 0; k < n_; ++k) oct_[k].amplitude *= norm;
}

double TextureField::octave_value(const Octave& o, const Eigen::Vector2d& ne) const noexcept {
  const double x = ne.x() * o.inv_wavelength, y = ne.y() * o.inv_wavelength;
  const double xr = o.cos_a * x - o.sin_a * y + o.off_x;
  const double yr = o.sin_a * x + o.cos_a * y + o.off_y;
  // floor() without a libm call: the lattice coordinates are far inside the int range
  // (|x| < 2^31 lattice cells is 8000 km at the finest octave).
  auto i = static_cast<std::int32_t>(xr), j = static_cast<std::int32_t>(yr);
  i -= xr < i;
  j -= yr < j;
  const double tx = fade(xr - i), ty = fade(yr - j);
  // Perlin's permutation hash: lattice point (i, j) → perm[perm[i] + j], then the octave's
  // key selects one of the value table's entries; period 256 cells, which the per-octave
  // rotation and the sum of octaves hide.
  const std::uint32_t a0 = perm_[i & 255], a1 = perm_[(i + 1) & 255];
  const std::uint32_t jj = static_cast<std::uint32_t>(j) & 255;
  constexpr std::uint32_t mask = kLatticeTable - 1;
  const double v00 = lattice_[(perm_[a0 + jj] + o.key) & mask], v10 = lattice_[(perm_[a1 + jj] + o.key) & mask];
  const double v01 = lattice_[(perm_[a0 + jj + 1] + o.key) & mask];
  const double v11 = lattice_[(perm_[a1 + jj + 1] + o.key) & mask];
  const double a = v00 + tx * (v10 - v00);
  const double b = v01 + tx * (v11 - v01);
  return o.amplitude * (a + ty * (b - a));
}

double TextureField::band(const Eigen::Vector2d& ne, double footprint_m, int k_begin) const noexcept {
  double v = 0.0;
  const double inv_fp = footprint_m > 0.0 ? 1.0 / footprint_m : 0.0;
  for (int k = std::max(k_begin, 0); k < n_; ++k) {
    const Octave& o = oct_[k];
    // An octave is resolved when its wavelength spans >= 3 footprints and averages to its
    // mean (0) below 1.5 footprints (Nyquist: 2); octaves only get finer, so stop there.
    const double w = footprint_m > 0.0 ? smoothstep(1.5, 3.0, o.wavelength_m * inv_fp) : 1.0;
    if (w <= 0.0) break;
    v += w * octave_value(o, ne);
  }
  return v;
}

double TextureField::range(const Eigen::Vector2d& ne, int k_begin, int k_end) const noexcept {
  double v = 0.0;
  for (int k = std::max(k_begin, 0); k < std::min(k_end, n_); ++k) v += octave_value(oct_[k], ne);
  return v;
}

int TextureField::octaves_longer_than(double min_wavelength_m) const noexcept {
  int k = 0;
  while (k < n_ && oct_[k].wavelength_m >= min_wavelength_m) ++k;
  return k;
}

double TextureField::albedo(const Eigen::Vector2d& ne, double footprint_m) const noexcept {
  return std::clamp(mean_ + band(ne, footprint_m, 0), 0.0, 1.0);
}

double signed_distance(const Shape& s, const Eigen::Vector2d& ne) noexcept {
  switch (s.kind) {
    case ShapeKind::rectangle: return sd_rect(local(ne, s.centre_ne_m, s.heading_rad), s.length_m, s.width_m);
    case ShapeKind::disk: return (ne - s.centre_ne_m).norm() - s.radius_m;
    case ShapeKind::ring: {
      const double r = (ne - s.centre_ne_m).norm();
      return std::max(r - s.radius_m, s.inner_radius_m - r);
    }
  }
  return 1e30;
}

double signed_distance(const Shadow& s, const Eigen::Vector2d& ne) noexcept {
  if (s.kind == ShapeKind::rectangle) return sd_rect(local(ne, s.centre_ne_m, s.heading_rad), s.length_m, s.width_m);
  return (ne - s.centre_ne_m).norm() - s.radius_m;
}

double target_signed_distance(const TargetPlacement& t, const Eigen::Vector2d& ne) noexcept {
  switch (t.kind) {
    case TargetPlacement::Kind::none: return 1e30;
    case TargetPlacement::Kind::disk: return ne.norm() - t.disk_radius_m;
    case TargetPlacement::Kind::pattern: {
      const Eigen::Vector2d xy = target_axes_from_ne(ne, t.heading_rad);
      return sd_rect(xy, t.spec.big_size_m, t.spec.big_size_m);
    }
  }
  return 1e30;
}

double target_albedo(const TargetPlacement& t, const Eigen::Vector2d& ne) noexcept {
  switch (t.kind) {
    case TargetPlacement::Kind::none: return -1.0;
    case TargetPlacement::Kind::disk: return ne.squaredNorm() <= t.disk_radius_m * t.disk_radius_m ? t.white_albedo : -1.0;
    case TargetPlacement::Kind::pattern: {
      const Eigen::Vector2d xy = target_axes_from_ne(ne, t.heading_rad);
      const double r = target::reflectance(t.spec, xy.x(), xy.y());
      if (r < 0.0) return -1.0;
      return t.black_albedo + (t.white_albedo - t.black_albedo) * r;
    }
  }
  return -1.0;
}

double light_factor(const Scene& scene, const Eigen::Vector2d& ne) noexcept {
  double f = 1.0;
  for (const Shadow& s : scene.shadows) {
    const double d = signed_distance(s, ne);
    const double cover = s.penumbra_m > 0.0 ? std::clamp(0.5 - d / s.penumbra_m, 0.0, 1.0) : (d <= 0.0 ? 1.0 : 0.0);
    f *= 1.0 - s.darkness * cover;
  }
  return f;
}

double surface_albedo(const Scene& scene, const Eigen::Vector2d& ne, double ground) noexcept {
  const double t = target_albedo(scene.target, ne);
  if (t >= 0.0) return t;
  for (auto it = scene.shapes.rbegin(); it != scene.shapes.rend(); ++it)
    if (signed_distance(*it, ne) <= 0.0)
      return std::clamp(it->albedo + it->texture_mix * (ground - scene.ground.mean_albedo), 0.0, 1.0);
  return ground;
}

std::vector<Eigen::Vector2d> outline_ne(const Shape& s) {
  if (s.kind == ShapeKind::rectangle) return rect_outline(s.centre_ne_m, s.heading_rad, s.length_m, s.width_m);
  return rect_outline(s.centre_ne_m, 0.0, 2.0 * s.radius_m, 2.0 * s.radius_m);
}

std::vector<Eigen::Vector2d> outline_ne(const Shadow& s) {
  // The penumbra reaches half its width beyond the nominal edge.
  const double grow = s.penumbra_m;
  if (s.kind == ShapeKind::rectangle)
    return rect_outline(s.centre_ne_m, s.heading_rad, s.length_m + grow, s.width_m + grow);
  return rect_outline(s.centre_ne_m, 0.0, 2.0 * s.radius_m + grow, 2.0 * s.radius_m + grow);
}

std::vector<Eigen::Vector2d> outline_ne(const TargetPlacement& t) {
  switch (t.kind) {
    case TargetPlacement::Kind::none: return {};
    case TargetPlacement::Kind::disk:
      return rect_outline(Eigen::Vector2d::Zero(), 0.0, 2.0 * t.disk_radius_m, 2.0 * t.disk_radius_m);
    case TargetPlacement::Kind::pattern:
      return rect_outline(Eigen::Vector2d::Zero(), t.heading_rad, t.spec.big_size_m, t.spec.big_size_m);
  }
  return {};
}

Scene make_default_scene(const target::TargetSpec& spec, double target_heading_rad, const SceneOptions& opt) {
  Scene scene;
  scene.ground.seed = Rng::derive(opt.seed, 1);
  scene.target.kind = opt.target_present ? TargetPlacement::Kind::pattern : TargetPlacement::Kind::none;
  scene.target.spec = spec;
  scene.target.heading_rad = target_heading_rad;
  Rng rng(Rng::derive(opt.seed, 2));

  // The landing platform: a concrete slab (grey, with the ground's grain showing).
  const double slab_m = 2.0 * spec.big_size_m;
  scene.shapes.push_back({ShapeKind::rectangle, Eigen::Vector2d::Zero(), target_heading_rad, slab_m, slab_m, 0, 0,
                          0.55, 0.5});
  if (opt.distractors) {
    // Painted lines (a road or apron): two edge lines and a dashed centre line.
    const double road_heading = rng.uniform(0.0, M_PI);
    const Eigen::Vector2d along(std::cos(road_heading), std::sin(road_heading));
    const Eigen::Vector2d across(-along.y(), along.x());
    const double road_offset_m = rng.uniform(9.0, 16.0) * (rng.uniform() < 0.5 ? -1.0 : 1.0);
    for (double side : {-3.5, 3.5})
      scene.shapes.push_back({ShapeKind::rectangle, (road_offset_m + side) * across, road_heading, 240.0, 0.15, 0, 0,
                              0.80, 0.2});
    for (int k = -20; k <= 20; ++k)
      scene.shapes.push_back({ShapeKind::rectangle, road_offset_m * across + 6.0 * k * along, road_heading, 3.0, 0.15,
                              0, 0, 0.80, 0.2});
    // Target-sized rectangles and squares, dark (tarps, hatches) and white (signs,
    // vehicles' roofs), some with a dark bar: what a detector must not lock onto.
    int placed = 0;
    while (placed < 14) {
      const Eigen::Vector2d c(rng.uniform(-90.0, 90.0), rng.uniform(-90.0, 90.0));
      if (c.norm() < 2.0 * slab_m) continue;
      const double size = rng.uniform(0.5, 1.5) * spec.big_size_m;
      const double aspect = rng.uniform() < 0.5 ? 1.0 : rng.uniform(1.5, 3.0);
      const double heading = rng.uniform(0.0, M_PI);
      const bool dark = rng.uniform() < 0.5;
      scene.shapes.push_back({ShapeKind::rectangle, c, heading, size * aspect, size, 0, 0, dark ? 0.08 : 0.80, 0.15});
      if (!dark && rng.uniform() < 0.5)
        scene.shapes.push_back({ShapeKind::rectangle, c, heading, 0.7 * size * aspect, 0.25 * size, 0, 0, 0.06, 0.1});
      ++placed;
    }
    // An "H" helipad: dark disk, white ring, white H.
    const Eigen::Vector2d pad = (rng.uniform(14.0, 25.0)) * Eigen::Vector2d(std::cos(rng.uniform(0.0, 2 * M_PI)),
                                                                             std::sin(rng.uniform(0.0, 2 * M_PI)));
    const double ph = rng.uniform(0.0, M_PI);
    const double r = spec.big_size_m;  // pad radius comparable to the target
    const Eigen::Vector2d pa(std::cos(ph), std::sin(ph)), pc(-std::sin(ph), std::cos(ph));
    scene.shapes.push_back({ShapeKind::disk, pad, 0, 0, 0, r, 0, 0.12, 0.2});
    scene.shapes.push_back({ShapeKind::ring, pad, 0, 0, 0, 0.9 * r, 0.8 * r, 0.85, 0.1});
    scene.shapes.push_back({ShapeKind::rectangle, pad + 0.28 * r * pc, ph, 0.9 * r, 0.14 * r, 0, 0, 0.85, 0.1});
    scene.shapes.push_back({ShapeKind::rectangle, pad - 0.28 * r * pc, ph, 0.9 * r, 0.14 * r, 0, 0, 0.85, 0.1});
    scene.shapes.push_back({ShapeKind::rectangle, pad, ph + M_PI / 2, 0.56 * r, 0.12 * r, 0, 0, 0.85, 0.1});
    // Tree shadows: soft dark blobs.
    int trees = 0;
    while (trees < 8) {
      const Eigen::Vector2d c(rng.uniform(-100.0, 100.0), rng.uniform(-100.0, 100.0));
      const double radius = rng.uniform(1.5, 4.0);
      if (c.norm() < slab_m + radius + 2.0) continue;
      scene.shadows.push_back({ShapeKind::disk, c, 0, 0, 0, radius, 0.45, 0.4 * radius});
      ++trees;
    }
  }
  if (opt.shadow_on_target) {
    // A mast's shadow: a long, narrow band crossing one side of the target.
    const double h = rng.uniform(0.0, M_PI);
    const Eigen::Vector2d across(-std::sin(h), std::cos(h));
    scene.shadows.push_back({ShapeKind::rectangle, 0.25 * spec.big_size_m * across, h, 5.0 * spec.big_size_m,
                             0.15 * spec.big_size_m, 0, 0.5, 0.02 * spec.big_size_m});
  }
  return scene;
}

}  // namespace tvp::sim
