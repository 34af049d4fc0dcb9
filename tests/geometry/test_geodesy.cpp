#include <cmath>
#include <random>

#include <GeographicLib/Geodesic.hpp>
#include <gtest/gtest.h>

#include "tvp/geometry/geodesy.hpp"

using namespace tvp::geometry;

TEST(Geodesy, OriginMapsToItself) {
  const LocalFrame f({31.4567, 104.7, 480.0});
  const auto p = f.to_geodetic(Eigen::Vector3d::Zero());
  EXPECT_NEAR(p.lat_deg, 31.4567, 1e-12);
  EXPECT_NEAR(p.lon_deg, 104.7, 1e-12);
  EXPECT_NEAR(p.alt_m, 480.0, 1e-8);
}

TEST(Geodesy, RoundTripsAtManyLatitudes) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> off(-1000.0, 1000.0), up(-400.0, 10.0);
  for (double lat : {-89.9, -60.0, -12.5, 0.0, 31.4, 64.0, 89.9}) {
    const LocalFrame f({lat, 104.7, 500.0});
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d ned(off(rng), off(rng), up(rng));
      const Eigen::Vector3d back = f.to_ned(f.to_geodetic(ned));
      EXPECT_LT((back - ned).norm(), 1e-6) << "lat " << lat;
    }
  }
}

TEST(Geodesy, DownIsMinusHeightAndNorthIsNorth) {
  const LocalFrame f({45.0, 7.0, 100.0});
  const auto above = f.to_geodetic({0, 0, -220.0});
  EXPECT_NEAR(above.alt_m, 320.0, 1e-6);
  EXPECT_NEAR(above.lat_deg, 45.0, 1e-12);
  EXPECT_GT(f.to_geodetic({10, 0, 0}).lat_deg, 45.0);
  EXPECT_GT(f.to_geodetic({0, 10, 0}).lon_deg, 7.0);
}

TEST(Geodesy, AgreesWithGeodesicDistanceAndAzimuth) {
  // A point on the local tangent plane at horizontal distance d and azimuth α lies,
  // after dropping it onto the ellipsoid, at geodesic distance d(1 + O(d²/R²)) and
  // azimuth α: for d ≤ 2 km both agree within 1 mm and 1e-5°.
  const auto& geod = GeographicLib::Geodesic::WGS84();
  for (double lat : {0.0, 31.4, 60.0}) {
    // On the ellipsoid (height 0): at height h the tangent-plane distances are longer
    // than geodesic ones by the factor (R + h) / R.
    const LocalFrame f({lat, 104.7, 0.0});
    for (double az_deg = -170.0; az_deg <= 180.0; az_deg += 35.0) {
      for (double d : {10.0, 350.0, 2000.0}) {
        const double az = az_deg * M_PI / 180.0;
        const auto p = f.to_geodetic({d * std::cos(az), d * std::sin(az), 0.0});
        double s12, azi1, azi2;
        geod.Inverse(lat, 104.7, p.lat_deg, p.lon_deg, s12, azi1, azi2);
        EXPECT_NEAR(s12, d, 1e-3) << lat << " " << az_deg << " " << d;
        EXPECT_NEAR(std::remainder(azi1 - az_deg, 360.0), 0.0, 1e-5) << lat << " " << az_deg << " " << d;
      }
    }
  }
}

TEST(Geodesy, EcefOfOriginMatchesGeocentric) {
  const LocalFrame f({0.0, 0.0, 0.0});
  const Eigen::Vector3d e = f.to_ecef(Eigen::Vector3d::Zero());
  EXPECT_NEAR(e.x(), 6378137.0, 1e-6);
  EXPECT_NEAR(e.y(), 0.0, 1e-6);
  EXPECT_NEAR(e.z(), 0.0, 1e-6);
  // 1 m up at the equator/prime meridian is +x in ECEF; 1 m north is +z; 1 m east is +y.
  EXPECT_LT((f.to_ecef({0, 0, -1}) - e - Eigen::Vector3d(1, 0, 0)).norm(), 1e-9);
  EXPECT_LT((f.to_ecef({1, 0, 0}) - e - Eigen::Vector3d(0, 0, 1)).norm(), 1e-9);
  EXPECT_LT((f.to_ecef({0, 1, 0}) - e - Eigen::Vector3d(0, 1, 0)).norm(), 1e-9);
}

TEST(Geodesy, RejectsBadSurvey) {
  EXPECT_THROW(LocalFrame({91.0, 0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(LocalFrame({NAN, 0.0, 0.0}), std::invalid_argument);
}
