// The README's first command at its quick size: the whole loop runs, every
// stage leaves its files, and the report names the three strategies with
// their scores. Which strategy wins is the demo's finding, measured, not
// asserted; the scores must only be those of a loop that works.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "scenes/mesh.h"
#include "scenes/mesh_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan::testing {
namespace {

namespace fs = std::filesystem;

// One test: ctest runs each test in its own process, and the run is long.
TEST(DemoQuick, RunsTheLoopAndScoresEachStrategyAtTheSameBudget) {
  TempDir dir;
  const CommandResult result = RunAeroscan("demo --quick -o out", dir.path());
  const fs::path out = dir.path() / "out";
  ASSERT_EQ(result.exit_code, 0) << result.err.substr(
      result.err.size() > 3000 ? result.err.size() - 3000 : 0);
  for (int k = 1; k <= 8; ++k) {
    EXPECT_NE(result.out.find("[" + std::to_string(k) + "/8]"), std::string::npos) << "stage " << k;
  }
  EXPECT_TRUE(fs::exists(out / "coarse" / "coarse.ply"));
  for (const char* file : {"mission.plan", "mission.waypoints", "mission.csv", "mission.kmz",
                           "mission.kml", "mission.geojson"}) {
    EXPECT_TRUE(fs::exists(out / "optimized" / "missions" / file)) << file;
  }
  for (const char* strategy : {"optimized", "orbit", "grid"}) {
    EXPECT_TRUE(fs::exists(out / strategy / "plan.json")) << strategy;
    EXPECT_TRUE(fs::exists(out / strategy / "reconstruction" / "mesh.ply")) << strategy;
    EXPECT_TRUE(fs::exists(out / strategy / "error.ply")) << strategy;
    EXPECT_TRUE(fs::exists(out / strategy / "missing.ply")) << strategy;
  }
  EXPECT_TRUE(fs::exists(out / "report" / "index.html"));

  const nlohmann::json summary = nlohmann::json::parse(ReadAll(out / "report" / "summary.json"));
  ASSERT_TRUE(summary.contains("strategies"));
  std::set<std::string> names;
  double budget = -1;
  for (const auto& s : summary["strategies"]) {
    names.insert(s["name"].get<std::string>());
    if (budget < 0) budget = s["budget_s"].get<double>();
    EXPECT_EQ(s["budget_s"].get<double>(), budget) << "the strategies share one budget";
    EXPECT_LE(s["budget_used_s"].get<double>(), budget * (1 + 1e-6));
    EXPECT_GT(s["photos"].get<int>(), 0);
    EXPECT_GT(s["coverage_m2"].get<double>(), 0);
    ASSERT_FALSE(s["metrics"].empty());
    for (const auto& m : s["metrics"]) {
      for (const char* key : {"tau_m", "precision", "recall", "fscore"})
        ASSERT_TRUE(m.contains(key)) << key;
      EXPECT_GE(m["fscore"].get<double>(), 0);
      EXPECT_LE(m["fscore"].get<double>(), 1);
    }
    // Bounds below what measured runs gave at 3 x GSD (precision 0.96-1.00
    // for all three strategies; the weakest recall, the quick grid's, about
    // 0.33) and far above what a broken stage leaves (misplaced depths, a
    // lost photo set).
    const auto& headline = s["metrics"][1];
    EXPECT_GT(headline["precision"].get<double>(), 0.9) << s["name"];
    EXPECT_GT(headline["recall"].get<double>(), 0.2) << s["name"];
  }
  EXPECT_EQ(names, (std::set<std::string>{"optimized", "orbit", "grid"}));
}

// Bad slant hypotheses are refused before any work: one line, exit 2, no
// output folder.
TEST(DemoCli, BadSlantsAreRefusedBeforeAnyWork) {
  TempDir dir;
  for (const char* value : {"0,x", "0,3"}) {
    const CommandResult r =
        RunAeroscan(std::string("demo --quick --slants ") + value + " -o out", dir.path());
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("slant"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << value;
  }
}

// A ground square with a box on it, in metres, as a user's mesh file.
scenes::Mesh GroundAndBox(double scale) {
  scenes::Mesh m;
  auto quad = [&](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c, Eigen::Vector3d d) {
    const int i = static_cast<int>(m.vertices.size());
    for (const auto& v : {a, b, c, d}) m.vertices.push_back(scale * v);
    m.triangles.emplace_back(i, i + 1, i + 2);
    m.triangles.emplace_back(i, i + 2, i + 3);
  };
  quad({-40, -40, 0}, {40, -40, 0}, {40, 40, 0}, {-40, 40, 0});
  const double x = 8, y = 6, h = 12;
  quad({-x, -y, h}, {x, -y, h}, {x, y, h}, {-x, y, h});
  quad({-x, -y, 0}, {x, -y, 0}, {x, -y, h}, {-x, -y, h});
  quad({x, -y, 0}, {x, y, 0}, {x, y, h}, {x, -y, h});
  quad({x, y, 0}, {-x, y, 0}, {-x, y, h}, {x, y, h});
  quad({-x, y, 0}, {-x, -y, 0}, {-x, -y, h}, {-x, y, h});
  return m;
}

// demo --scene FILE refuses what plan refuses, before any folder is made:
// a missing file, an empty mesh, a mesh in millimetres.
TEST(DemoCli, BadSceneFilesAreRefusedBeforeAnyWork) {
  TempDir dir;
  scenes::WriteMesh(GroundAndBox(1000), dir.File("millimetres.ply"));
  std::ofstream(dir.File("empty.obj")) << "# nothing\n";
  for (const char* file : {"missing.ply", "empty.obj", "millimetres.ply"}) {
    const CommandResult r =
        RunAeroscan(std::string("demo --quick --scene ") + file + " -o out", dir.path());
    EXPECT_EQ(r.exit_code, 2) << file << ": " << r.err;
    EXPECT_EQ(CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir.path() / "out")) << file;
  }
}

// demo --scene FILE on a small mesh runs the whole loop and scores all three.
TEST(DemoFile, RunsTheLoopOnAUsersMesh) {
  TempDir dir;
  scenes::WriteMesh(GroundAndBox(1), dir.File("site.ply"));
  const CommandResult result = RunAeroscan("demo --quick --scene site.ply -o out", dir.path());
  ASSERT_EQ(result.exit_code, 0) << result.out << result.err;
  nlohmann::json summary;
  std::ifstream(dir.path() / "out" / "report" / "summary.json") >> summary;
  ASSERT_EQ(summary["strategies"].size(), 3u);
  for (const auto& s : summary["strategies"]) {
    EXPECT_EQ(s["status"], "ok") << s["name"];
    EXPECT_TRUE(s["predicted_recall"].is_number()) << s["name"];
    EXPECT_GT(s["metrics"].back()["recall"].get<double>(), 0.05) << s["name"];
  }
}

// The safety gate: a wall the first flight never saw (added to the truth
// only) stands across every flight; the run fails naming it, and with
// --allow-unsafe it reports the same plans without failing. Without the
// wall every plan made with the first flight's map is safe.
TEST(DemoFile, TheSafetyGateFailsAPlanUnsafeAgainstTheTrueScene) {
  TempDir dir;
  scenes::WriteMesh(GroundAndBox(1), dir.File("site.ply"));
  scenes::Mesh wall;  // a 2 m thick wall along x = 0 from the box to the edge, 150 m high
  for (int k = 0; k < 8; ++k)
    wall.vertices.emplace_back((k & 1) ? 1.0 : -1.0, (k & 2) ? 40.0 : 7.0, (k & 4) ? 150.0 : 0.0);
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    wall.triangles.emplace_back(f[0], f[1], f[2]);
    wall.triangles.emplace_back(f[0], f[2], f[3]);
  }
  scenes::WriteMesh(wall, dir.File("wall.ply"));
  const CommandResult safe =
      RunAeroscan("demo --quick --plans-only --scene site.ply -o out", dir.path());
  ASSERT_EQ(safe.exit_code, 0) << safe.out << safe.err;
  nlohmann::json plans;
  std::ifstream(dir.path() / "out" / "plans_summary.json") >> plans;
  EXPECT_TRUE(plans["free_space"].get<bool>());
  for (const auto& s : plans["strategies"]) {
    EXPECT_EQ(s["unsafe_legs"].get<int>(), 0) << s["name"];
    EXPECT_EQ(s["checked_against"], "mesh and free-space map") << s["name"];
  }
  const CommandResult unsafe = RunAeroscan(
      "demo --quick --plans-only --reuse-coarse --scene site.ply --truth-obstacle wall.ply -o out",
      dir.path());
  EXPECT_EQ(unsafe.exit_code, 1) << unsafe.out << unsafe.err;
  EXPECT_NE(unsafe.err.find("breaks the margin against the true scene"), std::string::npos)
      << unsafe.err;
  EXPECT_NE(unsafe.err.find("--allow-unsafe"), std::string::npos) << unsafe.err;
  const CommandResult allowed = RunAeroscan(
      "demo --quick --plans-only --reuse-coarse --allow-unsafe --scene site.ply --truth-obstacle "
      "wall.ply -o out",
      dir.path());
  EXPECT_EQ(allowed.exit_code, 0) << allowed.err;
  std::ifstream(dir.path() / "out" / "plans_summary.json") >> plans;
  int unsafe_plans = 0;
  for (const auto& s : plans["strategies"]) unsafe_plans += s["unsafe_legs"].get<int>() > 0;
  EXPECT_GE(unsafe_plans, 1);
}

}  // namespace
}  // namespace aeroscan::testing
