#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.h"
#include "scenes/mesh_distance.h"
#include "tests/planner/planner_test_meshes.h"

namespace aeroscan::scenes {
namespace {

using planner::testing::Box;
using planner::testing::GroundWithBox;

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

TEST(MeshDistance, QueriesEqualBruteForce) {
  scenes::Mesh mesh = GroundWithBox();
  mesh.Append(Box(Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(25, 30, 40)));
  const MeshDistance distance(mesh);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50, 50), z(-5, 50);
  std::vector<Eigen::Vector3d> points;
  std::vector<double> brute;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3d p(u(rng), u(rng), z(rng));
    double best = INFINITY;
    for (const auto& t : mesh.triangles) {
      best = std::min(best, std::sqrt(PointTriangleDistanceSquared(
                                p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]])));
    }
    const double r = 8;
    EXPECT_EQ(distance.DistanceUpTo(p, r), std::min(best, r)) << p.transpose();
    EXPECT_EQ(distance.Distance(p), best) << p.transpose();
    points.push_back(p);
    brute.push_back(best);
  }
  // Far outside the mesh's box, and the parallel batch.
  EXPECT_NEAR(distance.Distance(Eigen::Vector3d(22, 25, 1000)), 960, 1e-9);  // over the tall box
  EXPECT_EQ(distance.Distances(points, 2), brute);
}

// Padded: each triangle thickened by its own padding, brute force over the
// triangles for points and over dense samples for legs.
TEST(MeshDistance, PaddedQueriesEqualBruteForceOverThickenedTriangles) {
  scenes::Mesh mesh = GroundWithBox();
  mesh.Append(Box(Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(25, 30, 40)));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-50, 50), z(-5, 50), pad(0, 3);
  std::vector<double> padding;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) padding.push_back(i % 3 ? pad(rng) : 0.0);
  const MeshDistance distance(mesh, padding);
  EXPECT_NEAR(distance.max_padding_m(), *std::max_element(padding.begin(), padding.end()), 0);
  auto brute = [&](const Eigen::Vector3d& p) {
    double best = INFINITY;
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      const auto& t = mesh.triangles[i];
      const double d = std::sqrt(PointTriangleDistanceSquared(
          p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]));
      best = std::min(best, std::max(0.0, d - padding[i]));
    }
    return best;
  };
  for (int trial = 0; trial < 400; ++trial) {
    const Eigen::Vector3d p(u(rng), u(rng), z(rng));
    const double best = brute(p);
    EXPECT_NEAR(distance.Distance(p), best, 1e-9) << p.transpose();
    EXPECT_NEAR(distance.DistanceUpTo(p, 6), std::min(best, 6.0), 1e-9) << p.transpose();
  }
  int near = 0;
  std::uniform_real_distribution<double> len(1, 30);
  for (int trial = 0; trial < 150; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), z(rng) + 5);
    const Eigen::Vector3d b =
        a + len(rng) * Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)).normalized();
    double sampled = 6;
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.02));
    for (int i = 0; i <= n; ++i) sampled = std::min(sampled, brute(a + (b - a) * (double(i) / n)));
    const double exact = distance.SegmentDistanceUpTo(a, b, 6);
    EXPECT_LE(exact, sampled + 1e-9) << a.transpose() << " -> " << b.transpose();
    EXPECT_GE(exact, sampled - 0.01 - 1e-9) << a.transpose() << " -> " << b.transpose();
    near += exact < 6;
  }
  EXPECT_GT(near, 20);
  // Zero padding everywhere is the plain distance.
  const MeshDistance plain(mesh), zero(mesh, std::vector<double>(mesh.triangles.size(), 0.0));
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d p(u(rng), u(rng), z(rng));
    EXPECT_EQ(zero.Distance(p), plain.Distance(p));
  }
  EXPECT_THROW(MeshDistance(mesh, std::vector<double>(3, 1.0)), BadInputError);
  padding[4] = -0.1;
  EXPECT_THROW(MeshDistance(mesh, padding), BadInputError);
}

