#include <gtest/gtest.h>

#include <GeographicLib/UTMUPS.hpp>

#include "base/error.h"
#include "scenes/projected_crs.h"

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

}  // namespace
}  // namespace aeroscan::scenes
