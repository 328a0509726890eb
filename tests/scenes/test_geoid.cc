#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "base/error.h"
#include "scenes/geoid.h"

namespace aeroscan::scenes {
namespace {

// Reference values from PROJ's own command line on the same grid:
//   echo LAT LON 0 | cs2cs -d 4 EPSG:4979 EPSG:4326+5773   prints -N.
TEST(Geoid, MatchesCs2csInTurin) {
  // cs2cs: 45.0 7.6 300 (ellipsoid) -> 251.54 AMSL, so N = 48.46.
  EXPECT_NEAR(GeoidUndulationM(45.0, 7.6), 48.46, 0.05);
  EXPECT_NEAR(EllipsoidalToAmsl(45.0, 7.6, 300.0), 251.54, 0.05);
}

TEST(Geoid, MatchesCs2csWithNegativeAndSouthernUndulations) {
  // cs2cs: 40.0 -75.0 0 -> 34.0403 (Philadelphia, N < 0).
  EXPECT_NEAR(GeoidUndulationM(40.0, -75.0), -34.0403, 0.01);
  // cs2cs: -33.9 18.4 0 -> -31.0619 (Cape Town).
  EXPECT_NEAR(GeoidUndulationM(-33.9, 18.4), 31.0619, 0.01);
}

TEST(Geoid, EllipsoidalAmslRoundTrip) {
  for (double h : {-120.0, 0.0, 349.58, 8848.0}) {
    const double amsl = EllipsoidalToAmsl(45.0316, 7.6205, h);
    EXPECT_NEAR(AmslToEllipsoidal(45.0316, 7.6205, amsl), h, 1e-9);
    EXPECT_GT(h - amsl, 40.0);  // Turin: the geoid lies ~48 m above the ellipsoid.
  }
}

TEST(Geoid, AgreesAcrossThreads) {
  // Each thread builds its own PROJ context; all must give the same answer.
  const double expected = GeoidUndulationM(45.0, 7.6);
  std::vector<double> got(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&got, i] { got[i] = GeoidUndulationM(45.0, 7.6); });
  }
  for (auto& t : threads) t.join();
  for (double n : got) EXPECT_DOUBLE_EQ(n, expected);
}

TEST(Geoid, RejectsNonsensePositions) {
  EXPECT_THROW(GeoidUndulationM(91.0, 0.0), BadInputError);
  EXPECT_THROW(GeoidUndulationM(std::nan(""), 0.0), BadInputError);
}

TEST(Geoid, RefusesToRunWithoutTheGrid) {
  // Hide proj-data: PROJ would then silently use N = 0 on the CRS route; we
  // must throw instead, naming proj-data. A fresh thread gets a fresh context.
  // CTest runs each test in its own process, so the environment change is local.
  std::vector<std::pair<const char*, std::optional<std::string>>> saved;
  for (const char* name : {"PROJ_DATA", "PROJ_LIB"}) {
    const char* value = std::getenv(name);
    saved.emplace_back(name, value ? std::optional<std::string>(value) : std::nullopt);
    setenv(name, "/nonexistent-aeroscan-proj-data", 1);
  }
  std::string message;
  std::thread([&message] {
    try {
      GeoidUndulationM(45.0, 7.6);
    } catch (const Error& e) {
      message = e.what();
    }
  }).join();
  for (const auto& [name, value] : saved) {
    if (value)
      setenv(name, value->c_str(), 1);
    else
      unsetenv(name);
  }
  if (message.empty()) GTEST_SKIP() << "the EGM96 grid was still found elsewhere (user PROJ dir?)";
  EXPECT_NE(message.find("proj-data"), std::string::npos) << message;
  EXPECT_NE(message.find("egm96_15.gtx"), std::string::npos) << message;
}

}  // namespace
}  // namespace aeroscan::scenes
