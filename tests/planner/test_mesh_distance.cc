#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/mesh_distance.h"
#include "planner_test_meshes.h"

namespace aeroscan::planner {
namespace {

TEST(MeshDistance, PointTriangleDistanceMatchesDenseSampling) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)),
        c(u(rng), u(rng), u(rng));
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    double best = INFINITY;
    const int n = 150;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const Eigen::Vector3d q = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        best = std::min(best, (p - q).norm());
      }
    const double exact = std::sqrt(PointTriangleDistanceSquared(p, a, b, c));
    EXPECT_LE(exact, best + 1e-9);
    EXPECT_NEAR(exact, best, 0.05);
  }
}

TEST(MeshDistance, GridQueryEqualsBruteForce) {
  scenes::Mesh mesh = testing::GroundWithBox();
  mesh.Append(testing::Box(Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(25, 30, 40)));
  const MeshDistance distance(mesh, 3.0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50, 50), z(-5, 50);
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3d p(u(rng), u(rng), z(rng));
    double brute = INFINITY;
    for (const auto& t : mesh.triangles) {
      brute =
          std::min(brute, std::sqrt(PointTriangleDistanceSquared(
                              p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]])));
    }
    const double r = 8;
    EXPECT_NEAR(distance.DistanceUpTo(p, r), std::min(brute, r), 1e-9) << p.transpose();
  }
}

TEST(MeshDistance, SegmentThroughBoxIsNotClear) {
  const MeshDistance distance(testing::GroundWithBox());
  EXPECT_FALSE(distance.SegmentClear(Eigen::Vector3d(-30, 0, 8), Eigen::Vector3d(30, 0, 8), 2, 1));
  EXPECT_TRUE(distance.SegmentClear(Eigen::Vector3d(-30, 0, 25), Eigen::Vector3d(30, 0, 25), 5, 1));
  // 6 m above the roof: clear at 5 m, not at 7 m.
  EXPECT_TRUE(distance.SegmentClear(Eigen::Vector3d(-5, 0, 21), Eigen::Vector3d(5, 0, 21), 5, 0.5));
  EXPECT_FALSE(
      distance.SegmentClear(Eigen::Vector3d(-5, 0, 21), Eigen::Vector3d(5, 0, 21), 7, 0.5));
}

}  // namespace
}  // namespace aeroscan::planner
