// Ties the local ENU frame to WGS84. The origin is the take-off point at
// ground level; heights here are ellipsoidal (WGS84). Conversion to AMSL
// needs a geoid model and lives with the formats that need it (drone_io).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

namespace aeroscan::scenes {

struct GeodeticPoint {
  double latitude_deg = 0;
  double longitude_deg = 0;
  double ellipsoidal_height_m = 0;
};

class Georeference {
 public:
  // Throws BadInputError for a latitude outside [-90, 90], a longitude outside
  // [-180, 180] or a non-finite value.
  explicit Georeference(const GeodeticPoint& origin = DefaultOrigin());

  const GeodeticPoint& origin() const { return origin_; }

  GeodeticPoint ToGeodetic(const Eigen::Vector3d& enu) const;
  Eigen::Vector3d ToEnu(const GeodeticPoint& point) const;

  // The built-in scenes' origin: a square in Turin, Italy, on the ellipsoid
  // at about the town's height (the real drone set is from there too).
  static GeodeticPoint DefaultOrigin();

 private:
  GeodeticPoint origin_;
};

}  // namespace aeroscan::scenes
