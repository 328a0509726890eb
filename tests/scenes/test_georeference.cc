// Tests for scenes/georeference.h: local ENU ↔ WGS84 (ellipsoidal heights).
// Reference values come from GeographicLib's CartConvert (geographiclib-tools),
// run by hand; the commands are quoted next to each value.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "base/error.h"
#include "scenes/georeference.h"

namespace aeroscan::scenes {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPiValue = 3.14159265358979323846;

// Degrees of latitude per millimetre is about 9e-9; 1e-8° is about 1.1 mm.
constexpr double kMillimetreInLatitudeDeg = 1e-3 / 111000.0;

GeodeticPoint Turin() { return {45.0650, 7.6950, 287.0}; }

double Distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); }

TEST(Georeference, DefaultOriginIsTurin) {
  const Georeference geo;
  EXPECT_DOUBLE_EQ(geo.origin().latitude_deg, Georeference::DefaultOrigin().latitude_deg);
  EXPECT_DOUBLE_EQ(geo.origin().longitude_deg, Georeference::DefaultOrigin().longitude_deg);
  EXPECT_DOUBLE_EQ(geo.origin().ellipsoidal_height_m,
                   Georeference::DefaultOrigin().ellipsoidal_height_m);
  EXPECT_NEAR(geo.origin().latitude_deg, 45.07, 0.1);
  EXPECT_NEAR(geo.origin().longitude_deg, 7.69, 0.1);
}

TEST(Georeference, OriginMapsToZero) {
  for (const GeodeticPoint& o :
       {Turin(), GeodeticPoint{0, 0, 0}, GeodeticPoint{-33.86, 151.2, 10},
        GeodeticPoint{64.1, -21.9, -50}, GeodeticPoint{-89.5, 179.9, 2800}}) {
    SCOPED_TRACE(testing::Message() << o.latitude_deg << " " << o.longitude_deg);
    const Georeference geo(o);
    EXPECT_LT(geo.ToEnu(o).norm(), 1e-9);
    const GeodeticPoint back = geo.ToGeodetic(Eigen::Vector3d::Zero());
    EXPECT_NEAR(back.latitude_deg, o.latitude_deg, 1e-12);
    EXPECT_NEAR(back.longitude_deg, o.longitude_deg, 1e-12);
    EXPECT_NEAR(back.ellipsoidal_height_m, o.ellipsoidal_height_m, 1e-6);
  }
}

TEST(Georeference, EnuRoundTripsBelowOneMillimetreWithinFiveKilometres) {
  for (const GeodeticPoint& o :
       {Turin(), GeodeticPoint{-33.86, 151.2, 10}, GeodeticPoint{69.65, 18.96, 0}}) {
    const Georeference geo(o);
    double worst = 0;
    for (double e = -5000; e <= 5000; e += 1250) {
      for (double n = -5000; n <= 5000; n += 1250) {
        for (double u = -2000; u <= 2000; u += 500) {
          const Eigen::Vector3d enu(e, n, u);
          worst = std::max(worst, Distance(geo.ToEnu(geo.ToGeodetic(enu)), enu));
        }
      }
    }
    EXPECT_LT(worst, 1e-3) << o.latitude_deg;
  }
}

TEST(Georeference, GeodeticRoundTripsThroughEnu) {
  const Georeference geo(Turin());
  for (double dlat = -0.04; dlat <= 0.04; dlat += 0.01) {
    for (double dlon = -0.06; dlon <= 0.06; dlon += 0.015) {
      const GeodeticPoint p{45.0650 + dlat, 7.6950 + dlon, 287.0 + 1000 * dlat};
      const GeodeticPoint back = geo.ToGeodetic(geo.ToEnu(p));
      EXPECT_NEAR(back.latitude_deg, p.latitude_deg, kMillimetreInLatitudeDeg);
      EXPECT_NEAR(back.longitude_deg, p.longitude_deg, kMillimetreInLatitudeDeg);
      EXPECT_NEAR(back.ellipsoidal_height_m, p.ellipsoidal_height_m, 1e-3);
    }
  }
}

