#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "base/error.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::scenes {
namespace {

using Eigen::Vector3d;

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection 5.1.5).
double PointTriangleDistance(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * vb * denom + ac * vc * denom)).norm();
}

double DistanceToMesh(const Mesh& mesh, const Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& f : mesh.triangles) {
    best = std::min(best, PointTriangleDistance(p, mesh.vertices[f[0]], mesh.vertices[f[1]],
                                                mesh.vertices[f[2]]));
  }
  return best;
}

Vector3d BackProject(const Camera& camera, const Pose& pose, double x, double y, double depth) {
  return pose.ToWorld(depth * camera.Unproject({x, y}));
}

Mesh GroundWithBox() {
  Mesh m;
  m.vertices = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  // A 4 m cube at the origin.
  const int o = 4;
  for (int i = 0; i < 8; ++i)
    m.vertices.emplace_back((i & 1) ? 2 : -2, (i & 2) ? 2 : -2, (i & 4) ? 4 : 0);
  const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(o + f[0], o + f[1], o + f[2]);
    m.triangles.emplace_back(o + f[0], o + f[2], o + f[3]);
  }
  return m;
}

class RendererOnBlock : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SceneOptions options;
    options.preset = "block";
    scene_ = std::make_unique<Scene>(GenerateScene(options));
  }
  static void TearDownTestSuite() { scene_.reset(); }
  static inline std::unique_ptr<Scene> scene_;
};

TEST_F(RendererOnBlock, DepthBackProjectsOntoTheMeshWithinOneMillimetre) {
  const Renderer renderer(scene_->mesh);
  const Camera camera = Camera::FromFov(160, 120, DegToRad(75));
  const Pose pose = PoseFromAttitude({{-70, -60, 45}, DegToRad(50), DegToRad(-30)});
  RenderOptions options;
  const RenderedImage image = renderer.Render(camera, pose, options);
  int checked = 0;
  double worst = 0;
  for (int y = 0; y < camera.height; y += 3) {
    for (int x = 0; x < camera.width; x += 3) {
      const float z = image.depth[y * camera.width + x];
      if (!std::isfinite(z)) continue;
      const Vector3d p = BackProject(camera, pose, x + 0.5, y + 0.5, z);
      worst = std::max(worst, DistanceToMesh(scene_->mesh, p));
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  EXPECT_LT(worst, 1e-3) << "metres";
}

TEST_F(RendererOnBlock, DepthIsCorrectWithLensDistortion) {
  const Renderer renderer(scene_->mesh);
  Camera camera = Camera::FromFov(120, 90, DegToRad(80));
  camera.k1 = -0.08;
  camera.k2 = 0.01;
  const Pose pose = PoseFromAttitude({{0, -90, 50}, 0, DegToRad(-35)});
  const RenderedImage image = renderer.Render(camera, pose, RenderOptions{});
  double worst = 0;
  for (int y = 0; y < camera.height; y += 4) {
    for (int x = 0; x < camera.width; x += 4) {
      const float z = image.depth[y * camera.width + x];
      if (!std::isfinite(z)) continue;
      worst = std::max(
          worst, DistanceToMesh(scene_->mesh, BackProject(camera, pose, x + 0.5, y + 0.5, z)));
    }
  }
  EXPECT_LT(worst, 1e-3);
}

TEST_F(RendererOnBlock, StereoDisparityMatchesGeometry) {
  const Renderer renderer(scene_->mesh);
  const Camera camera = Camera::FromFov(200, 150, DegToRad(60));
  const Pose left = PoseFromAttitude({{-60, -60, 40}, DegToRad(45), DegToRad(-30)});
  RenderOptions options;
  options.noise_sigma = 0;
  const StereoPair pair = RenderStereoPair(renderer, camera, left, 2.0, options);
  // The right camera sits 2 m along the left camera's x axis, same rotation.
  EXPECT_NEAR((pair.right_pose.Center() - pair.left_pose.Center()).norm(), 2.0, 1e-9);
  EXPECT_NEAR((pair.right_pose.Center() - pair.left_pose.Center()).dot(left.R.row(0).transpose()),
              2.0, 1e-9);
  int checked = 0, consistent = 0;
  double photometric = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const size_t i = static_cast<size_t>(y) * camera.width + x;
      const float d = pair.disparity[i];
      if (!std::isfinite(d)) continue;
      // The left pixel's 3D point projects into the right image at x - d, same row.
      const Vector3d p = BackProject(camera, left, x + 0.5, y + 0.5, pair.left.depth[i]);
      const Eigen::Vector2d r = camera.Project(pair.right_pose.ToCamera(p));
      EXPECT_NEAR(r.x(), x + 0.5 - d, 1e-3);
      EXPECT_NEAR(r.y(), y + 0.5, 1e-3);
      ++checked;
      // Where the point is visible in the right view too, colours agree.
      const int xr = static_cast<int>(std::floor(r.x()));
      if (xr < 0 || xr >= camera.width) continue;
      const size_t j = static_cast<size_t>(y) * camera.width + xr;
      if (std::abs(pair.right.depth[j] - pair.left.depth[i]) > 0.05f * pair.left.depth[i]) continue;
      ++consistent;
      for (int c = 0; c < 3; ++c)
        photometric += std::abs(pair.left.rgb[3 * i + c] - pair.right.rgb[3 * j + c]);
    }
  }
  EXPECT_GT(checked, 20000);
  ASSERT_GT(consistent, 15000);
  EXPECT_LT(photometric / (3.0 * consistent), 12.0)
      << "mean absolute colour difference, 8-bit levels";
}

