#include "tvp/pipeline/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "tvp/geometry/attitude.hpp"

namespace tvp::pipeline {

ErrorStats error_stats(std::vector<double> v) {
  ErrorStats s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  double sum = 0.0, sum2 = 0.0;
  for (double x : v) {
    sum += x;
    sum2 += x * x;
  }
  const double n = static_cast<double>(v.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sum2 / n);
  auto rank = [&](double p) {
    const auto k = static_cast<std::size_t>(std::ceil(p * n));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  s.p50 = rank(0.50);
  s.p95 = rank(0.95);
  s.max = v.back();
  return s;
}

ReferenceTrack::ReferenceTrack(std::vector<ReferencePoint> points, std::int64_t max_gap_ns)
    : pts_(std::move(points)), max_gap_ns_(max_gap_ns) {
  std::stable_sort(pts_.begin(), pts_.end(),
                   [](const ReferencePoint& a, const ReferencePoint& b) { return a.t_ns < b.t_ns; });
}

std::optional<ReferencePoint> ReferenceTrack::at(std::int64_t t_ns) const {
  auto it = std::lower_bound(pts_.begin(), pts_.end(), t_ns,
                             [](const ReferencePoint& p, std::int64_t t) { return p.t_ns < t; });
  if (it != pts_.end() && it->t_ns == t_ns) return *it;
  if (it == pts_.end() || it == pts_.begin()) return std::nullopt;
  const ReferencePoint& a = *std::prev(it);
  const ReferencePoint& b = *it;
  if (b.t_ns - a.t_ns > max_gap_ns_) return std::nullopt;
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ReferencePoint r;
  r.t_ns = t_ns;
  r.uav_ned_m = a.uav_ned_m + s * (b.uav_ned_m - a.uav_ned_m);
  if (a.yaw_rad && b.yaw_rad) r.yaw_rad = geometry::wrap_pi(*a.yaw_rad + s * geometry::wrap_pi(*b.yaw_rad - *a.yaw_rad));
  return r;
}

Evaluation evaluate(const std::vector<Fix>& fixes, const ReferenceTrack& reference,
                    const std::vector<double>& band_edges_m) {
  constexpr double kRadToDeg = 180.0 / std::numbers::pi;
  Evaluation ev;
  ev.fixes = fixes.size();
  std::vector<double> h, v, yaw;
  std::size_t within = 0, within_v = 0, within_yaw = 0;
  for (const Fix& f : fixes) {
    if (!f.valid) continue;
    ++ev.valid;
    const auto ref = reference.at(f.t_ns);
    if (!ref) continue;
    ErrorSample e;
    e.t_ns = f.t_ns;
    e.height_m = -ref->uav_ned_m.z();
    e.fix_ned_m = f.uav_ned_m;
    e.ref_ned_m = ref->uav_ned_m;
    e.horizontal_m = (f.uav_ned_m.head<2>() - ref->uav_ned_m.head<2>()).norm();
    e.vertical_m = std::abs(f.uav_ned_m.z() - ref->uav_ned_m.z());
    if (f.yaw_valid && ref->yaw_rad) e.heading_deg = std::abs(geometry::wrap_pi(f.yaw_rad - *ref->yaw_rad)) * kRadToDeg;
    e.sigma_h_m = f.sigma_h_m;
    e.sigma_v_m = f.sigma_v_m;
    e.sigma_yaw_deg = f.sigma_yaw_rad * kRadToDeg;
    // σ_h is per axis; the 2-D error's 3σ circle is ≈ 3·√2·σ_h for equal axes.
    if (e.horizontal_m <= 3.0 * std::numbers::sqrt2 * f.sigma_h_m) ++within;
    if (e.vertical_m <= 3.0 * f.sigma_v_m) ++within_v;
    if (e.heading_deg && *e.heading_deg <= 3.0 * e.sigma_yaw_deg) ++within_yaw;
    h.push_back(e.horizontal_m);
    v.push_back(e.vertical_m);
    if (e.heading_deg) yaw.push_back(*e.heading_deg);
    ev.samples.push_back(e);
  }
  ev.matched = ev.samples.size();
  ev.horizontal_m = error_stats(h);
  ev.vertical_m = error_stats(v);
  ev.heading_deg = error_stats(yaw);
  ev.within_3sigma = ev.matched == 0 ? 0.0 : static_cast<double>(within) / static_cast<double>(ev.matched);
  ev.within_3sigma_v = ev.matched == 0 ? 0.0 : static_cast<double>(within_v) / static_cast<double>(ev.matched);
  ev.within_3sigma_yaw = yaw.empty() ? 0.0 : static_cast<double>(within_yaw) / static_cast<double>(yaw.size());

  for (std::size_t i = 0; i < band_edges_m.size(); ++i) {
    HeightBand b;
    b.lo_m = band_edges_m[i];
    b.hi_m = i + 1 < band_edges_m.size() ? band_edges_m[i + 1] : std::numeric_limits<double>::infinity();
    std::vector<double> bh, bv, by;
    for (const ErrorSample& e : ev.samples) {
      if (e.height_m < b.lo_m || e.height_m >= b.hi_m) continue;
      bh.push_back(e.horizontal_m);
      bv.push_back(e.vertical_m);
      if (e.heading_deg) by.push_back(*e.heading_deg);
    }
    b.horizontal_m = error_stats(bh);
    b.vertical_m = error_stats(bv);
    b.heading_deg = error_stats(by);
    ev.bands.push_back(b);
  }
  return ev;
}

}  // namespace tvp::pipeline
