// The mesh's own error from its fused points: the spread of the points about
// it where they support it, the distance to the nearest point where they do
// not.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.h"
#include "reconstruction/mesh_error.h"

namespace aeroscan::reconstruction {
namespace {

// A 20 x 20 m plane at z = 0 in 1 m quads.
scenes::Mesh Plane(int n = 20) {
  scenes::Mesh mesh;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) mesh.vertices.emplace_back(i, j, 0);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      mesh.triangles.emplace_back(a, b, d);
      mesh.triangles.emplace_back(a, d, c);
    }
  }
  return mesh;
}

// Points over the plane with z ~ N(0, sigma), left out where x > cut.
scenes::Mesh NoisyPoints(double sigma, double cut, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 20);
  std::normal_distribution<double> z(0, sigma);
  scenes::Mesh cloud;
  for (int k = 0; k < 40000; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), z(rng));
    if (p.x() <= cut) cloud.vertices.push_back(p);
  }
  return cloud;
}

TEST(MeshError, IsTheSpreadOfThePointsAboutTheMesh) {
  const scenes::Mesh mesh = Plane();
  for (double sigma : {0.05, 0.2}) {
    MeshErrorSummary summary;
    const std::vector<float> error =
        EstimateMeshError(mesh, NoisyPoints(sigma, 100, 3), {}, &summary);
    ASSERT_EQ(error.size(), mesh.vertices.size());
    // |N(0, sigma)| has its 95th percentile at 1.96 sigma.
    for (size_t v = 0; v < error.size(); ++v)
      EXPECT_NEAR(error[v], 1.96 * sigma, 0.5 * sigma) << v << " at sigma " << sigma;
    EXPECT_NEAR(summary.mean_m, 1.96 * sigma, 0.2 * sigma);
    EXPECT_EQ(summary.thin_vertices, 0);
    EXPECT_EQ(summary.unsupported_vertices, 0);
    EXPECT_GT(summary.point_spacing_m, 0.01);
    EXPECT_LT(summary.point_spacing_m, 0.2);
  }
}

TEST(MeshError, WhereNoPointSupportsTheMeshItIsTheDistanceToTheNearestPoint) {
  const scenes::Mesh mesh = Plane();
  MeshErrorSummary summary;
  const std::vector<float> error = EstimateMeshError(mesh, NoisyPoints(0.05, 10, 5), {}, &summary);
  EXPECT_GT(summary.thin_vertices, 0);
  EXPECT_GT(summary.unsupported_vertices, 0);
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const double x = mesh.vertices[v].x();
    if (x <= 9) {
      EXPECT_LT(error[v], 0.2) << v;
    }
    // A vertex at x has its nearest point about x - 10 away.
    if (x >= 12) {
      EXPECT_NEAR(error[v], x - 10, 0.1) << v;
    }
  }
  EXPECT_NEAR(summary.max_m, 10, 0.1);
}

TEST(MeshError, RefusesAnEmptyCloudAndBadOptions) {
  const scenes::Mesh mesh = Plane(4);
  EXPECT_THROW(EstimateMeshError(mesh, scenes::Mesh()), BadInputError);
  MeshErrorOptions o;
  o.quantile = 0;
  EXPECT_THROW(EstimateMeshError(mesh, NoisyPoints(0.1, 100, 1), o), BadInputError);
  o = {};
  o.min_points = 0;
  EXPECT_THROW(o.Check(), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