TEST_F(RendererOnBlock, IsDeterministicAndIndependentOfThreadCount) {
  const Renderer renderer(scene_->mesh);
  const Camera camera = Camera::FromFov(96, 64, DegToRad(70));
  const Pose pose = PoseFromAttitude({{-50, 20, 30}, DegToRad(100), DegToRad(-20)});
  RenderOptions one, two;
  one.threads = 1;
  two.threads = 2;
  one.seed = two.seed = 42;
  EXPECT_EQ(renderer.Render(camera, pose, one).rgb, renderer.Render(camera, pose, two).rgb);
  two.seed = 43;
  EXPECT_NE(renderer.Render(camera, pose, one).rgb, renderer.Render(camera, pose, two).rgb);
}

TEST(Renderer, FlatGroundSeenFromAboveHasConstantDepth) {
  const Mesh mesh = GroundWithBox();
  const Renderer renderer(mesh);
  const Camera camera = Camera::FromFov(64, 48, DegToRad(40));
  const Pose pose = PoseFromAttitude({{20, 20, 10}, 0, DegToRad(-90)});
  const RenderedImage image = renderer.Render(camera, pose, RenderOptions{});
  for (float z : image.depth) EXPECT_NEAR(z, 10.0f, 1e-4f);
  for (const auto& n : image.normals) EXPECT_NEAR(n.z(), 1.0f, 1e-6f);
}

TEST(Renderer, CastShadowDarkensTheGroundBehindABox) {
  const Mesh mesh = GroundWithBox();
  const Renderer renderer(mesh);
  RenderOptions options;
  options.sun_azimuth_deg = 90;  // sun in the east: the shadow falls west
  options.sun_elevation_deg = 30;
  options.noise_sigma = 0;
  const Camera camera = Camera::FromFov(101, 101, DegToRad(60));
  const Pose pose = PoseFromAttitude({{0, 0, 30}, 0, DegToRad(-90)});
  const RenderedImage image = renderer.Render(camera, pose, options);
  auto brightness_at = [&](const Vector3d& p) {
    const Eigen::Vector2d px = camera.Project(pose.ToCamera(p));
    const size_t i = static_cast<size_t>(px.y()) * camera.width + static_cast<size_t>(px.x());
    return image.rgb[3 * i] + image.rgb[3 * i + 1] + image.rgb[3 * i + 2];
  };
  // 4 m box, sun 30 degrees up: the shadow reaches about 6.9 m west of it.
  const int shadowed = brightness_at({-5, 0, 0}), lit = brightness_at({5, 0, 0});
  EXPECT_LT(shadowed * 1.3, lit);  // linear 0.35 vs 0.85, compressed by sRGB
  options.cast_shadows = false;
  const RenderedImage unshadowed = renderer.Render(camera, pose, options);
  const Eigen::Vector2d px = camera.Project(pose.ToCamera(Vector3d(-5, 0, 0)));
  const size_t i = static_cast<size_t>(px.y()) * camera.width + static_cast<size_t>(px.x());
  EXPECT_GT(unshadowed.rgb[3 * i] + unshadowed.rgb[3 * i + 1] + unshadowed.rgb[3 * i + 2],
            shadowed * 1.3);
}

TEST(Renderer, MissedRaysAreSkyWithInfiniteDepth) {
  const Mesh mesh = GroundWithBox();
  const Renderer renderer(mesh);
  const Camera camera = Camera::FromFov(32, 32, DegToRad(30));
  const Pose pose = PoseFromAttitude({{0, 0, 10}, 0, DegToRad(20)});  // looking up
  const RenderedImage image = renderer.Render(camera, pose, RenderOptions{});
  for (float z : image.depth) EXPECT_TRUE(std::isinf(z));
  for (const auto& n : image.normals) EXPECT_TRUE(n.isZero());
}

TEST(Renderer, RefusesBadOptions) {
  const Mesh mesh = GroundWithBox();
  const Renderer renderer(mesh);
  const Camera camera = Camera::FromFov(32, 32, DegToRad(30));
  RenderOptions options;
  options.samples_per_pixel = 3;
  EXPECT_THROW(renderer.Render(camera, Pose{}, options), BadInputError);
  Camera bad = camera;
  bad.fx = 0;
  EXPECT_THROW(renderer.Render(bad, Pose{}, RenderOptions{}), BadInputError);
  EXPECT_THROW(RenderStereoPair(renderer, camera, Pose{}, 0.0, RenderOptions{}), BadInputError);
}

}  // namespace
}  // namespace aeroscan::scenes
