// The command line as users meet it: outputs, exit codes, one-line errors,
// and nothing half-written left behind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drone_io/photo_metadata.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "tests/apps/cli_runner.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::CountLines;
using aeroscan::testing::RunAeroscan;

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aeroscan_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Files in the folder other than the runner's own capture files.
  int OutputFiles() const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const auto name = e.path().filename().string();
      if (name != "stdout.txt" && name != "stderr.txt") ++n;
    }
    return n;
  }
  void ExpectBadInput(const testing::CommandResult& r, const std::string& mention) {
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(mention), std::string::npos) << r.err;
  }
  fs::path dir_;
};

TEST_F(Cli, HelpListsEveryCommand) {
  // Every command a user can run, in the order --help shows them. A command
  // added without a line here, or one that stops being registered, fails.
  const std::vector<std::string> commands = {
      "scene",        "render",         "render-pair",   "orbit",    "grid",
      "simulate",     "plan",           "verify",        "coverage", "predict",
      "export",       "import-mission", "import-photos", "stereo",   "stereo-eval",
      "stereo-train", "reconstruct",    "coarse",        "texture",  "import-cameras",
      "snapshot",     "fuse",           "mesh",          "evaluate", "demo"};
  const auto r = RunAeroscan("--help", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const size_t start = r.out.find("Subcommands:");
  ASSERT_NE(start, std::string::npos) << r.out;
  std::vector<std::string> listed;
  std::istringstream lines(r.out.substr(start));
  std::string line;
  std::getline(lines, line);  // "Subcommands:"
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    if (words >> name) listed.push_back(name);
  }
  EXPECT_EQ(listed, commands);
  for (const std::string& command : commands) {
    const auto help = RunAeroscan(command + " --help", dir_);
    EXPECT_EQ(help.exit_code, 0) << command << "\n" << help.err;
    EXPECT_NE(help.out.find("Usage:"), std::string::npos) << command;
  }
}

TEST_F(Cli, SceneWritesMeshAndGeoreference) {
  const auto r = RunAeroscan("scene --preset tower --seed 3 -o tower.ply", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir_ / "tower.geo.json"));
  const scenes::Mesh mesh = scenes::ReadMesh((dir_ / "tower.ply").string());
  EXPECT_GT(mesh.BoundsMax().z(), 60.0);
  EXPECT_TRUE(mesh.HasMaterials());
  ASSERT_EQ(RunAeroscan("scene --preset block -o block.obj", dir_).exit_code, 0);
  EXPECT_GT(scenes::ReadMesh((dir_ / "block.obj").string()).triangles.size(), 1000u);
}

TEST_F(Cli, UnknownPresetIsBadInputAndWritesNothing) {
  ExpectBadInput(RunAeroscan("scene --preset castle -o castle.ply", dir_), "castle");
  EXPECT_EQ(OutputFiles(), 0);
}

TEST_F(Cli, MissingPlanFileIsBadInput) {
  ExpectBadInput(RunAeroscan("simulate --plan nowhere.json -o out", dir_), "nowhere.json");
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(Cli, NanInAMeshIsBadInputNamingTheFile) {
  std::ofstream(dir_ / "bad.ply") << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                     "property float y\nproperty float z\nelement face 1\n"
                                     "property list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n";
  ASSERT_EQ(RunAeroscan("orbit -o plan.json", dir_).exit_code, 0);
  ExpectBadInput(RunAeroscan("simulate --scene bad.ply --plan plan.json -o out", dir_), "bad.ply");
}

TEST_F(Cli, ZeroFocalLengthInAPlanIsBadInput) {
  ASSERT_EQ(RunAeroscan("orbit -o plan.json", dir_).exit_code, 0);
  scenes::FlightPlan plan = scenes::ReadFlightPlan((dir_ / "plan.json").string());
  std::string text = scenes::FlightPlanToJson(plan);
  const auto at = text.find("\"fx\"");
  ASSERT_NE(at, std::string::npos);
  const auto comma = text.find(',', at);
  text.replace(at, comma - at, "\"fx\": 0");
  std::ofstream(dir_ / "zero_fx.json") << text;
  ExpectBadInput(RunAeroscan("simulate --plan zero_fx.json -o out", dir_), "fx");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "images" / "IMG_0001.JPG"));
}

