#pragma once
// Relative NED ↔ WGS84 with GeographicLib (paper §3.3.2 step 5 / eq. 11–12 replaced).

#include <Eigen/Core>

namespace tvp::geometry {

struct GeodeticPoint {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;  ///< ellipsoidal height, WGS84
};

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
