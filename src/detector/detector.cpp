#include "tvp/detector/detector.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

namespace tvp::detector {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr double kPi = std::numbers::pi;

// Radius (units of the target side) of the disc over which centre, size and correlation
// are measured. The arrow reaches 0.40 (shaft corners), the extent 0.5 (edge midpoints):
// 0.44 keeps the disc on the white margin under blur and ±30° tilt.
constexpr double kDiscRadius = 0.44;
// Outer radius of the correlation mask, units of the side (inside the extent).
constexpr double kMaskOuter = 0.46;
// Largest side/decimated-bbox ratio of the arrow: its bounding box is 0.76 of the side
// axis-aligned and 0.63 at 45°; 0.70 is the middle, refinement fixes the rest.
constexpr double kBboxToSide = 1.0 / 0.70;
// Flood-fill window side for full-resolution seeding, px (covers 1.5× a 48-px target at
// the default full_res_seed_below_px; larger seeds are clipped to it).
constexpr int kSeedWindow = 160;
// Step of the centroid pass for large targets: about this many samples across the side.
constexpr double kRefineSamplesAcross = 120.0;
// Shadow-robust correlation: samples within this fraction of the contrast of neither the
// black nor the white level are left out (a 50 % shadow puts the white margin at ~0.45 of
// the contrast, its black arrow stays black) ...
constexpr double kShadowLevelFraction = 0.3;
// ... as long as at least this fraction of the mask remains.
constexpr double kShadowMinKept = 0.6;
// Smallest side (px) for the shadow-band path, and the centre shift (fraction of the side,
// plus 0.5 px) between the mass centre and the dark-core centre that signals a band.
constexpr double kShadowMinSizePx = 24.0;
constexpr double kShadowCentreShift = 0.015;
// A first shadow-robust score this far below min_score ends the path (ground blobs;
// the full frame's time): under a 50 % band the big target scored 0.96–0.98 there on the
// replayed shadow landing (46–480 px).
constexpr double kShadowHopeless = 0.1;

double wrap_pi(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

}  // namespace

void validate(const DetectorParams& p) {
  check_params(p);
  if (p.decimate != 1 && p.decimate != 2 && p.decimate != 4 && p.decimate != 8) {
    throw ParamError("decimate", "expected 1, 2, 4 or 8, got " + std::to_string(p.decimate));
  }
  if (!(p.min_fill < p.max_fill)) {
    throw ParamError("min_fill", "must be less than max_fill (" + number_text(p.max_fill) + "), got " +
                                     number_text(p.min_fill));
  }
  if (!(p.coarse_step_deg >= p.angle_step_deg)) {
    throw ParamError("coarse_step_deg", "must be at least angle_step_deg (" + number_text(p.angle_step_deg) +
                                            "), got " + number_text(p.coarse_step_deg));
  }
}

Detector::Detector(const target::TargetSpec& spec, const DetectorParams& params, int width_px,
                   int height_px)
    : spec_(spec), p_(params), width_(width_px), height_(height_px) {
  target::validate(spec_);
  validate(p_);
  if (width_px < 16 || height_px < 16) {
    throw std::invalid_argument("Detector: a " + std::to_string(width_px) + "×" + std::to_string(height_px) +
                                " px frame is too small (at least 16×16 px)");
  }
  if (p_.max_size_px <= 0.0) p_.max_size_px = static_cast<double>(std::max(width_px, height_px));

  // Worst-case buffers: the decimated region never exceeds the full frame at p_.decimate
  // (tracking raises its decimation if it would).
  const std::size_t dec_cap = static_cast<std::size_t>(width_px / p_.decimate + 1) *
                              static_cast<std::size_t>(height_px / p_.decimate + 1);
  dec_.assign(dec_cap, 0);
  const std::size_t tiles = static_cast<std::size_t>(width_px / p_.tile_px + 2) *
                            static_cast<std::size_t>(height_px / p_.tile_px + 2);
  tmin_.assign(tiles, 0);
  tmax_.assign(tiles, 0);
  tthr_.assign(tiles, 0);
  tdone_.assign(tiles, 0);
  trmin_.assign(tiles, 0);
  trmax_.assign(tiles, 0);
  thr_row_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  thr_dark_row_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  vmin_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  vmax_.assign(static_cast<std::size_t>(width_px) * 2 + 16, 0);
  mask_row_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  const std::size_t run_cap = dec_cap / 2 + static_cast<std::size_t>(height_px) + 16;
  runs_.resize(run_cap);
  parent_.resize(run_cap);
  comp_of_root_.assign(run_cap, -1);
  comps_.resize(run_cap);
  row_start_.resize(static_cast<std::size_t>(height_px) + 2);
  cand_idx_.resize(run_cap);
  verified_.resize(static_cast<std::size_t>(p_.max_candidates));
  {
    const int win = kSeedWindow;
    seed_mask_.assign(static_cast<std::size_t>(win * win), 0);
    seed_stack_.assign(static_cast<std::size_t>(win * win), 0);
  }

  // Template bank (eq. 3–4). Mask: the annulus between the nested small target (half
  // diagonal of its extent plus one template pixel of blur) and kMaskOuter, so that one
  // bank serves both targets and never sees the ground.
  const int n = p_.template_px;
  const double r_in = std::sqrt(0.5) * spec_.small_size_m / spec_.big_size_m + 1.0 / n;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = (j + 0.5) / n - 0.5, v = (i + 0.5) / n - 0.5;
      const double r = std::hypot(u, v);
      if (r >= r_in && r <= kMaskOuter) {
        mask_u_.push_back(static_cast<float>(u));
        mask_v_.push_back(static_cast<float>(v));
      }
    }
  }
  mask_n_ = static_cast<int>(mask_u_.size());
  n_angles_ = static_cast<int>(std::lround(360.0 / p_.angle_step_deg));
  bank_.resize(static_cast<std::size_t>(n_angles_) * static_cast<std::size_t>(mask_n_));
  sample_.resize(static_cast<std::size_t>(mask_n_));
  keep_.resize(static_cast<std::size_t>(mask_n_));
  scores_.resize(static_cast<std::size_t>(n_angles_));
  cv::Mat raster(n, n, CV_32F);
  constexpr int ss = 4;
  for (int k = 0; k < n_angles_; ++k) {
    const double th = 2 * kPi * k / n_angles_;
    const double ct = std::cos(th), st = std::sin(th);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        double acc = 0;
        for (int a = 0; a < ss; ++a) {
          for (int b = 0; b < ss; ++b) {
            const double dx = (j + (b + 0.5) / ss) / n - 0.5;
            const double dy = (i + (a + 0.5) / ss) / n - 0.5;
            // Image offset (dx right, dy down) → pattern coordinates for an arrow whose
            // up points at angle th clockwise from image up.
            const double pu = dx * ct + dy * st;
            const double pv = dx * st - dy * ct;
            acc += target::unit_arrow_dark(pu, pv) ? 0.0 : 1.0;
          }
        }
        raster.at<float>(i, j) = static_cast<float>(acc / (ss * ss));
      }
    }
    if (p_.template_blur_px > 0) cv::GaussianBlur(raster, raster, cv::Size(0, 0), p_.template_blur_px);
    float* t = &bank_[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
    double mean = 0;
    for (int m = 0; m < mask_n_; ++m) {
      const int j = static_cast<int>(std::lround((mask_u_[m] + 0.5) * n - 0.5));
      const int i = static_cast<int>(std::lround((mask_v_[m] + 0.5) * n - 0.5));
      t[m] = raster.at<float>(i, j);
      mean += t[m];
    }
    mean /= mask_n_;
    double var = 0;
    for (int m = 0; m < mask_n_; ++m) var += (t[m] - mean) * (t[m] - mean);
    const double sd = std::sqrt(var / mask_n_);
    for (int m = 0; m < mask_n_; ++m) t[m] = static_cast<float>((t[m] - mean) / sd);
  }
  reset();
}

