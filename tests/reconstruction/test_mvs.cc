#include <gtest/gtest.h>
#include <omp.h>

#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "base/error.h"
#include "reconstruction/dense_maps.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/fusion.h"
#include "reconstruction/mvs.h"
#include "reconstruction/pipeline.h"
#include "reconstruction/rectification.h"
#include "scenes/colmap_model.h"
#include "scenes/ray_caster.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"
#include "tests/test_support.h"

namespace aeroscan::reconstruction {
namespace {

// Rendered photos of the block from a ring, with a sparse model built from
// the true geometry (points sampled from the true depth, tracks by
// visibility), so the test measures the dense stage alone.
class MvsOnRenderedRing : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::make_unique<testing::TempDir>();
    scenes::SceneOptions scene_options;
    scene_ = std::make_unique<scenes::Scene>(scenes::GenerateScene(scene_options));
    const scenes::Renderer renderer(scene_->mesh);
    const scenes::Camera camera = scenes::Camera::FromFov(320, 240, scenes::DegToRad(60));
    model_ = std::make_unique<SparseModel>();
    model_->cameras[1] = camera;
    std::vector<std::vector<float>> depths;
    for (int k = 0; k < 8; ++k) {
      const double bearing = scenes::DegToRad(12.0 * k);
      const Eigen::Vector3d c(90 * std::sin(bearing), -90 * std::cos(bearing), 55);
      SparseImage image;
      image.image_id = k + 1;
      image.camera_id = 1;
      image.name = "photo" + std::to_string(k) + ".png";
      image.pose =
          scenes::PoseFromAttitude({c, scenes::WrapTwoPi(-bearing), scenes::DegToRad(-30)});
      const scenes::RenderedImage r = renderer.Render(camera, image.pose, scenes::RenderOptions{});
      cv::Mat rgb(r.height, r.width, CV_8UC3, const_cast<std::uint8_t*>(r.rgb.data())), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::imwrite(dir_->File(image.name), bgr);
      depths.push_back(r.depth);
      model_->images[image.image_id] = image;
    }
    // Sparse points: 300 per image from its true depth, observed by every
    // image whose own depth agrees.
    std::mt19937 rng(3);
    std::int64_t next_id = 0;
    for (auto& [id, image] : model_->images) {
      for (int s = 0; s < 300; ++s) {
        const int x = std::uniform_int_distribution<int>(0, camera.width - 1)(rng);
        const int y = std::uniform_int_distribution<int>(0, camera.height - 1)(rng);
        const float z = depths[id - 1][static_cast<size_t>(y) * camera.width + x];
        if (!std::isfinite(z)) continue;
        SparsePoint point;
        point.xyz = image.pose.ToWorld(z * camera.Unproject({x + 0.5, y + 0.5}));
        for (auto& [other_id, other] : model_->images) {
          const Eigen::Vector3d c = other.pose.ToCamera(point.xyz);
          if (c.z() <= 0) continue;
          const Eigen::Vector2d px = camera.Project(c);
          if (px.x() < 0 || px.y() < 0 || px.x() >= camera.width || px.y() >= camera.height)
            continue;
          const float zo = depths[other_id - 1][static_cast<size_t>(px.y()) * camera.width +
                                                static_cast<size_t>(px.x())];
          if (std::abs(zo - c.z()) > 0.01 * c.z()) continue;
          point.track.emplace_back(other_id, static_cast<int>(other.points2d.size()));
          other.points2d.push_back(px);
          other.point3d_ids.push_back(next_id);
        }
        if (point.track.size() >= 2) model_->points[next_id] = point;
        ++next_id;
      }
    }
    true_depths_ = std::make_unique<std::vector<std::vector<float>>>(depths);
  }
  static void TearDownTestSuite() {
    model_.reset();
    scene_.reset();
    true_depths_.reset();
    dir_.reset();
  }
  // The depth map ComputeDepthMaps wrote under `dense` for `image`.
  static std::vector<float> WrittenDepth(const std::string& dense, const SparseImage& image) {
    int w, h, c;
    return scenes::ReadColmapDenseMap(dense + "/stereo/depth_maps/" + image.name + ".geometric.bin",
                                      &w, &h, &c);
  }
  // Of the depths written under `dense`, the share within 1 % of the truth.
  static double ShareWithinOnePercent(const std::string& dense) {
    long good = 0, estimated = 0;
    for (const auto& [id, image] : model_->images) {
      const std::vector<float> depth = WrittenDepth(dense, image);
      const std::vector<float>& truth = (*true_depths_)[id - 1];
      for (size_t i = 0; i < depth.size(); ++i) {
        if (!(depth[i] > 0) || !std::isfinite(truth[i])) continue;
        ++estimated;
        if (std::abs(depth[i] - truth[i]) < 0.01 * truth[i]) ++good;
      }
    }
    return estimated ? static_cast<double>(good) / estimated : 0;
  }
  static inline std::unique_ptr<testing::TempDir> dir_;
  static inline std::unique_ptr<scenes::Scene> scene_;
  static inline std::unique_ptr<SparseModel> model_;
  static inline std::unique_ptr<std::vector<std::vector<float>>> true_depths_;
};

