#include "reconstruction/georeferenced_outputs.h"

#include <fmt/format.h>
#include <gdal.h>
#include <ogr_srs_api.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/las_io.h"
#include "scenes/ray_caster.h"

namespace aeroscan::reconstruction {
namespace fs = std::filesystem;

namespace {

constexpr long kMaxDsmCells = 200l * 1000 * 1000;

// A north-up raster as a Cloud-Optimised GeoTIFF (deflate), through an
// in-memory dataset, since the COG driver only copies. `pixels` holds the
// bands interleaved by pixel, row-major; `interpretation` names each band.
struct Raster {
  const void* pixels = nullptr;
  GDALDataType type = GDT_Byte;
  int width = 0, height = 0;
  std::vector<GDALColorInterp> interpretation;
  std::optional<double> nodata;
};

void WriteCog(const Raster& r, const double transform[6], const std::string& wkt,
              const std::string& path) {
  GDALAllRegister();
  GDALDriverH mem = GDALGetDriverByName("MEM");
  GDALDriverH cog = GDALGetDriverByName("COG");
  if (!mem || !cog) throw Error("GDAL has no MEM or COG driver (GDAL >= 3.1 is needed)");
  const int bands = static_cast<int>(r.interpretation.size());
  GDALDatasetH ds = GDALCreate(mem, "", r.width, r.height, bands, r.type, nullptr);
  if (!ds) throw Error("GDAL: cannot create the raster in memory");
  double gt[6];
  std::copy(transform, transform + 6, gt);
  GDALSetGeoTransform(ds, gt);
  GDALSetProjection(ds, wkt.c_str());
  const int bytes = GDALGetDataTypeSizeBytes(r.type);
  for (int b = 0; b < bands; ++b) {
    GDALRasterBandH band = GDALGetRasterBand(ds, b + 1);
    GDALSetRasterColorInterpretation(band, r.interpretation[b]);
    if (r.nodata) GDALSetRasterNoDataValue(band, *r.nodata);
    // Band b starts b samples into each pixel.
    auto* first = const_cast<std::uint8_t*>(static_cast<const std::uint8_t*>(r.pixels)) + b * bytes;
    if (GDALRasterIO(band, GF_Write, 0, 0, r.width, r.height, first, r.width, r.height, r.type,
                     static_cast<GSpacing>(bands) * bytes,
                     static_cast<GSpacing>(bands) * bytes * r.width) != CE_None) {
      GDALClose(ds);
      throw Error("GDAL: cannot fill the raster");
    }
  }
  WriteFileAtomicallyByName(path, [&](const std::string& temp) {
    const char* options[] = {"COMPRESS=DEFLATE", "PREDICTOR=YES", nullptr};
    GDALDatasetH out =
        GDALCreateCopy(cog, temp.c_str(), ds, FALSE, const_cast<char**>(options), nullptr, nullptr);
    if (!out)
      throw IoError(path + ": GDAL cannot write the GeoTIFF (" + CPLGetLastErrorMsg() + ")");
    GDALClose(out);
  });
  GDALClose(ds);
}

}  // namespace

OrthophotoSummary WriteOrthophoto(const TexturedMesh& textured, const scenes::Georeference& frame,
                                  const scenes::ProjectedCrs& crs, double gsd_m,
                                  const std::string& path) {
  OrthophotoSummary s;
  s.path = path;
  s.pixel_m = DsmCellFor(gsd_m / 2);  // the GSD, rounded up
  const scenes::Mesh& mesh = textured.mesh;
  const Eigen::Vector3d lo = mesh.BoundsMin(), hi = mesh.BoundsMax();
  Eigen::Vector2d plo(1e300, 1e300), phi(-1e300, -1e300);
  for (int c = 0; c < 4; ++c) {
    const Eigen::Vector3d corner((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), lo.z());
    const Eigen::Vector2d p = crs.FromEnu(frame, {corner})[0].head<2>();
    plo = plo.cwiseMin(p);
    phi = phi.cwiseMax(p);
  }
  const double px = s.pixel_m;
  const double x0 = std::floor(plo.x() / px) * px, y1 = (std::floor(phi.y() / px) + 1) * px;
  s.width = static_cast<int>(std::floor(phi.x() / px) - std::floor(plo.x() / px)) + 1;
  s.height = static_cast<int>(std::floor(phi.y() / px) - std::floor(plo.y() / px)) + 1;
  if (static_cast<long>(s.width) * s.height > kMaxDsmCells)
    throw BadInputError(
        fmt::format("orthophoto: {} x {} pixels of {} m is too large", s.width, s.height, px));
  // CRS (E, N) to ENU (x, y): affine through three exact corners.
  auto enu_of = [&](double e, double n) {
    const Eigen::Vector3d p(e, n, frame.origin().ellipsoidal_height_m);
    return Eigen::Vector2d(frame.ToEnu(crs.ToGeodetic(p)).head<2>());
  };
  const Eigen::Vector2d o = enu_of(x0, y1);
  const Eigen::Vector2d de = (enu_of(x0 + s.width * px, y1) - o) / s.width;
  const Eigen::Vector2d dn = (enu_of(x0, y1 - s.height * px) - o) / s.height;
  const scenes::RayCaster caster(mesh);
  std::vector<std::uint8_t> rgba(static_cast<size_t>(s.width) * s.height * 4, 0);
  long covered = 0;
#pragma omp parallel for schedule(dynamic, 8) reduction(+ : covered)
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) {
      const Eigen::Vector2d xy = o + (col + 0.5) * de + (row + 0.5) * dn;
      scenes::Ray ray;
      ray.origin = Eigen::Vector3f(xy.x(), xy.y(), hi.z() + 10);
      ray.direction = -Eigen::Vector3f::UnitZ();
      const scenes::Hit hit = caster.Intersect(ray);
      if (!hit.hit()) continue;
      const Eigen::Vector3d bgr = TexelAt(textured, hit.triangle, hit.u, hit.v);
      std::uint8_t* p = &rgba[(static_cast<size_t>(row) * s.width + col) * 4];
      for (int c = 0; c < 3; ++c)
        p[c] = static_cast<std::uint8_t>(std::clamp(std::lround(bgr[2 - c]), 0l, 255l));
      p[3] = 255;
      ++covered;
    }
  s.covered = static_cast<double>(covered) / (static_cast<double>(s.width) * s.height);
  const double transform[6] = {x0, px, 0, y1, 0, -px};
  WriteCog({rgba.data(),
            GDT_Byte,
            s.width,
            s.height,
            {GCI_RedBand, GCI_GreenBand, GCI_BlueBand, GCI_AlphaBand},
            std::nullopt},
           transform, crs.wkt(), path);
  return s;
}

