// The dense half of the pipeline from the command line, on the simulator's
// exact depth: fuse → mesh → evaluate must land on the true surface. With
// exact depth, every loss here is fusion's or meshing's own.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "scenes/colmap_model.h"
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
  run("orbit --scene tower --center 25,25 --ring 60,45 --ring 45,75 --target-height 30 --step 30 "
      "-o plan.json");
  run("simulate --scene tower.ply --plan plan.json --image-width 320 -o flight");
  run("fuse --sparse flight/true/sparse --depth-dir flight/true/depth --depth-suffix .bin --images "
      "flight/images "
      "--min-views 2 -o fused.ply");
  run("mesh --cloud fused.ply --max-points 200000 -o mesh.ply");
  run("evaluate --gt tower.ply --model fused.ply --views flight/true/sparse --tau 0.05,0.5 -o "
      "cloud.json");
  run("evaluate --gt tower.ply --model mesh.ply --views flight/true/sparse --tau 0.05,0.5 -o "
      "mesh.json");
  const auto cloud = nlohmann::json::parse(testing::ReadAll(dir.path() / "cloud.json"));
  const auto mesh = nlohmann::json::parse(testing::ReadAll(dir.path() / "mesh.json"));
  std::printf(
      "fused cloud: P %.3f R %.3f F %.3f at 0.5 m; mesh: P %.3f R %.3f F %.3f\n",
      cloud["scores"][1]["precision"].get<double>(), cloud["scores"][1]["recall"].get<double>(),
      cloud["scores"][1]["f_score"].get<double>(), mesh["scores"][1]["precision"].get<double>(),
      mesh["scores"][1]["recall"].get<double>(), mesh["scores"][1]["f_score"].get<double>());
  // 320 px photos 45-90 m away: points lie about 0.3 m apart, so recall
  // is judged at 0.5 m; precision at 5 cm shows the points are exact.
  EXPECT_GT(cloud["scores"][0]["precision"].get<double>(), 0.98);
  EXPECT_GT(cloud["scores"][1]["f_score"].get<double>(), 0.8);
  EXPECT_GT(mesh["scores"][1]["f_score"].get<double>(), 0.8);

  // Pictures of both, from above and from a photo (shown beside it).
  run("snapshot fused.ply --view top --width 300 -o top.png");
  const auto model = scenes::ReadColmapTextModel((dir.path() / "flight/true/sparse").string());
  const std::string photo = model.images.front().name;
  run("snapshot mesh.ply --view " + photo +
      " --sparse flight/true/sparse --photos flight/images -o beside.png");
  const cv::Mat top = cv::imread((dir.path() / "top.png").string());
  const cv::Mat beside = cv::imread((dir.path() / "beside.png").string());
  EXPECT_EQ(top.cols, 300);
  EXPECT_EQ(beside.cols, 2 * 320);
  // The mesh covers much of the picture from a photo that sees the tower.
  cv::Mat rendered = beside(cv::Rect(320, 0, 320, beside.rows)), gray;
  cv::cvtColor(rendered, gray, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(gray < 240), 0.2 * gray.total());
  const auto r = testing::RunAeroscan(
      "snapshot mesh.ply --view nosuch.jpg --sparse flight/true/sparse -o x.png", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nosuch.jpg"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "x.png"));
}

// A calibrated set's camera file (Middlebury layout, integer pixel
// centres) written from the simulator's truth comes back as the same model.
TEST(DensePipelineCli, ImportCamerasReadsACameraFileBackIntoTheTrueModel) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunAeroscan("orbit --step 60 -o plan.json", dir.path()).exit_code, 0);
  ASSERT_EQ(testing::RunAeroscan("simulate --plan plan.json --image-width 96 --no-depth -o flight",
                                 dir.path())
                .exit_code,
            0);
  const auto truth = scenes::ReadColmapTextModel((dir.path() / "flight/true/sparse").string());
  const scenes::Camera& c = truth.cameras.front().second;
  {
    std::ofstream par(dir.path() / "flight/images/flight_par.txt");
    par.precision(17);
    par << truth.images.size() << "\n";
    for (const auto& image : truth.images) {
      par << image.name << " " << c.fx << " 0 " << c.cx - 0.5 << " 0 " << c.fy << " " << c.cy - 0.5
          << " 0 0 1";
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) par << " " << image.pose.R(i, j);
      par << " " << image.pose.t.x() << " " << image.pose.t.y() << " " << image.pose.t.z() << "\n";
    }
  }
  const auto r =
      testing::RunAeroscan("import-cameras flight/images/flight_par.txt -o cams", dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto model = scenes::ReadColmapTextModel((dir.path() / "cams").string());
  ASSERT_EQ(model.images.size(), truth.images.size());
  EXPECT_NEAR(model.cameras.front().second.cx, c.cx, 1e-9);
  EXPECT_EQ(model.cameras.front().second.width, c.width);
  for (size_t i = 0; i < truth.images.size(); ++i) {
    EXPECT_EQ(model.images[i].name, truth.images[i].name);
    EXPECT_LT((model.images[i].pose.Center() - truth.images[i].pose.Center()).norm(), 1e-6);
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "cams/reference_positions.txt"));
  // A listed photo that is not there is named.
  const auto missing = testing::RunAeroscan(
      "import-cameras flight/images/flight_par.txt --photos . -o cams2", dir.path());
  EXPECT_EQ(missing.exit_code, 2);
}

TEST(DensePipelineCli, MissingDepthFolderIsBadInput) {
  testing::TempDir dir;
  testing::RunAeroscan("orbit --step 90 -o plan.json", dir.path());
  testing::RunAeroscan("simulate --plan plan.json --image-width 64 --no-depth -o flight",
                       dir.path());
  const auto r = testing::RunAeroscan(
      "fuse --sparse flight/true/sparse --depth-dir nowhere -o f.ply", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nowhere"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "f.ply"));
}

}  // namespace
}  // namespace aeroscan
