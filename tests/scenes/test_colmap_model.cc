#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "base/error.h"
#include "scenes/colmap_model.h"
#include "tests/test_support.h"

namespace aeroscan::scenes {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::TempDir;
using aeroscan::testing::WriteText;

Camera TestCamera() {
  Camera c;
  c.width = 1600;
  c.height = 1300;
  c.fx = 1913.3312345;
  c.fy = 1914.1;
  c.cx = 801.25;
  c.cy = 649.5;
  return c;
}

std::vector<ColmapImage> RandomImages(int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<ColmapImage> images;
  for (int i = 0; i < count; ++i) {
    ColmapImage image;
    image.image_id = i + 1;
    image.name = "DJI_" + std::to_string(10 * i) + ".JPG";
    image.pose.R =
        Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    image.pose.t = {100 * n(rng), 100 * n(rng), 30 * n(rng)};
    images.push_back(image);
  }
  return images;
}

TEST(ColmapModel, RoundTripsPosesAndPinholeCamera) {
  TempDir dir;
  const std::vector<ColmapImage> images = RandomImages(20);
  WriteColmapTextModel(dir.File("sparse/0"), TestCamera(), images);
  EXPECT_TRUE(fs::exists(dir.File("sparse/0/points3D.txt")));
  const ColmapTextModel model = ReadColmapTextModel(dir.File("sparse/0"));
  ASSERT_EQ(model.cameras.size(), 1u);
  EXPECT_EQ(model.cameras[0].first, 1);
  const Camera& c = model.cameras[0].second;
  EXPECT_EQ(c.width, 1600);
  EXPECT_EQ(c.height, 1300);
  EXPECT_EQ(c.fx, TestCamera().fx);
  EXPECT_EQ(c.fy, TestCamera().fy);
  EXPECT_EQ(c.cx, TestCamera().cx);
  EXPECT_EQ(c.cy, TestCamera().cy);
  EXPECT_EQ(c.k1, 0);
  EXPECT_EQ(c.k2, 0);
  ASSERT_EQ(model.images.size(), images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(model.images[i].image_id, images[i].image_id);
    EXPECT_EQ(model.images[i].camera_id, 1);
    EXPECT_EQ(model.images[i].name, images[i].name);
    EXPECT_LT((model.images[i].pose.R - images[i].pose.R).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_LT((model.images[i].pose.t - images[i].pose.t).cwiseAbs().maxCoeff(), 1e-12) << i;
  }
}

TEST(ColmapModel, WritesDistortedCameraAsOpencvKeepingBothFocals) {
  TempDir dir;
  Camera camera = TestCamera();
  camera.k1 = -0.0321;
  camera.k2 = 0.0045;
  WriteColmapTextModel(dir.path(), camera, RandomImages(2));
  std::ifstream in(dir.File("cameras.txt"));
  std::string line, last;
  while (std::getline(in, line)) last = line;
  EXPECT_EQ(last.rfind("1 OPENCV 1600 1300 ", 0), 0u) << last;
  const Camera read = ReadColmapTextModel(dir.path()).cameras.at(0).second;
  EXPECT_EQ(read.fx, camera.fx);
  EXPECT_EQ(read.fy, camera.fy);
  EXPECT_EQ(read.k1, camera.k1);
  EXPECT_EQ(read.k2, camera.k2);
}

TEST(ColmapModel, ReadsColmapCameraModels) {
  TempDir dir;
  WriteText(dir.File("cameras.txt"),
            "# comment\n"
            "1 SIMPLE_PINHOLE 640 480 500 320 240\n"
            "2 PINHOLE 640 480 500 510 320 240\n"
            "3 SIMPLE_RADIAL 640 480 500 320 240 0.01\n"
            "4 RADIAL 640 480 500 320 240 0.01 -0.002\n"
            "5 OPENCV 640 480 500 510 320 240 0.01 -0.002 0 0\n");
  WriteText(dir.File("images.txt"),
            "# header\n"
            "7 1 0 0 0 1 2 3 4 a.png\n"
            "100.5 200.5 -1 300 400 12\n"
            "8 0.7071067811865476 0 0.7071067811865476 0 0 0 0 5 b.png\n"
            "\n");
  const ColmapTextModel model = ReadColmapTextModel(dir.path());
  ASSERT_EQ(model.cameras.size(), 5u);
  EXPECT_EQ(model.cameras[0].second.fy, 500);
  EXPECT_EQ(model.cameras[1].second.fy, 510);
  EXPECT_EQ(model.cameras[2].second.k1, 0.01);
  EXPECT_EQ(model.cameras[3].second.k2, -0.002);
  EXPECT_EQ(model.cameras[4].second.fy, 510);
  EXPECT_EQ(model.cameras[4].second.k2, -0.002);
  ASSERT_EQ(model.images.size(), 2u);
  EXPECT_EQ(model.images[0].image_id, 7);
  EXPECT_EQ(model.images[0].camera_id, 4);
  EXPECT_EQ(model.images[0].pose.t, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(model.images[1].name, "b.png");
  // Image 8's quaternion is 90° about y, which takes x to -z.
  EXPECT_LT((model.images[1].pose.R * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, 0, -1)).norm(),
            1e-12);
}

TEST(ColmapModel, RefusesUnsupportedCameraModel) {
  TempDir dir;
  WriteText(dir.File("cameras.txt"), "1 OPENCV_FISHEYE 640 480 500 500 320 240 0 0 0 0\n");
  WriteText(dir.File("images.txt"), "");
  try {
    ReadColmapTextModel(dir.path());
    FAIL() << "fisheye camera accepted";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("OPENCV_FISHEYE"), std::string::npos) << e.what();
  }
}

TEST(ColmapModel, RefusesImageOfUnknownCamera) {
  TempDir dir;
  WriteText(dir.File("cameras.txt"), "1 PINHOLE 640 480 500 500 320 240\n");
  WriteText(dir.File("images.txt"), "1 1 0 0 0 0 0 0 2 a.png\n\n");
  EXPECT_THROW(ReadColmapTextModel(dir.path()), BadInputError);
}

TEST(ColmapModel, RefusesMissingModel) {
  TempDir dir;
  EXPECT_THROW(ReadColmapTextModel(dir.path()), BadInputError);
}

TEST(ColmapModel, RoundTripsDenseMapChannelMajor) {
  TempDir dir;
  const int w = 7, h = 5, c = 3;
  std::vector<float> data(w * h * c);
  for (size_t i = 0; i < data.size(); ++i) data[i] = 0.5f * i - 3.25f;
  WriteColmapDenseMap(dir.File("d/map.bin"), w, h, c, data);
  int rw = 0, rh = 0, rc = 0;
  EXPECT_EQ(ReadColmapDenseMap(dir.File("d/map.bin"), &rw, &rh, &rc), data);
  EXPECT_EQ(rw, w);
  EXPECT_EQ(rh, h);
  EXPECT_EQ(rc, c);
  // The layout COLMAP's Mat<float>::Read expects: text header, then the
  // planes as little-endian float32, value (row, col, ch) at ch*w*h + row*w + col.
  std::ifstream in(dir.File("d/map.bin"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(bytes.substr(0, 6), "7&5&3&");
  ASSERT_EQ(bytes.size(), 6 + data.size() * 4);
  float value;
  std::memcpy(&value, bytes.data() + 6 + 4 * (2 * w * h + 3 * w + 4), 4);
  EXPECT_EQ(value, data[2 * w * h + 3 * w + 4]);
}

TEST(ColmapModel, RefusesDenseMapWithBadHeaderOrSize) {
  TempDir dir;
  WriteText(dir.File("bad_header.bin"), "7&5&x&" + std::string(7 * 5 * 4, '\0'));
  EXPECT_THROW(ReadColmapDenseMap(dir.File("bad_header.bin"), nullptr, nullptr, nullptr),
               BadInputError);
  WriteText(dir.File("short.bin"), "7&5&1&" + std::string(7 * 5 * 4 - 1, '\0'));
  EXPECT_THROW(ReadColmapDenseMap(dir.File("short.bin"), nullptr, nullptr, nullptr), BadInputError);
  WriteText(dir.File("zero.bin"), "0&5&1&");
  EXPECT_THROW(ReadColmapDenseMap(dir.File("zero.bin"), nullptr, nullptr, nullptr), BadInputError);
  EXPECT_THROW(ReadColmapDenseMap(dir.File("absent.bin"), nullptr, nullptr, nullptr),
               BadInputError);
  EXPECT_THROW(WriteColmapDenseMap(dir.File("w.bin"), 2, 2, 1, std::vector<float>(3)),
               BadInputError);
}

}  // namespace
}  // namespace aeroscan::scenes
