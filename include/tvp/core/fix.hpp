#pragma once
// The value the whole pipeline exists to produce: one position fix per camera frame.
// Every field names its frame and unit (docs/conventions.md). A Fix with valid == false
// must never be sent to the flight controller as a usable position.

#include <cstdint>
#include <string_view>

#include <Eigen/Core>

namespace tvp {

/// Which of the two nested targets produced a detection (paper §1.2, §3.2.6).
enum class TargetKind : std::uint8_t { none = 0, big = 1, small = 2 };

/// Detector search mode (paper §3.2.4–3.2.5).
enum class SearchMode : std::uint8_t {
  full = 0,      ///< whole frame, no lock yet
  tracking = 1,  ///< sub-region around the predicted position
  growing = 2,   ///< lock lost: sub-region growing step by step towards the full frame
};

/// Why a fix is not valid; none when it is.
enum class FixStatus : std::uint8_t {
  ok = 0,
  no_target,          ///< detector found nothing above the minimum score
  telemetry_missing,  ///< no attitude/height sample covers the frame's exposure time
  telemetry_gap,      ///< the samples around the exposure time are too far apart
  no_height,          ///< neither barometer nor vision height usable
  geometry,           ///< camera ray does not hit the target plane (horizon, bad attitude)
  held_too_long,      ///< target lost longer than the hold time
  implausible,        ///< measurement rejected by a consistency gate
  bad_frame,          ///< the frame was not the configured size or not 8-bit grey (nothing searched)
};

std::string_view to_string(TargetKind kind) noexcept;
std::string_view to_string(SearchMode mode) noexcept;
std::string_view to_string(FixStatus status) noexcept;

/// Where the height above the target came from.
enum class HeightSource : std::uint8_t { none = 0, baro = 1, vision = 2 };
std::string_view to_string(HeightSource source) noexcept;

struct Fix {
  std::int64_t t_ns = 0;  ///< exposure midpoint of the frame, CLOCK_MONOTONIC
  bool valid = false;
  FixStatus status = FixStatus::no_target;

  /// UAV position relative to the big target's centre, NED, metres (down is negative in flight).
  Eigen::Vector3d uav_ned_m = Eigen::Vector3d::Zero();
  double lat_deg = 0.0;  ///< WGS84 latitude of the UAV
  double lon_deg = 0.0;  ///< WGS84 longitude of the UAV
  double alt_m = 0.0;    ///< WGS84 ellipsoidal height of the UAV

  bool yaw_valid = false;
  double yaw_rad = 0.0;  ///< UAV heading from the target's angle, NED, (−π, π]

  double sigma_h_m = 0.0;  ///< 1-σ horizontal position uncertainty (per axis)
  double sigma_v_m = 0.0;  ///< 1-σ vertical position uncertainty
  double sigma_yaw_rad = 0.0;

  double height_m = 0.0;  ///< height of the UAV above the target plane used for this fix
  HeightSource height_source = HeightSource::none;

  TargetKind target = TargetKind::none;
  SearchMode mode = SearchMode::full;
  double score = 0.0;  ///< detector's normalised correlation, [−1, 1]
};

}  // namespace tvp
