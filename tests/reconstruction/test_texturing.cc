// Texturing's parts on small synthetic cases: view selection prefers the
// frontal of two photos, the atlas packer never lays one chart over another
// (random patches, small pages), and a shrunk atlas keeps every face's texels.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "base/error.h"
#include "reconstruction/texturing.h"
#include "scenes/pose.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

using reconstruction::TexturedMesh;
using reconstruction::TextureView;

// A camera at `center` looking at `target`, of a 320 × 240 pinhole.
TextureView ViewOf(const Eigen::Vector3d& center, const Eigen::Vector3d& target,
                   const std::string& image_path) {
  TextureView view;
  view.image_path = image_path;
  view.camera = scenes::Camera::FromFov(320, 240, scenes::DegToRad(60));
  scenes::DroneAttitude attitude;
  attitude.center = center;
  const Eigen::Vector3d d = (target - center).normalized();
  attitude.heading_rad = scenes::WrapTwoPi(std::atan2(d.x(), d.y()));
  attitude.pitch_rad = std::asin(d.z());
  view.pose = scenes::PoseFromAttitude(attitude);
  return view;
}

// A square of two triangles, `half` metres each way round the origin, at z = 0.
scenes::Mesh Square(double half) {
  scenes::Mesh mesh;
  mesh.vertices = {{-half, -half, 0}, {half, -half, 0}, {half, half, 0}, {-half, half, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

// The photo's colour (BGR, bilinear) where `view` sees world point `p`.
Eigen::Vector3d PhotoAt(const cv::Mat& photo, const TextureView& view, const Eigen::Vector3d& p) {
  const Eigen::Vector2d px = view.camera.Project(view.pose.ToCamera(p));
  cv::Mat patch;
  cv::getRectSubPix(photo, cv::Size(1, 1), cv::Point2f(float(px.x() - 0.5), float(px.y() - 0.5)),
                    patch, CV_32F);
  const cv::Vec3f c = patch.at<cv::Vec3f>(0, 0);
  return Eigen::Vector3d(c[0], c[1], c[2]);
}

Eigen::Vector3d Centroid(const scenes::Mesh& mesh, size_t f) {
  const auto& t = mesh.triangles[f];
  return (mesh.vertices[t[0]] + mesh.vertices[t[1]] + mesh.vertices[t[2]]) / 3;
}

TEST(Texturing, ViewSelectionPrefersTheFrontalOfTwoPhotos) {
  testing::TempDir tmp;
  const std::string red = (tmp.path() / "frontal.png").string();
  const std::string blue = (tmp.path() / "oblique.png").string();
  cv::imwrite(red, cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 0, 255)));
  cv::imwrite(blue, cv::Mat(240, 320, CV_8UC3, cv::Scalar(255, 0, 0)));
  // Both 20 m from the square's centre: one straight above, one 60° off.
  const double a = scenes::DegToRad(60);
  const std::vector<TextureView> views = {
      ViewOf({20 * std::sin(a), 0, 20 * std::cos(a)}, Eigen::Vector3d::Zero(), blue),
      ViewOf({0, 0.01, 20}, Eigen::Vector3d::Zero(), red)};
  reconstruction::TexturingOptions options;
  options.threads = 1;
  reconstruction::TexturingSummary summary;
  const TexturedMesh textured = reconstruction::TextureMesh(Square(2), views, options, &summary);
  EXPECT_EQ(summary.faces_without_view, 0);
  for (size_t f = 0; f < textured.mesh.triangles.size(); ++f) {
    const Eigen::Vector3d c = reconstruction::TexelAt(textured, int(f), 1 / 3.f, 1 / 3.f);
    EXPECT_GT(c.z(), 200) << "face " << f << " took the oblique photo: " << c.transpose();
    EXPECT_LT(c.x(), 50) << "face " << f;
  }
}

// Many separate patches (each its own chart) of random sizes, textured from
// one photo of smoothed noise into small pages: if the packer laid two
// charts over each other, the one copied later would show in the other's
// faces. Every face's texel must match the photo where it sees the face.
TEST(Texturing, PackedChartsNeverOverlap) {
  testing::TempDir tmp;
  std::mt19937 rng(11);
  cv::Mat noise(960, 1280, CV_8UC3);
  cv::randu(noise, cv::Scalar::all(0), cv::Scalar::all(255));
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.5);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  const std::string photo = (tmp.path() / "noise.png").string();
  cv::imwrite(photo, noise);
  TextureView view = ViewOf({0, 0.01, 30}, Eigen::Vector3d::Zero(), photo);
  view.camera = scenes::Camera::FromFov(1280, 960, scenes::DegToRad(60));
  for (int trial = 0; trial < 3; ++trial) {
    scenes::Mesh mesh;
    // One patch in each cell of a 10 × 6 grid of 2.8 m cells, so none hides
    // or touches another.
    std::uniform_real_distribution<double> size(0.2, 2.5);
    for (int p = 0; p < 60; ++p) {
      const Eigen::Vector3d o(-14 + 2.8 * (p % 10), -8.4 + 2.8 * (p / 10), 0);
      const double w = size(rng), h = size(rng);
      const int base = int(mesh.vertices.size());
      mesh.vertices.insert(mesh.vertices.end(),
                           {o, o + Eigen::Vector3d(w, 0, 0), o + Eigen::Vector3d(w, h, 0),
                            o + Eigen::Vector3d(0, h, 0)});
      mesh.triangles.emplace_back(base, base + 1, base + 2);
      mesh.triangles.emplace_back(base, base + 2, base + 3);
    }
    reconstruction::TexturingOptions options;
    options.max_atlas_size = 256;  // forces several pages and full shelves
    options.level_seams = false;   // texels are the photo's own
    options.smoothness = 0;
    options.threads = 1;
    reconstruction::TexturingSummary summary;
    const TexturedMesh textured = reconstruction::TextureMesh(mesh, {view}, options, &summary);
    EXPECT_GT(summary.pages, 1) << "trial " << trial;
    long faces = 0, off = 0;
    for (size_t f = 0; f < textured.mesh.triangles.size(); ++f) {
      const Eigen::Vector3d want = PhotoAt(noise, view, Centroid(textured.mesh, f));
      const Eigen::Vector3d got = reconstruction::TexelAt(textured, int(f), 1 / 3.f, 1 / 3.f);
      ++faces;
      if ((want - got).cwiseAbs().maxCoeff() > 12) ++off;
    }
    // A chart laid over another would put most of its faces off.
    EXPECT_EQ(off, 0) << "trial " << trial << ": " << off << " of " << faces
                      << " faces show another chart's texels";
  }
}