TEST_F(MvsOnRenderedRing, DepthMapsMatchTheTrueDepth) {
  MvsOptions options;
  const std::string dense = dir_->File("dense");
  const MvsSummary summary = ComputeDepthMaps(*model_, dir_->path().string(), dense, options);
  EXPECT_EQ(summary.images, 8);
  EXPECT_GT(summary.pairs, 8);
  EXPECT_GT(summary.valid_fraction, 0.4);
  const double share = ShareWithinOnePercent(dense);
  std::printf(
      "MVS: %d maps, %d SGM pairs, %.1f %% of pixels with a depth, %.1f %% of those within 1 %% of "
      "the truth\n",
      summary.images, summary.pairs, 100 * summary.valid_fraction, 100 * share);
  EXPECT_GT(share, 0.8);

  // Fused, the maps land on the true surface.
  DenseMapPaths paths;
  paths.depth_dir = dense + "/stereo/depth_maps";
  paths.normal_dir = dense + "/stereo/normal_maps";
  const scenes::Mesh cloud = FuseDepthMaps(LoadDepthViews(*model_, paths), {}, FusionOptions{});
  EvaluationOptions eval;
  eval.taus_m = {0.1, 0.3};
  eval.sample_spacing_m = 0.5;
  const EvaluationResult r = Evaluate(scene_->mesh, cloud, {}, eval);
  std::printf("fused %zu points: precision %.3f at 0.1 m, %.3f at 0.3 m\n", cloud.vertices.size(),
              r.scores[0].precision, r.scores[1].precision);
  EXPECT_GT(r.scores[1].precision, 0.9);
}

// Views matched two at a time write the same maps as one at a time: each
// map depends on its own view only.
TEST_F(MvsOnRenderedRing, ViewsMatchedAtOnceGiveTheSameMaps) {
  MvsOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const std::string dense_one = dir_->File("dense_one"), dense_two = dir_->File("dense_two");
  const int caller_threads = omp_get_max_threads();
  const MvsSummary a = ComputeDepthMaps(*model_, dir_->path().string(), dense_one, one);
  const MvsSummary b = ComputeDepthMaps(*model_, dir_->path().string(), dense_two, two);
  // The workers' thread counts stay theirs: later stages keep all cores.
  EXPECT_EQ(omp_get_max_threads(), caller_threads);
  EXPECT_EQ(a.workers, 1);
  EXPECT_EQ(b.workers, 2);
  EXPECT_EQ(a.images, b.images);
  EXPECT_EQ(a.pairs, b.pairs);
  EXPECT_EQ(a.reduced_pairs, b.reduced_pairs);
  EXPECT_NEAR(a.valid_fraction, b.valid_fraction, 1e-12);
  for (const auto& [id, image] : model_->images)
    EXPECT_EQ(WrittenDepth(dense_one, image), WrittenDepth(dense_two, image)) << image.name;
}

// A scene deeper than the disparity search keeps its nearest part: the pair
// is matched at the lower resolution where its whole range fits, not cut
// off at the search's end.
TEST_F(MvsOnRenderedRing, SceneDeeperThanTheSearchKeepsItsNearestPart) {
  // Of the pixels nearer than each view's median true depth, the share with
  // a depth within 2 % of the truth.
  auto near_share = [](const std::string& dense) {
    long near = 0, good = 0;
    for (const auto& [id, image] : model_->images) {
      const std::vector<float> depth = WrittenDepth(dense, image);
      const std::vector<float>& truth = (*true_depths_)[id - 1];
      std::vector<float> finite;
      for (float z : truth)
        if (std::isfinite(z)) finite.push_back(z);
      std::nth_element(finite.begin(), finite.begin() + finite.size() / 2, finite.end());
      const float median = finite[finite.size() / 2];
      for (size_t i = 0; i < depth.size(); ++i) {
        if (!(truth[i] < median)) continue;
        ++near;
        good += depth[i] > 0 && std::abs(depth[i] - truth[i]) < 0.02 * truth[i];
      }
    }
    return static_cast<double>(good) / near;
  };
  MvsOptions options;
  const std::string full = dir_->File("dense_full_range");
  const MvsSummary wide = ComputeDepthMaps(*model_, dir_->path().string(), full, options);
  EXPECT_LT(wide.reduced_pairs, wide.pairs / 2);
  options.max_disparities = 64;  // a third to a half of what most of these pairs need
  const std::string short_search = dir_->File("dense_short_search");
  const MvsSummary narrow = ComputeDepthMaps(*model_, dir_->path().string(), short_search, options);
  EXPECT_GT(narrow.reduced_pairs, narrow.pairs / 2);
  const double full_share = near_share(full), short_share = near_share(short_search);
  std::printf("near half within 2 %%: %.1f %% with the whole search, %.1f %% with 64 disparities\n",
              100 * full_share, 100 * short_share);
  EXPECT_GT(full_share, 0.4);
  EXPECT_GT(short_share, 0.6 * full_share);
}