cv::Mat Detector::template_image(int k) const {
  const int n = p_.template_px;
  cv::Mat img(n, n, CV_8UC1, cv::Scalar(128));
  k = ((k % n_angles_) + n_angles_) % n_angles_;
  const float* t = &bank_[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
  for (int m = 0; m < mask_n_; ++m) {
    const int j = static_cast<int>(std::lround((mask_u_[static_cast<std::size_t>(m)] + 0.5) * n - 0.5));
    const int i = static_cast<int>(std::lround((mask_v_[static_cast<std::size_t>(m)] + 0.5) * n - 0.5));
    img.at<std::uint8_t>(i, j) = cv::saturate_cast<std::uint8_t>(128.0 + 60.0 * t[m]);
  }
  return img;
}

void Detector::reset() {
  locked_ = false;
  last_found_ = false;
  last_kind_ = TargetKind::none;
  last_c_.setZero();
  vel_.setZero();
  last_size_ = 0;
  last_angle_ = 0;
  last_ratio_ = 0;
  last_white_ = last_black_ = 0;
  grow_side_ = 0;
  frames_since_found_ = 0;
  use_small_ = false;
  n_verified_ = 0;
  det_ = Detection{};
}

int Detector::find(int i) noexcept {
  while (parent_[static_cast<std::size_t>(i)] != i) {
    auto& pi = parent_[static_cast<std::size_t>(i)];
    pi = parent_[static_cast<std::size_t>(pi)];  // path halving
    i = pi;
  }
  return i;
}

// Max-decimation, threshold map, dark runs and their connected components (4-connected),
// all on the decimated search region. Decimated pixel (xd, yd) covers full-resolution
// pixels roi.x + xd·dec … + dec − 1.
void Detector::binarise_and_label(const cv::Mat& grey, const cv::Rect& roi, int dec) {
  const auto t0 = Clock::now();
  dec_w_ = roi.width / dec;
  dec_h_ = roi.height / dec;
  const int w = dec_w_, h = dec_h_;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* out = &dec_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
    const std::uint8_t* r0 = grey.ptr<std::uint8_t>(roi.y + y * dec) + roi.x;
    if (dec == 1) {
      std::copy(r0, r0 + w, out);
      continue;
    }
    if (dec >= 4) {
      // Large decimation is only used for large tracked targets (>= 4·track_min_dec_px),
      // whose white margin is many pixels wide: the max over a sparse 2×2 subset of each
      // block is enough, and keeps the cost proportional to the region / dec².
      const int q0 = dec / 4, q1 = (3 * dec) / 4;
      const std::uint8_t* ra = grey.ptr<std::uint8_t>(roi.y + y * dec + q0) + roi.x;
      const std::uint8_t* rb = grey.ptr<std::uint8_t>(roi.y + y * dec + q1) + roi.x;
      for (int x = 0; x < w; ++x) {
        const int b = x * dec;
        out[x] = std::max(std::max(ra[b + q0], ra[b + q1]), std::max(rb[b + q0], rb[b + q1]));
      }
      continue;
    }
    // Vertical max of the dec rows (vectorises), then the horizontal max of each group.
    std::uint8_t* v = vmax_.data();
    std::copy(r0, r0 + w * dec, v);
    for (int k = 1; k < dec; ++k) {
      const std::uint8_t* r = grey.ptr<std::uint8_t>(roi.y + y * dec + k) + roi.x;
      for (int x = 0; x < w * dec; ++x) v[x] = std::max(v[x], r[x]);
    }
    for (int x = 0; x < w; ++x) out[x] = std::max(v[2 * x], v[2 * x + 1]);
  }

  // Tile minima and maxima: vertical min/max over the tile's rows, then per tile.
  const int T = p_.tile_px;
  const int tw = (w + T - 1) / T, th = (h + T - 1) / T;
  region_ = roi;
  cur_dec_ = dec;
  tiles_w_ = tw;
  tiles_h_ = th;
  for (int ty = 0; ty < th; ++ty) {
    const int y0 = ty * T, y1 = std::min(h, y0 + T);
    std::uint8_t* vn = vmin_.data();
    std::uint8_t* vx = vmax_.data();
    const std::uint8_t* first = &dec_[static_cast<std::size_t>(y0) * static_cast<std::size_t>(w)];
    std::copy(first, first + w, vn);
    std::copy(first, first + w, vx);
    for (int y = y0 + 1; y < y1; ++y) {
      const std::uint8_t* row = &dec_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
      for (int x = 0; x < w; ++x) {
        vn[x] = std::min(vn[x], row[x]);
        vx[x] = std::max(vx[x], row[x]);
      }
    }
    std::uint8_t* mn = &tmin_[static_cast<std::size_t>(ty * tw)];
    std::uint8_t* mx = &tmax_[static_cast<std::size_t>(ty * tw)];
    for (int tx = 0; tx < tw; ++tx) {
      const int x0 = tx * T, x1 = std::min(w, x0 + T);
      std::uint8_t lo = 255, hi = 0;
      for (int x = x0; x < x1; ++x) {
        lo = std::min(lo, vn[x]);
        hi = std::max(hi, vx[x]);
      }
      mn[tx] = lo;
      mx[tx] = hi;
    }
  }

  const std::size_t nt = static_cast<std::size_t>(tw * th);
  const auto nt_d = static_cast<std::ptrdiff_t>(nt);
  const bool use_learned = p_.threshold_mode == ThresholdMode::learned && locked_ && last_found_ &&
                           last_white_ - last_black_ >= p_.min_contrast_dn;
  if (p_.threshold_mode == ThresholdMode::otsu) {
    std::array<int, 256> hist{};
    for (int i = 0; i < w * h; ++i) ++hist[dec_[static_cast<std::size_t>(i)]];
    const double total = static_cast<double>(w) * h;
    double sum_all = 0;
    for (int i = 0; i < 256; ++i) sum_all += i * static_cast<double>(hist[static_cast<std::size_t>(i)]);
    double wb = 0, sb = 0, best = -1;
    int best_t = 0;
    for (int t = 0; t < 256; ++t) {
      wb += hist[static_cast<std::size_t>(t)];
      if (wb == 0) continue;
      const double wf = total - wb;
      if (wf == 0) break;
      sb += t * static_cast<double>(hist[static_cast<std::size_t>(t)]);
      const double mb = sb / wb, mf = (sum_all - sb) / wf;
      const double between = wb * wf * (mb - mf) * (mb - mf);
      if (between > best) {
        best = between;
        best_t = t;
      }
    }
    // "dark" = value <= best_t.
    std::fill(tthr_.begin(), tthr_.begin() + nt_d, static_cast<std::uint8_t>(std::min(255, best_t + 1)));
  } else if (use_learned) {
    const int thr = static_cast<int>(std::lround(0.5 * (last_white_ + last_black_)));
    std::fill(tthr_.begin(), tthr_.begin() + nt_d, static_cast<std::uint8_t>(std::clamp(thr, 1, 255)));
  } else {
    std::fill(tthr_.begin(), tthr_.begin() + nt_d, std::uint8_t{0});
    std::fill(tdone_.begin(), tdone_.begin() + nt_d, std::uint8_t{0});
    int remaining = static_cast<int>(nt);
    for (int r : p_.reach_tiles) {
      if (remaining == 0) break;
      // Separable min/max filter of radius r tiles: rows, then columns for undecided tiles.
      for (int ty = 0; ty < th; ++ty) {
        const std::uint8_t* mn = &tmin_[static_cast<std::size_t>(ty * tw)];
        const std::uint8_t* mx = &tmax_[static_cast<std::size_t>(ty * tw)];
        std::uint8_t* rn = &trmin_[static_cast<std::size_t>(ty * tw)];
        std::uint8_t* rx = &trmax_[static_cast<std::size_t>(ty * tw)];
        for (int tx = 0; tx < tw; ++tx) {
          std::uint8_t lo = 255, hi = 0;
          for (int xx = std::max(0, tx - r); xx <= std::min(tw - 1, tx + r); ++xx) {
            lo = std::min(lo, mn[xx]);
            hi = std::max(hi, mx[xx]);
          }
          rn[tx] = lo;
          rx[tx] = hi;
        }
      }
      for (int ty = 0; ty < th; ++ty) {
        for (int tx = 0; tx < tw; ++tx) {
          const std::size_t i = static_cast<std::size_t>(ty * tw + tx);
          if (tdone_[i]) continue;
          int lo = 255, hi = 0;
          for (int yy = std::max(0, ty - r); yy <= std::min(th - 1, ty + r); ++yy) {
            lo = std::min<int>(lo, trmin_[static_cast<std::size_t>(yy * tw + tx)]);
            hi = std::max<int>(hi, trmax_[static_cast<std::size_t>(yy * tw + tx)]);
          }
          if (hi - lo >= p_.min_contrast_dn) {
            tthr_[i] = static_cast<std::uint8_t>(std::lround(lo + p_.threshold_fraction * (hi - lo)));
            tdone_[i] = 1;
            --remaining;
          }
        }
      }
    }
  }
  det_.timings.binarise_ms += ms_since(t0);

  // Dark runs per row, then union-find between overlapping runs of adjacent rows.
  const auto t1 = Clock::now();
  n_runs_ = 0;
  runs_truncated_ = false;
  const int run_cap = static_cast<int>(runs_.size());
  int prev_tile_row = -1;
  for (int y = 0; y < h; ++y) {
    row_start_[static_cast<std::size_t>(y)] = n_runs_;
    if (y / T != prev_tile_row) {
      prev_tile_row = y / T;
      const std::uint8_t* tr = &tthr_[static_cast<std::size_t>(prev_tile_row * tw)];
      // Dark = at least dark_margin_dn below the threshold: shallow texture blobs vanish
      // (fewer runs to label) and the white margin around the arrow is kept.
      const int margin = p_.dark_margin_dn;
      for (int x = 0; x < w; ++x) {
        const std::uint8_t t = tr[x / T];
        thr_row_[static_cast<std::size_t>(x)] = t;
        thr_dark_row_[static_cast<std::size_t>(x)] = static_cast<std::uint8_t>(std::max(0, t - margin));
      }
    }
    const std::uint8_t* row = &dec_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
    std::uint8_t* m = mask_row_.data();
    const std::uint8_t* td = thr_dark_row_.data();
    for (int x = 0; x < w; ++x) m[x] = row[x] < td[x] ? 1 : 0;
    m[w] = 0;
    int x = 0;
    while (x < w) {
      // Skip 8 light pixels at a time.
      while (x + 8 <= w) {
        std::uint64_t word;
        std::copy(m + x, m + x + 8, reinterpret_cast<std::uint8_t*>(&word));
        if (word != 0) break;
        x += 8;
      }
      while (x < w && !m[x]) ++x;
      if (x >= w) break;
      const int c0 = x;
      std::int32_t depth = 0;
      while (m[x]) {
        depth += thr_row_[static_cast<std::size_t>(x)] - row[x];
        ++x;
      }
      if (n_runs_ >= run_cap) {
        runs_truncated_ = true;
        break;
      }
      runs_[static_cast<std::size_t>(n_runs_)] = Run{y, c0, x, depth, thr_dark_row_[static_cast<std::size_t>(c0)]};
      parent_[static_cast<std::size_t>(n_runs_)] = n_runs_;
      ++n_runs_;
    }
    if (y > 0) {
      int a = row_start_[static_cast<std::size_t>(y - 1)], a_end = row_start_[static_cast<std::size_t>(y)];
      int b = row_start_[static_cast<std::size_t>(y)];
      const int b_end = n_runs_;
      while (a < a_end && b < b_end) {
        const Run& ra = runs_[static_cast<std::size_t>(a)];
        const Run& rb = runs_[static_cast<std::size_t>(b)];
        if (ra.c0 < rb.c1 && rb.c0 < ra.c1) {
          const int pa = find(a), pb = find(b);
          if (pa != pb) parent_[static_cast<std::size_t>(std::max(pa, pb))] = std::min(pa, pb);
        }
        if (ra.c1 < rb.c1) ++a; else ++b;
      }
    }
    if (runs_truncated_) break;
  }
  row_start_[static_cast<std::size_t>(h)] = n_runs_;

  n_comps_ = 0;
  for (int i = 0; i < n_runs_; ++i) {
    const int root = find(i);
    int& ci = comp_of_root_[static_cast<std::size_t>(root)];
    const Run& r = runs_[static_cast<std::size_t>(i)];
    if (ci < 0) {
      ci = n_comps_++;
      comps_[static_cast<std::size_t>(ci)] = Component{0, 0, r.thr, 0, 0, r.c0, r.row, r.c1 - 1, r.row};
    }
    Component& c = comps_[static_cast<std::size_t>(ci)];
    const std::int64_t len = r.c1 - r.c0;
    c.area += len;
    c.depth += r.depth;
    c.sx += (static_cast<std::int64_t>(r.c0) + r.c1 - 1) * len / 2;
    c.sy += static_cast<std::int64_t>(r.row) * len;
    c.x0 = std::min(c.x0, r.c0);
    c.x1 = std::max(c.x1, r.c1 - 1);
    c.y1 = std::max(c.y1, r.row);
  }
  for (int i = 0; i < n_runs_; ++i) comp_of_root_[static_cast<std::size_t>(find(i))] = -1;
  det_.timings.components = n_comps_;
  det_.timings.segment_ms += ms_since(t1);
}

