// A projected coordinate reference system for the outputs users open in GIS
// and point-cloud tools (LAS, GeoTIFF): the site's UTM zone by default, or
// any projected EPSG code PROJ knows. Coordinates are easting, northing and
// a height: the WGS84 ellipsoidal height, unchanged (the ENU frame's heights
// are ellipsoidal too, scenes/georeference.h), or the EGM96 geoid height
// (EPSG:5773, what most maps and survey points give): the ellipsoidal one
// less the geoid's undulation (geoid.h), with the compound CRS in the WKT.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "scenes/georeference.h"

namespace aeroscan::scenes {

enum class Heights { kEllipsoidal, kEgm96 };

// "ellipsoidal" or "egm96"; throws BadInputError naming `text` otherwise.
Heights ParseHeights(const std::string& text);

class ProjectedCrs {
 public:
  // `spec`: "auto" (or empty) for the UTM zone of `site` (EPSG:326zz north
  // of the equator, 327zz south), or "EPSG:N". Throws BadInputError naming
  // the spec when PROJ does not know it or it is not a projected CRS, and
  // for EGM96 heights when the geoid's grid is missing.
  ProjectedCrs(const std::string& spec, const GeodeticPoint& site,
               Heights heights = Heights::kEllipsoidal);
  ~ProjectedCrs();
  ProjectedCrs(ProjectedCrs&&) noexcept;
  ProjectedCrs& operator=(ProjectedCrs&&) noexcept;

  int epsg() const { return epsg_; }  // the horizontal CRS
  Heights heights() const { return heights_; }
  // 5773 for EGM96 heights, 0 for ellipsoidal ones (no vertical CRS).
  int vertical_epsg() const { return heights_ == Heights::kEgm96 ? 5773 : 0; }
  // "WGS 84 / UTM zone 32N" (+ " + EGM96 height").
  const std::string& name() const { return name_; }
  // OGC WKT (the WKT1 dialect GDAL and the LAS 1.4 specification use); a
  // COMPD_CS with the vertical CRS for EGM96 heights.
  const std::string& wkt() const { return wkt_; }
  const char* heights_text() const;  // for people: "WGS84 ellipsoidal, metres", ...

  // (easting, northing, height), metres. Not thread-safe.
  Eigen::Vector3d FromGeodetic(const GeodeticPoint& point) const;
  GeodeticPoint ToGeodetic(const Eigen::Vector3d& projected) const;
  // Points of the ENU frame of `frame`, through GeographicLib's geodetic.
  std::vector<Eigen::Vector3d> FromEnu(const Georeference& frame,
                                       const std::vector<Eigen::Vector3d>& enu) const;

 private:
  struct Proj;
  std::unique_ptr<Proj> proj_;
  int epsg_ = 0;
  Heights heights_ = Heights::kEllipsoidal;
  std::string name_, wkt_;
};

// The EPSG code of the WGS84 UTM zone that holds `site` (Norway's and
// Svalbard's exceptions included).
int UtmEpsgFor(const GeodeticPoint& site);

}  // namespace aeroscan::scenes
