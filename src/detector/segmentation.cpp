// Steps 2–3 (README): max-decimation, tile thresholds (eq. 1, "from the surroundings"),
// dark runs per row, union-find between overlapping runs of adjacent rows, components;
// and the full-resolution seed of small candidates.
#include <algorithm>
#include <cmath>
#include <limits>

#include "detector_internal.hpp"

namespace tvp::detector::internal {

Segmenter::Segmenter(const DetectorParams& p, int width_px, int height_px)
    : mode_(p.threshold_mode),
      tile_px_(p.tile_px),
      reach_tiles_(p.reach_tiles),
      min_contrast_dn_(p.min_contrast_dn),
      threshold_fraction_(p.threshold_fraction),
      dark_margin_dn_(p.dark_margin_dn) {
  // Worst-case buffers: the decimated region never exceeds the full frame at p.decimate
  // (tracking raises its decimation if it would).
  const std::size_t dec_cap = static_cast<std::size_t>(width_px / p.decimate + 1) *
                              static_cast<std::size_t>(height_px / p.decimate + 1);
  decimated_.assign(dec_cap, 0);
  const std::size_t tiles = static_cast<std::size_t>(width_px / p.tile_px + 2) *
                            static_cast<std::size_t>(height_px / p.tile_px + 2);
  tile_min_.assign(tiles, 0);
  tile_max_.assign(tiles, 0);
  tile_threshold_.assign(tiles, 0);
  tile_decided_.assign(tiles, 0);
  reach_min_.assign(tiles, 0);
  reach_max_.assign(tiles, 0);
  row_threshold_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  row_dark_below_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  column_min_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  // Also the vertical max of dec full-resolution rows when decimating (width · 2 at dec 2).
  column_max_.assign(static_cast<std::size_t>(width_px) * 2 + 16, 0);
  row_dark_.assign(static_cast<std::size_t>(width_px) + 8, 0);
  const std::size_t run_cap = dec_cap / 2 + static_cast<std::size_t>(height_px) + 16;
  runs_.resize(run_cap);
  parent_.resize(run_cap);
  comp_of_root_.assign(run_cap, -1);
  run_comp_.resize(run_cap);
  comps_.resize(run_cap);
  outline_.resize(2 * static_cast<std::size_t>(height_px) + 8);
  hull_.resize(2 * static_cast<std::size_t>(height_px) + 9);
  row_start_.resize(static_cast<std::size_t>(height_px) + 2);
}

int Segmenter::find(int i) noexcept {
  while (parent_[static_cast<std::size_t>(i)] != i) {
    auto& pi = parent_[static_cast<std::size_t>(i)];
    pi = parent_[static_cast<std::size_t>(pi)];  // path halving
    i = pi;
  }
  return i;
}

void Segmenter::run(const cv::Mat& grey, const cv::Rect& roi, int dec, int learned_threshold, StageTimings& timings) {
  const auto t0 = Clock::now();
  decimate(grey, roi, dec);
  tile_extremes();
  tile_thresholds(learned_threshold);
  timings.binarise_ms += ms_since(t0);

  const auto t1 = Clock::now();
  label(Polarity::dark);
  timings.components = n_comps_;
  timings.segment_ms += ms_since(t1);
}

void Segmenter::relabel(Polarity polarity, StageTimings& timings) {
  const auto t1 = Clock::now();
  label(polarity);
  timings.components += n_comps_;
  timings.segment_ms += ms_since(t1);
}

// 2×2-max-decimation of the region (a max keeps thin white margins white).
void Segmenter::decimate(const cv::Mat& grey, const cv::Rect& roi, int dec) {
  region_ = roi;
  dec_ = dec;
  dec_w_ = roi.width / dec;
  dec_h_ = roi.height / dec;
  const int w = dec_w_, h = dec_h_;
  for (int y = 0; y < h; ++y) {
    std::uint8_t* out = &decimated_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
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
    std::uint8_t* v = column_max_.data();
    std::copy(r0, r0 + w * dec, v);
    for (int k = 1; k < dec; ++k) {
      const std::uint8_t* r = grey.ptr<std::uint8_t>(roi.y + y * dec + k) + roi.x;
      for (int x = 0; x < w * dec; ++x) v[x] = std::max(v[x], r[x]);
    }
    for (int x = 0; x < w; ++x) out[x] = std::max(v[2 * x], v[2 * x + 1]);
  }
}

// Tile minima and maxima: vertical min/max over the tile's rows, then per tile.
void Segmenter::tile_extremes() {
  const int w = dec_w_, h = dec_h_;
  const int T = tile_px_;
  const int tw = (w + T - 1) / T, th = (h + T - 1) / T;
  tiles_w_ = tw;
  tiles_h_ = th;
  for (int ty = 0; ty < th; ++ty) {
    const int y0 = ty * T, y1 = std::min(h, y0 + T);
    std::uint8_t* vn = column_min_.data();
    std::uint8_t* vx = column_max_.data();
    const std::uint8_t* first = &decimated_[static_cast<std::size_t>(y0) * static_cast<std::size_t>(w)];
    std::copy(first, first + w, vn);
    std::copy(first, first + w, vx);
    for (int y = y0 + 1; y < y1; ++y) {
      const std::uint8_t* row = &decimated_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
      for (int x = 0; x < w; ++x) {
        vn[x] = std::min(vn[x], row[x]);
        vx[x] = std::max(vx[x], row[x]);
      }
    }
    std::uint8_t* mn = &tile_min_[static_cast<std::size_t>(ty * tw)];
    std::uint8_t* mx = &tile_max_[static_cast<std::size_t>(ty * tw)];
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
}

// The threshold of each tile: one Otsu value, the learned one, or (adaptive) min +
// threshold_fraction·(max − min) over the smallest neighbourhood of reach_tiles whose
// contrast reaches min_contrast_dn; 0 where none does.
void Segmenter::tile_thresholds(int learned_threshold) {
  const int w = dec_w_, h = dec_h_;
  const int tw = tiles_w_, th = tiles_h_;
  const std::size_t nt = static_cast<std::size_t>(tw * th);
  const auto nt_d = static_cast<std::ptrdiff_t>(nt);
  if (mode_ == ThresholdMode::otsu) {
    std::array<int, 256> hist{};
    for (int i = 0; i < w * h; ++i) ++hist[decimated_[static_cast<std::size_t>(i)]];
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
    std::fill(tile_threshold_.begin(), tile_threshold_.begin() + nt_d,
              static_cast<std::uint8_t>(std::min(255, best_t + 1)));
    return;
  }
  if (learned_threshold >= 0) {
    std::fill(tile_threshold_.begin(), tile_threshold_.begin() + nt_d,
              static_cast<std::uint8_t>(std::clamp(learned_threshold, 1, 255)));
    return;
  }
  std::fill(tile_threshold_.begin(), tile_threshold_.begin() + nt_d, std::uint8_t{0});
  std::fill(tile_decided_.begin(), tile_decided_.begin() + nt_d, std::uint8_t{0});
  int remaining = static_cast<int>(nt);
  for (int r : reach_tiles_) {
    if (remaining == 0) break;
    // Separable min/max filter of radius r tiles: rows, then columns for undecided tiles.
    for (int ty = 0; ty < th; ++ty) {
      const std::uint8_t* mn = &tile_min_[static_cast<std::size_t>(ty * tw)];
      const std::uint8_t* mx = &tile_max_[static_cast<std::size_t>(ty * tw)];
      std::uint8_t* rn = &reach_min_[static_cast<std::size_t>(ty * tw)];
      std::uint8_t* rx = &reach_max_[static_cast<std::size_t>(ty * tw)];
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
        if (tile_decided_[i]) continue;
        int lo = 255, hi = 0;
        for (int yy = std::max(0, ty - r); yy <= std::min(th - 1, ty + r); ++yy) {
          lo = std::min<int>(lo, reach_min_[static_cast<std::size_t>(yy * tw + tx)]);
          hi = std::max<int>(hi, reach_max_[static_cast<std::size_t>(yy * tw + tx)]);
        }
        if (hi - lo >= min_contrast_dn_) {
          tile_threshold_[i] = static_cast<std::uint8_t>(std::lround(lo + threshold_fraction_ * (hi - lo)));
          tile_decided_[i] = 1;
          --remaining;
        }
      }
    }
  }
}

// Dark runs per row, then union-find between overlapping runs of adjacent rows
// (4-connected), then one component per root.
void Segmenter::label(Polarity polarity) {
  const int w = dec_w_, h = dec_h_;
  const int T = tile_px_, tw = tiles_w_;
  const bool bright = polarity == Polarity::bright;
  n_runs_ = 0;
  runs_truncated_ = false;
  const int run_cap = static_cast<int>(runs_.size());
  int prev_tile_row = -1;
  for (int y = 0; y < h; ++y) {
    row_start_[static_cast<std::size_t>(y)] = n_runs_;
    if (y / T != prev_tile_row) {
      prev_tile_row = y / T;
      const std::uint8_t* tr = &tile_threshold_[static_cast<std::size_t>(prev_tile_row * tw)];
      // Dark = at least dark_margin_dn below the threshold: shallow texture blobs vanish
      // (fewer runs to label) and the white margin around the arrow is kept. Bright = at
      // least as far above it (a tile without contrast, threshold 0, has no bright pixels).
      const int margin = dark_margin_dn_;
      for (int x = 0; x < w; ++x) {
        const std::uint8_t t = tr[x / T];
        row_threshold_[static_cast<std::size_t>(x)] = t;
        row_dark_below_[static_cast<std::size_t>(x)] =
            bright ? static_cast<std::uint8_t>(t == 0 ? 255 : std::min(255, t + margin))
                   : static_cast<std::uint8_t>(std::max(0, t - margin));
      }
    }
    const std::uint8_t* row = &decimated_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w)];
    std::uint8_t* m = row_dark_.data();
    const std::uint8_t* td = row_dark_below_.data();
    if (bright) {
      for (int x = 0; x < w; ++x) m[x] = row[x] > td[x] ? 1 : 0;
    } else {
      for (int x = 0; x < w; ++x) m[x] = row[x] < td[x] ? 1 : 0;
    }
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
        const int d = row_threshold_[static_cast<std::size_t>(x)] - row[x];
        depth += bright ? -d : d;
        ++x;
      }
      if (n_runs_ >= run_cap) {
        runs_truncated_ = true;
        break;
      }
      runs_[static_cast<std::size_t>(n_runs_)] =
          Run{y, c0, x, depth, row_dark_below_[static_cast<std::size_t>(c0)]};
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
    run_comp_[static_cast<std::size_t>(i)] = ci;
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
}

