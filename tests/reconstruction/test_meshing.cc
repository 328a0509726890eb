#include <gtest/gtest.h>

#include "base/error.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/meshing.h"
#include "scenes/surface_samples.h"

namespace aeroscan::reconstruction {
namespace {

using Eigen::Vector3d;

// 30 x 30 m of ground with a 6 x 6 x 8 m box on it (no bottom face): an
// open aerial-style surface.
scenes::Mesh GroundAndBox() {
  scenes::Mesh m;
  auto quad = [&m](Vector3d a, Vector3d b, Vector3d c, Vector3d d) {
    const int i = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c, d});
    m.triangles.emplace_back(i, i + 1, i + 2);
    m.triangles.emplace_back(i, i + 2, i + 3);
  };
  quad({-15, -15, 0}, {15, -15, 0}, {15, 15, 0}, {-15, 15, 0});
  const double h = 8;
  quad({-3, -3, h}, {3, -3, h}, {3, 3, h}, {-3, 3, h});
  quad({-3, -3, 0}, {3, -3, 0}, {3, -3, h}, {-3, -3, h});
  quad({3, -3, 0}, {3, 3, 0}, {3, 3, h}, {3, -3, h});
  quad({3, 3, 0}, {-3, 3, 0}, {-3, 3, h}, {3, 3, h});
  quad({-3, 3, 0}, {-3, -3, 0}, {-3, -3, h}, {-3, 3, h});
  return m;
}

scenes::Mesh Cloud(const scenes::Mesh& surface, double spacing) {
  const scenes::SurfaceSamples s = scenes::SampleSurface(surface, spacing, 5);
  scenes::Mesh cloud;
  cloud.vertices = s.points;
  cloud.vertex_normals = s.normals;
  cloud.vertex_colors.assign(s.points.size(), Eigen::Vector3f(0.5f, 0.25f, 1.0f));
  return cloud;
}

double FScore(const scenes::Mesh& truth, const scenes::Mesh& mesh, double tau) {
  EvaluationOptions options;
  options.taus_m = {tau};
  options.sample_spacing_m = 0.1;
  return Evaluate(truth, mesh, {}, options).scores[0].f_score;
}

TEST(Meshing, AdvancingFrontRebuildsAnOpenSurface) {
  const scenes::Mesh truth = GroundAndBox();
  MeshingSummary summary;
  const scenes::Mesh mesh = MeshPointCloud(Cloud(truth, 0.3), MeshingOptions{}, &summary);
  EXPECT_GT(summary.faces, 10000);
  EXPECT_NEAR(summary.average_spacing_m, 0.2, 0.1);
  EXPECT_GT(FScore(truth, mesh, 0.1), 0.95);
  EXPECT_TRUE(mesh.HasColors());
  EXPECT_EQ(mesh.vertex_colors.size(), mesh.vertices.size());
}

TEST(Meshing, AdvancingFrontDoesNotBridgeAGap) {
  // Two patches 5 m apart: no triangle may span the gap.
  scenes::Mesh a, b;
  a.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
  a.triangles = {{0, 1, 2}, {0, 2, 3}};
  b = a;
  for (auto& v : b.vertices) v.x() += 15;
  a.Append(b);
  const scenes::Mesh mesh = MeshPointCloud(Cloud(a, 0.25), MeshingOptions{});
  for (const auto& t : mesh.triangles) {
    const double xs[3] = {mesh.vertices[t[0]].x(), mesh.vertices[t[1]].x(),
                          mesh.vertices[t[2]].x()};
    const bool left = xs[0] <= 10.01 && xs[1] <= 10.01 && xs[2] <= 10.01;
    const bool right = xs[0] >= 14.99 && xs[1] >= 14.99 && xs[2] >= 14.99;
    EXPECT_TRUE(left || right);
  }
}

TEST(Meshing, TrimmedPoissonKeepsOnlyFacesNearThePointsTheSameOnEveryRun) {
  const scenes::Mesh truth = GroundAndBox();
  MeshingOptions options;
  options.method = MeshingMethod::kPoisson;
  MeshingSummary summary;
  const scenes::Mesh cloud = Cloud(truth, 0.3);
  const scenes::Mesh mesh = MeshPointCloud(cloud, options, &summary);
  EXPECT_GT(summary.removed_faces, 0) << "the closed surface's bubble is trimmed";
  EXPECT_GT(FScore(truth, mesh, 0.2), 0.9);
  // The contouring draws random starting points: a second run in the same
  // process must give the same mesh.
  const scenes::Mesh again = MeshPointCloud(cloud, options);
  ASSERT_EQ(again.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(again.triangles.size(), mesh.triangles.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i)
    ASSERT_EQ(again.vertices[i], mesh.vertices[i]) << "vertex " << i;
}

TEST(Meshing, ThinsToThePointBudgetAndSimplifiesToTheFaceTarget) {
  const scenes::Mesh truth = GroundAndBox();
  MeshingOptions options;
  options.max_points = 5000;
  options.target_faces = 3000;
  MeshingSummary summary;
  const scenes::Mesh mesh = MeshPointCloud(Cloud(truth, 0.15), options, &summary);
  EXPECT_LE(summary.meshed_points, 5000);
  EXPECT_GT(summary.meshed_points, 2000);
  EXPECT_LE(static_cast<long>(mesh.triangles.size()), 3000);
  EXPECT_GT(FScore(truth, mesh, 0.3), 0.85);
}

TEST(Meshing, RefusesTooFewPointsAndPoissonWithoutNormals) {
  scenes::Mesh two;
  two.vertices = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(MeshPointCloud(two, MeshingOptions{}), BadInputError);
  scenes::Mesh cloud = Cloud(GroundAndBox(), 1.0);
  cloud.vertex_normals.clear();
  MeshingOptions options;
  options.method = MeshingMethod::kPoisson;
  EXPECT_THROW(MeshPointCloud(cloud, options), BadInputError);
  options = MeshingOptions{};
  options.max_edge_spacings = 0.5;
  EXPECT_THROW(MeshPointCloud(cloud, options), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