double Detector::sample_bilinear(const cv::Mat& grey, double x, double y) const noexcept {
  x = std::clamp(x, 0.0, width_ - 1.001);
  y = std::clamp(y, 0.0, height_ - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = grey.ptr<std::uint8_t>(y0 + 1) + x0;
  return (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
}

// Full-resolution re-segmentation of a small candidate: flood fill (4-connected) of the
// pixels below the candidate's threshold from the darkest pixel near its centre, inside a
// window of 1.6× the estimated side. The white margin stops the fill; a fill that reaches
// the window border has merged with the ground and is rejected.
bool Detector::seed_full_res(const cv::Mat& grey, int thr, Eigen::Vector2d& c, double& s) {
  const int half = std::min(kSeedWindow / 2 - 1, static_cast<int>(std::ceil(0.8 * s)) + 2);
  const int cx = static_cast<int>(std::lround(c.x())), cy = static_cast<int>(std::lround(c.y()));
  // The window is clipped by the image; a fill that reaches its edge is rejected either
  // way (merged with the ground, or cut by the image border).
  const int x0 = std::max(0, cx - half), y0 = std::max(0, cy - half);
  const int x1 = std::min(width_ - 1, cx + half), y1 = std::min(height_ - 1, cy + half);
  const int ww = x1 - x0 + 1, wh = y1 - y0 + 1;
  if (ww < 3 || wh < 3) return false;
  // Seed: darkest pixel within ±0.2 s of the estimate.
  const int r_seed = std::max(1, static_cast<int>(0.2 * s));
  int best = 256, sx = -1, sy = -1;
  for (int y = std::max(y0 + 1, cy - r_seed); y <= std::min(y1 - 1, cy + r_seed); ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y);
    for (int x = std::max(x0 + 1, cx - r_seed); x <= std::min(x1 - 1, cx + r_seed); ++x) {
      if (row[x] < best) {
        best = row[x];
        sx = x - x0;
        sy = y - y0;
      }
    }
  }
  if (sx < 0 || best >= thr) return false;
  for (int y = 0; y < wh; ++y) {
    const std::uint8_t* row = grey.ptr<std::uint8_t>(y0 + y) + x0;
    std::uint8_t* m = &seed_mask_[static_cast<std::size_t>(y * ww)];
    for (int x = 0; x < ww; ++x) m[x] = row[x] < thr ? 1 : 0;
  }
  int top = 0;
  seed_stack_[static_cast<std::size_t>(top++)] = sy * ww + sx;
  seed_mask_[static_cast<std::size_t>(sy * ww + sx)] = 2;
  std::int64_t n = 0, mx = 0, my = 0;
  while (top > 0) {
    const int idx = seed_stack_[static_cast<std::size_t>(--top)];
    const int x = idx % ww, y = idx / ww;
    if (x == 0 || y == 0 || x == ww - 1 || y == wh - 1) return false;
    ++n;
    mx += x;
    my += y;
    for (const int nb : {idx - 1, idx + 1, idx - ww, idx + ww}) {
      if (seed_mask_[static_cast<std::size_t>(nb)] == 1) {
        seed_mask_[static_cast<std::size_t>(nb)] = 2;
        seed_stack_[static_cast<std::size_t>(top++)] = nb;
      }
    }
  }
  if (n < 4) return false;
  c = Eigen::Vector2d(x0 + static_cast<double>(mx) / n, y0 + static_cast<double>(my) / n);
  s = std::sqrt(static_cast<double>(n) / target::kDarkAreaFraction);
  return true;
}

// Darkness-weighted centroid and area over the disc of radius kDiscRadius·s. The arrow's
// dark mass is centred on the extent's centre by design (target.hpp), so the centroid of
// (white − I) is the centre; the mass / (white − black) is the dark area = f·side².
bool Detector::disc_inside(const Eigen::Vector2d& c, double rd) const noexcept {
  return c.x() - rd >= 0 && c.y() - rd >= 0 && c.x() + rd <= width_ - 1 && c.y() + rd <= height_ - 1;
}

namespace {
// Visits the pixels of the disc of radius rd around c on a grid of step st, row by row:
// row_fn(y, row pointer, x_lo, x_hi) for every non-empty row span (x_hi inclusive). The
// disc must be inside the image (Detector::disc_inside).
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
}  // namespace

bool Detector::refine_candidate(const cv::Mat& grey, Eigen::Vector2d c, double s, Candidate& out) {
  const double f = target::kDarkAreaFraction;
  double white = 0, black = 0;
  out.white = out.black = 0;
  for (int it = 0; it < p_.refine_iterations; ++it) {
    const double rd = kDiscRadius * s;
    if (!disc_inside(c, rd)) return false;
    const int st = std::max(1, static_cast<int>(s / kRefineSamplesAcross));
    std::array<std::int32_t, 256> hist{};
    std::int64_t n = 0, sx = 0, sy = 0, si = 0, six = 0, siy = 0;
    for_each_disc_row(grey, c, rd, st, [&](int y, const std::uint8_t* row, int x_lo, int x_hi) {
      std::int64_t rn = 0, rsx = 0, rsi = 0, rsix = 0;
      for (int x = x_lo; x <= x_hi; x += st) {
        const int v = row[x];
        ++hist[static_cast<std::size_t>(v)];
        ++rn;
        rsx += x;
        rsi += v;
        rsix += static_cast<std::int64_t>(v) * x;
      }
      n += rn;
      sx += rsx;
      sy += rn * y;
      si += rsi;
      six += rsix;
      siy += rsi * y;
    });
    if (n < 16) return false;
    // Levels: medians of the expected dark and white populations of the disc.
    const double dark_frac = std::clamp(f / (kPi * kDiscRadius * kDiscRadius), 0.05, 0.95);
    const auto rank_value = [&](double rank) {
      std::int64_t acc = 0;
      for (int v = 0; v < 256; ++v) {
        acc += hist[static_cast<std::size_t>(v)];
        if (static_cast<double>(acc) > rank) return static_cast<double>(v);
      }
      return 255.0;
    };
    black = rank_value(0.5 * dark_frac * static_cast<double>(n));
    white = rank_value(static_cast<double>(n) - 0.5 * (1.0 - dark_frac) * static_cast<double>(n));
    if (white - black < p_.min_target_contrast_dn) return false;
    if (it == 0) {
      // The first levels come from around the component itself and stay usable for the
      // binary fallback even if the mass below turns out contaminated.
      out.white = white;
      out.black = black;
    }
    const double mass = white * static_cast<double>(n) - static_cast<double>(si);
    if (mass <= 0) return false;
    const double mx = (white * static_cast<double>(sx) - static_cast<double>(six)) / mass;
    const double my = (white * static_cast<double>(sy) - static_cast<double>(siy)) / mass;
    const double area = mass * st * st / (white - black);
    const double s_new = std::sqrt(area / f);
    if (!std::isfinite(mx) || !std::isfinite(my) || !(s_new > 0)) return false;
    // An estimate that jumps has mixed ground or a shadow into the mass: give up (the
    // caller falls back to the binary component with the last good levels).
    if ((Eigen::Vector2d(mx, my) - c).norm() > 0.2 * s || std::abs(s_new / s - 1.0) > 0.35) return false;
    out.white = white;
    out.black = black;
    c = Eigen::Vector2d(mx, my);
    s = s_new;
  }
  if (s < p_.min_size_px || s > p_.max_size_px) return false;
  if (!disc_inside(c, kDiscRadius * s)) return false;
  out.center_px = c;
  out.size_px = s;
  out.white = white;
  out.black = black;
  out.nest_visible = nest_visible(grey, c, s, white, black);
  return true;
}

// Nest check: the big target carries the small one's white square at its centre; a
// genuine small target is dark there. Meaningful once the nest spans a few pixels.
bool Detector::nest_visible(const cv::Mat& grey, const Eigen::Vector2d& c, double s, double white,
                            double black) const noexcept {
  const double nest = s * spec_.small_size_m / spec_.big_size_m;
  if (nest < 4.0) return false;
  double acc = 0;
  int cnt = 0;
  for (int a = -2; a <= 2; ++a) {
    for (int b = -2; b <= 2; ++b) {
      acc += sample_bilinear(grey, c.x() + 0.18 * nest * b, c.y() + 0.18 * nest * a);
      ++cnt;
    }
  }
  return acc / cnt > 0.5 * (white + black);
}

// Centre of the clearly dark pixels of the disc: weight clamp((t − I)/(t − black), 0, 1)
// with t = black + kShadowLevelFraction·(white − black), iterated like refine_candidate. A
// shadowed white margin (between the levels) carries no weight; the arrow stays dark under
// a shadow and, saturated, weighs no more there. The threshold erodes a blurred arrow
// slightly and evenly, so the centre stays on the arrow's axis. Used for marginal
// candidates only (shadow band, see evaluate_components).
bool Detector::dark_core_centre(const cv::Mat& grey, Candidate& cand, double& core_size_px) const noexcept {
  const double t = cand.black + kShadowLevelFraction * (cand.white - cand.black);
  const double s = cand.size_px;
  if (!(cand.white - cand.black >= p_.min_target_contrast_dn) || !(s > 0)) return false;
  Eigen::Vector2d c = cand.center_px;
  const double inv_ramp = 1.0 / (t - cand.black);
  const int st = std::max(1, static_cast<int>(s / kRefineSamplesAcross));
  double m = 0;
  for (int it = 0; it < p_.refine_iterations; ++it) {
    const double rd = kDiscRadius * s;
    if (!disc_inside(c, rd)) return false;
    double mx = 0, my = 0;
    m = 0;
    for_each_disc_row(grey, c, rd, st, [&](int y, const std::uint8_t* row, int x_lo, int x_hi) {
      double rm = 0, rmx = 0;
      for (int x = x_lo; x <= x_hi; x += st) {
        // Saturated at black: a shadowed (darker) arrow weighs no more than a lit one.
        const double wgt = std::min(1.0, (t - row[x]) * inv_ramp);
        if (wgt <= 0) continue;
        rm += wgt;
        rmx += wgt * x;
      }
      m += rm;
      mx += rmx;
      my += rm * y;
    });
    if (!(m > 0)) return false;
    const Eigen::Vector2d c_new(mx / m, my / m);
    if ((c_new - cand.center_px).norm() > 0.2 * s) return false;
    c = c_new;
  }
  cand.center_px = c;
  // Dark area below t (slightly eroded by blur) → a size estimate to try.
  core_size_px = std::sqrt(m * st * st / target::kDarkAreaFraction);
  return true;
}

// Perspective refinement. The similarity pose (centre, angle, size) predicts each of the
// arrow's 7 edges in the image; along each edge's normal the crossing of the level midway
// between black and white is found with sub-pixel interpolation (a symmetric blur moves
// it by nothing), lines are fitted (total least squares), adjacent lines intersect in the
// 7 vertices, and the homography from the unit pattern to the image follows by a
// normalised DLT. Fixed-size Eigen types: no allocation.
bool Detector::refine_homography(const cv::Mat& grey, Candidate& cand) const noexcept {
  constexpr double a = target::kArrowHalf, w = target::kShaftHalfWidth;
  constexpr double V[7][2] = {{0, a}, {-a, 0}, {-w, 0}, {-w, -a}, {w, -a}, {w, 0}, {a, 0}};
  const double s = cand.size_px, th = cand.angle_rad;
  const Eigen::Vector2d r_hat(std::cos(th), std::sin(th)), u_hat(std::sin(th), -std::cos(th));
  const auto to_img = [&](double x, double y) -> Eigen::Vector2d { return cand.center_px + s * (x * r_hat + y * u_hat); };
  const double level = 0.5 * (cand.white + cand.black);
  // Search ±range along the normal: inside the white margin (0.12 s) and past the
  // similarity model's error under perspective.
  const double range = std::min(0.09 * s, 0.04 * s + 4.0);
  const double step = 0.5;
  const int n_steps = static_cast<int>(range / step);
  const int ns = std::clamp(p_.edge_samples, 3, 32);
  Eigen::Vector3d lines[7];
  for (int e = 0; e < 7; ++e) {
    const Eigen::Vector2d A = to_img(V[e][0], V[e][1]);
    const Eigen::Vector2d B = to_img(V[(e + 1) % 7][0], V[(e + 1) % 7][1]);
    const Eigen::Vector2d dir = (B - A).normalized();
    // Vertices run counter-clockwise in pattern axes (y up) = clockwise in the image
    // (y down): the outward normal is the edge direction rotated by −90° in the image.
    const Eigen::Vector2d nrm(-dir.y(), dir.x());
    double pts[32][2];
    int np = 0;
    for (int k = 0; k < ns; ++k) {
      const double t = 0.15 + 0.7 * (k + 0.5) / ns;
      const Eigen::Vector2d p0 = A + t * (B - A);
      // Walk outwards from the inner end; the first dark→light crossing is the edge.
      double prev = sample_bilinear(grey, p0.x() - n_steps * step * nrm.x(), p0.y() - n_steps * step * nrm.y());
      if (prev >= level) continue;  // inner end not dark: edge not where predicted
      for (int q = -n_steps + 1; q <= n_steps; ++q) {
        const double d = q * step;
        const double v = sample_bilinear(grey, p0.x() + d * nrm.x(), p0.y() + d * nrm.y());
        if (v >= level) {
          const double frac = (level - prev) / (v - prev);
          const double dd = d - step + frac * step;
          pts[np][0] = p0.x() + dd * nrm.x();
          pts[np][1] = p0.y() + dd * nrm.y();
          ++np;
          break;
        }
        prev = v;
      }
    }
    if (np < std::max(3, ns / 2)) return false;
    double mx = 0, my = 0;
    for (int i = 0; i < np; ++i) {
      mx += pts[i][0];
      my += pts[i][1];
    }
    mx /= np;
    my /= np;
    double sxx = 0, sxy = 0, syy = 0;
    for (int i = 0; i < np; ++i) {
      const double dx = pts[i][0] - mx, dy = pts[i][1] - my;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
    }
    // Line normal = eigenvector of the smaller eigenvalue of the scatter matrix.
    const double ang = 0.5 * std::atan2(2 * sxy, sxx - syy);  // direction of the line
    const Eigen::Vector2d ln(-std::sin(ang), std::cos(ang));
    const double lam_small = 0.5 * (sxx + syy) - std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
    if (lam_small / np > 1.0) return false;  // points scatter > 1 px rms off the line
    lines[e] = Eigen::Vector3d(ln.x(), ln.y(), -(ln.x() * mx + ln.y() * my));
  }
  // Vertex i = intersection of edge i−1 and edge i.
  Eigen::Vector2d img_v[7];
  for (int i = 0; i < 7; ++i) {
    const Eigen::Vector3d x = lines[(i + 6) % 7].cross(lines[i]);
    if (std::abs(x.z()) < 1e-9) return false;
    img_v[i] = x.hnormalized();
    if ((img_v[i] - to_img(V[i][0], V[i][1])).norm() > 0.12 * s + 3.0) return false;
  }
  // Normalised DLT (pattern side is already unit-scaled; normalise the image points).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& v : img_v) mean += v;
  mean /= 7.0;
  double spread = 0;
  for (const auto& v : img_v) spread += (v - mean).norm();
  spread /= 7.0;
  if (!(spread > 0)) return false;
  const double k = 1.0 / spread;
  Eigen::Matrix<double, 14, 9> M;
  for (int i = 0; i < 7; ++i) {
    const double X = V[i][0], Y = V[i][1];
    const double x = (img_v[i].x() - mean.x()) * k, y = (img_v[i].y() - mean.y()) * k;
    M.row(2 * i) << X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x;
    M.row(2 * i + 1) << 0, 0, 0, X, Y, 1, -y * X, -y * Y, -y;
  }
  const Eigen::Matrix<double, 9, 9> MtM = M.transpose() * M;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> es(MtM);
  const Eigen::Matrix<double, 9, 1> h = es.eigenvectors().col(0);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const auto map = [&](double X, double Y) -> Eigen::Vector2d {
    const Eigen::Vector3d q = H * Eigen::Vector3d(X, Y, 1);
    return Eigen::Vector2d(q.x() / q.z() / k + mean.x(), q.y() / q.z() / k + mean.y());
  };
  const Eigen::Vector2d c = map(0, 0);
  const Eigen::Vector2d up = map(0, 0.01) - c;
  if (!c.allFinite() || (c - cand.center_px).norm() > 0.05 * s + 1.0) return false;
  // Apparent side: square root of the projected extent's area (shoelace).
  const Eigen::Vector2d q0 = map(-0.5, -0.5), q1 = map(0.5, -0.5), q2 = map(0.5, 0.5), q3 = map(-0.5, 0.5);
  const double area = 0.5 * std::abs((q0.x() * q1.y() - q1.x() * q0.y()) + (q1.x() * q2.y() - q2.x() * q1.y()) +
                                     (q2.x() * q3.y() - q3.x() * q2.y()) + (q3.x() * q0.y() - q0.x() * q3.y()));
  cand.center_px = c;
  cand.angle_rad = std::atan2(up.x(), -up.y());
  cand.size_px = std::sqrt(area);
  cand.corners[0] = q0;
  cand.corners[1] = q1;
  cand.corners[2] = q2;
  cand.corners[3] = q3;
  Eigen::Matrix3d T_inv;
  T_inv << 1.0 / k, 0, mean.x(), 0, 1.0 / k, mean.y(), 0, 0, 1;
  cand.homography = T_inv * H;
  cand.has_corners = true;
  return true;
}

// Whether a square of side s centred at c, rotated by angle, lies inside the image with
// margin_px to spare.
bool Detector::extent_inside(const Eigen::Vector2d& c, double s, double angle, double margin_px) const noexcept {
  const double h = 0.5 * s * (std::abs(std::cos(angle)) + std::abs(std::sin(angle))) + margin_px;
  return c.x() - h >= 0 && c.y() - h >= 0 && c.x() + h <= width_ - 1 && c.y() + h <= height_ - 1;
}

// Normalised correlation (eq. 2–4) of the unrotated template with the image sampled
// through the candidate's homography (pattern → image): verifies an oblique view.
double Detector::correlate_homography(const Candidate& cand) noexcept {
  const Eigen::Matrix3d& H = cand.homography;
  double sum = 0, sum2 = 0;
  for (int m = 0; m < mask_n_; ++m) {
    // Template grid offsets are image axes (y down) for rotation 0 = pattern (x, −y).
    const Eigen::Vector3d q = H * Eigen::Vector3d(mask_u_[static_cast<std::size_t>(m)], -mask_v_[static_cast<std::size_t>(m)], 1.0);
    const double v = sample_bilinear(*frame_, q.x() / q.z(), q.y() / q.z());
    sample_[static_cast<std::size_t>(m)] = static_cast<float>(v);
    sum += v;
    sum2 += v * v;
  }
  const double mean = sum / mask_n_;
  const double var = sum2 / mask_n_ - mean * mean;
  if (var <= 1e-6) return -1.0;
  const double inv_sd = 1.0 / std::sqrt(var);
  double acc = 0;
  for (int m = 0; m < mask_n_; ++m) acc += (sample_[static_cast<std::size_t>(m)] - mean) * inv_sd * bank_[static_cast<std::size_t>(m)];
  return acc / mask_n_;
}

// Whether a detected target's square extent lies inside the image: the homography's
// corners when the perspective refinement ran, else the rotated square.
bool Detector::corners_inside(const Candidate& cand, double margin_px) const noexcept {
  if (!cand.has_corners) return extent_inside(cand.center_px, cand.size_px, cand.angle_rad, margin_px);
  for (const auto& q : cand.corners) {
    if (q.x() < margin_px || q.y() < margin_px || q.x() > width_ - 1 - margin_px || q.y() > height_ - 1 - margin_px) {
      return false;
    }
  }
  return true;
}

// Binarisation threshold of the tile holding full-resolution point (x, y); 0 = none.
double Detector::threshold_at(double x, double y) const noexcept {
  const int T = p_.tile_px;
  const int tx = std::clamp(static_cast<int>((x - region_.x) / cur_dec_) / T, 0, tiles_w_ - 1);
  const int ty = std::clamp(static_cast<int>((y - region_.y) / cur_dec_) / T, 0, tiles_h_ - 1);
  return tthr_[static_cast<std::size_t>(ty * tiles_w_ + tx)];
}

// Resample the candidate's disc to the template grid, normalise (eq. 2) and correlate with
// the rotated bank (eq. 3–4): coarse pass, then the neighbouring rotations, then a parabola.
// With local_levels, each sample is first soft-binarised against its tile's threshold,
// clamp((I − thr)/Δ, −1, 1), Δ = a quarter of the target's contrast: a shadow edge
// across the target then no longer breaks the normalisation of eq. 2. With shadow_robust,
// samples between the black and white levels are left out and the template is
// renormalised over the rest (a shadow band across the white margin).
void Detector::correlate(Candidate& cand, Samples mode) noexcept {
  const bool local_levels = mode == Samples::local_levels;
  const bool shadow_robust = mode == Samples::shadow_robust;
  const double s = cand.size_px;
  const int n = p_.template_px;
  const double px = s / n;
  // Supersampling per template pixel: enough to average a large target's cell (anti-
  // aliasing); capped at 2×2 since the templates are blurred by template_blur_px (0.7 cell)
  // anyway. 3×3 raised the score of a 250–600 px target by only 0.003 and cost 2.2× the
  // samples: the tracked 600-px frame took 0.33–0.36 ms instead of 0.25–0.28 ms (README,
  // Measured).
  const int ss = std::clamp(static_cast<int>(std::ceil(px / 3.0)), 1, 2);
  const double sub = px / ss;
  const double off0 = -0.5 * px + 0.5 * sub;
  const double cx = cand.center_px.x(), cy = cand.center_px.y();
  const double soft_delta = std::max(4.0, 0.25 * (cand.white - cand.black));
  const double keep_lo = cand.black + kShadowLevelFraction * (cand.white - cand.black);
  const double keep_hi = cand.white - kShadowLevelFraction * (cand.white - cand.black);
  int n_keep = 0;
  double sum = 0, sum2 = 0;
  for (int m = 0; m < mask_n_; ++m) {
    const double bx = cx + mask_u_[static_cast<std::size_t>(m)] * s + off0;
    const double by = cy + mask_v_[static_cast<std::size_t>(m)] * s + off0;
    double acc = 0;
    for (int a = 0; a < ss; ++a) {
      for (int b = 0; b < ss; ++b) acc += sample_bilinear(*frame_, bx + b * sub, by + a * sub);
    }
    double v = acc / (ss * ss);
    if (local_levels) {
      double t = threshold_at(bx, by);
      if (t <= 0) t = 0.5 * (cand.white + cand.black);
      v = std::clamp((v - t) / soft_delta, -1.0, 1.0);
    }
    sample_[static_cast<std::size_t>(m)] = static_cast<float>(v);
    if (shadow_robust) {
      // Neither clearly black nor clearly white: a shadowed white (or a blurred edge,
      // dropped symmetrically on both sides of it). Left out of eq. 2–4.
      const bool keep = v <= keep_lo || v >= keep_hi;
      keep_[static_cast<std::size_t>(m)] = keep ? 1.0f : 0.0f;
      if (!keep) continue;
      ++n_keep;
    }
    sum += v;
    sum2 += v * v;
  }
  cand.score = -1;
  if (shadow_robust && n_keep < kShadowMinKept * mask_n_) return;
  const double n_used = shadow_robust ? static_cast<double>(n_keep) : static_cast<double>(mask_n_);
  const double mean = sum / n_used;
  const double var = sum2 / n_used - mean * mean;
  if (var <= 1e-6) return;
  const float inv_sd = static_cast<float>(1.0 / std::sqrt(var));
  const float fmean = static_cast<float>(mean);
  for (int m = 0; m < mask_n_; ++m) {
    float& f = sample_[static_cast<std::size_t>(m)];
    f = (f - fmean) * inv_sd;
    if (shadow_robust) f *= keep_[static_cast<std::size_t>(m)];
  }
  const auto score_at = [&](int k) {
    k = ((k % n_angles_) + n_angles_) % n_angles_;
    const float* t = &bank_[static_cast<std::size_t>(k) * static_cast<std::size_t>(mask_n_)];
    const float* f = sample_.data();
    if (shadow_robust) {
      // Normalised correlation over the kept samples only: the template's mean and
      // variance over that subset differ per rotation.
      const float* w = keep_.data();
      float ft = 0, wt = 0, wt2 = 0;
      for (int m = 0; m < mask_n_; ++m) {
        ft += f[m] * t[m];
        wt += w[m] * t[m];
        wt2 += w[m] * t[m] * t[m];
      }
      const double mt = wt / n_used;
      const double vt = wt2 / n_used - mt * mt;
      const double r = vt > 1e-6 ? ft / (n_used * std::sqrt(vt)) : -1.0;
      scores_[static_cast<std::size_t>(k)] = r;
      return r;
    }
    float a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0;
    int m = 0;
    for (; m + 8 <= mask_n_; m += 8) {
      a0 += f[m] * t[m];
      a1 += f[m + 1] * t[m + 1];
      a2 += f[m + 2] * t[m + 2];
      a3 += f[m + 3] * t[m + 3];
      a4 += f[m + 4] * t[m + 4];
      a5 += f[m + 5] * t[m + 5];
      a6 += f[m + 6] * t[m + 6];
      a7 += f[m + 7] * t[m + 7];
    }
    for (; m < mask_n_; ++m) a0 += f[m] * t[m];
    const double r = static_cast<double>((a0 + a1) + (a2 + a3) + (a4 + a5) + (a6 + a7)) / mask_n_;
    scores_[static_cast<std::size_t>(k)] = r;
    return r;
  };
  const int coarse = std::max(1, static_cast<int>(std::lround(p_.coarse_step_deg / p_.angle_step_deg)));
  int best_k = 0;
  double best = -2;
  for (int k = 0; k < n_angles_; k += coarse) {
    const double r = score_at(k);
    if (r > best) {
      best = r;
      best_k = k;
    }
  }
  // Hopeless candidates (ground texture) stop after the coarse pass.
  if (best < p_.min_score - 0.25) {
    cand.score = best;
    return;
  }
  const int centre_k = best_k;
  for (int d = -coarse + 1; d < coarse; ++d) {
    if (d == 0) continue;
    const double r = score_at(centre_k + d);
    if (r > best) {
      best = r;
      best_k = centre_k + d;
    }
  }
  const double sm = score_at(best_k - 1), sp = score_at(best_k + 1);
  const double denom = sm - 2 * best + sp;
  const double delta = denom < 0 ? std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5) : 0.0;
  cand.angle_rad = wrap_pi((best_k + delta) * 2 * kPi / n_angles_);
  cand.score = std::min(1.0, best - 0.25 * (sm - sp) * delta);
}