TEST(Georeference, ForwardMatchesCartConvert) {
  const Georeference geo(Turin());
  // echo "45.0700 7.7000 300.0" | CartConvert -l 45.0650 7.6950 287.0 -p 9
  //   → 393.772337955 555.703824828 12.963617968
  EXPECT_LT(
      Distance(geo.ToEnu({45.0700, 7.7000, 300.0}), {393.772337955, 555.703824828, 12.963617968}),
      1e-3);
  // echo "45.0200 7.6400 250.0" | CartConvert -l 45.0650 7.6950 287.0 -p 9
  //   → -4335.235965901 -4999.690203118 -40.433601964
  EXPECT_LT(Distance(geo.ToEnu({45.0200, 7.6400, 250.0}),
                     {-4335.235965901, -4999.690203118, -40.433601964}),
            1e-3);
  // Southern and eastern hemisphere:
  // echo "-33.8688 151.2093 20" | CartConvert -l -33.8600 151.2000 10 -p 9
  //   → 860.499860481 -976.137442670 9.867048844
  const Georeference sydney({-33.8600, 151.2000, 10});
  EXPECT_LT(Distance(sydney.ToEnu({-33.8688, 151.2093, 20}),
                     {860.499860481, -976.137442670, 9.867048844}),
            1e-3);
}

TEST(Georeference, ReverseMatchesCartConvert) {
  const Georeference geo(Turin());
  // echo "1000 2000 -50" | CartConvert -r -l 45.0650 7.6950 287.0 -p 12
  //   → 45.082995041903082 7.707700695155246 237.3923434235
  GeodeticPoint p = geo.ToGeodetic({1000, 2000, -50});
  EXPECT_NEAR(p.latitude_deg, 45.082995041903082, kMillimetreInLatitudeDeg);
  EXPECT_NEAR(p.longitude_deg, 7.707700695155246, kMillimetreInLatitudeDeg);
  EXPECT_NEAR(p.ellipsoidal_height_m, 237.3923434235, 1e-3);
  // echo "-5000 5000 2000" | CartConvert -r -l 45.0650 7.6950 287.0 -p 12
  //   → 45.109957116629339 7.631487034677186 2290.9182211263
  p = geo.ToGeodetic({-5000, 5000, 2000});
  EXPECT_NEAR(p.latitude_deg, 45.109957116629339, kMillimetreInLatitudeDeg);
  EXPECT_NEAR(p.longitude_deg, 7.631487034677186, kMillimetreInLatitudeDeg);
  EXPECT_NEAR(p.ellipsoidal_height_m, 2290.9182211263, 1e-3);
}

TEST(Georeference, OneKilometreNorthIsAbout0Point009DegreesOfLatitudeAt45) {
  // Independent of GeographicLib: meridional radius of curvature of WGS84,
  // M = a (1 − e²) / (1 − e² sin²φ)^1.5 ≈ 6 367 381 m at 45°, so 1 km north is
  // 1000 / M rad ≈ 0.0089983°. The ENU plane is tangent, so the point 1 km
  // north on it is 8 cm above the ellipsoid; that changes latitude by ~1e-9°.
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double s = std::sin(45.0 * kPiValue / 180);
  const double m = a * (1 - e2) / std::pow(1 - e2 * s * s, 1.5);
  const double expected_deg = 1000 / m * 180 / kPiValue;
  EXPECT_NEAR(expected_deg, 0.008998, 1e-6);  // the hand value itself

  const Georeference geo({45.0, 7.0, 0.0});
  const GeodeticPoint p = geo.ToGeodetic({0, 1000, 0});
  EXPECT_NEAR(p.latitude_deg - 45.0, expected_deg, 1e-5);
  EXPECT_NEAR(p.latitude_deg - 45.0, 0.008993, 1e-5);  // the rounded rule of thumb
  EXPECT_NEAR(p.longitude_deg, 7.0, 1e-12);
  // Curvature drop 1000² / (2 R) ≈ 7.85 cm: the tangent point lies above.
  EXPECT_NEAR(p.ellipsoidal_height_m, 0.0785, 0.002);
}

