// aeroscan texture from the command line: the true mesh of a simulated
// flight textured from its own photos (exact poses and geometry) must give
// those photos back; bad input is refused with one line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

testing::CommandResult RunOk(const testing::TempDir& dir, const std::string& args) {
  const auto r = testing::RunAeroscan(args, dir.path());
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  return r;
}

class TextureCli : public ::testing::Test {
 protected:
  void SetUp() override {
    RunOk(dir_, "scene --preset tower -o tower.ply");
    RunOk(dir_,
          "orbit --scene tower --center 25,25 --ring 55,45 --target-height 30 --step 45 -o "
          "plan.json");
    RunOk(dir_,
          "simulate --scene tower.ply --plan plan.json --image-width 480 --no-depth -o flight");
  }
  testing::TempDir dir_;
};

TEST_F(TextureCli, TheTrueMeshTexturedFromItsPhotosGivesThemBack) {
  const auto r =
      RunOk(dir_,
            "texture --mesh tower.ply --sparse flight/true/sparse --photos flight/images "
            "-o tex --psnr 4 --preview-faces 2000");
  std::printf("%s", r.out.c_str());
  std::smatch m;
  ASSERT_TRUE(
      std::regex_search(r.out, m, std::regex("model.glb: mean PSNR ([0-9.]+) dB over 4 photos")))
      << r.out;
  // Exact geometry and poses: what is left is resampling between photos
  // and JPEG (28.4 dB when written). Faces left whole, or charts packed on
  // top of each other, fall below 22.
  EXPECT_GT(std::stod(m[1]), 27.0);
  for (const char* file :
       {"tex/model.obj", "tex/model.mtl", "tex/model_atlas_0.png", "tex/model.glb"})
    EXPECT_TRUE(std::filesystem::exists(dir_.path() / file)) << file;
  const std::string obj = testing::ReadAll(dir_.path() / "tex" / "model.obj");
  EXPECT_NE(obj.find("mtllib model.mtl"), std::string::npos);
  EXPECT_NE(obj.find("usemtl atlas_0"), std::string::npos);
  const std::string glb = testing::ReadAll(dir_.path() / "tex" / "model.glb");
  ASSERT_GT(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");

  // The preview for viewers: 7454 faces simplified to 2000, textured again
  // (which splits long faces: 8952 for the model), JPEG; smaller than the
  // model and still close to the photos.
  ASSERT_TRUE(std::regex_search(r.out, m, std::regex("preview.glb: ([0-9]+) faces"))) << r.out;
  EXPECT_LT(std::stoi(m[1]), 6000);
  EXPECT_GT(std::stoi(m[1]), 1000);
  const std::string preview = testing::ReadAll(dir_.path() / "tex" / "preview.glb");
  EXPECT_EQ(preview.substr(0, 4), "glTF");
  EXPECT_NE(preview.find("image/jpeg"), std::string::npos);
  EXPECT_LT(preview.size(), glb.size());
  ASSERT_TRUE(
      std::regex_search(r.out, m, std::regex("preview.glb: mean PSNR ([0-9.]+) dB over 4 photos")))
      << r.out;
  EXPECT_GT(std::stod(m[1]), 22.0);
}

TEST_F(TextureCli, AMeshInAnotherFrameOrAMissingPhotoIsRefused) {
  // A square 10 km east of the orbit: no photo sees any of its faces.
  std::ofstream(dir_.path() / "far.ply")
      << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
         "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
         "10000 0 0\n10010 0 0\n10010 10 0\n10000 10 0\n3 0 1 2\n3 0 2 3\n";
  auto r = testing::RunAeroscan(
      "texture --mesh far.ply --sparse flight/true/sparse --photos flight/images -o far",
      dir_.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no face of the mesh is seen"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "far" / "model.obj"));
  std::filesystem::remove(dir_.path() / "flight" / "images" / "IMG_0002.JPG");
  r = testing::RunAeroscan(
      "texture --mesh tower.ply --sparse flight/true/sparse --photos flight/images -o missing",
      dir_.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("IMG_0002.JPG"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir_.path() / "missing" / "model.obj"));
}

}  // namespace
}  // namespace aeroscan
