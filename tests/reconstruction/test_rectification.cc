#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "base/error.h"
#include "reconstruction/rectification.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"
#include "stereo/sgm.h"

namespace aeroscan::reconstruction {
namespace {

class RectificationOnBlock : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes::SceneOptions options;
    scene_ = std::make_unique<scenes::Scene>(scenes::GenerateScene(options));
    renderer_ = std::make_unique<scenes::Renderer>(scene_->mesh);
  }
  static void TearDownTestSuite() {
    renderer_.reset();
    scene_.reset();
  }
  static inline std::unique_ptr<scenes::Scene> scene_;
  static inline std::unique_ptr<scenes::Renderer> renderer_;
};

// Two photos of an orbit 15 degrees apart: different orientations, a
// baseline mostly sideways and a little down.
struct Views {
  scenes::Camera camera = scenes::Camera::FromFov(200, 150, scenes::DegToRad(70));
  scenes::Pose left = scenes::PoseFromAttitude({{0, -85, 60}, 0, scenes::DegToRad(-33)});
  scenes::Pose right = scenes::PoseFromAttitude(
      {{85 * std::sin(scenes::DegToRad(15)), -85 * std::cos(scenes::DegToRad(15)), 58},
       scenes::DegToRad(-15),
       scenes::DegToRad(-32)});
};

