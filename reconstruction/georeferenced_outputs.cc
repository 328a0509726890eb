#include "reconstruction/georeferenced_outputs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "scenes/las_io.h"

namespace aeroscan::reconstruction {
namespace fs = std::filesystem;

GeoreferencedSummary WriteGeoreferencedCloud(const scenes::Mesh& cloud,
                                             const scenes::Georeference& frame,
                                             const scenes::ProjectedCrs& crs,
                                             const std::string& output_dir) {
  GeoreferencedSummary s;
  s.epsg = crs.epsg();
  s.crs_name = crs.name();
  s.points = static_cast<long>(cloud.vertices.size());
  scenes::LasCloud las;
  las.points = crs.FromEnu(frame, cloud.vertices);
  las.wkt = crs.wkt();
  if (cloud.HasColors()) {
    las.colors.reserve(cloud.vertex_colors.size());
    for (const Eigen::Vector3f& c : cloud.vertex_colors)
      las.colors.push_back(
          (c.array().max(0.0f).min(1.0f) * 255.0f).round().cast<std::uint8_t>().matrix());
  }
  s.las_path = (fs::path(output_dir) / "fused.las").string();
  scenes::WriteLas(las, s.las_path);

  // Grid north at the origin: the direction in which northing grows along
  // the ENU frame's north, from 10 m each way.
  s.origin_projected = crs.FromEnu(frame, {Eigen::Vector3d::Zero()})[0];
  const std::vector<Eigen::Vector3d> ns =
      crs.FromEnu(frame, {Eigen::Vector3d(0, -10, 0), Eigen::Vector3d(0, 10, 0)});
  const Eigen::Vector3d north = ns[1] - ns[0];
  s.convergence_deg = -std::atan2(north.x(), north.y()) * 180.0 / M_PI;

  const scenes::GeodeticPoint& o = frame.origin();
  const nlohmann::json j = {
      {"schema", "aeroscan.model"},
      {"version", 1},
      {"crs",
       {{"epsg", s.epsg},
        {"name", s.crs_name},
        {"wkt", crs.wkt()},
        {"heights", "WGS84 ellipsoidal, metres"}}},
      {"enu_frame",
       {{"origin_wgs84",
         {{"latitude_deg", o.latitude_deg},
          {"longitude_deg", o.longitude_deg},
          {"ellipsoidal_height_m", o.ellipsoidal_height_m}}},
        {"origin_in_crs", {s.origin_projected.x(), s.origin_projected.y(), s.origin_projected.z()}},
        {"meridian_convergence_deg", s.convergence_deg},
        {"note",
         "mesh.ply and fused.ply are in the local ENU frame (x east, y north, z up, metres) of "
         "this origin; the CRS's grid is that frame turned by the meridian convergence about the "
         "origin, plus the projection's scale and curvature over the site"}}},
      {"files",
       {{"fused.las", "the fused cloud in the CRS (LAS 1.4, point format 7, RGB, 1 mm steps)"},
        {"fused.ply", "the fused cloud in the ENU frame"},
        {"mesh.ply", "the mesh in the ENU frame"}}},
      {"points", s.points}};
  s.model_json_path = (fs::path(output_dir) / "model.json").string();
  WriteFileAtomically(s.model_json_path, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  return s;
}

}  // namespace aeroscan::reconstruction
