// The plan / verify / coverage commands as a user runs them.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "scenes/flight_plan.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan::planner {
namespace {

using aeroscan::testing::RunAeroscan;

const char* kSmall = "--samples 1500 --candidates 120 --ilp-time 3 --threads 2";

TEST(PlannerCli, PlanVerifyCoverageRoundTrip) {
  aeroscan::testing::TempDir dir;
  const auto plan = RunAeroscan(
      std::string("plan --mesh block --budget-s 200 -o opt.json ") + kSmall, dir.path());
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  EXPECT_NE(plan.out.find("SAFE"), std::string::npos);
  const auto verify = RunAeroscan("verify --mesh block --plan opt.json", dir.path());
  EXPECT_EQ(verify.exit_code, 0) << verify.out << verify.err;
  // The exported missions, read back, pass the verifier too.
  ASSERT_EQ(RunAeroscan("export --plan opt.json --format all -o missions", dir.path()).exit_code,
            0);
  for (const char* file : {"mission.plan", "mission.waypoints", "mission.kmz", "mission.kml"}) {
    const auto r =
        RunAeroscan(std::string("verify --mesh block --plan missions/") + file, dir.path());
    EXPECT_EQ(r.exit_code, 0) << file << "\n" << r.out << r.err;
  }
  // `coverage` takes its sample counts from a config.
  aeroscan::testing::WriteText(dir.File("small.json"),
                               "{\"sample_count\": 1500, \"candidate_count\": 120}");
  const auto cov = RunAeroscan(
      "coverage --mesh block --plan opt.json --json c.json --config small.json", dir.path());
  ASSERT_EQ(cov.exit_code, 0) << cov.err;
  const auto j = nlohmann::json::parse(aeroscan::testing::ReadAll(dir.path() / "c.json"));
  EXPECT_TRUE(j.at("coverage").is_number());
  EXPECT_GT(j.at("coverage").get<double>(), 0);
  // `predict` scores the plan against an orbit over the surface either sees.
  ASSERT_EQ(
      RunAeroscan("orbit --scene block --ring 85,62 --target-height 12 -o orbit.json", dir.path())
          .exit_code,
      0);
  const auto pr = RunAeroscan(
      "predict --mesh block --plan opt.json --plan orbit.json --samples 1500 --json p.json "
      "--samples-csv s.csv",
      dir.path());
  ASSERT_EQ(pr.exit_code, 0) << pr.err;
  const auto pj = nlohmann::json::parse(aeroscan::testing::ReadAll(dir.path() / "p.json"));
  ASSERT_EQ(pj.size(), 2u);
  for (const auto& e : pj) {
    EXPECT_GT(e.at("predicted_recall").get<double>(), 0) << e;
    EXPECT_LE(e.at("predicted_recall").get<double>(), 1) << e;
  }
  // The per-sample table: a header naming both plans' columns, one row per
  // sample, and the mean of p over the samples either plan sees is each
  // plan's predicted recall.
  std::istringstream csv(aeroscan::testing::ReadAll(dir.path() / "s.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "x,y,z,nx,ny,nz,seen_0,p_0,seen_1,p_1");
  double sum[2] = {0, 0};
  long rows = 0, seen = 0;
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) v.push_back(std::stod(f));
    ASSERT_EQ(v.size(), 10u) << line;
    ++rows;
    if (v[6] > 0 || v[8] > 0) {
      ++seen;
      sum[0] += v[7];
      sum[1] += v[9];
    }
  }
  EXPECT_GT(rows, 1000);
  ASSERT_GT(seen, 0);
  EXPECT_NEAR(sum[0] / seen, pj[0].at("predicted_recall").get<double>(), 1e-3);
  EXPECT_NEAR(sum[1] / seen, pj[1].at("predicted_recall").get<double>(), 1e-3);
  // Bad model constants are bad input naming the field.
  const auto bad = RunAeroscan("predict --mesh block --plan opt.json --success 2", dir.path());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("success_frontal"), std::string::npos) << bad.err;
}

TEST(PlannerCli, VerifyExitsThreeOnUnsafePlanAndTwoOnBadInput) {
  aeroscan::testing::TempDir dir;
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4pro");
  plan.home = Eigen::Vector3d(-60, -60, 0);
  scenes::Waypoint w;
  w.position = Eigen::Vector3d(-60, -60, 500);  // far above the ceiling
  plan.waypoints = {w};
  scenes::WriteFlightPlan(plan, dir.File("high.json"));
  const auto r = RunAeroscan("verify --mesh block --plan high.json --alt-max 120", dir.path());
  EXPECT_EQ(r.exit_code, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("waypoint 0"), std::string::npos) << r.out;
  EXPECT_EQ(RunAeroscan("verify --mesh block --plan missing.json", dir.path()).exit_code, 2);
  EXPECT_EQ(RunAeroscan("plan --mesh block --budget-s 2 -o x.json", dir.path()).exit_code, 2);
}

// A free-space map that is not an OctoMap file, or is missing, is refused
// in one line naming the file (exit 2), and no plan is written.
TEST(PlannerCli, PlanRefusesABadFreeSpaceMap) {
  aeroscan::testing::TempDir dir;
  aeroscan::testing::WriteText(dir.File("garbage.bt"), "not an octree\n");
  const auto bad = RunAeroscan(
      std::string("plan --mesh block --budget-s 200 --free-space garbage.bt -o p.json ") + kSmall,
      dir.path());
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("garbage.bt"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "p.json"));
  const auto missing = RunAeroscan(
      std::string("plan --mesh block --budget-s 200 --free-space none.bt -o p.json ") + kSmall,
      dir.path());
  EXPECT_EQ(missing.exit_code, 2) << missing.err;
  EXPECT_NE(missing.err.find("none.bt"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace aeroscan::planner
