#include "tvp/target/target.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>

namespace tvp::target {

void validate(const TargetSpec& spec) {
  check_params(spec);
  if (spec.small_size_m > kMaxNestedRatio * spec.big_size_m) {
    throw ParamError("small_size_m", std::to_string(spec.small_size_m) +
                                         " m does not fit inside the big arrow's centre: it must be <= " +
                                         std::to_string(kMaxNestedRatio) + " * big_size_m = " +
                                         std::to_string(kMaxNestedRatio * spec.big_size_m) + " m");
  }
}

double side_m(const TargetSpec& spec, TargetKind which) noexcept {
  switch (which) {
    case TargetKind::big: return spec.big_size_m;
    case TargetKind::small: return spec.small_size_m;
    case TargetKind::none: break;
  }
  return 0.0;
}

bool unit_arrow_dark(double u, double v) noexcept {
  constexpr double a = kArrowHalf;
  if (v >= 0.0) {
    // Head: |u| <= a·(1 − v/a) for 0 <= v <= a.
    return v <= a && std::abs(u) <= a - v;
  }
  return v >= -a && std::abs(u) <= kShaftHalfWidth;
}

double reflectance(const TargetSpec& spec, double x_m, double y_m) noexcept {
  const double half_big = 0.5 * spec.big_size_m;
  if (!(std::abs(x_m) <= half_big && std::abs(y_m) <= half_big)) return -1.0;
  const double half_small = 0.5 * spec.small_size_m;
  if (std::abs(x_m) <= half_small && std::abs(y_m) <= half_small) {
    return unit_arrow_dark(x_m / spec.small_size_m, y_m / spec.small_size_m) ? 0.0 : 1.0;
  }
  return unit_arrow_dark(x_m / spec.big_size_m, y_m / spec.big_size_m) ? 0.0 : 1.0;
}

cv::Mat render_pattern(const TargetSpec& spec, TargetKind which, int n_px, int supersample) {
  if (which == TargetKind::none) throw std::invalid_argument("render_pattern: target kind 'none'");
  if (n_px < 1) throw std::invalid_argument("render_pattern: n_px must be >= 1");
  if (supersample < 1) throw std::invalid_argument("render_pattern: supersample must be >= 1");
  const double side = side_m(spec, which);
  cv::Mat out(n_px, n_px, CV_8UC1);
  const double px = side / n_px;
  const double sub = px / supersample;
  const double norm = 255.0 / (supersample * supersample);
  for (int r = 0; r < n_px; ++r) {
    auto* row = out.ptr<std::uint8_t>(r);
    for (int c = 0; c < n_px; ++c) {
      double sum = 0.0;
      for (int sr = 0; sr < supersample; ++sr) {
        // Image row grows downwards, target y upwards.
        const double y = 0.5 * side - r * px - (sr + 0.5) * sub;
        for (int sc = 0; sc < supersample; ++sc) {
          const double x = -0.5 * side + c * px + (sc + 0.5) * sub;
          // The small target's raster is the unit pattern alone; the big one includes the nest.
          const double refl = which == TargetKind::big
                                  ? reflectance(spec, x, y)
                                  : (unit_arrow_dark(x / side, y / side) ? 0.0 : 1.0);
          sum += refl < 0.0 ? 1.0 : refl;
        }
      }
      row[c] = cv::saturate_cast<std::uint8_t>(sum * norm);
    }
  }
  return out;
}

}  // namespace tvp::target
