// The reconstruction's outputs in a projected CRS, for the tools surveyors
// use (CloudCompare, QGIS, PDAL): OUT/fused.las (LAS 1.4, point format 7,
// RGB, the CRS as WKT) and OUT/model.json, which says what frame every
// output is in and how the local ENU frame of mesh.ply and fused.ply sits
// in the CRS.
#pragma once

#include <Eigen/Core>
#include <string>

#include "scenes/georeference.h"
#include "scenes/mesh.h"
#include "scenes/projected_crs.h"

namespace aeroscan::reconstruction {

struct GeoreferencedSummary {
  int epsg = 0;
  std::string crs_name;
  std::string las_path, model_json_path;
  long points = 0;
  // The ENU origin in the CRS (easting, northing, ellipsoidal height), and
  // the angle from the CRS's grid north to true north at the origin
  // (meridian convergence, degrees, positive when grid north lies east of
  // true north): the ENU frame is the CRS turned by it about the origin, to
  // within the curvature of the projection over the site.
  Eigen::Vector3d origin_projected = Eigen::Vector3d::Zero();
  double convergence_deg = 0;
};

// Writes fused.las and model.json into `output_dir` (atomically) for a cloud
// in the ENU frame of `frame`. Throws BadInputError for an unusable CRS.
GeoreferencedSummary WriteGeoreferencedCloud(const scenes::Mesh& cloud,
                                             const scenes::Georeference& frame,
                                             const scenes::ProjectedCrs& crs,
                                             const std::string& output_dir);

}  // namespace aeroscan::reconstruction