TEST(Texturing, AShrunkAtlasKeepsEveryFacesTexels) {
  TexturedMesh textured;
  textured.mesh = Square(1);
  textured.pages = {cv::Mat(400, 600, CV_8UC3, cv::Scalar(10, 20, 30)),
                    cv::Mat(300, 300, CV_8UC3, cv::Scalar(0, 0, 0))};
  // Face 0 on a 200 px red block of page 0; face 1 on a green one of page 1.
  textured.pages[0](cv::Rect(300, 100, 200, 200)).setTo(cv::Scalar(0, 0, 255));
  textured.pages[1](cv::Rect(50, 50, 200, 200)).setTo(cv::Scalar(0, 255, 0));
  textured.corner_pixels = {{320, 120}, {480, 120}, {480, 280}, {70, 70}, {230, 70}, {230, 230}};
  textured.face_page = {0, 1};
  const Eigen::Vector3d red = reconstruction::TexelAt(textured, 0, 0.3f, 0.3f);
  const Eigen::Vector3d green = reconstruction::TexelAt(textured, 1, 0.3f, 0.3f);
  reconstruction::ShrinkAtlas(&textured, 1'000'000);  // already smaller: untouched
  EXPECT_EQ(textured.pages[0].cols, 600);
  reconstruction::ShrinkAtlas(&textured, 60'000);
  const long pixels = long(textured.pages[0].total() + textured.pages[1].total());
  EXPECT_LE(pixels, 60'000);
  EXPECT_GT(pixels, 50'000);
  EXPECT_LT((reconstruction::TexelAt(textured, 0, 0.3f, 0.3f) - red).norm(), 2.0);
  EXPECT_LT((reconstruction::TexelAt(textured, 1, 0.3f, 0.3f) - green).norm(), 2.0);
  EXPECT_THROW(reconstruction::ShrinkAtlas(&textured, 0), BadInputError);
}

}  // namespace
}  // namespace aeroscan
