#include "tvp/pipeline/params.hpp"

#include <numbers>

namespace tvp::pipeline {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

}  // namespace

geometry::ErrorSources UncertaintyConfig::sources() const noexcept {
  geometry::ErrorSources e;
  e.attitude_rad = attitude_deg * kDegToRad;
  e.yaw_rad = yaw_deg * kDegToRad;
  e.mount_rad = mount_deg * kDegToRad;
  e.pixel_px = pixel_px;
  e.height_m = 0.0;  // per fix, from the height source
  return e;
}

void validate(const TelemetryConfig& config) { check_params(config); }
void validate(const HeightConfig& config) { check_params(config); }
void validate(const SmoothingConfig& config) { check_params(config); }
void validate(const UncertaintyConfig& config) { check_params(config); }

}  // namespace tvp::pipeline
