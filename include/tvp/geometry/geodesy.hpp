#pragma once
// Relative NED ↔ WGS84 with GeographicLib (paper §3.3.2 step 5 / eq. 11–12 replaced).

#include <Eigen/Core>

#include "tvp/core/geodetic.hpp"
#include "tvp/core/params.hpp"

namespace tvp::geometry {

/// tvp::GeodeticPoint (tvp/core/geodetic.hpp), also spelled geometry::GeodeticPoint.
using tvp::GeodeticPoint;

/// [survey]: the big target's centre (WGS84) and the NED heading of its "up" arrow.
struct SurveyConfig {
  double lat_deg = 0.0, lon_deg = 0.0, alt_m = 0.0;
  double heading_deg = 0.0;

  GeodeticPoint origin() const noexcept { return GeodeticPoint{lat_deg, lon_deg, alt_m}; }
  /// heading_deg in radians, wrapped to (−π, π].
  double heading_rad() const noexcept;
};

/// The [survey] keys and their allowed values.
template <class V>
void visit_params(V& v, SurveyConfig& s) {
  v.number("lat_deg", s.lat_deg, between(-90.0, 90.0));
  v.number("lon_deg", s.lon_deg, between(-180.0, 180.0));
  v.number("alt_m", s.alt_m, between(-1000.0, 10000.0));
  v.number("heading_deg", s.heading_deg, between(-360.0, 360.0));
}

/// Throws tvp::ParamError naming the [survey] key.
void validate(const SurveyConfig& config);

/// A local NED frame anchored at a surveyed point (the target's centre). Immutable,
/// safe to share between threads.
class LocalFrame {
 public:
  explicit LocalFrame(const GeodeticPoint& origin);
  const GeodeticPoint& origin() const noexcept { return origin_; }

  GeodeticPoint to_geodetic(const Eigen::Vector3d& ned_m) const;
  Eigen::Vector3d to_ned(const GeodeticPoint& p) const;
  /// Earth-centred, Earth-fixed coordinates of a local NED point, metres.
  Eigen::Vector3d to_ecef(const Eigen::Vector3d& ned_m) const;

 private:
  GeodeticPoint origin_;
  Eigen::Vector3d origin_ecef_m_;
  Eigen::Matrix3d R_ecef_from_ned_;
};

}  // namespace tvp::geometry
