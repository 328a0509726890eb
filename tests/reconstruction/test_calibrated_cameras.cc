#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "reconstruction/calibrated_cameras.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

class MiddleburyCameras : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aeroscan_cameras_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& text) {
    const std::string path = (dir_ / "cams_par.txt").string();
    std::ofstream(path) << text;
    return path;
  }
  fs::path dir_;
};

// K, then a rotation by 90 degrees about z, then t.
const char* kTwoCameras =
    "2\n"
    "a.png 1000 0 319.5 0 1010 239.5 0 0 1 0 -1 0 1 0 0 0 0 1 1 2 3\n"
    "b.png 1000 0 319.5 0 1010 239.5 0 0 1 1 0 0 0 1 0 0 0 1 0 0 5\n";

TEST_F(MiddleburyCameras, ReadsIntrinsicsInColmapsPixelConventionAndPoses) {
  const CalibratedImages cameras = ReadMiddleburyCameras(Write(kTwoCameras), 640, 480);
  EXPECT_EQ(cameras.camera.width, 640);
  EXPECT_DOUBLE_EQ(cameras.camera.fx, 1000);
  EXPECT_DOUBLE_EQ(cameras.camera.fy, 1010);
  EXPECT_DOUBLE_EQ(cameras.camera.cx, 320);  // integer pixel centres → COLMAP's
  EXPECT_DOUBLE_EQ(cameras.camera.cy, 240);
  ASSERT_EQ(cameras.images.size(), 2u);
  EXPECT_EQ(cameras.images[0].name, "a.png");
  EXPECT_EQ(cameras.images[1].image_id, 2);
  // C = -Rᵀ t with R the rotation by 90° about z.
  EXPECT_TRUE(cameras.images[0].pose.Center().isApprox(Eigen::Vector3d(-2, 1, -3), 1e-12));
  EXPECT_TRUE(cameras.images[1].pose.Center().isApprox(Eigen::Vector3d(0, 0, -5), 1e-12));

  const std::string refs = (dir_ / "refs.txt").string();
  WriteReferencePositions(cameras.images, refs);
  std::ifstream in(refs);
  std::string name;
  double x, y, z;
  ASSERT_TRUE(in >> name >> x >> y >> z);
  EXPECT_EQ(name, "a.png");
  EXPECT_DOUBLE_EQ(x, -2);
  EXPECT_DOUBLE_EQ(y, 1);
  EXPECT_DOUBLE_EQ(z, -3);
}

TEST_F(MiddleburyCameras, RefusesMalformedFilesNamingTheLine) {
  auto message = [&](const std::string& text) {
    try {
      ReadMiddleburyCameras(Write(text), 640, 480);
    } catch (const BadInputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("3\n" + std::string(kTwoCameras).substr(2)).find("says 3 images but lists 2"),
            std::string::npos);
  EXPECT_NE(message("2\na.png 1000 0 319.5\n").find("line 2"), std::string::npos);
  EXPECT_NE(message("1\na.png 1000 0 319.5 0 1010 239.5 0 0 1 2 0 0 0 1 0 0 0 1 0 0 0\n")
                .find("not a rotation"),
            std::string::npos);
  EXPECT_NE(
      message("1\na.png 1000 5 319.5 0 1010 239.5 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n").find("skewed"),
      std::string::npos);
  EXPECT_NE(message("2\na.png 1000 0 319.5 0 1010 239.5 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n"
                    "b.png 900 0 319.5 0 1010 239.5 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n")
                .find("other intrinsics"),
            std::string::npos);
  EXPECT_NE(message("1\na.png 1000 0 900 0 1010 239.5 0 0 1 1 0 0 0 1 0 0 0 1 0 0 0\n").find("cx"),
            std::string::npos);
  EXPECT_NE(message("").find("empty"), std::string::npos);
  EXPECT_THROW(ReadMiddleburyCameras((dir_ / "missing.txt").string(), 640, 480), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