bool Segmenter::enclosing_square(int i, int i2, double max_aspect, Eigen::Vector2d& centre, double& side,
                                 double& fill) noexcept {
  // Per row of the component(s), the centres of the leftmost and rightmost blocks, in
  // (row, column) order: the hull's input, sorted without a sort. (Block corners would
  // stick out of a slanted edge's staircase by up to half a block diagonal.)
  std::size_t n = 0;
  const Component& comp = comps_[static_cast<std::size_t>(i)];
  const Component* other = i2 >= 0 ? &comps_[static_cast<std::size_t>(i2)] : nullptr;
  const int y_first = other ? std::min(comp.y0, other->y0) : comp.y0;
  const int y_last = other ? std::max(comp.y1, other->y1) : comp.y1;
  const std::int64_t comp_area = comp.area + (other ? other->area : 0);
  for (int y = y_first; y <= y_last; ++y) {
    // (After a truncated labelling the later rows' starts are stale: stay within the runs.)
    const int k_begin = std::min(n_runs_, row_start_[static_cast<std::size_t>(y)]);
    const int k_end = std::min(n_runs_, row_start_[static_cast<std::size_t>(y + 1)]);
    int lo = -1, hi = -1;
    for (int k = k_begin; k < k_end; ++k) {
      const int rc = run_comp_[static_cast<std::size_t>(k)];
      if (rc != i && rc != i2) continue;
      const Run& r = runs_[static_cast<std::size_t>(k)];
      if (lo < 0) lo = r.c0;
      hi = r.c1 - 1;
    }
    if (lo < 0) continue;
    const double yc = region_.y + (y + 0.5) * dec_;
    outline_[n++] = {region_.x + (lo + 0.5) * dec_, yc};
    if (hi != lo) outline_[n++] = {region_.x + (hi + 0.5) * dec_, yc};
  }
  if (n < 6) return false;
  // Convex hull (Andrew's monotone chain over points in (y, x) order), last point = first.
  const auto turn = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::size_t k = 0;
  for (std::size_t j = 0; j < n; ++j) {
    while (k >= 2 && turn(hull_[k - 2], hull_[k - 1], outline_[j]) <= 0) --k;
    hull_[k++] = outline_[j];
  }
  for (std::size_t j = n - 1, lower = k + 1; j-- > 0;) {
    while (k >= lower && turn(hull_[k - 2], hull_[k - 1], outline_[j]) <= 0) --k;
    hull_[k++] = outline_[j];
  }
  const std::size_t h = k - 1;
  if (h < 3) return false;
  // Share of the outline the component fills (shoelace area of the hull between block
  // centres, grown by the half block all round that the centres leave out).
  double twice_area = 0;
  for (std::size_t j = 0; j < h; ++j) twice_area += hull_[j].x() * hull_[j + 1].y() - hull_[j + 1].x() * hull_[j].y();
  double perimeter = 0;
  for (std::size_t j = 0; j < h; ++j) perimeter += (hull_[j + 1] - hull_[j]).norm();
  const double hull_area = 0.5 * std::abs(twice_area) + 0.5 * dec_ * perimeter + dec_ * dec_;
  fill = static_cast<double>(comp_area) * dec_ * dec_ / hull_area;
  // Rotating calipers: the smallest-area enclosing rectangle has a side on a hull edge.
  double best_area = std::numeric_limits<double>::infinity();
  double wa = 0, wb = 0;
  for (std::size_t e = 0; e < h; ++e) {
    Eigen::Vector2d u = hull_[e + 1] - hull_[e];
    const double len = u.norm();
    if (len <= 0) continue;
    u /= len;
    const Eigen::Vector2d v(-u.y(), u.x());
    double a_lo = std::numeric_limits<double>::infinity(), a_hi = -a_lo, b_lo = a_lo, b_hi = -a_lo;
    for (std::size_t j = 0; j < h; ++j) {
      const double a = hull_[j].dot(u), b = hull_[j].dot(v);
      a_lo = std::min(a_lo, a);
      a_hi = std::max(a_hi, a);
      b_lo = std::min(b_lo, b);
      b_hi = std::max(b_hi, b);
    }
    const double area = (a_hi - a_lo) * (b_hi - b_lo);
    if (area < best_area) {
      best_area = area;
      centre = 0.5 * (a_lo + a_hi) * u + 0.5 * (b_lo + b_hi) * v;
      wa = a_hi - a_lo;
      wb = b_hi - b_lo;
    }
  }
  // Between block centres the extent is one block short; max-decimation has dilated the
  // bright area by about (dec − 1)/2 px per side: the full-resolution extent is ~1 px more.
  wa += 1.0;
  wb += 1.0;
  if (!(std::min(wa, wb) > 0) || std::max(wa, wb) > max_aspect * std::min(wa, wb)) return false;
  side = 0.5 * (wa + wb);
  return true;
}