// Geometric prefilters on the decimated components, then refinement, correlation and
// checks; verified candidates are appended to verified_ (duplicates of earlier ones skipped).
void Detector::evaluate_components(const cv::Mat& grey, const cv::Rect& region, int dec, double s_lo, double s_hi) {
  const auto t_match = Clock::now();
  int n_cand = 0;
  for (int i = 0; i < n_comps_; ++i) {
    const Component& c = comps_[static_cast<std::size_t>(i)];
    const int bw = c.x1 - c.x0 + 1, bh = c.y1 - c.y0 + 1;
    const double s_est = ((std::max(bw, bh) + 1) * dec + dec) * kBboxToSide;
    if (s_est < 0.7 * p_.min_size_px || s_est > 1.3 * p_.max_size_px) continue;
    if (s_est < s_lo || s_est > s_hi) continue;
    // Shape tests only where the decimated blob has a shape: a 10–15 px arrow erodes to a
    // sliver of a few decimated pixels.
    if (std::max(bw, bh) >= 6 && static_cast<double>(std::max(bw, bh) + 1) > p_.max_aspect * (std::min(bw, bh) + 1)) {
      continue;
    }
    if (static_cast<double>(c.depth) < p_.min_depth_dn * static_cast<double>(c.area)) continue;
    if (c.area >= 12) {
      const double fill = static_cast<double>(c.area) / (static_cast<double>(bw) * bh);
      if (fill < p_.min_fill || fill > p_.max_fill) continue;
    }
    cand_idx_[static_cast<std::size_t>(n_cand++)] = i;
  }
  det_.timings.candidates += n_cand;
  const int n_eval = std::min(n_cand, p_.max_candidates);
  std::partial_sort(cand_idx_.begin(), cand_idx_.begin() + n_eval, cand_idx_.begin() + n_cand,
                    [&](int a, int b) {
                      const Component& ca = comps_[static_cast<std::size_t>(a)];
                      const Component& cb = comps_[static_cast<std::size_t>(b)];
                      return ca.depth * cb.area > cb.depth * ca.area;  // mean depth, deepest first
                    });
  for (int q = 0; q < n_eval; ++q) {
    const Component& c = comps_[static_cast<std::size_t>(cand_idx_[static_cast<std::size_t>(q)])];
    const int bw = c.x1 - c.x0 + 1, bh = c.y1 - c.y0 + 1;
    const Eigen::Vector2d c0(region.x + 0.5 * (c.x0 + c.x1) * dec + 0.5 * (dec - 1),
                             region.y + 0.5 * (c.y0 + c.y1) * dec + 0.5 * (dec - 1));
    // Max-decimation erodes the dark arrow by about dec/2 per side: add it back.
    double s0 = ((std::max(bw, bh) + 1) * dec + dec) * kBboxToSide;
    Eigen::Vector2d c_seed = c0;
    if (s0 < p_.full_res_seed_below_px && !seed_full_res(grey, c.thr, c_seed, s0)) continue;
    Candidate cand;
    const bool ok_refine = refine_candidate(grey, c_seed, s0, cand);
    if (!ok_refine) {
      // The darkness mass assumes one white level over the target; a shadow edge across
      // it breaks that. Fall back to the binary component (decimated, or the full-
      // resolution seed), whose threshold follows the shadow.
      if (!(cand.white - cand.black >= p_.min_target_contrast_dn)) continue;
      if (s0 < p_.full_res_seed_below_px) {
        cand.center_px = c_seed;
        cand.size_px = s0;
      } else {
        const double ca = static_cast<double>(c.area);
        cand.center_px = Eigen::Vector2d(region.x + static_cast<double>(c.sx) / ca * dec + 0.5 * (dec - 1),
                                         region.y + static_cast<double>(c.sy) / ca * dec + 0.5 * (dec - 1));
        cand.size_px = std::sqrt(ca / target::kDarkAreaFraction) * dec + dec;
      }
      const double rd = kDiscRadius * cand.size_px;
      if (cand.center_px.x() - rd < 0 || cand.center_px.y() - rd < 0 || cand.center_px.x() + rd > width_ - 1 ||
          cand.center_px.y() + rd > height_ - 1) {
        continue;
      }
    }
    bool dup = false;
    for (int v = 0; v < n_verified_; ++v) {
      const Candidate& o = verified_[static_cast<std::size_t>(v)];
      if ((o.center_px - cand.center_px).norm() < 0.1 * cand.size_px &&
          std::abs(std::log(o.size_px / cand.size_px)) < 0.2) {
        dup = true;
      }
    }
    if (dup) continue;
    correlate(cand, ok_refine ? Samples::raw : Samples::local_levels);
    bool shadowed = false;  // verified by the shadow-robust correlation
    if (cand.score < p_.min_score + 0.05 && cand.score > p_.min_score - 0.2) {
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
      const bool have_core = s_ref >= kShadowMinSizePx && dark_core_centre(grey, core, s_core);
      const bool band_signalled =
          have_core && (core.center_px - cand.center_px).norm() > kShadowCentreShift * s_ref + 0.5;
      const auto try_shadow = [&]() {
        for (const double s_try : {s_ref, s0, s_core}) {
          Candidate a = core;
          a.size_px = s_try;
          correlate(a, Samples::shadow_robust);
          if (a.score >= p_.min_score && a.score > best.score) {
            best = a;
            shadowed = true;
          }
          if (a.score < p_.min_score - kShadowHopeless) break;
        }
        if (shadowed) best.nest_visible = nest_visible(grey, best.center_px, best.size_px, best.white, best.black);
      };
      if (band_signalled) try_shadow();
      if (!shadowed) {
        for (const Samples mode : {Samples::raw, Samples::local_levels}) {
          for (const double s_try : {s_ref, s0}) {
            if (mode == Samples::raw && s_try == s_ref) continue;
            Candidate alt = cand;
            alt.size_px = s_try;
            correlate(alt, mode);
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
            correlate(alt, Samples::raw);
            if (alt.score > best.score) best = alt;
          }
        }
        if (have_core && !band_signalled && best.score < p_.min_score) try_shadow();
      }
      cand = best;
    }
    if (cand.score < p_.min_score) {
      // Strongly oblique views (near the image border at low height) are projective
      // enough that a rigid template fails: fit the homography from the edges anyway and
      // verify through it.
      if (cand.score < p_.min_score - 0.2 || cand.size_px < p_.homography_min_px) continue;
      Candidate alt = cand;
      if (!refine_homography(grey, alt)) continue;
      alt.score = correlate_homography(alt);
      if (alt.score < p_.min_score) continue;
      cand = alt;
    } else if (p_.homography_min_px > 0 && cand.size_px >= p_.homography_min_px && !shadowed) {
      // (Not under a shadow band: the level crossings along the edges it covers would
      // land on the band's border and bias the lines.)
      refine_homography(grey, cand);
    }
    if (n_verified_ < static_cast<int>(verified_.size())) verified_[static_cast<std::size_t>(n_verified_++)] = cand;
  }

  det_.timings.match_ms += ms_since(t_match);
}

