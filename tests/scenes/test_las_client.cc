// fused.las as another program reads it: copc.js (npm, web/node_modules),
// a LAS reader aeroscan did not write, run under node. Skips, with the
// reason, where node or the npm packages are missing (label: client).
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "scenes/las_io.h"
#include "scenes/projected_crs.h"
#include "tests/test_support.h"

#ifndef AEROSCAN_WEB_DIR
#error "AEROSCAN_WEB_DIR must point at web/"
#endif

namespace aeroscan::scenes {
namespace {

using aeroscan::testing::Capture;

TEST(LasClient, CopcJsReadsTheCountBoundsCrsPointsAndColours) {
  const std::string web = AEROSCAN_WEB_DIR;
  if (std::system("command -v node >/dev/null 2>&1") != 0) GTEST_SKIP() << "node is not installed";
  if (!std::filesystem::exists(web + "/node_modules/copc/package.json"))
    GTEST_SKIP() << "web/node_modules has no copc: run scripts/install_deps.sh";
  testing::TempDir dir;
  const Georeference frame(Georeference::DefaultOrigin());
  const ProjectedCrs crs("auto", frame.origin());
  LasCloud cloud;
  const std::vector<Eigen::Vector3d> enu = {{-60.0, -45.5, 0.25}, {12.5, 30.0, 36.0}, {70, 65, 1}};
  cloud.points = crs.FromEnu(frame, enu);
  cloud.colors = {{200, 10, 0}, {0, 255, 3}, {17, 34, 51}};
  cloud.wkt = crs.wkt();
  const std::string path = dir.File("fused.las");
  WriteLas(cloud, path);
  LasHeader ours;
  ReadLas(path, &ours);

  const std::string out = Capture("node " + web + "/tools/las_info.mjs " + path + " 3 2>&1");
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(out)) << out;
  EXPECT_EQ(j["version"], "1.4");
  EXPECT_EQ(j["pointDataRecordFormat"], 7);
  EXPECT_EQ(j["pointDataRecordLength"], 36);
  EXPECT_EQ(j["pointCount"], 3);
  EXPECT_EQ(j["viewPointCount"], 3);
  EXPECT_EQ(j["globalEncoding"].get<int>() & 16, 16);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(j["scale"][k].get<double>(), 0.001);
    EXPECT_EQ(j["offset"][k].get<double>(), ours.offset[k]);
    EXPECT_EQ(j["min"][k].get<double>(), ours.min[k]);
    EXPECT_EQ(j["max"][k].get<double>(), ours.max[k]);
  }
  EXPECT_EQ(j["wkt"].get<std::string>(), crs.wkt());
  EXPECT_NE(j["wkt"].get<std::string>().find("UTM zone 32N"), std::string::npos);
  for (size_t i = 0; i < 3; ++i) {
    const auto& p = j["points"][i];
    EXPECT_NEAR(p["X"].get<double>(), cloud.points[i].x(), 0.0005 + 1e-9);
    EXPECT_NEAR(p["Y"].get<double>(), cloud.points[i].y(), 0.0005 + 1e-9);
    EXPECT_NEAR(p["Z"].get<double>(), cloud.points[i].z(), 0.0005 + 1e-9);
    EXPECT_EQ(p["Red"].get<int>(), cloud.colors[i][0] * 257);
    EXPECT_EQ(p["Green"].get<int>(), cloud.colors[i][1] * 257);
    EXPECT_EQ(p["Blue"].get<int>(), cloud.colors[i][2] * 257);
    EXPECT_EQ(p["ReturnNumber"], 1);
    EXPECT_EQ(p["NumberOfReturns"], 1);
  }
  // Turin lies in the northern hemisphere, about 396 km east of zone 32's
  // false origin and 4990 km north of the equator.
  EXPECT_NEAR(j["points"][0]["X"].get<double>(), 396000, 2000);
  EXPECT_NEAR(j["points"][0]["Y"].get<double>(), 4991000, 2000);
}

}  // namespace
}  // namespace aeroscan::scenes
