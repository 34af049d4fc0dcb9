#include "tvp/geometry/geodesy.hpp"

#include <numbers>
#include <stdexcept>
#include <vector>

#include <GeographicLib/Geocentric.hpp>

#include "tvp/geometry/attitude.hpp"

namespace tvp::geometry {

namespace {
// NED ↔ ENU axis permutation: ENU = P · NED.
Eigen::Matrix3d ned_to_enu() {
  Eigen::Matrix3d P;
  P << 0, 1, 0,
       1, 0, 0,
       0, 0, -1;
  return P;
}
}  // namespace

double SurveyConfig::heading_rad() const noexcept { return wrap_pi(heading_deg * (std::numbers::pi / 180.0)); }

void validate(const SurveyConfig& config) { check_params(config); }

LocalFrame::LocalFrame(const GeodeticPoint& origin) : origin_(origin) {
  if (!(origin.lat_deg >= -90.0 && origin.lat_deg <= 90.0))
    throw std::invalid_argument("survey latitude must be within [-90, 90] degrees");
  if (!(origin.lon_deg >= -180.0 && origin.lon_deg <= 360.0))
    throw std::invalid_argument("survey longitude must be within [-180, 360] degrees");
  const auto& earth = GeographicLib::Geocentric::WGS84();
  std::vector<double> M(9);  // row-major rotation, ECEF = M · ENU
  earth.Forward(origin.lat_deg, origin.lon_deg, origin.alt_m, origin_ecef_m_.x(), origin_ecef_m_.y(),
                origin_ecef_m_.z(), M);
  Eigen::Matrix3d R_ecef_from_enu;
  R_ecef_from_enu << M[0], M[1], M[2], M[3], M[4], M[5], M[6], M[7], M[8];
  R_ecef_from_ned_ = R_ecef_from_enu * ned_to_enu();
}

Eigen::Vector3d LocalFrame::to_ecef(const Eigen::Vector3d& ned_m) const {
  return origin_ecef_m_ + R_ecef_from_ned_ * ned_m;
}

GeodeticPoint LocalFrame::to_geodetic(const Eigen::Vector3d& ned_m) const {
  const Eigen::Vector3d ecef = to_ecef(ned_m);
  GeodeticPoint p;
  GeographicLib::Geocentric::WGS84().Reverse(ecef.x(), ecef.y(), ecef.z(), p.lat_deg, p.lon_deg, p.alt_m);
  return p;
}

Eigen::Vector3d LocalFrame::to_ned(const GeodeticPoint& p) const {
  Eigen::Vector3d ecef;
  GeographicLib::Geocentric::WGS84().Forward(p.lat_deg, p.lon_deg, p.alt_m, ecef.x(), ecef.y(), ecef.z());
  return R_ecef_from_ned_.transpose() * (ecef - origin_ecef_m_);
}

}  // namespace tvp::geometry