const Detection& Detector::detect(const cv::Mat& grey, double height_hint_m) {
  const auto t_start = Clock::now();
  if (grey.type() != CV_8UC1 || grey.cols != width_ || grey.rows != height_) {
    throw std::invalid_argument("Detector::detect: expected a " + std::to_string(width_) + "×" +
                                std::to_string(height_) + " CV_8UC1 frame");
  }
  frame_ = &grey;
  det_.timings = StageTimings{};
  const double ratio_bs = spec_.big_size_m / spec_.small_size_m;
  const bool have_h = height_hint_m > 0 && p_.fx_px > 0;

  // ---- search region (§3.2.4–3.2.5) ----
  cv::Rect region(0, 0, width_, height_), small_region;
  SearchMode mode = SearchMode::full;
  int dec = p_.decimate, small_dec = 1;
  bool small_pass = false;
  double s_lo = 0, s_hi = 1e30, s_track = 0;  // size window of the main pass; predicted big side
  double s_roi_track = 0;
  bool want_small_too = false;
  if (locked_) {
    const double s_big = last_kind_ == TargetKind::big ? last_size_ : last_size_ * ratio_bs;
    const double s_small = s_big / ratio_bs;
    const Eigen::Vector2d c = last_c_ + vel_;
    // Keep the small target resolvable whenever the next frame may switch to it: the big
    // one near the border, or the eq. 6 ratio above the lower threshold.
    const bool big_fits = extent_inside(c, s_big, last_angle_, 0.0);
    const bool big_near_border = !extent_inside(c, 1.1 * s_big, last_angle_, 2.0 * vel_.norm() + 4.0);
    const bool near_switch = last_ratio_ > p_.thresh_val_px2_per_m * (1 - p_.switch_hysteresis);
    const double s_roi = (use_small_ || !big_fits) ? s_small : s_big;
    const double s_dec = s_roi;
    s_track = s_big;
    s_roi_track = s_roi;
    want_small_too = s_roi == s_big && (big_near_border || near_switch);
    // While tracking the big one, search the small one's neighbourhood too, at the small
    // one's decimation (it sits at the big one's centre).
    small_pass = s_roi == s_big && (big_near_border || near_switch) && frames_since_found_ == 0;
    double side = p_.track_roi_scale * s_roi + 2.0 * p_.track_motion_gain * vel_.norm() + 8.0;
    mode = SearchMode::tracking;
    if (frames_since_found_ > 0) {
      mode = SearchMode::growing;
      side *= std::pow(p_.grow_factor, frames_since_found_);
    }
    if (side >= 2.0 * std::max(width_, height_)) {
      locked_ = false;  // the region has grown to the whole frame: back to full search
      mode = SearchMode::full;
    } else {
      const int x0 = static_cast<int>(std::floor(c.x() - 0.5 * side));
      const int y0 = static_cast<int>(std::floor(c.y() - 0.5 * side));
      const int sd = static_cast<int>(std::ceil(side));
      region = cv::Rect(x0, y0, sd, sd) & cv::Rect(0, 0, width_, height_);
      dec = 1;
      while (dec * 2 <= p_.max_track_decimate && s_dec / (dec * 2) >= p_.track_min_dec_px) dec *= 2;
      const double cap = static_cast<double>(dec_.size());
      while (static_cast<double>(region.width / dec + 1) * (region.height / dec + 1) > cap) dec *= 2;
      if (region.width < 4 * dec || region.height < 4 * dec) {
        region = cv::Rect(0, 0, width_, height_);
        dec = p_.decimate;
        mode = SearchMode::full;
        locked_ = false;
      }
    }
  }
  if (small_pass && mode == SearchMode::tracking) {
    const double s_small = (last_kind_ == TargetKind::big ? last_size_ : last_size_ * ratio_bs) / ratio_bs;
    const Eigen::Vector2d c = last_c_ + vel_;
    const double side = p_.track_roi_scale * s_small + 2.0 * p_.track_motion_gain * vel_.norm() + 8.0;
    small_region = cv::Rect(static_cast<int>(std::floor(c.x() - 0.5 * side)), static_cast<int>(std::floor(c.y() - 0.5 * side)),
                            static_cast<int>(std::ceil(side)), static_cast<int>(std::ceil(side))) &
                   cv::Rect(0, 0, width_, height_);
    small_dec = 1;
    while (small_dec * 2 <= p_.max_track_decimate && s_small / (small_dec * 2) >= p_.track_min_dec_px) small_dec *= 2;
    small_pass = small_region.width >= 4 * small_dec && small_region.height >= 4 * small_dec &&
                 static_cast<double>(small_region.width / small_dec + 1) * (small_region.height / small_dec + 1) <=
                     static_cast<double>(dec_.size());
  } else {
    small_pass = false;
  }
  if (mode == SearchMode::tracking) {
    // Tracking: only components near the predicted size of the target(s) searched; the
    // big region also holds the small one, kept when a switch may be near and the
    // separate small pass is not run.
    const bool small_in_main = want_small_too && !small_pass;
    const double lo_target = (s_roi_track == s_track && !small_in_main) ? s_track : s_track / ratio_bs;
    s_lo = lo_target / p_.track_size_tolerance;
    s_hi = s_roi_track * p_.track_size_tolerance;
  }
  det_.mode = mode;
  det_.search_region = region;
  det_.timings.decimation = dec;

  binarise_and_label(grey, region, dec);

  // ---- candidates ----
  n_verified_ = 0;
  evaluate_components(grey, region, dec, s_lo, s_hi);
  if (small_pass) {
    binarise_and_label(grey, small_region, small_dec);
    const double s_small = s_track / ratio_bs;
    evaluate_components(grey, small_region, small_dec, s_small / p_.track_size_tolerance,
                        s_small * p_.track_size_tolerance);
  }
  const auto t_classify = Clock::now();

  // ---- classification: which target is each verified candidate ----
  int best_big = -1, best_small = -1;
  for (int v = 0; v < n_verified_; ++v) {
    const Candidate& cd = verified_[static_cast<std::size_t>(v)];
    TargetKind kind = TargetKind::big;
    if (have_h) {
      const double lb = std::abs(std::log(cd.size_px * height_hint_m / (p_.fx_px * spec_.big_size_m)));
      const double ls = std::abs(std::log(cd.size_px * height_hint_m / (p_.fx_px * spec_.small_size_m)));
      if (p_.size_height_tolerance > 0 && std::min(lb, ls) > std::log(p_.size_height_tolerance)) continue;
      kind = lb <= ls ? TargetKind::big : TargetKind::small;
    } else if (cd.nest_visible) {
      kind = TargetKind::big;
    } else if (cd.size_px * spec_.small_size_m / spec_.big_size_m >= 4.0) {
      kind = TargetKind::small;  // the nest would be visible if this were the big target
    } else {
      // Concentric partner ~B/S times larger → this is the small one.
      for (int o = 0; o < n_verified_; ++o) {
        const Candidate& oc = verified_[static_cast<std::size_t>(o)];
        if (o != v && (oc.center_px - cd.center_px).norm() < 0.1 * oc.size_px &&
            std::abs(std::log(oc.size_px / (cd.size_px * ratio_bs))) < 0.4) {
          kind = TargetKind::small;
        }
      }
      if (kind == TargetKind::big && locked_ && last_size_ > 0) {
        const double pb = last_kind_ == TargetKind::big ? last_size_ : last_size_ * ratio_bs;
        if (std::abs(std::log(cd.size_px / (pb / ratio_bs))) < std::abs(std::log(cd.size_px / pb))) {
          kind = TargetKind::small;
        }
      }
    }
    int& slot = kind == TargetKind::big ? best_big : best_small;
    if (slot < 0 || cd.score > verified_[static_cast<std::size_t>(slot)].score) slot = v;
  }
  // Prefer a small detection concentric with the chosen big one.
  if (best_big >= 0 && best_small >= 0) {
    const Candidate& b = verified_[static_cast<std::size_t>(best_big)];
    for (int v = 0; v < n_verified_; ++v) {
      const Candidate& cd = verified_[static_cast<std::size_t>(v)];
      if (v != best_big && (cd.center_px - b.center_px).norm() < 0.1 * b.size_px &&
          std::abs(std::log(b.size_px / (cd.size_px * ratio_bs))) < 0.4) {
        best_small = v;
        break;
      }
    }
  }

  // ---- eq. 6 switching with hysteresis, border fallback ----
  double s_big_est = 0;
  Eigen::Vector2d c_big_est = Eigen::Vector2d::Zero();
  if (best_big >= 0) {
    s_big_est = verified_[static_cast<std::size_t>(best_big)].size_px;
    c_big_est = verified_[static_cast<std::size_t>(best_big)].center_px;
  } else if (best_small >= 0) {
    s_big_est = verified_[static_cast<std::size_t>(best_small)].size_px * ratio_bs;
    c_big_est = verified_[static_cast<std::size_t>(best_small)].center_px;
  }
  det_.switch_ratio = 0;
  det_.big_cut_by_border = false;
  if (s_big_est > 0) {
    const double h = have_h ? height_hint_m : p_.fx_px * spec_.big_size_m / s_big_est;
    const double ratio = s_big_est * s_big_est / h;
    det_.switch_ratio = ratio;
    if (!use_small_ && ratio > p_.thresh_val_px2_per_m * (1 + p_.switch_hysteresis)) use_small_ = true;
    if (use_small_ && ratio < p_.thresh_val_px2_per_m * (1 - p_.switch_hysteresis)) use_small_ = false;
    const double ang = best_big >= 0 ? verified_[static_cast<std::size_t>(best_big)].angle_rad
                                     : verified_[static_cast<std::size_t>(best_small)].angle_rad;
    det_.big_cut_by_border = best_big >= 0
                                 ? !corners_inside(verified_[static_cast<std::size_t>(best_big)], p_.border_margin_px)
                                 : !extent_inside(c_big_est, s_big_est, ang, p_.border_margin_px);
  }
  last_ratio_ = det_.switch_ratio;
  int chosen = -1;
  TargetKind kind = TargetKind::none;
  const bool want_small = use_small_ || det_.big_cut_by_border;
  if (want_small && best_small >= 0) {
    chosen = best_small;
    kind = TargetKind::small;
  } else if (best_big >= 0) {
    chosen = best_big;
    kind = TargetKind::big;
  } else if (best_small >= 0) {
    chosen = best_small;
    kind = TargetKind::small;
  }
  det_.timings.matched = n_verified_;
  det_.timings.match_ms += ms_since(t_classify);  // classification and selection count as matching

  if (chosen >= 0) {
    const Candidate& cd = verified_[static_cast<std::size_t>(chosen)];
    det_.found = true;
    det_.target = kind;
    det_.center_px = cd.center_px;
    det_.angle_rad = cd.angle_rad;
    det_.size_px = cd.size_px;
    det_.area_px2 = cd.size_px * cd.size_px;
    det_.score = cd.score;
    det_.white_dn = cd.white;
    det_.black_dn = cd.black;
    if (last_found_ && last_kind_ == kind) {
      vel_ = cd.center_px - last_c_;
    } else if (last_found_ && last_kind_ != TargetKind::none) {
      vel_.setZero();
    }
    if (!last_found_) vel_.setZero();
    last_c_ = cd.center_px;
    last_size_ = cd.size_px;
    last_angle_ = cd.angle_rad;
    last_kind_ = kind;
    last_white_ = cd.white;
    last_black_ = cd.black;
    locked_ = true;
    last_found_ = true;
    frames_since_found_ = 0;
  } else {
    det_.found = false;
    det_.target = TargetKind::none;
    det_.score = 0;
    last_found_ = false;
    if (locked_) ++frames_since_found_;
  }
  det_.timings.total_ms = ms_since(t_start);
  return det_;
}

}  // namespace tvp::detector