// The prior's slopes are those of the true disparity: the renderer's depth
// in the rectified view, differentiated, agrees with the ray-cast prior.
TEST_F(MvsOnRenderedRing, PriorFromMeshIsTheSlopeOfTheSurfacesDisparity) {
  const SparseImage& a = model_->images.at(1);
  const SparseImage& b = model_->images.at(2);
  const scenes::Camera& camera = model_->cameras.at(1);
  const RectifiedPair pair = RectifyPair(camera, a.pose, camera, b.pose);
  const scenes::RayCaster caster(scene_->mesh);
  double covered = 0;
  const stereo::DisparityGradientPrior prior = PriorFromMesh(caster, pair, 0, &covered);
  ASSERT_EQ(prior.width, pair.camera.width);
  ASSERT_EQ(prior.dx.size(), static_cast<size_t>(pair.camera.width) * pair.camera.height);
  EXPECT_GT(covered, 0.5);
  scenes::RenderOptions options;
  options.samples_per_pixel = 1;
  const scenes::RenderedImage rect =
      scenes::Renderer(scene_->mesh).Render(pair.camera, pair.left_pose, options);
  const int w = pair.camera.width;
  auto disparity = [&](int x, int y) {
    return pair.camera.fx * pair.baseline_m / rect.depth[static_cast<size_t>(y) * w + x];
  };
  long agree = 0, checked = 0;
  for (int y = 1; y + 1 < pair.camera.height; y += 3) {
    for (int x = 1; x + 1 < w; x += 3) {
      const double l = disparity(x - 1, y), r = disparity(x + 1, y), u = disparity(x, y - 1),
                   d = disparity(x, y + 1);
      if (!std::isfinite(l + r + u + d) || std::abs(r - l) > 1 || std::abs(d - u) > 1) continue;
      const size_t i = static_cast<size_t>(y) * w + x;
      ++checked;
      agree +=
          std::abs(prior.dx[i] - (r - l) / 2) < 0.02 && std::abs(prior.dy[i] - (d - u) / 2) < 0.02;
    }
  }
  ASSERT_GT(checked, 1000);
  EXPECT_GT(static_cast<double>(agree) / checked, 0.95);
  for (size_t i = 0; i < prior.dx.size(); ++i) {
    ASSERT_TRUE(std::isfinite(prior.dx[i]) && std::isfinite(prior.dy[i]));
    ASSERT_LE(std::abs(prior.dx[i]), 1.0f);  // no slope across a jump
  }
}

TEST_F(MvsOnRenderedRing, TruePriorMeshKeepsTheDepthsRight) {
  MvsOptions options;
  const std::string dense = dir_->File("dense_prior");
  const MvsSummary summary =
      ComputeDepthMaps(*model_, dir_->path().string(), dense, options, {}, &scene_->mesh);
  EXPECT_EQ(summary.images, 8);
  EXPECT_GT(summary.prior_coverage, 0.5);
  EXPECT_GT(summary.valid_fraction, 0.4);
  const double share = ShareWithinOnePercent(dense);
  std::printf(
      "MVS with the true mesh as SGM-P prior: %.1f %% of pixels with a depth, %.1f %% within 1 "
      "%%\n",
      100 * summary.valid_fraction, 100 * share);
  EXPECT_GT(share, 0.8);
}

TEST_F(MvsOnRenderedRing, PriorMeshInAnotherFrameIsRefused) {
  EXPECT_NO_THROW(CheckPriorMeshFrame(scene_->mesh, *model_, "scene.ply"));
  scenes::Mesh elsewhere = scene_->mesh;
  for (auto& v : elsewhere.vertices) v += Eigen::Vector3d(5000, 0, 0);  // another origin
  try {
    CheckPriorMeshFrame(elsewhere, *model_, "elsewhere.ply");
    ADD_FAILURE() << "no error";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("elsewhere.ply: only 0 % of the sparse points"),
              std::string::npos)
        << e.what();
  }
}

TEST(Mvs, RefusesBadOptions) {
  MvsOptions options;
  options.scale = 0;
  EXPECT_THROW(options.Check(), BadInputError);
  options = MvsOptions{};
  options.max_disparities = 8;
  EXPECT_THROW(options.Check(), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
