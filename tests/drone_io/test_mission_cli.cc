// The mission commands as a user runs them: export, import-mission,
// import-photos, and bad input as one line with exit code 2.
#include <gtest/gtest.h>

#include <filesystem>

#include "scenes/flight_plan.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;
using testing::CountLines;
using testing::DataDir;
using testing::RunAeroscan;
using testing::TempDir;
using testing::WriteText;

scenes::FlightPlan SmallPlan() {
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4pro");
  for (int i = 0; i < 6; ++i) {
    scenes::Waypoint w;
    w.position = {10.0 * i, 5.0 * (i % 2), 30.0 + i};
    w.heading_rad = scenes::DegToRad(30.0 * i);
    w.gimbal_pitch_rad = scenes::DegToRad(-60);
    w.capture = i != 3;
    plan.waypoints.push_back(w);
  }
  plan.UpdateSummary();
  return plan;
}

TEST(MissionCli, ExportsAllFormatsAndImportsEachBack) {
  TempDir dir;
  scenes::WriteFlightPlan(SmallPlan(), dir.File("plan.json"));
  const auto exported = RunAeroscan("export --plan plan.json --format all -o out", dir.path());
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  for (const char* file : {"mission.plan", "mission.waypoints", "mission.csv", "mission.kmz",
                           "mission.kml", "mission.geojson"}) {
    ASSERT_TRUE(fs::exists(dir.path() / "out" / file)) << file;
    const auto imported = RunAeroscan(
        std::string("import-mission out/") + file + " -o back.json --frame plan.json", dir.path());
    ASSERT_EQ(imported.exit_code, 0) << file << ": " << imported.err;
    const scenes::FlightPlan back = scenes::ReadFlightPlan(dir.File("back.json"));
    ASSERT_EQ(back.waypoints.size(), 6u) << file;
    EXPECT_EQ(back.CaptureCount(), 5) << file;
    EXPECT_NEAR((back.waypoints[4].position - SmallPlan().waypoints[4].position).norm(), 0, 0.01)
        << file;
    EXPECT_EQ(back.summary.strategy, "imported");
  }
}

TEST(MissionCli, BadInputIsOneLineAndExitTwo) {
  TempDir dir;
  WriteText(dir.File("bad.waypoints"), "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45\t7\t300\n");
  auto r = RunAeroscan("import-mission bad.waypoints -o p.json", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("bad.waypoints: line 2: 11 columns"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir.File("p.json")));
  scenes::WriteFlightPlan(SmallPlan(), dir.File("plan.json"));
  r = RunAeroscan("export --plan plan.json --format mavlink -o out", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(CountLines(r.err), 1) << r.err;
  // Litchi refuses waypoints 0.2 m apart: with --format all nothing is written.
  scenes::FlightPlan close = SmallPlan();
  close.waypoints[2].position = close.waypoints[1].position + Eigen::Vector3d(0, 0.2, 0);
  scenes::WriteFlightPlan(close, dir.File("close.json"));
  r = RunAeroscan("export --plan close.json --format all -o close_out", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("cannot export to litchi: waypoints[2] is 0.20 m"), std::string::npos)
      << r.err;
  EXPECT_TRUE(!fs::exists(dir.File("close_out")) || fs::is_empty(dir.File("close_out")));
  WriteText(dir.File("photos/IMG_1.JPG"), "not a jpeg");
  r = RunAeroscan("import-photos photos -o photos.json", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("IMG_1.JPG' is not a readable image"), std::string::npos) << r.err;
}

TEST(MissionCli, ImportsRealDjiPhotosIntoColmapInputs) {
  const fs::path folder = DataDir() / "drone/turin_nadir";
  if (!fs::exists(folder)) GTEST_SKIP() << "no shared data at " << folder;
  TempDir dir;
  const auto r = RunAeroscan(
      "import-photos '" + fs::absolute(folder).string() + "' -o colmap/photos.json", dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("33 photos, 33 usable, 0 flagged"), std::string::npos) << r.out;
  const std::string refs = testing::ReadAll(dir.path() / "colmap/reference_positions.txt");
  EXPECT_EQ(CountLines(refs), 33);
  EXPECT_EQ(refs.rfind("DJI_0010.JPG ", 0), 0u);
  EXPECT_NE(testing::ReadAll(dir.path() / "colmap/colmap_cameras.txt")
                .find("1 FULL_OPENCV 1600 1300 1973.0899658 1955.6500244 780.9580078 638.5750122 "
                      "-0.4227500"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(dir.path() / "colmap/feature_extractor_args.txt"));
}

}  // namespace
}  // namespace aeroscan
