#include <gtest/gtest.h>

#include <GeographicLib/UTMUPS.hpp>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "base/error.h"
#include "scenes/projected_crs.h"
#include "tests/test_support.h"

namespace aeroscan::scenes {
namespace {

TEST(ProjectedCrs, AutoPicksTheSitesUtmZoneInEitherHemisphere) {
  EXPECT_EQ(UtmEpsgFor({45.065, 7.695, 287}), 32632);   // Turin: 32N
  EXPECT_EQ(UtmEpsgFor({-33.86, 151.21, 20}), 32756);   // Sydney: 56S
  EXPECT_EQ(UtmEpsgFor({-12.05, -77.04, 100}), 32718);  // Lima: 18S
  EXPECT_EQ(UtmEpsgFor({60.39, 5.32, 10}), 32632);      // Bergen: Norway's zone 32V
  EXPECT_EQ(UtmEpsgFor({89.5, 0, 0}), 32661);           // UPS north
  const ProjectedCrs turin("auto", {45.065, 7.695, 287});
  EXPECT_EQ(turin.epsg(), 32632);
  EXPECT_NE(turin.name().find("UTM zone 32N"), std::string::npos) << turin.name();
  EXPECT_NE(turin.wkt().find("PROJCS[\"WGS 84 / UTM zone 32N\""), std::string::npos) << turin.wkt();
  EXPECT_NE(turin.wkt().find("AUTHORITY[\"EPSG\",\"32632\"]"), std::string::npos);
}

// PROJ's UTM against GeographicLib's (an independent implementation), to
// the millimetre, and back; heights stay ellipsoidal.
TEST(ProjectedCrs, AgreesWithGeographicLibsUtmBothWays) {
  for (const GeodeticPoint& p :
       {GeodeticPoint{45.065, 7.695, 287.0}, GeodeticPoint{-33.86, 151.21, 21.5},
        GeodeticPoint{0.0001, -77.04, -10.0}}) {
    const ProjectedCrs crs("auto", p);
    int zone = 0;
    bool north = false;
    double e = 0, n = 0;
    GeographicLib::UTMUPS::Forward(p.latitude_deg, p.longitude_deg, zone, north, e, n);
    const Eigen::Vector3d q = crs.FromGeodetic(p);
    EXPECT_NEAR(q.x(), e, 1e-3);
    EXPECT_NEAR(q.y(), n, 1e-3);
    EXPECT_EQ(q.z(), p.ellipsoidal_height_m);
    const GeodeticPoint back = crs.ToGeodetic(q);
    EXPECT_NEAR(back.latitude_deg, p.latitude_deg, 1e-9);
    EXPECT_NEAR(back.longitude_deg, p.longitude_deg, 1e-9);
  }
}

// A point of the ENU frame (GeographicLib) through the CRS and back with
// PROJ lands within 1 cm of where GeographicLib puts it.
TEST(ProjectedCrs, EnuPointsRoundTripThroughTheCrsToTheCentimetre) {
  const Georeference frame(Georeference::DefaultOrigin());
  const ProjectedCrs crs("auto", frame.origin());
  const std::vector<Eigen::Vector3d> enu = {{0, 0, 0}, {120.5, -80.25, 36.0}, {-400, 300, 2}};
  const std::vector<Eigen::Vector3d> projected = crs.FromEnu(frame, enu);
  for (size_t i = 0; i < enu.size(); ++i) {
    const GeodeticPoint truth = frame.ToGeodetic(enu[i]);
    const GeodeticPoint back = crs.ToGeodetic(projected[i]);
    const Eigen::Vector3d again = frame.ToEnu(back);
    EXPECT_LT((again - enu[i]).norm(), 0.01) << enu[i].transpose();
    EXPECT_NEAR(back.ellipsoidal_height_m, truth.ellipsoidal_height_m, 1e-9);
  }
  // East in the ENU frame is (about) east in UTM, north is north: no mirror.
  EXPECT_GT(projected[1].x(), projected[0].x() + 100);
  EXPECT_LT(projected[1].y(), projected[0].y() - 70);
}

TEST(ProjectedCrs, RefusesUnknownAndGeographicCodes) {
  const GeodeticPoint site{45.065, 7.695, 287};
  EXPECT_THROW(ProjectedCrs("EPSG:999999", site), BadInputError);
  EXPECT_THROW(ProjectedCrs("EPSG:4326", site), BadInputError);  // degrees, not metres
  EXPECT_THROW(ProjectedCrs("UTM32", site), BadInputError);
  EXPECT_THROW(ProjectedCrs("EPSG:32a", site), BadInputError);
  EXPECT_EQ(ProjectedCrs("EPSG:3003", site).epsg(), 3003);  // Monte Mario / Italy zone 1
}

// EGM96 heights: the geoid lies about 48 m above the ellipsoid at Turin
// (48.03 m in egm96_15.gtx, as cs2cs EPSG:4979 EPSG:32632+5773 gives it), so
// a point's EGM96 height is that much lower; the way back restores the
// ellipsoidal height, and the WKT names both CRSs.
TEST(ProjectedCrs, Egm96HeightsAreTheEllipsoidalOnesLessTheGeoid) {
  const GeodeticPoint site{45.07, 7.68, 300};
  const ProjectedCrs ellipsoidal("auto", site);
  const ProjectedCrs geoid("auto", site, Heights::kEgm96);
  EXPECT_EQ(geoid.epsg(), 32632);
  EXPECT_EQ(geoid.vertical_epsg(), 5773);
  EXPECT_EQ(ellipsoidal.vertical_epsg(), 0);
  EXPECT_NE(geoid.wkt().find("COMPD_CS"), std::string::npos) << geoid.wkt();
  EXPECT_NE(geoid.wkt().find("EGM96"), std::string::npos) << geoid.wkt();
  EXPECT_EQ(ellipsoidal.wkt().find("COMPD_CS"), std::string::npos);
  const Eigen::Vector3d e = ellipsoidal.FromGeodetic(site), g = geoid.FromGeodetic(site);
  EXPECT_NEAR((e - g).head<2>().norm(), 0, 1e-6);
  EXPECT_NEAR(e.z() - g.z(), 48.03, 0.1);
  const GeodeticPoint back = geoid.ToGeodetic(g);
  EXPECT_NEAR(back.ellipsoidal_height_m, 300, 1e-3);
  EXPECT_NEAR(back.latitude_deg, site.latitude_deg, 1e-9);
  EXPECT_EQ(ParseHeights("egm96"), Heights::kEgm96);
  EXPECT_EQ(ParseHeights("ellipsoidal"), Heights::kEllipsoidal);
  EXPECT_THROW(ParseHeights("msl"), BadInputError);
}

// Without the geoid grid, EGM96 heights are refused before any work.
TEST(ProjectedCrs, Egm96WithoutTheGeoidGridIsRefused) {
  testing::TempDir tmp;
  std::filesystem::copy_file("/usr/share/proj/proj.db", tmp.path() / "proj.db");
  const char* saved = std::getenv("PROJ_DATA");
  const std::string old = saved ? saved : "";
  ::setenv("PROJ_DATA", tmp.path().c_str(), 1);
  const GeodeticPoint site{45.07, 7.68, 300};
  // A new thread: the geoid keeps one PROJ context per thread, and this
  // one's may already have read the grid.
  std::string message;
  std::thread([&] {
    message = testing::ErrorMessage([&] { ProjectedCrs("auto", site, Heights::kEgm96); });
  }).join();
  EXPECT_NE(message.find("no EGM96 geoid grid"), std::string::npos) << message;
  EXPECT_NO_THROW(ProjectedCrs("auto", site));  // ellipsoidal heights need no grid
  if (saved) {
    ::setenv("PROJ_DATA", old.c_str(), 1);
  } else {
    ::unsetenv("PROJ_DATA");
  }
}

}  // namespace
}  // namespace aeroscan::scenes