TEST(MeshDistance, RefusesAMeshWithoutTriangles) {
  scenes::Mesh empty;
  EXPECT_THROW(MeshDistance{empty}, BadInputError);
  scenes::Mesh flat;  // one triangle with three corners on a line
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(MeshDistance{flat}, BadInputError);
}

TEST(MeshDistance, SegmentThroughBoxIsNotClear) {
  const MeshDistance distance(GroundWithBox());
  EXPECT_FALSE(distance.SegmentClear(Eigen::Vector3d(-30, 0, 8), Eigen::Vector3d(30, 0, 8), 2, 1));
  EXPECT_TRUE(distance.SegmentClear(Eigen::Vector3d(-30, 0, 25), Eigen::Vector3d(30, 0, 25), 5, 1));
  // 6 m above the roof: clear at 5 m, not at 7 m.
  EXPECT_TRUE(distance.SegmentClear(Eigen::Vector3d(-5, 0, 21), Eigen::Vector3d(5, 0, 21), 5, 0.5));
  EXPECT_FALSE(
      distance.SegmentClear(Eigen::Vector3d(-5, 0, 21), Eigen::Vector3d(5, 0, 21), 7, 0.5));
}

TEST(MeshDistance, ExactSegmentDistanceNeverMissesWhatDenseSamplingFinds) {
  scenes::Mesh mesh = GroundWithBox();
  mesh.Append(Box(Eigen::Vector3d(20, 20, 0), Eigen::Vector3d(25, 30, 40)));
  const MeshDistance distance(mesh);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-40, 40), z(1, 45), len(1, 40);
  const double r = 6;
  int near = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Vector3d a(u(rng), u(rng), z(rng));
    const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), 0.3 * u(rng)).normalized();
    const Eigen::Vector3d b = a + len(rng) * dir;
    double sampled = r;
    const int n = static_cast<int>(std::ceil((b - a).norm() / 0.01));
    for (int i = 0; i <= n; ++i)
      sampled = std::min(sampled, distance.DistanceUpTo(a + (b - a) * (double(i) / n), r));
    double where = -1;
    const double exact = distance.SegmentDistanceUpTo(a, b, r, &where);
    // Never above any sample; samples 1 cm apart are within 5 mm of the minimum.
    EXPECT_LE(exact, sampled + 1e-9) << a.transpose() << " -> " << b.transpose();
    EXPECT_GE(exact, sampled - 0.005 - 1e-9) << a.transpose() << " -> " << b.transpose();
    if (exact < r) {
      ++near;
      EXPECT_NEAR(distance.DistanceUpTo(a + where * (b - a), r), exact, 1e-6);
    }
  }
  EXPECT_GT(near, 30);  // the test exercised legs near the mesh
}

TEST(MeshDistance, ExactSegmentDistanceSeparatesACentimetreEitherSideOfTheMargin) {
  // A wall face at x = 10 (the box's side), a leg parallel to it.
  const MeshDistance distance(Box(Eigen::Vector3d(10, -20, 0), Eigen::Vector3d(20, 20, 30)));
  const double margin = 5;
  for (double off : {-0.01, 0.01}) {
    const double x = 10 - margin - off;
    const double d = distance.SegmentDistanceUpTo(Eigen::Vector3d(x, -15, 12),
                                                  Eigen::Vector3d(x, 15, 18), margin);
    if (off > 0) {
      EXPECT_EQ(d, margin) << "at " << x;  // 5.01 m away: the query stops at the margin
    } else {
      EXPECT_NEAR(d, margin - 0.01, 1e-9) << "at " << x;
    }
  }
  // A leg crossing a face: distance zero.
  EXPECT_EQ(
      distance.SegmentDistanceUpTo(Eigen::Vector3d(0, 0, 5), Eigen::Vector3d(15, 0, 5), margin),
      0.0);
}

}  // namespace
}  // namespace aeroscan::scenes
