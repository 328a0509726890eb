// The dense half of the pipeline from the command line, on the simulator's
// exact depth: fuse → mesh → evaluate must land on the true surface. With
// exact depth, every loss here is fusion's or meshing's own.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

TEST(DensePipelineCli, TrueDepthFusesAndMeshesOntoTheTrueSurface) {
  testing::TempDir dir;
  auto run = [&](const std::string& args) {
    const auto r = testing::RunAeroscan(args, dir.path());
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    return r;
  };
  run("scene --preset tower -o tower.ply");
  run("orbit --scene tower --center 25,25 --ring 60,45 --ring 45,75 --target-height 30 --step 30 -o plan.json");
  run("simulate --scene tower.ply --plan plan.json --image-width 320 -o flight");
  run("fuse --sparse flight/true/sparse --depth-dir flight/true/depth --depth-suffix .bin --images flight/images "
      "--min-views 2 -o fused.ply");
  run("mesh --cloud fused.ply --max-points 200000 -o mesh.ply");
  run("evaluate --gt tower.ply --model fused.ply --views flight/true/sparse --tau 0.05,0.5 -o cloud.json");
  run("evaluate --gt tower.ply --model mesh.ply --views flight/true/sparse --tau 0.05,0.5 -o mesh.json");
  const auto cloud = nlohmann::json::parse(testing::ReadAll(dir.path() / "cloud.json"));
  const auto mesh = nlohmann::json::parse(testing::ReadAll(dir.path() / "mesh.json"));
  std::printf("fused cloud: P %.3f R %.3f F %.3f at 0.5 m; mesh: P %.3f R %.3f F %.3f\n",
              cloud["scores"][1]["precision"].get<double>(), cloud["scores"][1]["recall"].get<double>(),
              cloud["scores"][1]["f_score"].get<double>(), mesh["scores"][1]["precision"].get<double>(),
              mesh["scores"][1]["recall"].get<double>(), mesh["scores"][1]["f_score"].get<double>());
  // 320 px photos 45-90 m away: points lie about 0.3 m apart, so recall
  // is judged at 0.5 m; precision at 5 cm shows the points are exact.
  EXPECT_GT(cloud["scores"][0]["precision"].get<double>(), 0.98);
  EXPECT_GT(cloud["scores"][1]["f_score"].get<double>(), 0.8);
  EXPECT_GT(mesh["scores"][1]["f_score"].get<double>(), 0.8);
}

TEST(DensePipelineCli, MissingDepthFolderIsBadInput) {
  testing::TempDir dir;
  testing::RunAeroscan("orbit --step 90 -o plan.json", dir.path());
  testing::RunAeroscan("simulate --plan plan.json --image-width 64 --no-depth -o flight", dir.path());
  const auto r = testing::RunAeroscan("fuse --sparse flight/true/sparse --depth-dir nowhere -o f.ply", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nowhere"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "f.ply"));
}

}  // namespace
}  // namespace aeroscan