TEST_F(Cli, BadNumbersAreBadInput) {
  ExpectBadInput(RunAeroscan("orbit --ring 50,abc -o p.json", dir_), "abc");
  ExpectBadInput(RunAeroscan("orbit --ring 50x,40 -o p.json", dir_), "50x");
  ExpectBadInput(RunAeroscan("evaluate --gt a.ply --model b.ply --tau 0.3m -o e.json", dir_),
                 "0.3m");
  ExpectBadInput(RunAeroscan("orbit --step 0 -o p.json", dir_), "photo_every_deg");
  ExpectBadInput(RunAeroscan("grid --front-overlap 1.5 -o p.json", dir_), "front_overlap");
  ExpectBadInput(RunAeroscan("orbit --camera nikon -o p.json", dir_), "nikon");
  ExpectBadInput(RunAeroscan("render --at 1,2 -o x.png", dir_), "--at");
  ExpectBadInput(RunAeroscan("scene --preset", dir_), "preset");
  EXPECT_EQ(OutputFiles(), 0);
}

TEST_F(Cli, OrbitAndGridWritePlansWithTheRequestedShape) {
  ASSERT_EQ(
      RunAeroscan("orbit --ring 60,40 --ring 40,70,-60 --step 15 -o orbit.json", dir_).exit_code,
      0);
  const scenes::FlightPlan orbit = scenes::ReadFlightPlan((dir_ / "orbit.json").string());
  EXPECT_EQ(orbit.CaptureCount(), 48);
  EXPECT_NEAR(orbit.waypoints.back().gimbal_pitch_rad, scenes::DegToRad(-60), 1e-9);
  // Without a pitch the camera aims at the target: atan(40 / 60).
  EXPECT_NEAR(orbit.waypoints.front().gimbal_pitch_rad, -std::atan2(40.0, 60.0), 1e-6);
  ASSERT_EQ(
      RunAeroscan("grid --min -30,-30 --max 30,30 --altitude 50 --crosshatch -o grid.json", dir_)
          .exit_code,
      0);
  const scenes::FlightPlan grid = scenes::ReadFlightPlan((dir_ / "grid.json").string());
  EXPECT_GT(grid.CaptureCount(), 10);
  EXPECT_EQ(grid.summary.strategy, "grid");
}

TEST_F(Cli, SimulateWritesPhotosWithExifAndTruePoses) {
  ASSERT_EQ(RunAeroscan("orbit --ring 80,50 --step 90 -o plan.json", dir_).exit_code, 0);
  const auto r =
      RunAeroscan("simulate --scene block --plan plan.json --image-width 120 -o flight", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (int i = 1; i <= 4; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "IMG_%04d.JPG", i);
    const auto photo = dir_ / "flight" / "images" / name;
    ASSERT_TRUE(fs::exists(photo));
    const auto meta = drone_io::ReadPhotoMetadata(photo.string());
    EXPECT_TRUE(meta.latitude_deg && meta.relative_altitude_m && meta.gimbal_pitch_deg);
    EXPECT_NEAR(*meta.relative_altitude_m, 50.0, 0.01);
    EXPECT_TRUE(fs::exists(dir_ / "flight" / "true" / "depth" / (std::string(name) + ".bin")));
  }
  EXPECT_TRUE(fs::exists(dir_ / "flight" / "true" / "sparse" / "images.txt"));
  EXPECT_TRUE(fs::exists(dir_ / "flight" / "true" / "sparse" / "points3D.txt"));
}

TEST_F(Cli, RenderPairWritesTheStereoBenchmarkLayout) {
  const auto r = RunAeroscan("render-pair --image-width 96 --baseline 1.5 -o pair", dir_);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"im0.png", "im1.png", "disp0GT.png", "meta.json"}) {
    EXPECT_TRUE(fs::exists(dir_ / "pair" / f)) << f;
  }
}

}  // namespace
}  // namespace aeroscan
