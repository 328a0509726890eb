// A projected coordinate reference system for the outputs users open in GIS
// and point-cloud tools (LAS, GeoTIFF): the site's UTM zone by default, or
// any projected EPSG code PROJ knows. Coordinates are easting, northing and
// the WGS84 ellipsoidal height, unchanged (the ENU frame's heights are
// ellipsoidal too, scenes/georeference.h).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "scenes/georeference.h"

namespace aeroscan::scenes {

class ProjectedCrs {
 public:
  // `spec`: "auto" (or empty) for the UTM zone of `site` (EPSG:326zz north
  // of the equator, 327zz south), or "EPSG:N". Throws BadInputError naming
  // the spec when PROJ does not know it or it is not a projected CRS.
  ProjectedCrs(const std::string& spec, const GeodeticPoint& site);
  ~ProjectedCrs();
  ProjectedCrs(ProjectedCrs&&) noexcept;
  ProjectedCrs& operator=(ProjectedCrs&&) noexcept;

  int epsg() const { return epsg_; }
  const std::string& name() const { return name_; }  // "WGS 84 / UTM zone 32N"
  // OGC WKT (the WKT1 dialect GDAL and the LAS 1.4 specification use).
  const std::string& wkt() const { return wkt_; }

  // (easting, northing, ellipsoidal height), metres. Not thread-safe.
  Eigen::Vector3d FromGeodetic(const GeodeticPoint& point) const;
  GeodeticPoint ToGeodetic(const Eigen::Vector3d& projected) const;
  // Points of the ENU frame of `frame`, through GeographicLib's geodetic.
  std::vector<Eigen::Vector3d> FromEnu(const Georeference& frame,
                                       const std::vector<Eigen::Vector3d>& enu) const;

 private:
  struct Proj;
  std::unique_ptr<Proj> proj_;
  int epsg_ = 0;
  std::string name_, wkt_;
};

// The EPSG code of the WGS84 UTM zone that holds `site` (Norway's and
// Svalbard's exceptions included).
int UtmEpsgFor(const GeodeticPoint& site);

}  // namespace aeroscan::scenes
