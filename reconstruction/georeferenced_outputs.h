// The reconstruction's outputs in a projected CRS, for the tools surveyors
// use (CloudCompare, QGIS, PDAL, GDAL): OUT/fused.las (LAS 1.4, point format
// 7, RGB, the CRS as WKT), OUT/dsm.tif (the highest fused point per cell, a
// Cloud-Optimised GeoTIFF written with GDAL, nodata where nothing was seen)
// and OUT/model.json, which says what frame every output is in and how the
// local ENU frame of mesh.ply and fused.ply sits in the CRS; the textured
// mesh (texturing.h) is stored in the CRS less an offset model.json gives.
#pragma once

#include <Eigen/Core>
#include <string>

#include "reconstruction/texturing.h"
#include "scenes/georeference.h"
#include "scenes/mesh.h"
#include "scenes/projected_crs.h"

namespace aeroscan::reconstruction {

struct GeoreferencedSummary {
  int epsg = 0;
  std::string crs_name;
  std::string las_path, dsm_path, model_json_path;
  long points = 0;
  // The photos' ground sampling distance (median over the depth maps of
  // their median depth / focal length), the DSM's cell, its size in cells
  // and the share of cells with a height.
  double gsd_m = 0, dsm_cell_m = 0;
  int dsm_width = 0, dsm_height = 0;
  double dsm_filled = 0;
  // The ENU origin in the CRS (easting, northing, ellipsoidal height), and
  // the angle from the CRS's grid north to true north at the origin
  // (meridian convergence, degrees, positive when grid north lies east of
  // true north): the ENU frame is the CRS turned by it about the origin, to
  // within the curvature of the projection over the site.
  Eigen::Vector3d origin_projected = Eigen::Vector3d::Zero();
  double convergence_deg = 0;
};

// Writes fused.las, dsm.tif and model.json into `output_dir` (each
// atomically) for a cloud in the ENU frame of `frame`; `gsd_m` (> 0) sets
// the DSM's cell: twice it, rounded up to 1, 2, 2.5 or 5 x 10^k metres.
GeoreferencedSummary WriteGeoreferencedOutputs(const scenes::Mesh& cloud,
                                               const scenes::Georeference& frame,
                                               const scenes::ProjectedCrs& crs, double gsd_m,
                                               const std::string& output_dir);

// The highest point per cell of a north-up grid: `origin` is the top-left
// corner (smallest easting, largest northing), row 0 at the top; cells
// without a point hold `nodata`.
struct HeightGrid {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double cell_m = 1;
  int width = 0, height = 0;
  float nodata = -9999.0f;
  std::vector<float> heights;  // row-major
};
HeightGrid HighestPointGrid(const std::vector<Eigen::Vector3d>& points, double cell_m);

// OUT/orthophoto.tif: the textured mesh seen straight down, one ray per
// pixel through Embree, at the GSD rounded up to 1, 2, 2.5 or 5 x 10^k m,
// over the mesh's extent in the CRS; RGB plus an alpha band (0 where no
// surface lies under the pixel), a Cloud-Optimised GeoTIFF. Pixel centres
// go from the CRS to the ENU frame by an affine map fitted exactly at three
// corners of the raster (the projection bends less than a millimetre over a
// site).
struct OrthophotoSummary {
  std::string path;
  double pixel_m = 0;
  int width = 0, height = 0;
  double covered = 0;  // share of opaque pixels
};
OrthophotoSummary WriteOrthophoto(const TexturedMesh& textured, const scenes::Georeference& frame,
                                  const scenes::ProjectedCrs& crs, double gsd_m,
                                  const std::string& path);

// The offset the textured mesh is stored relative to in the CRS (so float32
// vertices keep millimetres): the ENU origin's CRS coordinates, rounded to
// whole metres. model.json states it.
Eigen::Vector3d MeshOffsetInCrs(const scenes::Georeference& frame, const scenes::ProjectedCrs& crs);

// The textured mesh with its vertices moved from the ENU frame into the CRS,
// less `offset` (easting, northing, height); texture coordinates unchanged.
TexturedMesh TexturedMeshInCrs(const TexturedMesh& enu, const scenes::Georeference& frame,
                               const scenes::ProjectedCrs& crs, const Eigen::Vector3d& offset);

// The DSM cell for a ground sampling distance: 2 x gsd rounded up to 1, 2,
// 2.5 or 5 x 10^k.
double DsmCellFor(double gsd_m);

}  // namespace aeroscan::reconstruction