double DsmCellFor(double gsd_m) {
  if (!(gsd_m > 0) || !std::isfinite(gsd_m))
    throw BadInputError(fmt::format("DSM: ground sampling distance {} m must be > 0", gsd_m));
  const double want = 2 * gsd_m;
  const double decade = std::pow(10.0, std::floor(std::log10(want)));
  for (double step : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (step * decade >= want * (1 - 1e-9)) return step * decade;
  return 10 * decade;
}

HeightGrid HighestPointGrid(const std::vector<Eigen::Vector3d>& points, double cell_m) {
  HeightGrid g;
  g.cell_m = cell_m;
  if (points.empty()) return g;
  Eigen::Vector2d lo = points[0].head<2>(), hi = lo;
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  // Whole cells of the CRS's own grid, so tiles of two runs line up.
  const double x0 = std::floor(lo.x() / cell_m) * cell_m,
               y1 = (std::floor(hi.y() / cell_m) + 1) * cell_m;
  g.width = static_cast<int>(std::floor(hi.x() / cell_m) - std::floor(lo.x() / cell_m)) + 1;
  g.height = static_cast<int>(std::floor(hi.y() / cell_m) - std::floor(lo.y() / cell_m)) + 1;
  if (static_cast<long>(g.width) * g.height > kMaxDsmCells)
    throw BadInputError(
        fmt::format("DSM: {} x {} cells of {} m is too large", g.width, g.height, cell_m));
  g.origin = Eigen::Vector2d(x0, y1);
  g.heights.assign(static_cast<size_t>(g.width) * g.height,
                   -std::numeric_limits<float>::infinity());
  for (const Eigen::Vector3d& p : points) {
    const int col = std::clamp(static_cast<int>(std::floor((p.x() - x0) / cell_m)), 0, g.width - 1);
    const int row =
        std::clamp(static_cast<int>(std::floor((y1 - p.y()) / cell_m)), 0, g.height - 1);
    float& h = g.heights[static_cast<size_t>(row) * g.width + col];
    h = std::max(h, static_cast<float>(p.z()));
  }
  for (float& h : g.heights)
    if (!std::isfinite(h)) h = g.nodata;
  return g;
}

GeoreferencedSummary WriteGeoreferencedOutputs(const scenes::Mesh& cloud,
                                               const scenes::Georeference& frame,
                                               const scenes::ProjectedCrs& crs, double gsd_m,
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

  s.gsd_m = gsd_m;
  s.dsm_cell_m = DsmCellFor(gsd_m);
  const HeightGrid dsm = HighestPointGrid(las.points, s.dsm_cell_m);
  s.dsm_width = dsm.width;
  s.dsm_height = dsm.height;
  s.dsm_filled =
      dsm.heights.empty()
          ? 0
          : static_cast<double>(std::count_if(dsm.heights.begin(), dsm.heights.end(),
                                              [&](float h) { return h != dsm.nodata; })) /
                dsm.heights.size();
  s.dsm_path = (fs::path(output_dir) / "dsm.tif").string();
  if (!dsm.heights.empty()) {
    const double transform[6] = {dsm.origin.x(), dsm.cell_m, 0, dsm.origin.y(), 0, -dsm.cell_m};
    WriteCog({dsm.heights.data(),
              GDT_Float32,
              dsm.width,
              dsm.height,
              {GCI_GrayIndex},
              static_cast<double>(dsm.nodata)},
             transform, crs.wkt(), s.dsm_path);
  }

  // Grid north at the origin: the direction in which northing grows along
  // the ENU frame's north, from 10 m each way.
  s.origin_projected = crs.FromEnu(frame, {Eigen::Vector3d::Zero()})[0];
  const std::vector<Eigen::Vector3d> ns =
      crs.FromEnu(frame, {Eigen::Vector3d(0, -10, 0), Eigen::Vector3d(0, 10, 0)});
  const Eigen::Vector3d north = ns[1] - ns[0];
  s.convergence_deg = -std::atan2(north.x(), north.y()) * 180.0 / M_PI;

  const scenes::GeodeticPoint& o = frame.origin();
  const Eigen::Vector3d offset = MeshOffsetInCrs(frame, crs);
  const nlohmann::json j = {
      {"schema", "aeroscan.model"},
      {"version", 1},
      {"crs",
       {{"epsg", s.epsg},
        {"name", s.crs_name},
        {"wkt", crs.wkt()},
        {"vertical_epsg",
         crs.vertical_epsg() ? nlohmann::json(crs.vertical_epsg()) : nlohmann::json(nullptr)},
        {"heights", crs.heights_text()}}},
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
      {"dsm",
       {{"cell_m", s.dsm_cell_m},
        {"gsd_m", s.gsd_m},
        {"width", s.dsm_width},
        {"height", s.dsm_height},
        {"filled_share", s.dsm_filled},
        {"nodata", -9999}}},
      {"files",
       {{"fused.las", "the fused cloud in the CRS (LAS 1.4, point format 7, RGB, 1 mm steps)"},
        {"dsm.tif",
         "the highest fused point per cell, ellipsoidal metres, in the CRS (Cloud-Optimised "
         "GeoTIFF, float32, nodata -9999 where nothing was seen)"},
        {"fused.ply", "the fused cloud in the ENU frame"},
        {"mesh.ply", "the mesh in the ENU frame"},
        {"textured/model.obj",
         "the textured mesh in the CRS less textured_mesh_offset_in_crs (x easting, y "
         "northing, z height)"},
        {"textured/model.glb",
         "the same in glTF's Y-up axes: (easting, height, -northing) less the offset"},
        {"textured/preview.glb",
         "a light textured mesh in the ENU frame (glTF Y-up: x east, y up, -z north), for "
         "viewers"}}},
      {"textured_mesh_offset_in_crs", {offset.x(), offset.y(), offset.z()}},
      {"points", s.points}};
  s.model_json_path = (fs::path(output_dir) / "model.json").string();
  WriteFileAtomically(s.model_json_path, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  return s;
}

Eigen::Vector3d MeshOffsetInCrs(const scenes::Georeference& frame,
                                const scenes::ProjectedCrs& crs) {
  return crs.FromEnu(frame, {Eigen::Vector3d::Zero()})[0].array().round().matrix();
}

TexturedMesh TexturedMeshInCrs(const TexturedMesh& enu, const scenes::Georeference& frame,
                               const scenes::ProjectedCrs& crs, const Eigen::Vector3d& offset) {
  TexturedMesh out = enu;
  out.mesh.vertices = crs.FromEnu(frame, enu.mesh.vertices);
  for (Eigen::Vector3d& v : out.mesh.vertices) v -= offset;
  return out;
}

}  // namespace aeroscan::reconstruction