Seeder::Seeder()
    : mask_(static_cast<std::size_t>(kSeedWindow * kSeedWindow), 0),
      stack_(static_cast<std::size_t>(kSeedWindow * kSeedWindow), 0) {}

// Full-resolution re-segmentation of a small candidate: flood fill (4-connected) of the
// pixels below the candidate's threshold from the darkest pixel near its centre, inside a
// window of 1.6× the estimated side. The white margin stops the fill; a fill that reaches
// the window border has merged with the ground and is rejected.
bool Seeder::seed(const cv::Mat& grey, int thr, Eigen::Vector2d& c, double& s) noexcept {
  const int width = grey.cols, height = grey.rows;
  const int half = std::min(kSeedWindow / 2 - 1, static_cast<int>(std::ceil(0.8 * s)) + 2);
  const int cx = static_cast<int>(std::lround(c.x())), cy = static_cast<int>(std::lround(c.y()));
  // The window is clipped by the image; a fill that reaches its edge is rejected either
  // way (merged with the ground, or cut by the image border).
  const int x0 = std::max(0, cx - half), y0 = std::max(0, cy - half);
  const int x1 = std::min(width - 1, cx + half), y1 = std::min(height - 1, cy + half);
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
    std::uint8_t* m = &mask_[static_cast<std::size_t>(y * ww)];
    for (int x = 0; x < ww; ++x) m[x] = row[x] < thr ? 1 : 0;
  }
  int top = 0;
  stack_[static_cast<std::size_t>(top++)] = sy * ww + sx;
  mask_[static_cast<std::size_t>(sy * ww + sx)] = 2;
  std::int64_t n = 0, mx = 0, my = 0;
  while (top > 0) {
    const int idx = stack_[static_cast<std::size_t>(--top)];
    const int x = idx % ww, y = idx / ww;
    if (x == 0 || y == 0 || x == ww - 1 || y == wh - 1) return false;
    ++n;
    mx += x;
    my += y;
    for (const int nb : {idx - 1, idx + 1, idx - ww, idx + ww}) {
      if (mask_[static_cast<std::size_t>(nb)] == 1) {
        mask_[static_cast<std::size_t>(nb)] = 2;
        stack_[static_cast<std::size_t>(top++)] = nb;
      }
    }
  }
  if (n < 4) return false;
  c = Eigen::Vector2d(x0 + static_cast<double>(mx) / n, y0 + static_cast<double>(my) / n);
  s = std::sqrt(static_cast<double>(n) / target::kDarkAreaFraction);
  return true;
}

}  // namespace tvp::detector::internal
