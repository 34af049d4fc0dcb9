#include "tvp/core/fix.hpp"

namespace tvp {

std::string_view to_string(TargetKind kind) noexcept {
  switch (kind) {
    case TargetKind::none: return "none";
    case TargetKind::big: return "big";
    case TargetKind::small: return "small";
  }
  return "?";
}

std::string_view to_string(SearchMode mode) noexcept {
  switch (mode) {
    case SearchMode::full: return "full";
    case SearchMode::tracking: return "tracking";
    case SearchMode::growing: return "growing";
  }
  return "?";
}

std::string_view to_string(FixStatus status) noexcept {
  switch (status) {
    case FixStatus::ok: return "ok";
    case FixStatus::no_target: return "no_target";
    case FixStatus::telemetry_missing: return "telemetry_missing";
    case FixStatus::telemetry_gap: return "telemetry_gap";
    case FixStatus::no_height: return "no_height";
    case FixStatus::geometry: return "geometry";
    case FixStatus::held_too_long: return "held_too_long";
    case FixStatus::implausible: return "implausible";
    case FixStatus::bad_frame: return "bad_frame";
  }
  return "?";
}

std::string_view to_string(HeightSource source) noexcept {
  switch (source) {
    case HeightSource::none: return "none";
    case HeightSource::baro: return "baro";
    case HeightSource::vision: return "vision";
  }
  return "?";
}

}  // namespace tvp