TEST(Georeference, OneKilometreEastShrinksWithCosineOfLatitude) {
  const Georeference equator({0.0, 10.0, 0.0});
  const Georeference north({60.0, 10.0, 0.0});
  const double at_equator = equator.ToGeodetic({1000, 0, 0}).longitude_deg - 10.0;
  const double at_60 = north.ToGeodetic({1000, 0, 0}).longitude_deg - 10.0;
  EXPECT_NEAR(at_equator, 1000 / 6378137.0 * 180 / kPiValue, 1e-9);
  // The prime-vertical radius grows slightly with latitude, so the ratio is a
  // little under 2; loose check.
  EXPECT_NEAR(at_60 / at_equator, 2.0, 0.01);
}

TEST(Georeference, AxesAreEastNorthUp) {
  const Georeference geo(Turin());
  const GeodeticPoint east = geo.ToGeodetic({100, 0, 0});
  EXPECT_GT(east.longitude_deg, Turin().longitude_deg);
  EXPECT_NEAR(east.latitude_deg, Turin().latitude_deg, 1e-6);
  const GeodeticPoint north = geo.ToGeodetic({0, 100, 0});
  EXPECT_GT(north.latitude_deg, Turin().latitude_deg);
  EXPECT_NEAR(north.longitude_deg, Turin().longitude_deg, 1e-12);
  const GeodeticPoint up = geo.ToGeodetic({0, 0, 100});
  EXPECT_NEAR(up.ellipsoidal_height_m, Turin().ellipsoidal_height_m + 100, 1e-6);
  EXPECT_NEAR(up.latitude_deg, Turin().latitude_deg, 1e-12);
}

// Expects the constructor to throw BadInputError whose message names `field`.
void ExpectRejected(const GeodeticPoint& origin, const std::string& field) {
  try {
    const Georeference geo(origin);
    ADD_FAILURE() << "accepted " << origin.latitude_deg << " " << origin.longitude_deg << " "
                  << origin.ellipsoidal_height_m;
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Georeference, InvalidOriginsThrowBadInput) {
  ExpectRejected({91, 7, 0}, "latitude_deg");
  ExpectRejected({-90.0001, 7, 0}, "latitude_deg");
  ExpectRejected({kNaN, 7, 0}, "latitude_deg");
  ExpectRejected({kInf, 7, 0}, "latitude_deg");
  ExpectRejected({45, 180.5, 0}, "longitude_deg");
  ExpectRejected({45, kNaN, 0}, "longitude_deg");
  ExpectRejected({45, -kInf, 0}, "longitude_deg");
  ExpectRejected({45, 7, kNaN}, "ellipsoidal_height_m");
  ExpectRejected({45, 7, kInf}, "ellipsoidal_height_m");
  ExpectRejected({45, 7, 1e6}, "ellipsoidal_height_m");
  EXPECT_THROW(Georeference(GeodeticPoint{91, 0, 0}), BadInputError);
}

TEST(Georeference, BoundaryOriginsAreAccepted) {
  EXPECT_NO_THROW(Georeference(GeodeticPoint{90, 0, 0}));
  EXPECT_NO_THROW(Georeference(GeodeticPoint{-90, 0, 0}));
  EXPECT_NO_THROW(Georeference(GeodeticPoint{0, 180, 0}));
  EXPECT_NO_THROW(Georeference(GeodeticPoint{0, -180, 0}));
  EXPECT_NO_THROW(Georeference(GeodeticPoint{27.98, 86.92, 8800}));
  EXPECT_NO_THROW(Georeference(GeodeticPoint{31.5, 35.5, -430}));
}

}  // namespace
}  // namespace aeroscan::scenes
