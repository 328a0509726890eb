#include <gdal.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "reconstruction/georeferenced_outputs.h"
#include "scenes/las_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan::reconstruction {
namespace {

TEST(Dsm, CellIsTwiceTheGsdRoundedUpToARoundNumber) {
  EXPECT_DOUBLE_EQ(DsmCellFor(0.1), 0.2);
  EXPECT_DOUBLE_EQ(DsmCellFor(0.11), 0.25);
  EXPECT_DOUBLE_EQ(DsmCellFor(0.13), 0.5);
  EXPECT_DOUBLE_EQ(DsmCellFor(0.02), 0.05);
  EXPECT_DOUBLE_EQ(DsmCellFor(3), 10);
  EXPECT_THROW(DsmCellFor(0), BadInputError);
}

TEST(Dsm, KeepsTheHighestPointPerCellNorthUp) {
  const HeightGrid g =
      HighestPointGrid({{10.2, 20.9, 5}, {10.4, 20.6, 7}, {11.6, 20.1, 1}, {10.1, 22.4, 3}}, 1.0);
  EXPECT_EQ(g.width, 2);
  EXPECT_EQ(g.height, 3);
  EXPECT_EQ(g.origin, Eigen::Vector2d(10, 23));  // top-left: west and north
  EXPECT_EQ(g.heights[0], 3);                    // row 0 is the north edge
  EXPECT_EQ(g.heights[1], g.nodata);
  EXPECT_EQ(g.heights[2 * 2 + 0], 7);  // the higher of the two in (10, 20)
  EXPECT_EQ(g.heights[2 * 2 + 1], 1);
}

// The written GeoTIFF read back with GDAL: its geotransform maps a known
// ENU point to the pixel holding its height, in the site's UTM zone.
TEST(Dsm, TheGeoTiffsGeotransformMapsAnEnuPointToItsPixel) {
  testing::TempDir dir;
  const scenes::Georeference frame(scenes::Georeference::DefaultOrigin());
  const scenes::ProjectedCrs crs("auto", frame.origin());
  scenes::Mesh cloud;
  for (double x = -30; x <= 30; x += 0.5)
    for (double y = -20; y <= 20; y += 0.5)
      cloud.vertices.emplace_back(x, y, x > 10 && y > 5 ? 12.0 : 0.5);
  const GeoreferencedSummary s = WriteGeoreferencedOutputs(cloud, frame, crs, 0.5, dir.path());
  EXPECT_EQ(s.dsm_cell_m, 1.0);
  EXPECT_GT(s.dsm_filled, 0.95);
  EXPECT_EQ(scenes::ReadLas(s.las_path).points.size(), cloud.vertices.size());
  GDALAllRegister();
  GDALDatasetH ds = GDALOpen(s.dsm_path.c_str(), GA_ReadOnly);
  ASSERT_NE(ds, nullptr);
  double t[6];
  ASSERT_EQ(GDALGetGeoTransform(ds, t), CE_None);
  EXPECT_EQ(t[1], 1.0);
  EXPECT_EQ(t[5], -1.0);
  for (const Eigen::Vector3d& enu :
       {Eigen::Vector3d(20.2, 12.3, 12), Eigen::Vector3d(-20.2, -12.3, 0.5)}) {
    const Eigen::Vector3d p = crs.FromGeodetic(frame.ToGeodetic(enu));
    const int col = static_cast<int>(std::floor((p.x() - t[0]) / t[1]));
    const int row = static_cast<int>(std::floor((p.y() - t[3]) / t[5]));
    float h = 0;
    ASSERT_EQ(GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Read, col, row, 1, 1, &h, 1, 1, GDT_Float32,
                           0, 0),
              CE_None);
    // The ENU frame's heights are ellipsoidal above the origin's.
    EXPECT_NEAR(h, frame.origin().ellipsoidal_height_m + enu.z(), 0.05) << enu.transpose();
  }
  const std::string wkt = GDALGetProjectionRef(ds);
  EXPECT_NE(wkt.find("UTM zone 32N"), std::string::npos) << wkt;
  GDALClose(ds);
  const auto model = nlohmann::json::parse(testing::ReadAll(dir.path() / "model.json"));
  EXPECT_EQ(model["crs"]["epsg"], 32632);
  EXPECT_LT(model["enu_frame"]["meridian_convergence_deg"].get<double>(), 0);  // west of 9° E
}

// --heights egm96: the LAS and the DSM hold heights above the geoid (the
// ellipsoidal ones less its undulation there, about 48 m at the default
// site), and both files and model.json say so.
TEST(Dsm, Egm96HeightsAreWrittenAndNamedInEveryFile) {
  testing::TempDir dir;
  const scenes::Georeference frame(scenes::Georeference::DefaultOrigin());
  const scenes::ProjectedCrs ellipsoidal("auto", frame.origin());
  const scenes::ProjectedCrs crs("auto", frame.origin(), scenes::Heights::kEgm96);
  scenes::Mesh cloud;
  for (double x = -10; x <= 10; x += 0.5)
    for (double y = -10; y <= 10; y += 0.5) cloud.vertices.emplace_back(x, y, 4.0);
  const GeoreferencedSummary s = WriteGeoreferencedOutputs(cloud, frame, crs, 0.5, dir.path());
  const double undulation =
      ellipsoidal.FromGeodetic(frame.origin()).z() - crs.FromGeodetic(frame.origin()).z();
  EXPECT_GT(undulation, 30);  // the geoid grid was used, not a zero shift
  const scenes::LasCloud las = scenes::ReadLas(s.las_path);
  EXPECT_EQ(las.wkt, crs.wkt());
  EXPECT_NEAR(las.points[0].z(), frame.origin().ellipsoidal_height_m + 4 - undulation, 0.01);
  GDALAllRegister();
  GDALDatasetH ds = GDALOpen(s.dsm_path.c_str(), GA_ReadOnly);
  ASSERT_NE(ds, nullptr);
  float h = 0;
  ASSERT_EQ(
      GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Read, 5, 5, 1, 1, &h, 1, 1, GDT_Float32, 0, 0),
      CE_None);
  EXPECT_NEAR(h, frame.origin().ellipsoidal_height_m + 4 - undulation, 0.05);
  const std::string wkt = GDALGetProjectionRef(ds);
  EXPECT_NE(wkt.find("EGM96"), std::string::npos) << wkt;
  GDALClose(ds);
  const auto model = nlohmann::json::parse(testing::ReadAll(dir.path() / "model.json"));
  EXPECT_EQ(model["crs"]["vertical_epsg"], 5773);
  EXPECT_NE(model["crs"]["heights"].get<std::string>().find("EGM96"), std::string::npos);
}

}  // namespace
}  // namespace aeroscan::reconstruction
