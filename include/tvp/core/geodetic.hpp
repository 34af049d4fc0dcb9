#pragma once
// A point on the WGS84 ellipsoid: the target's surveyed point, a fix, the FC's global
// origin. One type for every stage (geometry converts it, link sends it).

namespace tvp {

struct GeodeticPoint {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_m = 0.0;  ///< ellipsoidal height, WGS84 (convert with a geoid separation where MSL is wanted)
};

}  // namespace tvp
