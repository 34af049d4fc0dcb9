#include "tvp/sim/renderer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "tvp/geometry/locate.hpp"

namespace tvp::sim {

namespace {

// A ray this close to the horizon (NED z of the unnormalised ray) is sky: the ground
// point would be kilometres away and its footprint larger than any scene feature.
constexpr double kHorizonRayZ = 1e-6;
// Texture octaves at least this many interpolation steps long (in pixel footprints) are
// interpolated along the row (d/λ <= 1/16).
constexpr double kCoarseRatio = 16.0;

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of the calling thread: render cost independent of how loaded the machine is.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace

Renderer::Renderer(const geometry::CameraModel& camera, const geometry::Mount& mount, Scene scene,
                   const RenderOptions& options)
    : camera_(camera),
      mount_(mount),
      scene_(std::move(scene)),
      options_(options),
      texture_(scene_.ground),
      W_(camera.width_px()),
      H_(camera.height_px()) {
  if (options_.max_supersample < 1 || options_.edge_supersample < 1 || options_.target_samples_across < 1)
    throw std::invalid_argument("render options: supersampling factors must be >= 1");
  if (options_.threads < 1) throw std::invalid_argument("render options: threads must be >= 1");
  const std::size_t n = static_cast<std::size_t>(W_) * H_;
  centre_xy_.resize(2 * n);
  corner_xy_.resize(2 * static_cast<std::size_t>(W_ + 1) * (H_ + 1));
  pixel_size_.resize(n);
  for (int j = 0; j <= H_; ++j)
    for (int i = 0; i <= W_; ++i) {
      const Eigen::Vector2d xy = camera_.undistort_normalised({i - 0.5, j - 0.5});
      const std::size_t k = 2 * (static_cast<std::size_t>(j) * (W_ + 1) + i);
      corner_xy_[k] = xy.x();
      corner_xy_[k + 1] = xy.y();
    }
  row_y_min_.assign(H_, 1e300);
  row_y_max_.assign(H_, -1e300);
  col_x_min_.assign(W_, 1e300);
  col_x_max_.assign(W_, -1e300);
  const auto corner = [&](int i, int j) {
    const std::size_t k = 2 * (static_cast<std::size_t>(j) * (W_ + 1) + i);
    return Eigen::Vector2d(corner_xy_[k], corner_xy_[k + 1]);
  };
  for (int j = 0; j < H_; ++j)
    for (int i = 0; i < W_; ++i) {
      const std::size_t k = static_cast<std::size_t>(j) * W_ + i;
      const Eigen::Vector2d xy = camera_.undistort_normalised({double(i), double(j)});
      centre_xy_[2 * k] = xy.x();
      centre_xy_[2 * k + 1] = xy.y();
      const Eigen::Vector2d c00 = corner(i, j), c10 = corner(i + 1, j), c01 = corner(i, j + 1),
                            c11 = corner(i + 1, j + 1);
      const double side = std::max({(c10 - c00).norm(), (c01 - c00).norm(), (c11 - c10).norm(), (c11 - c01).norm()});
      pixel_size_[k] = static_cast<float>(side);
      max_pixel_size_ = std::max(max_pixel_size_, side);
      for (const Eigen::Vector2d& c : {c00, c10, c01, c11}) {
        row_y_min_[j] = std::min(row_y_min_[j], c.y());
        row_y_max_[j] = std::max(row_y_max_[j], c.y());
        col_x_min_[i] = std::min(col_x_min_[i], c.x());
        col_x_max_[i] = std::max(col_x_max_[i], c.x());
      }
    }
  // Vignetting relative to the farthest corner from the principal point.
  const auto& K = camera_.intrinsics();
  double r2_max = 0.0;
  for (double u : {-0.5, W_ - 0.5})
    for (double v : {-0.5, H_ - 0.5})
      r2_max = std::max(r2_max, (u - K.cx_px) * (u - K.cx_px) + (v - K.cy_px) * (v - K.cy_px));
  vignette_.create(H_, W_, CV_32FC1);
  for (int j = 0; j < H_; ++j) {
    auto* row = vignette_.ptr<float>(j);
    for (int i = 0; i < W_; ++i) {
      const double r2 = ((i - K.cx_px) * (i - K.cx_px) + (j - K.cy_px) * (j - K.cy_px)) / r2_max;
      row[i] = static_cast<float>(std::max(0.0, 1.0 - options_.vignetting * r2));
    }
  }
  linear_.create(H_, W_, CV_32FC1);
  blurred_.create(H_, W_, CV_32FC1);
  psf_.create(H_, W_, CV_32FC1);
  noise_.create(H_, W_, CV_32FC1);
  // Smallest printed feature of the target: the white margin of the small target is 0.12
  // of its side, its arrow's shaft 0.25; 0.1 · small side is a safe lower bound.
  target_min_feature_m_ = scene_.target.kind == TargetPlacement::Kind::disk ? scene_.target.disk_radius_m
                                                                             : 0.1 * scene_.target.spec.small_size_m;
  target_cos_ = std::cos(scene_.target.heading_rad);
  target_sin_ = std::sin(scene_.target.heading_rad);
  build_objects();
  active_.reserve(objects_.size());
  row_cand_.assign(options_.threads, std::vector<int>(objects_.size()));
  row_scratch_.resize(options_.threads);
  for (auto& r : row_scratch_) {
    r.p.resize(2 * W_);
    r.fp_max.resize(W_);
    r.fp_tex.resize(W_);
    r.coarse.resize(W_);
  }
  pix_cand_.assign(options_.threads, std::vector<int>(objects_.size()));
}

namespace {
std::array<Eigen::Vector2d, 4> four(const std::vector<Eigen::Vector2d>& v) {
  if (v.size() != 4) throw std::logic_error("renderer: object outline must have 4 corners");
  return {v[0], v[1], v[2], v[3]};
}
}  // namespace

void Renderer::build_objects() {
  objects_.clear();
  const TargetPlacement& t = scene_.target;
  if (t.kind != TargetPlacement::Kind::none) {
    Object o{};
    o.type = Object::Type::target;
    o.kind = t.kind == TargetPlacement::Kind::disk ? ShapeKind::disk : ShapeKind::rectangle;
    o.index = 0;
    o.centre = Eigen::Vector2d::Zero();
    o.cos_h = std::cos(t.heading_rad);
    o.sin_h = std::sin(t.heading_rad);
    o.half_len = o.half_wid = 0.5 * t.spec.big_size_m;
    o.radius = t.disk_radius_m;
    o.outline = four(outline_ne(t));
    objects_.push_back(o);
  }
  for (std::size_t i = 0; i < scene_.shapes.size(); ++i) {
    const Shape& s = scene_.shapes[i];
    Object o{};
    o.type = Object::Type::shape;
    o.kind = s.kind;
    o.index = static_cast<int>(i);
    o.centre = s.centre_ne_m;
    o.cos_h = std::cos(s.heading_rad);
    o.sin_h = std::sin(s.heading_rad);
    o.half_len = 0.5 * s.length_m;
    o.half_wid = 0.5 * s.width_m;
    o.radius = s.radius_m;
    o.inner_radius = s.inner_radius_m;
    o.albedo = s.albedo;
    o.texture_mix = s.texture_mix;
    o.outline = four(outline_ne(s));
    objects_.push_back(o);
  }
  for (std::size_t i = 0; i < scene_.shadows.size(); ++i) {
    const Shadow& s = scene_.shadows[i];
    Object o{};
    o.type = Object::Type::shadow;
    o.kind = s.kind == ShapeKind::rectangle ? ShapeKind::rectangle : ShapeKind::disk;
    o.index = static_cast<int>(i);
    o.centre = s.centre_ne_m;
    o.cos_h = std::cos(s.heading_rad);
    o.sin_h = std::sin(s.heading_rad);
    o.half_len = 0.5 * s.length_m;
    o.half_wid = 0.5 * s.width_m;
    o.radius = s.radius_m;
    o.darkness = s.darkness;
    o.penumbra_m = s.penumbra_m;
    o.outline = four(outline_ne(s));
    objects_.push_back(o);
  }
}

double Renderer::object_sd(const Object& o, const Eigen::Vector2d& ne) const noexcept {
  const double dn = ne.x() - o.centre.x(), de = ne.y() - o.centre.y();
  switch (o.kind) {
    case ShapeKind::rectangle: {
      const double along = dn * o.cos_h + de * o.sin_h;
      const double across = -dn * o.sin_h + de * o.cos_h;
      return std::max(std::abs(along) - o.half_len, std::abs(across) - o.half_wid);
    }
    case ShapeKind::disk: return std::sqrt(dn * dn + de * de) - o.radius;
    case ShapeKind::ring: {
      const double r = std::sqrt(dn * dn + de * de);
      return std::max(r - o.radius, o.inner_radius - r);
    }
  }
  return 1e30;
}

// Albedo × light at one ground point. cand lists the objects that may cover the pixel,
// in scene order (target, shapes bottom to top, shadows).
double Renderer::shade(const Eigen::Vector2d& ne, double ground, const int* cand, int n_cand) const noexcept {
  double target_albedo = -1.0;
  const Object* top_shape = nullptr;
  double light = 1.0;
  const TargetPlacement& tp = scene_.target;
  for (int k = 0; k < n_cand; ++k) {
    const Object& o = objects_[cand[k]];
    switch (o.type) {
      case Object::Type::target:
        if (tp.kind == TargetPlacement::Kind::disk) {
          if (ne.squaredNorm() <= o.radius * o.radius) target_albedo = tp.white_albedo;
        } else {
          // Target axes (docs/conventions.md): x = p·r, y = p·u, u = (cos ψ, sin ψ), r = (−sin ψ, cos ψ).
          const double x = -ne.x() * o.sin_h + ne.y() * o.cos_h;
          const double y = ne.x() * o.cos_h + ne.y() * o.sin_h;
          const double r = target::reflectance(tp.spec, x, y);
          if (r >= 0.0) target_albedo = tp.black_albedo + (tp.white_albedo - tp.black_albedo) * r;
        }
        break;
      case Object::Type::shape:
        if (object_sd(o, ne) <= 0.0) top_shape = &o;
        break;
      case Object::Type::shadow: {
        const double d = object_sd(o, ne);
        const double cover =
            o.penumbra_m > 0.0 ? std::clamp(0.5 - d / o.penumbra_m, 0.0, 1.0) : (d <= 0.0 ? 1.0 : 0.0);
        light *= 1.0 - o.darkness * cover;
        break;
      }
    }
  }
  double albedo = ground;
  if (target_albedo >= 0.0)
    albedo = target_albedo;
  else if (top_shape)
    albedo = std::clamp(top_shape->albedo + top_shape->texture_mix * (ground - texture_.mean_albedo()), 0.0, 1.0);
  return albedo * light;
}

void Renderer::activate_objects(const FrameGeometry& g) {
  active_.clear();
  const Eigen::Matrix3d R_cn = g.R_nc.transpose();
  // Margin in the normalised plane: a pixel whose centre is within two pixel sizes of the
  // box may still have samples inside it.
  const double m = 2.0 * max_pixel_size_;
  for (std::size_t oi = 0; oi < objects_.size(); ++oi) {
    const Object& o = objects_[oi];
    const auto& outline = o.outline;
    // Perspective maps the convex outline onto the convex hull of its vertices' images when
    // all vertices are in front of the camera; the box is then exact in the undistorted
    // normalised plane, where the per-row/column ranges below make it a pixel box.
    bool infinite = false;
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    double area2 = 0.0;  // twice the signed area of the image polygon, normalised units
    Eigen::Vector2d prev_xy, first_xy;
    for (std::size_t k = 0; k < outline.size(); ++k) {
      const Eigen::Vector3d p = R_cn * (Eigen::Vector3d(outline[k].x(), outline[k].y(), 0.0) - g.cam_ned);
      if (!(p.z() > 1e-6 * p.norm())) {
        infinite = true;
        break;
      }
      const Eigen::Vector2d xy(p.x() / p.z(), p.y() / p.z());
      x0 = std::min(x0, xy.x()), x1 = std::max(x1, xy.x());
      y0 = std::min(y0, xy.y()), y1 = std::max(y1, xy.y());
      if (k == 0)
        first_xy = xy;
      else
        area2 += prev_xy.x() * xy.y() - xy.x() * prev_xy.y();
      prev_xy = xy;
    }
    if (!infinite) area2 += prev_xy.x() * first_xy.y() - first_xy.x() * prev_xy.y();
    ActiveObject a{static_cast<int>(oi), 0, W_ - 1, 0, H_ - 1, 1};
    if (!infinite) {
      a.u0 = W_, a.u1 = -1, a.v0 = H_, a.v1 = -1;
      for (int j = 0; j < H_; ++j)
        if (row_y_max_[j] >= y0 - m && row_y_min_[j] <= y1 + m) a.v0 = std::min(a.v0, j), a.v1 = j;
      for (int i = 0; i < W_; ++i)
        if (col_x_max_[i] >= x0 - m && col_x_min_[i] <= x1 + m) a.u0 = std::min(a.u0, i), a.u1 = i;
      if (a.v1 < a.v0 || a.u1 < a.u0) continue;  // not in view
    }
    if (o.type == Object::Type::target) {
      const double size_px = infinite ? 1e9 : std::sqrt(0.5 * std::abs(area2)) * camera_.intrinsics().fx_px;
      const int s = static_cast<int>(std::ceil(options_.target_samples_across / std::max(size_px, 1e-9)));
      a.supersample = std::clamp(s, std::min(2, options_.max_supersample), options_.max_supersample);
    } else {
      a.supersample = options_.edge_supersample;
    }
    active_.push_back(a);
  }
}

void Renderer::render_rows(const FrameGeometry& g, int v_begin, int v_end, int thread, RenderStats& st) {
  const double cpu0 = thread_cpu_ms();
  std::vector<int>& row_cand = row_cand_[thread];
  std::vector<int>& pix_cand = pix_cand_[thread];
  const Eigen::Matrix3d& R = g.R_nc;
  const double h = g.cam_height_m;
  const Eigen::Vector2d cam_ne(g.cam_ned.x(), g.cam_ned.y());
  const double sky = scene_.sky_albedo;
  RowScratch& rs_buf = row_scratch_[thread];
  double* row_p = rs_buf.p.data();
  double* row_fp_max = rs_buf.fp_max.data();
  double* row_fp_tex = rs_buf.fp_tex.data();
  double* row_coarse = rs_buf.coarse.data();
  for (int v = v_begin; v < v_end; ++v) {
    int n_row = 0;
    for (std::size_t k = 0; k < active_.size(); ++k)
      if (v >= active_[k].v0 && v <= active_[k].v1) row_cand[n_row++] = static_cast<int>(k);
    float* out = linear_.ptr<float>(v);
    const float* vig = vignette_.ptr<float>(v);
    // Pass 1: ground point and footprint of every pixel of the row.
    bool any_sky = !(h > 0.0);
    double fp_row_max = 0.0;
    // Ground point and footprint of pixel u; false (footprint −1 = sky) when its ray
    // does not reach the ground.
    auto ground_pixel = [&](int u) {
      const std::size_t idx = static_cast<std::size_t>(v) * W_ + u;
      const Eigen::Vector3d r = R * Eigen::Vector3d(centre_xy_[2 * idx], centre_xy_[2 * idx + 1], 1.0);
      row_fp_tex[u] = -1.0;
      if (!(r.z() > kHorizonRayZ) || !(h > 0.0)) return false;
      const double t = h / r.z();
      row_p[2 * u] = cam_ne.x() + t * r.x();
      row_p[2 * u + 1] = cam_ne.y() + t * r.y();
      const double rn = r.norm();
      const double s = pixel_size_[idx];
      // Ground extent of the pixel: at most h·s·|r|/r_z² along the incidence plane (the
      // oblique projection stretches by 1/cos θ), h·s/r_z across; the texture uses their
      // geometric mean, the edge test the conservative maximum.
      row_fp_max[u] = h * s * rn / (r.z() * r.z());
      row_fp_tex[u] = h * s * std::sqrt(rn / r.z()) / r.z();
      return true;
    };
    for (int u = 0; u < W_ && !any_sky; ++u) {
      if (!ground_pixel(u)) {
        any_sky = true;
        continue;
      }
      fp_row_max = std::max(fp_row_max, row_fp_tex[u]);
    }
    if (any_sky) {
      // Horizon in view (extreme tilt): the slow path, every pixel on its own.
      for (int u = 0; u < W_; ++u) (void)ground_pixel(u);
    }
    // Pass 2: octaves much longer than a footprint vary slowly along the row; they are
    // evaluated every `step` pixels and interpolated linearly. Wavelengths >= 16 steps
    // (in footprints) keep the interpolation error (π d/λ)²/2 below 2 % of the octave's
    // amplitude, far below the sensor noise. Each level takes the next band of octaves.
    int k_coarse = 0;
    if (!any_sky) {
      std::fill(row_coarse, row_coarse + W_, 0.0);
      for (const int step : {8, 4, 2}) {
        const int k = texture_.octaves_longer_than(kCoarseRatio * step * fp_row_max);
        if (k <= k_coarse) continue;
        double c0 = texture_.range({row_p[0], row_p[1]}, k_coarse, k);
        for (int u0 = 0; u0 < W_ - 1; u0 += step) {
          const int u1 = std::min(u0 + step, W_ - 1);
          const double c1 = texture_.range({row_p[2 * u1], row_p[2 * u1 + 1]}, k_coarse, k);
          for (int u = u0; u < u1; ++u) row_coarse[u] += c0 + (c1 - c0) * (u - u0) / double(u1 - u0);
          c0 = c1;
        }
        row_coarse[W_ - 1] += c0;
        k_coarse = k;
      }
    }
    for (int u = 0; u < W_; ++u) {
      if (row_fp_tex[u] < 0.0) {
        out[u] = static_cast<float>(sky * vig[u]);
        continue;
      }
      const Eigen::Vector2d p(row_p[2 * u], row_p[2 * u + 1]);
      const double fp_max = row_fp_max[u];
      const double fp_tex = row_fp_tex[u];
      int n = 0;
      int ss = 1;
      bool inside_target = false;  // every sample lands on the print: no ground texture needed
      for (int k = 0; k < n_row; ++k) {
        const ActiveObject& a = active_[row_cand[k]];
        if (u < a.u0 || u > a.u1) continue;
        const Object& o = objects_[a.object];
        const double d = object_sd(o, p);
        // Every sample of the pixel lies within fp_max of its centre (half diagonal
        // ≤ 0.71 side, with margin for the pixel's perspective distortion).
        const double reach = o.type == Object::Type::shadow ? fp_max + 0.5 * o.penumbra_m : fp_max;
        if (d > reach) continue;  // no sample can touch it
        pix_cand[n++] = a.object;
        // The target's interior has the pattern's edges; a shadow needs samples only when
        // its penumbra is sharp at this pixel's scale (a soft ramp is linear in a pixel).
        bool on_edge = d >= -reach;
        if (o.type == Object::Type::target) {
          inside_target = !on_edge;
          on_edge = on_edge || !target_uniform_in_pixel(g, u, v, p, fp_max);
        } else if (o.type == Object::Type::shadow) {
          on_edge = on_edge && o.penumbra_m < 2.0 * fp_max;
        }
        if (on_edge) ss = std::max(ss, a.supersample);
      }
      const double ground =
          inside_target ? 0.0
                        : std::clamp(texture_.mean_albedo() + (k_coarse > 0 ? row_coarse[u] : 0.0) +
                                         texture_.band(p, fp_tex, k_coarse),
                                     0.0, 1.0);
      double value;
      if (ss == 1) {
        value = shade(p, ground, pix_cand.data(), n);
        st.samples += 1;
      } else {
        const std::size_t c = 2 * (static_cast<std::size_t>(v) * (W_ + 1) + u);
        const std::size_t cd = c + 2 * static_cast<std::size_t>(W_ + 1);
        const double x00 = corner_xy_[c], y00 = corner_xy_[c + 1], x10 = corner_xy_[c + 2], y10 = corner_xy_[c + 3];
        const double x01 = corner_xy_[cd], y01 = corner_xy_[cd + 1], x11 = corner_xy_[cd + 2], y11 = corner_xy_[cd + 3];
        double sum = 0.0;
        const double inv = 1.0 / ss;
        // ss² samples on an "n-rooks" lattice: sample (i, j) at ((i + (j + ½)/ss)/ss,
        // (j + (i + ½)/ss)/ss). Every sample has its own column and row out of ss², so an
        // edge near an image axis is resolved in steps of 1/ss² of a pixel instead of the
        // 1/ss a square grid gives; the pattern is point-symmetric about the pixel centre.
        for (int jb = 0; jb < ss; ++jb) {
          for (int ia = 0; ia < ss; ++ia) {
            const double a = (ia + (jb + 0.5) * inv) * inv;
            const double b = (jb + (ia + 0.5) * inv) * inv;
            // Bilinear in the corner rays: exact up to the second derivative of the
            // undistortion map over half a pixel (< 1e-3 px for usable lenses, tested).
            const double xl = x00 + b * (x01 - x00), xr = x10 + b * (x11 - x10);
            const double yl = y00 + b * (y01 - y00), yr = y10 + b * (y11 - y10);
            const Eigen::Vector3d rs = R * Eigen::Vector3d(xl + a * (xr - xl), yl + a * (yr - yl), 1.0);
            if (!(rs.z() > kHorizonRayZ)) {
              sum += sky;
              continue;
            }
            const double ts = h / rs.z();
            sum += shade({cam_ne.x() + ts * rs.x(), cam_ne.y() + ts * rs.y()}, ground, pix_cand.data(), n);
          }
        }
        value = sum * inv * inv;
        st.samples += ss * ss;
        st.pixels_supersampled += 1;
      }
      out[u] = static_cast<float>(value * vig[u]);
    }
  }
  st.render_cpu_ms += thread_cpu_ms() - cpu0;
}

double Renderer::target_reflectance(const Eigen::Vector2d& ne) const noexcept {
  const TargetPlacement& tp = scene_.target;
  if (tp.kind == TargetPlacement::Kind::disk) return ne.squaredNorm() <= tp.disk_radius_m * tp.disk_radius_m ? 1.0 : -1.0;
  const double c = target_cos_, s = target_sin_;
  return target::reflectance(tp.spec, -ne.x() * s + ne.y() * c, ne.x() * c + ne.y() * s);
}

bool Renderer::target_uniform_in_pixel(const FrameGeometry& g, int u, int v, const Eigen::Vector2d& centre_ne,
                                       double fp_max) const noexcept {
  // The corner test is only sound when every printed feature spans at least two pixels:
  // then a feature or edge crossing the pixel must include a corner or the centre.
  if (!(fp_max <= 0.5 * target_min_feature_m_)) return false;
  const double r0 = target_reflectance(centre_ne);
  const Eigen::Vector2d cam(g.cam_ned.x(), g.cam_ned.y());
  for (int dj = 0; dj <= 1; ++dj)
    for (int di = 0; di <= 1; ++di) {
      const std::size_t k = 2 * (static_cast<std::size_t>(v + dj) * (W_ + 1) + (u + di));
      const Eigen::Vector3d r = g.R_nc * Eigen::Vector3d(corner_xy_[k], corner_xy_[k + 1], 1.0);
      if (!(r.z() > kHorizonRayZ)) return false;
      const double t = g.cam_height_m / r.z();
      if (target_reflectance({cam.x() + t * r.x(), cam.y() + t * r.y()}) != r0) return false;
    }
  return true;
}

Eigen::Vector2d Renderer::interpolated_normalised(double u_px, double v_px) const noexcept {
  // Pixel whose area contains the point, and the position inside it (0..1 from its corner).
  const double fu = u_px + 0.5, fv = v_px + 0.5;
  const int i = std::clamp(static_cast<int>(std::floor(fu)), 0, W_ - 1);
  const int j = std::clamp(static_cast<int>(std::floor(fv)), 0, H_ - 1);
  const double a = fu - i, b = fv - j;
  const auto corner = [&](int ci, int cj) {
    const std::size_t k = 2 * (static_cast<std::size_t>(cj) * (W_ + 1) + ci);
    return Eigen::Vector2d(corner_xy_[k], corner_xy_[k + 1]);
  };
  const Eigen::Vector2d l = corner(i, j) + b * (corner(i, j + 1) - corner(i, j));
  const Eigen::Vector2d r = corner(i + 1, j) + b * (corner(i + 1, j + 1) - corner(i + 1, j));
  return l + a * (r - l);
}

void Renderer::apply_sensor(const FrameParams& frame, cv::Mat& out) {
  const cv::Mat* src = &linear_;
  const double blur = frame.blur_px.norm();
  // Below a quarter pixel the blur is invisible next to the optics' own softness.
  if (blur >= 0.25) {
    const int half = static_cast<int>(std::ceil(0.5 * blur)) + 1;
    const int size = 2 * half + 1;
    kernel_.create(size, size, CV_32FC1);
    kernel_.setTo(0.0f);
    // The exposure sweeps the image along blur_px; splat the segment −b/2 … +b/2
    // (centred: the blur does not move the centroid) bilinearly into the kernel.
    const int n = std::max(16, static_cast<int>(16 * blur));
    for (int k = 0; k < n; ++k) {
      const double s = (k + 0.5) / n - 0.5;
      const double x = half + s * frame.blur_px.x(), y = half + s * frame.blur_px.y();
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      const double fx = x - x0, fy = y - y0;
      const float w = 1.0f / n;
      kernel_.at<float>(y0, x0) += static_cast<float>(w * (1 - fx) * (1 - fy));
      kernel_.at<float>(y0, x0 + 1) += static_cast<float>(w * fx * (1 - fy));
      kernel_.at<float>(y0 + 1, x0) += static_cast<float>(w * (1 - fx) * fy);
      kernel_.at<float>(y0 + 1, x0 + 1) += static_cast<float>(w * fx * fy);
    }
    cv::filter2D(linear_, blurred_, CV_32F, kernel_, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
    src = &blurred_;
  }
  if (options_.psf_sigma_px > 0.0) {
    cv::GaussianBlur(*src, psf_, cv::Size(0, 0), options_.psf_sigma_px, options_.psf_sigma_px, cv::BORDER_REPLICATE);
    src = &psf_;
  }
  out.create(H_, W_, CV_8UC1);
  const bool noisy = options_.read_noise_dn > 0.0 || options_.shot_noise_dn > 0.0;
  if (noisy) {
    cv::RNG rng(frame.noise_seed ? frame.noise_seed : 0x5eed);
    rng.fill(noise_, cv::RNG::NORMAL, 0.0, 1.0);
  }
  const double scale = frame.gain * options_.white_dn;
  const double read2 = options_.read_noise_dn * options_.read_noise_dn;
  for (int v = 0; v < H_; ++v) {
    const float* in = src->ptr<float>(v);
    const float* nz = noise_.ptr<float>(v);
    auto* o = out.ptr<std::uint8_t>(v);
    for (int u = 0; u < W_; ++u) {
      const double signal = scale * in[u];
      double dn = options_.black_level_dn + signal;
      if (noisy) dn += std::sqrt(read2 + options_.shot_noise_dn * std::max(signal, 0.0)) * nz[u];
      o[u] = cv::saturate_cast<std::uint8_t>(dn);
    }
  }
}

void Renderer::render(const FrameParams& frame, cv::Mat& out) {
  const auto t0 = Clock::now();
  FrameGeometry g;
  const Eigen::Matrix3d R_nb = geometry::body_to_ned(frame.pose.attitude);
  g.R_nc = R_nb * mount_.camera_to_body();
  g.cam_ned = frame.pose.uav_from_target_ned_m + R_nb * mount_.lever_arm_b_m;
  g.cam_height_m = -g.cam_ned.z();
  activate_objects(g);
  stats_ = RenderStats{};
  for (const auto& a : active_)
    if (objects_[a.object].type == Object::Type::target) stats_.target_supersample = a.supersample;

  const int T = std::min(options_.threads, H_);
  if (T == 1) {
    render_rows(g, 0, H_, 0, stats_);
  } else {
    std::vector<RenderStats> st(T);
    std::vector<std::thread> workers;
    workers.reserve(T - 1);
    for (int k = 1; k < T; ++k)
      workers.emplace_back([&, k] { render_rows(g, k * H_ / T, (k + 1) * H_ / T, k, st[k]); });
    render_rows(g, 0, H_ / T, 0, st[0]);
    for (auto& w : workers) w.join();
    for (const auto& s : st) {
      stats_.samples += s.samples;
      stats_.pixels_supersampled += s.pixels_supersampled;
      stats_.render_cpu_ms += s.render_cpu_ms;
    }
  }
  stats_.render_ms = ms_since(t0);
  const auto t1 = Clock::now();
  apply_sensor(frame, out);
  stats_.sensor_ms = ms_since(t1);
}

Eigen::Vector2d image_motion_px(const geometry::CameraModel& camera, const geometry::Mount& mount, const Pose& start,
                                const Pose& end) noexcept {
  const auto& K = camera.intrinsics();
  const Eigen::Vector2d centre(K.cx_px, K.cy_px);
  const Eigen::Matrix3d R_nb = geometry::body_to_ned(start.attitude);
  const Eigen::Vector3d ray = R_nb * mount.camera_to_body() * camera.unproject(centre);
  const Eigen::Vector3d cam = start.uav_from_target_ned_m + R_nb * mount.lever_arm_b_m;
  if (!(ray.z() > 1e-3) || !(cam.z() < 0.0)) return Eigen::Vector2d::Zero();
  const Eigen::Vector3d ground = cam + (-cam.z() / ray.z()) * ray;
  const auto p0 = geometry::project_ground_point(camera, mount, start.attitude, start.uav_from_target_ned_m, ground);
  const auto p1 = geometry::project_ground_point(camera, mount, end.attitude, end.uav_from_target_ned_m, ground);
  if (!p0 || !p1) return Eigen::Vector2d::Zero();
  return *p1 - *p0;
}

}  // namespace tvp::sim
