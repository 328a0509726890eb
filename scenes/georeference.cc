#include "scenes/georeference.h"

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <sstream>

#include "base/error.h"

namespace aeroscan::scenes {

Georeference::Georeference(const GeodeticPoint& origin) : origin_(origin) {
  std::ostringstream s;
  if (!std::isfinite(origin.latitude_deg) || std::abs(origin.latitude_deg) > 90) {
    s << "georeference latitude_deg = " << origin.latitude_deg << ": must be within [-90, 90]";
  } else if (!std::isfinite(origin.longitude_deg) || std::abs(origin.longitude_deg) > 180) {
    s << "georeference longitude_deg = " << origin.longitude_deg << ": must be within [-180, 180]";
  } else if (!std::isfinite(origin.ellipsoidal_height_m) ||
             std::abs(origin.ellipsoidal_height_m) > 20000) {
    s << "georeference ellipsoidal_height_m = " << origin.ellipsoidal_height_m
      << ": must be a finite height within ±20 km";
  }
  if (!s.str().empty()) throw BadInputError(s.str());
}

GeodeticPoint Georeference::ToGeodetic(const Eigen::Vector3d& enu) const {
  const GeographicLib::LocalCartesian frame(origin_.latitude_deg, origin_.longitude_deg,
                                            origin_.ellipsoidal_height_m);
  GeodeticPoint p;
  frame.Reverse(enu.x(), enu.y(), enu.z(), p.latitude_deg, p.longitude_deg, p.ellipsoidal_height_m);
  return p;
}

Eigen::Vector3d Georeference::ToEnu(const GeodeticPoint& point) const {
  const GeographicLib::LocalCartesian frame(origin_.latitude_deg, origin_.longitude_deg,
                                            origin_.ellipsoidal_height_m);
  Eigen::Vector3d enu;
  frame.Forward(point.latitude_deg, point.longitude_deg, point.ellipsoidal_height_m, enu.x(),
                enu.y(), enu.z());
  return enu;
}

GeodeticPoint Georeference::DefaultOrigin() {
  // Piazza Vittorio Veneto, Turin: ground at about 239 m AMSL, geoid
  // undulation about 48 m, so about 287 m above the WGS84 ellipsoid.
  return {45.0650, 7.6950, 287.0};
}

}  // namespace aeroscan::scenes
