#include <gtest/gtest.h>

#include <memory>

#include "base/error.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/fusion.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::reconstruction {
namespace {

class FusionOfTrueDepth : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scenes::SceneOptions options;
    options.preset = "tower";
    scene_ = std::make_unique<scenes::Scene>(scenes::GenerateScene(options));
    const scenes::Renderer renderer(scene_->mesh);
    const scenes::Camera camera = scenes::Camera::FromFov(240, 160, scenes::DegToRad(60));
    views_ = std::make_unique<std::vector<DepthView>>();
    // Eight views on a ring around the tower, aimed at its middle.
    const Eigen::Vector2d tower(24.5, 24.5);
    for (int k = 0; k < 8; ++k) {
      const double bearing = scenes::DegToRad(45.0 * k);
      const Eigen::Vector3d c(tower.x() + 70 * std::sin(bearing),
                              tower.y() + 70 * std::cos(bearing), 50);
      const scenes::Pose pose = scenes::PoseFromAttitude(
          {c, scenes::WrapTwoPi(bearing + scenes::kPi), scenes::DegToRad(-20)});
      scenes::RenderOptions render;
      render.samples_per_pixel = 1;
      const scenes::RenderedImage image = renderer.Render(camera, pose, render);
      views_->push_back({camera, pose, image.depth, image.normals, image.rgb});
    }
  }
  static void TearDownTestSuite() {
    scene_.reset();
    views_.reset();
  }
  static double Precision(const scenes::Mesh& cloud, double tau) {
    EvaluationOptions options;
    options.taus_m = {tau};
    options.sample_spacing_m = 1.0;  // recall is not what these tests measure
    return Evaluate(scene_->mesh, cloud, {}, options).scores[0].precision;
  }
  static inline std::unique_ptr<scenes::Scene> scene_;
  static inline std::unique_ptr<std::vector<DepthView>> views_;
};

TEST_F(FusionOfTrueDepth, ExactDepthFusesOntoTheSurface) {
  FusionOptions options;
  options.min_views = 2;
  FusionSummary summary;
  const scenes::Mesh cloud = FuseDepthMaps(*views_, {}, options, &summary);
  EXPECT_GT(summary.points, 20000);
  EXPECT_LT(summary.points, summary.candidate_pixels) << "surface seen twice is emitted once";
  EXPECT_GT(Precision(cloud, 0.02), 0.99);
  EXPECT_TRUE(cloud.HasColors());
  ASSERT_TRUE(cloud.HasNormals());
  EXPECT_EQ(cloud.vertex_normals.size(), cloud.vertices.size());
}

TEST_F(FusionOfTrueDepth, InconsistentDepthIsRejected) {
  std::vector<DepthView> views = *views_;
  for (float& z : views[0].depth) z *= 1.1f;  // a view 10 % off
  FusionOptions options;
  options.min_views = 2;
  const scenes::Mesh cloud = FuseDepthMaps(views, {}, options);
  EXPECT_GT(Precision(cloud, 0.05), 0.99);
  // With one view only, nothing is checked and the bad view's points stay.
  options.min_views = 1;
  EXPECT_LT(Precision(FuseDepthMaps(views, {}, options), 0.05), 0.95);
}

TEST_F(FusionOfTrueDepth, MoreRequiredViewsGiveFewerPoints) {
  FusionOptions options;
  options.min_views = 2;
  const long two = static_cast<long>(FuseDepthMaps(*views_, {}, options).vertices.size());
  options.min_views = 4;
  const long four = static_cast<long>(FuseDepthMaps(*views_, {}, options).vertices.size());
  EXPECT_LT(four, two);
  options.pixel_step = 2;
  EXPECT_LT(static_cast<long>(FuseDepthMaps(*views_, {}, options).vertices.size()), four);
}

TEST(Fusion, RefusesMismatchedMaps) {
  DepthView v;
  v.camera = scenes::Camera::FromFov(10, 10, 1.0);
  v.depth.assign(99, 1.0f);
  EXPECT_THROW(FuseDepthMaps({v}, {}, FusionOptions{}), BadInputError);
  EXPECT_THROW(FuseDepthMaps({}, {}, FusionOptions{}), BadInputError);
  FusionOptions bad;
  bad.min_views = 0;
  v.depth.assign(100, 1.0f);
  EXPECT_THROW(FuseDepthMaps({v}, {}, bad), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
