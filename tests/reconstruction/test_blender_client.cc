// The textured models as another program opens them: headless Blender (Debian's
// blender, installed by scripts/install_deps.sh) imports model.obj, model.glb
// and preview.glb, and must find every face and the atlas at its size. Skips,
// with the reason, only where Blender is not installed (label: client).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

#ifndef AEROSCAN_TEST_SOURCE_DIR
#error "AEROSCAN_TEST_SOURCE_DIR must point at tests/reconstruction"
#endif

namespace aeroscan {
namespace {

using aeroscan::testing::Capture;

// What Blender found in `file`: faces, materials and images.
nlohmann::json BlenderImport(const std::filesystem::path& file) {
  const std::string out =
      Capture("timeout 300 blender -b --factory-startup --python '" AEROSCAN_TEST_SOURCE_DIR
              "/blender_import.py' -- '" +
              file.string() + "' 2>&1");
  std::smatch m;
  if (!std::regex_search(out, m, std::regex("AEROSCAN_IMPORT (\\{.*\\})"))) {
    ADD_FAILURE() << "Blender did not import " << file << ":\n" << out;
    return nlohmann::json::object();
  }
  return nlohmann::json::parse(m[1].str());
}

TEST(BlenderClient, ImportsTheTexturedObjAndBothGlbsWithEveryFaceAndTheAtlas) {
  if (std::system("command -v blender >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "blender is not installed (scripts/install_deps.sh installs Debian's)";
  testing::TempDir dir;
  auto run = [&](const std::string& args) {
    const auto r = testing::RunAeroscan(args, dir.path());
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    return r.out;
  };
  run("scene --preset tower -o tower.ply");
  run("orbit --scene tower --center 25,25 --ring 55,45 --target-height 30 --step 45 -o plan.json");
  run("simulate --scene tower.ply --plan plan.json --image-width 480 --no-depth -o flight");
  const std::string out =
      run("texture --mesh tower.ply --sparse flight/true/sparse --photos flight/images -o tex "
          "--preview-faces 2000");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      out, m, std::regex("([0-9]+) atlas page\\(s\\), model.glb: ([0-9]+) faces")))
      << out;
  const int pages = std::stoi(m[1]), faces = std::stoi(m[2]);
  ASSERT_TRUE(std::regex_search(out, m, std::regex("preview.glb: ([0-9]+) faces"))) << out;
  const int preview_faces = std::stoi(m[1]);
  const cv::Mat atlas = cv::imread((dir.path() / "tex" / "model_atlas_0.png").string());
  ASSERT_FALSE(atlas.empty());

  for (const char* file : {"model.obj", "model.glb"}) {
    const nlohmann::json j = BlenderImport(dir.path() / "tex" / file);
    EXPECT_EQ(j.value("faces", -1), faces) << file;
    EXPECT_EQ(j.value("materials", -1), pages) << file;
    ASSERT_EQ(j.value("images", nlohmann::json::array()).size(), size_t(pages)) << file;
    EXPECT_EQ(j["images"][0][1].get<int>(), atlas.cols) << file;
    EXPECT_EQ(j["images"][0][2].get<int>(), atlas.rows) << file;
  }
  const nlohmann::json preview = BlenderImport(dir.path() / "tex" / "preview.glb");
  EXPECT_EQ(preview.value("faces", -1), preview_faces);
  EXPECT_GE(preview.value("images", nlohmann::json::array()).size(), 1u);
}

}  // namespace
}  // namespace aeroscan