TEST_F(RectificationOnBlock, PutsEveryPointOnOneRowWithDisparityFBOverZ) {
  const Views v;
  const RectifiedPair pair = RectifyPair(v.camera, v.left, v.camera, v.right);
  EXPECT_NEAR(pair.baseline_m, (v.right.Center() - v.left.Center()).norm(), 1e-9);
  const scenes::RenderedImage image = renderer_->Render(v.camera, v.left, scenes::RenderOptions{});
  int checked = 0;
  for (int y = 0; y < v.camera.height; y += 5) {
    for (int x = 0; x < v.camera.width; x += 5) {
      const float z = image.depth[static_cast<size_t>(y) * v.camera.width + x];
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p = v.left.ToWorld(z * v.camera.Unproject({x + 0.5, y + 0.5}));
      const Eigen::Vector3d l = pair.left_pose.ToCamera(p), r = pair.right_pose.ToCamera(p);
      const Eigen::Vector2d pl = pair.camera.Project(l), pr = pair.camera.Project(r);
      EXPECT_NEAR(pl.y(), pr.y(), 1e-6);
      EXPECT_NEAR(pl.x() - pr.x(), pair.camera.fx * pair.baseline_m / l.z(), 1e-6);
      EXPECT_GT(pl.x() - pr.x(), 0);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST_F(RectificationOnBlock, RemappedPhotoMatchesARenderOfTheRectifiedCamera) {
  const Views v;
  const RectifiedPair pair = RectifyPair(v.camera, v.left, v.camera, v.right);
  scenes::RenderOptions options;
  options.noise_sigma = 0;
  const scenes::RenderedImage original = renderer_->Render(v.camera, v.left, options);
  const scenes::RenderedImage direct = renderer_->Render(pair.camera, pair.left_pose, options);
  const std::vector<std::uint8_t> remapped =
      RemapImage(original.rgb, v.camera.width, v.camera.height, 3, pair.left_map_x, pair.left_map_y,
                 pair.camera.width, pair.camera.height);
  double diff = 0;
  long n = 0;
  for (size_t i = 0; i < pair.left_map_x.size(); ++i) {
    if (!std::isfinite(pair.left_map_x[i])) continue;
    for (int c = 0; c < 3; ++c) diff += std::abs(remapped[3 * i + c] - direct.rgb[3 * i + c]);
    n += 3;
  }
  ASSERT_GT(n, 30000);
  EXPECT_LT(diff / n, 12.0) << "mean absolute difference, 8-bit levels";
}

TEST_F(RectificationOnBlock, TrueDisparityMapsBackToTheTrueDepth) {
  const Views v;
  const RectifiedPair pair = RectifyPair(v.camera, v.left, v.camera, v.right);
  const scenes::RenderedImage rect =
      renderer_->Render(pair.camera, pair.left_pose, scenes::RenderOptions{});
  std::vector<float> disparity(rect.depth.size());
  for (size_t i = 0; i < disparity.size(); ++i) {
    disparity[i] = std::isfinite(rect.depth[i])
                       ? static_cast<float>(pair.camera.fx * pair.baseline_m / rect.depth[i])
                       : std::numeric_limits<float>::quiet_NaN();
  }
  const std::vector<float> depth = DisparityToOriginalDepth(pair, disparity, v.camera, v.left);
  const scenes::RenderedImage truth = renderer_->Render(v.camera, v.left, scenes::RenderOptions{});
  long good = 0, known = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    if (!std::isfinite(truth.depth[i])) continue;
    ++known;
    if (std::isfinite(depth[i]) && std::abs(depth[i] - truth.depth[i]) < 0.005 * truth.depth[i])
      ++good;
  }
  EXPECT_GT(static_cast<double>(good) / known, 0.95);
}

// The whole chain multi-view stereo runs on one pair: two renders of the
// block 3 m apart, turned 4 degrees and pitched 2 degrees against each other
// (far from rectified), rectified, matched by SGM and mapped back to depth
// in the left photo.
TEST_F(RectificationOnBlock, SgmOnARenderedUnrectifiedPairGivesTrueDepthInTheLeftView) {
  const scenes::Camera camera = scenes::Camera::FromFov(320, 240, scenes::DegToRad(60));
  scenes::DroneAttitude a;
  a.center = Eigen::Vector3d(-50, -50, 45);
  a.heading_rad = scenes::DegToRad(45);
  a.pitch_rad = scenes::DegToRad(-35);
  const scenes::Pose left = scenes::PoseFromAttitude(a);
  scenes::DroneAttitude b = a;
  b.center += 3.0 * left.R.row(0).transpose() + 0.3 * left.R.row(1).transpose();
  b.heading_rad += scenes::DegToRad(4);
  b.pitch_rad += scenes::DegToRad(2);
  const scenes::Pose right = scenes::PoseFromAttitude(b);
  scenes::RenderOptions ro;
  ro.samples_per_pixel = 4;
  const scenes::RenderedImage left_image = renderer_->Render(camera, left, ro);
  ro.seed = 1;
  const scenes::RenderedImage right_image = renderer_->Render(camera, right, ro);
  const RectifiedPair pair = RectifyPair(camera, left, camera, right);
  const int w = pair.camera.width, h = pair.camera.height;
  auto rectified = [&](const scenes::RenderedImage& image, const std::vector<float>& mx,
                       const std::vector<float>& my) {
    stereo::Image out;
    out.width = w;
    out.height = h;
    out.channels = 3;
    out.data8 = RemapImage(image.rgb, camera.width, camera.height, 3, mx, my, w, h);
    return out;
  };
  stereo::SgmOptions sgm;
  sgm.num_disparities = 64;
  sgm.threads = 2;
  const stereo::SgmResult result =
      stereo::ComputeDisparity(rectified(left_image, pair.left_map_x, pair.left_map_y),
                               rectified(right_image, pair.right_map_x, pair.right_map_y), sgm);
  std::vector<float> disparity = result.disparity.data;
  for (size_t i = 0; i < disparity.size(); ++i) {
    if (!std::isfinite(pair.left_map_x[i])) disparity[i] = std::numeric_limits<float>::quiet_NaN();
  }
  const std::vector<float> depth = DisparityToOriginalDepth(pair, disparity, camera, left);
  std::vector<double> rel;
  long known = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    const float truth = left_image.depth[i];
    if (!std::isfinite(truth)) continue;
    ++known;
    if (std::isfinite(depth[i])) rel.push_back(std::abs(depth[i] - truth) / truth);
  }
  ASSERT_GT(rel.size(), 0.5 * known) << rel.size() << " of " << known << " pixels have a depth";
  std::sort(rel.begin(), rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.01) << "median relative depth error";
  EXPECT_LT(rel[rel.size() * 9 / 10], 0.05) << "90th percentile";
}

TEST_F(RectificationOnBlock, DisparityOffsetShiftsTheRightViewAndComesBackInTheDepth) {
  const Views v;
  RectifiedPair pair = RectifyPair(v.camera, v.left, v.camera, v.right);
  const int offset = 7;
  SetDisparityOffset(&pair, offset, v.camera, v.right);
  EXPECT_EQ(pair.disparity_offset, offset);
  const scenes::RenderedImage image = renderer_->Render(v.camera, v.left, scenes::RenderOptions{});
  // A scene point's right-view pixel now lies `offset` nearer its left-view
  // pixel: the right map there samples the point in the right photo.
  int checked = 0;
  for (int y = 0; y < v.camera.height; y += 7) {
    for (int x = 0; x < v.camera.width; x += 7) {
      const float z = image.depth[static_cast<size_t>(y) * v.camera.width + x];
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p = v.left.ToWorld(z * v.camera.Unproject({x + 0.5, y + 0.5}));
      const Eigen::Vector2d pr = pair.camera.Project(pair.right_pose.ToCamera(p));
      const int rx = static_cast<int>(std::floor(pr.x() + offset)),
                ry = static_cast<int>(std::floor(pr.y()));
      if (rx < 0 || ry < 0 || rx >= pair.camera.width || ry >= pair.camera.height) continue;
      const size_t i = static_cast<size_t>(ry) * pair.camera.width + rx;
      if (!std::isfinite(pair.right_map_x[i])) continue;
      const Eigen::Vector2d truth = v.camera.Project(v.right.ToCamera(p));
      EXPECT_NEAR(pair.right_map_x[i], truth.x(), 1.5);
      EXPECT_NEAR(pair.right_map_y[i], truth.y(), 1.5);
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
  // Disparities measured against the shifted view give the true depth.
  const scenes::RenderedImage rect =
      renderer_->Render(pair.camera, pair.left_pose, scenes::RenderOptions{});
  std::vector<float> disparity(rect.depth.size());
  for (size_t i = 0; i < disparity.size(); ++i) {
    disparity[i] =
        std::isfinite(rect.depth[i])
            ? static_cast<float>(pair.camera.fx * pair.baseline_m / rect.depth[i] - offset)
            : std::numeric_limits<float>::quiet_NaN();
  }
  const std::vector<float> depth = DisparityToOriginalDepth(pair, disparity, v.camera, v.left);
  long good = 0, known = 0;
  for (size_t i = 0; i < depth.size(); ++i) {
    if (!std::isfinite(image.depth[i])) continue;
    ++known;
    if (std::isfinite(depth[i]) && std::abs(depth[i] - image.depth[i]) < 0.005 * image.depth[i])
      ++good;
  }
  EXPECT_GT(static_cast<double>(good) / known, 0.95);
  EXPECT_THROW(SetDisparityOffset(&pair, -1, v.camera, v.right), BadInputError);
}

// Two photos of a grid strip: pitched 60 degrees down, the second 13 m
// further along the heading. The common axis (straight down) lies outside
// both photos, yet every pixel of the left one must land in the rectified
// image, or its depth is lost.
TEST(Rectification, OnePhotoAheadOfTheOtherKeepsTheWholeLeftImage) {
  const scenes::Camera camera = scenes::Camera::FromFov(300, 200, scenes::DegToRad(60));
  const scenes::Pose left = scenes::PoseFromAttitude({{0, 0, 45}, 0, scenes::DegToRad(-60)});
  const scenes::Pose right = scenes::PoseFromAttitude({{0, 13.2, 45}, 0, scenes::DegToRad(-60)});
  ASSERT_TRUE(CanRectify(left, right));
  const RectifiedPair pair = RectifyPair(camera, left, camera, right);
  const Eigen::Matrix3d camera_to_rect = pair.left_pose.R * left.R.transpose();
  long inside = 0, total = 0;
  for (int y = 0; y < camera.height; y += 4) {
    for (int x = 0; x < camera.width; x += 4) {
      ++total;
      const Eigen::Vector3d r = camera_to_rect * camera.Unproject({x + 0.5, y + 0.5});
      ASSERT_GT(r.z(), 0);
      const Eigen::Vector2d p = pair.camera.Project(r);
      const int u = static_cast<int>(std::floor(p.x())), v = static_cast<int>(std::floor(p.y()));
      if (u < 0 || v < 0 || u >= pair.camera.width || v >= pair.camera.height) continue;
      const size_t i = static_cast<size_t>(v) * pair.camera.width + u;
      // The rectified pixel samples the photo where this ray came from.
      if (std::isfinite(pair.left_map_x[i]) && std::abs(pair.left_map_x[i] - (x + 0.5)) < 3 &&
          std::abs(pair.left_map_y[i] - (y + 0.5)) < 3) {
        ++inside;
      }
    }
  }
  EXPECT_GT(static_cast<double>(inside) / total, 0.99) << inside << " of " << total;
}

TEST(Rectification, RefusesCoincidentCentres) {
  const scenes::Camera camera = scenes::Camera::FromFov(64, 48, 1.0);
  EXPECT_THROW(RectifyPair(camera, scenes::Pose{}, camera, scenes::Pose{}), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
