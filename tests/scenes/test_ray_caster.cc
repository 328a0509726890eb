// Tests for scenes/ray_caster.h on small hand-made meshes whose answers are
// known exactly: closest hits, barycentrics, ray intervals, occlusion between
// points, and agreement of the batch and 16-wide packet paths with one ray.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "base/error.h"
#include "scenes/mesh.h"
#include "scenes/ray_caster.h"

namespace aeroscan::scenes {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Unit square at z = 0 split along the diagonal x + y = 1:
// triangle 0 is the half with x + y < 1, triangle 1 the other.
Mesh UnitSquare() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 3}, {1, 2, 3}};
  return m;
}

// Vertical wall in the plane y = 0, x in [-1, 1], z in [0, 2].
Mesh Wall() {
  Mesh m;
  m.vertices = {{-1, 0, 0}, {1, 0, 0}, {1, 0, 2}, {-1, 0, 2}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

// Cube [-1, 1]³, twelve triangles wound with outward normals (counter-
// clockwise seen from outside).
Mesh Cube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.emplace_back((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3},   // -x, +x
                           {0, 4, 5, 1}, {2, 3, 7, 6},   // -y, +y
                           {0, 1, 3, 2}, {4, 6, 7, 5}};  // -z, +z
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[2], q[1]);
    m.triangles.emplace_back(q[0], q[3], q[2]);
  }
  return m;
}

// A bumpy 20 x 20 m heightfield with a box standing on it: enough triangles
// for a real BVH, and surfaces facing every way.
Mesh Terrain() {
  Mesh m;
  const int n = 21;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      m.vertices.emplace_back(i, j, 0.4 * std::sin(0.7 * i) * std::cos(0.5 * j));
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int a = j * n + i;
      m.triangles.emplace_back(a, a + 1, a + n + 1);
      m.triangles.emplace_back(a, a + n + 1, a + n);
    }
  }
  Mesh box = Cube();
  for (auto& v : box.vertices)
    v = Eigen::Vector3d(10, 10, 2) + Eigen::Vector3d(3, 2, 2).cwiseProduct(v);
  m.Append(box);
  return m;
}

Ray MakeRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_near = 0,
            float t_far = kInf) {
  Ray r;
  r.origin = origin;
  r.direction = direction;
  r.t_near = t_near;
  r.t_far = t_far;
  return r;
}

// The hit point from the barycentrics: (1-u-v) a + u b + v c.
Eigen::Vector3d BarycentricPoint(const Mesh& mesh, const Hit& hit) {
  const Eigen::Vector3i& tri = mesh.triangles[hit.triangle];
  return (1 - hit.u - hit.v) * mesh.vertices[tri[0]] + hit.u * mesh.vertices[tri[1]] +
         hit.v * mesh.vertices[tri[2]];
}

Eigen::Vector3d PointAlong(const Ray& ray, float t) {
  return (ray.origin + t * ray.direction).cast<double>();
}

std::vector<Ray> RandomRays(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-3, 23), z(0.5f, 9), dir(-1, 1), unit(0, 1);
  std::vector<Ray> rays;
  for (int i = 0; i < count; ++i) {
    Ray r;
    r.origin = {xy(rng), xy(rng), z(rng)};
    r.direction = {dir(rng), dir(rng), dir(rng) - 0.5f};  // mostly downwards
    if (r.direction.norm() < 1e-3f) r.direction = -Eigen::Vector3f::UnitZ();
    if (i % 3 == 0) r.direction.normalize();
    if (i % 5 == 1) r.t_far = 1 + 10 * unit(rng);
    if (i % 7 == 2) r.t_near = 2 * unit(rng);
    rays.push_back(r);
  }
  return rays;
}

void ExpectSameHit(const Hit& got, const Hit& want, const std::string& where) {
  ASSERT_EQ(got.triangle, want.triangle) << where;
  if (!want.hit()) return;
  EXPECT_NEAR(got.t, want.t, 1e-5f * std::max(1.0f, want.t)) << where;
  EXPECT_NEAR(got.u, want.u, 1e-5f) << where;
  EXPECT_NEAR(got.v, want.v, 1e-5f) << where;
}

TEST(RayCaster, RayDownOntoSquareHitsAtExactDistanceWithBarycentricsOnThePoint) {
  const Mesh mesh = UnitSquare();
  const RayCaster caster(mesh);
  EXPECT_EQ(caster.triangle_count(), 2);
  const Ray ray = MakeRay({0.25f, 0.25f, 5}, {0, 0, -1});
  const Hit hit = caster.Intersect(ray);
  ASSERT_TRUE(hit.hit());
  EXPECT_EQ(hit.triangle, 0);
  EXPECT_NEAR(hit.t, 5, 1e-5);
  EXPECT_NEAR(hit.u, 0.25, 1e-6);  // triangle 0 is (v0, v1, v3): point = (u, v, 0)
  EXPECT_NEAR(hit.v, 0.25, 1e-6);
  EXPECT_LT((BarycentricPoint(mesh, hit) - Eigen::Vector3d(0.25, 0.25, 0)).norm(), 1e-6);
}

TEST(RayCaster, BarycentricsReconstructHitPointsOnBothTriangles) {
  const Mesh mesh = UnitSquare();
  const RayCaster caster(mesh);
  for (float x = 0.05f; x < 1; x += 0.1f) {
    for (float y = 0.05f; y < 1; y += 0.1f) {
      if (std::abs(x + y - 1) < 1e-3f) continue;  // the shared edge: either is right
      const Ray ray = MakeRay({x, y, 3}, {0, 0, -1});
      const Hit hit = caster.Intersect(ray);
      ASSERT_TRUE(hit.hit()) << x << " " << y;
      EXPECT_EQ(hit.triangle, x + y < 1 ? 0 : 1) << x << " " << y;
      EXPECT_NEAR(hit.t, 3, 1e-5);
      EXPECT_GE(hit.u, 0);
      EXPECT_GE(hit.v, 0);
      EXPECT_LE(hit.u + hit.v, 1 + 1e-6);
      EXPECT_LT((BarycentricPoint(mesh, hit) - PointAlong(ray, hit.t)).norm(), 1e-5);
    }
  }
}

TEST(RayCaster, SquareIsHitFromBelowToo) {
  const RayCaster caster(UnitSquare());
  const Hit hit = caster.Intersect(MakeRay({0.6f, 0.7f, -2}, {0, 0, 1}));
  ASSERT_TRUE(hit.hit());
  EXPECT_EQ(hit.triangle, 1);
  EXPECT_NEAR(hit.t, 2, 1e-5);
}

TEST(RayCaster, RaysBesideOrAwayFromTheSquareMiss) {
  const RayCaster caster(UnitSquare());
  for (const Ray& ray : {MakeRay({1.5f, 0.5f, 5}, {0, 0, -1}),     // east of it
                         MakeRay({-0.01f, 0.5f, 5}, {0, 0, -1}),   // just west
                         MakeRay({0.5f, 1.01f, 5}, {0, 0, -1}),    // just north
                         MakeRay({0.25f, 0.25f, 5}, {0, 0, 1}),    // pointing away
                         MakeRay({0.25f, 0.25f, 5}, {1, 0, 0}),    // parallel above
                         MakeRay({-1, 0.5f, 1}, {1, 0, 0.5f})}) {  // passes over
    const Hit hit = caster.Intersect(ray);
    EXPECT_FALSE(hit.hit()) << ray.origin.transpose() << " → " << ray.direction.transpose();
    EXPECT_EQ(hit.triangle, Hit::kNone);
    EXPECT_FALSE(caster.Occluded(ray));
  }
}

TEST(RayCaster, RespectsNearAndFarLimits) {
  const RayCaster caster(UnitSquare());
  const Eigen::Vector3f o(0.25f, 0.25f, 5), d(0, 0, -1);
  EXPECT_FALSE(caster.Intersect(MakeRay(o, d, 0, 4.9f)).hit());
  EXPECT_FALSE(caster.Occluded(MakeRay(o, d, 0, 4.9f)));
  EXPECT_TRUE(caster.Intersect(MakeRay(o, d, 0, 5.1f)).hit());
  EXPECT_TRUE(caster.Occluded(MakeRay(o, d, 0, 5.1f)));
  EXPECT_FALSE(caster.Intersect(MakeRay(o, d, 5.1f)).hit());
  EXPECT_FALSE(caster.Occluded(MakeRay(o, d, 5.1f)));
  const Hit hit = caster.Intersect(MakeRay(o, d, 4.9f, 5.1f));
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.t, 5, 1e-5);
  EXPECT_TRUE(caster.Occluded(MakeRay(o, d, 4.9f, 5.1f)));
}

TEST(RayCaster, NearLimitSkipsTheFirstSurfaceAndFindsTheNext) {
  // Two squares, at z = 0 and z = -3.
  Mesh mesh = UnitSquare();
  Mesh lower = UnitSquare();
  for (auto& v : lower.vertices) v.z() = -3;
  mesh.Append(lower);
  const RayCaster caster(mesh);
  const Ray first = MakeRay({0.2f, 0.3f, 5}, {0, 0, -1});
  EXPECT_NEAR(caster.Intersect(first).t, 5, 1e-5);
  const Hit second = caster.Intersect(MakeRay({0.2f, 0.3f, 5}, {0, 0, -1}, 6));
  ASSERT_TRUE(second.hit());
  EXPECT_EQ(second.triangle, 2);
  EXPECT_NEAR(second.t, 8, 1e-5);
}

TEST(RayCaster, NonUnitDirectionScalesT) {
  const RayCaster caster(UnitSquare());
  const Eigen::Vector3f o(0.25f, 0.25f, 5);
  EXPECT_NEAR(caster.Intersect(MakeRay(o, {0, 0, -2})).t, 2.5, 1e-5);
  EXPECT_NEAR(caster.Intersect(MakeRay(o, {0, 0, -0.5f})).t, 10, 1e-5);
  // Slanted: direction (0.1, 0.1, -1) × 4 reaches z = 0 at t = 1.25.
  const Ray slanted = MakeRay(o, {0.4f, 0.4f, -4});
  const Hit hit = caster.Intersect(slanted);
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.t, 1.25, 1e-5);
  EXPECT_LT((PointAlong(slanted, hit.t) - Eigen::Vector3d(0.75, 0.75, 0)).norm(), 1e-5);
  // t_far is in the same units: 2.4 × |d| = 9.6 m < 10 m.
  EXPECT_FALSE(caster.Intersect(MakeRay(o, {0, 0, -0.5f}, 0, 9.6f)).hit());
}

TEST(RayCaster, WallBetweenTwoPointsBlocksThem) {
  const RayCaster caster(Wall());
  EXPECT_TRUE(caster.Occluded(Eigen::Vector3d(0, -5, 1), Eigen::Vector3d(0, 5, 1)));
  EXPECT_TRUE(caster.Occluded(Eigen::Vector3d(0, 5, 1), Eigen::Vector3d(0, -5, 1)));
  EXPECT_TRUE(caster.Occluded(Eigen::Vector3d(-3, -5, 0.5), Eigen::Vector3d(3, 5, 1.5)));
}

TEST(RayCaster, PointsBesideOrOverTheWallAreNotBlocked) {
  const RayCaster caster(Wall());
  // Beside it, above it, and both on one side.
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(3, -5, 1), Eigen::Vector3d(3, 5, 1)));
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(-1.5, -5, 1), Eigen::Vector3d(-1.5, 5, 1)));
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(0, -5, 2.5), Eigen::Vector3d(0, 5, 2.5)));
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(0, -5, 1), Eigen::Vector3d(0, -0.5, 1)));
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(0, 0.5, 1), Eigen::Vector3d(0, 5, 1)));
}

TEST(RayCaster, PointOnASurfaceIsNotBlockedByThatSurface) {
  const RayCaster square(UnitSquare());
  // Camera above, target on the square: visible.
  EXPECT_FALSE(square.Occluded(Eigen::Vector3d(0.3, 0.4, 10), Eigen::Vector3d(0.3, 0.4, 0)));
  EXPECT_FALSE(square.Occluded(Eigen::Vector3d(0.3, 0.4, 0), Eigen::Vector3d(0.3, 0.4, 10)));
  // Oblique view of a point on the square.
  EXPECT_FALSE(square.Occluded(Eigen::Vector3d(5, -3, 4), Eigen::Vector3d(0.7, 0.6, 0)));
  // From below the square, the same point is seen through its own surface:
  // still not blocked, the ends are shrunk.
  EXPECT_FALSE(square.Occluded(Eigen::Vector3d(0.3, 0.4, -10), Eigen::Vector3d(0.3, 0.4, 0)));
  // A target 1 cm under the square is blocked.
  EXPECT_TRUE(square.Occluded(Eigen::Vector3d(0.3, 0.4, 10), Eigen::Vector3d(0.3, 0.4, -0.01)));

  const RayCaster wall(Wall());
  EXPECT_FALSE(wall.Occluded(Eigen::Vector3d(0, -5, 1), Eigen::Vector3d(0.2, 0, 1.3)));
  EXPECT_TRUE(wall.Occluded(Eigen::Vector3d(0, -5, 1), Eigen::Vector3d(0.2, 0.01, 1.3)));
}

TEST(RayCaster, SegmentShorterThanTwoEpsilonIsNeverBlocked) {
  const RayCaster caster(UnitSquare());
  EXPECT_FALSE(
      caster.Occluded(Eigen::Vector3d(0.5, 0.5, 0.0005), Eigen::Vector3d(0.5, 0.5, -0.0005)));
  EXPECT_FALSE(caster.Occluded(Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(0.5, 0.5, 0)));
  // A larger epsilon hides a surface near the end.
  EXPECT_TRUE(caster.Occluded(Eigen::Vector3d(0.5, 0.5, 1), Eigen::Vector3d(0.5, 0.5, -0.05)));
  EXPECT_FALSE(
      caster.Occluded(Eigen::Vector3d(0.5, 0.5, 1), Eigen::Vector3d(0.5, 0.5, -0.05), 0.1));
}

TEST(RayCaster, CubeIsHitFromAllSixSidesAtExactDistance) {
  const Mesh mesh = Cube();
  const RayCaster caster(mesh);
  EXPECT_EQ(caster.triangle_count(), 12);
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      SCOPED_TRACE(testing::Message() << "axis " << axis << " sign " << sign);
      // Start 5 m out on the axis, a little off-centre so no edge is hit.
      Eigen::Vector3f origin(0.3f, -0.2f, 0.15f);
      origin[axis] = 5.0f * sign;
      Eigen::Vector3f direction = Eigen::Vector3f::Zero();
      direction[axis] = -sign;
      const Ray ray = MakeRay(origin, direction);
      const Hit hit = caster.Intersect(ray);
      ASSERT_TRUE(hit.hit());
      EXPECT_NEAR(hit.t, 4, 1e-5);
      const Eigen::Vector3d point = BarycentricPoint(mesh, hit);
      EXPECT_NEAR(point[axis], sign, 1e-6);
      EXPECT_LT((point - PointAlong(ray, hit.t)).norm(), 1e-5);
      // The face hit is the one facing the ray.
      const Eigen::Vector3d normal = mesh.FaceNormal(hit.triangle).normalized();
      EXPECT_NEAR(normal[axis], sign, 1e-12);
      // Twice as far with half the direction.
      EXPECT_NEAR(caster.Intersect(MakeRay(origin, 0.5f * direction)).t, 8, 1e-5);
      // From inside, the same face is 1 m away.
      const Hit inside = caster.Intersect(MakeRay(Eigen::Vector3f::Zero(), -direction));
      ASSERT_TRUE(inside.hit());
      EXPECT_NEAR(inside.t, 1, 1e-6);
      EXPECT_NEAR(mesh.FaceNormal(inside.triangle).normalized()[axis], sign, 1e-12);
    }
  }
}

TEST(RayCaster, BatchIntersectEqualsSingleRays) {
  const RayCaster caster(Terrain());
  const std::vector<Ray> rays = RandomRays(5003, 7);  // not a multiple of the chunk size
  const std::vector<Hit> batch = caster.Intersect(rays, 2);
  ASSERT_EQ(batch.size(), rays.size());
  int hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const Hit single = caster.Intersect(rays[i]);
    ExpectSameHit(batch[i], single, "ray " + std::to_string(i));
    hits += single.hit();
  }
  // Both outcomes are well represented.
  EXPECT_GT(hits, 1000);
  EXPECT_LT(hits, 4500);
}

TEST(RayCaster, BatchOccludedEqualsSingleRays) {
  const RayCaster caster(Terrain());
  const std::vector<Ray> rays = RandomRays(4099, 11);
  const std::vector<char> batch = caster.Occluded(rays, 2);
  ASSERT_EQ(batch.size(), rays.size());
  int blocked = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const bool single = caster.Occluded(rays[i]);
    EXPECT_EQ(batch[i] != 0, single) << "ray " << i;
    EXPECT_EQ(single, caster.Intersect(rays[i]).hit()) << "ray " << i;
    blocked += single;
  }
  EXPECT_GT(blocked, 1000);
  EXPECT_LT(blocked, 3700);
}

TEST(RayCaster, BatchAnswersDoNotDependOnThreadCount) {
  const RayCaster caster(Terrain());
  const std::vector<Ray> rays = RandomRays(1500, 3);
  const std::vector<Hit> one = caster.Intersect(rays, 1);
  const std::vector<Hit> all = caster.Intersect(rays, 0);
  const std::vector<char> occ_one = caster.Occluded(rays, 1);
  const std::vector<char> occ_all = caster.Occluded(rays, 0);
  for (size_t i = 0; i < rays.size(); ++i) {
    ExpectSameHit(all[i], one[i], "ray " + std::to_string(i));
    EXPECT_EQ(occ_all[i], occ_one[i]) << i;
  }
}

TEST(RayCaster, EmptyBatchGivesEmptyAnswers) {
  const RayCaster caster(UnitSquare());
  EXPECT_TRUE(caster.Intersect(std::vector<Ray>{}, 2).empty());
  EXPECT_TRUE(caster.Occluded(std::vector<Ray>{}, 2).empty());
}

TEST(RayCaster, Packet16EqualsSingleRaysAndInvalidLanesMiss) {
  const RayCaster caster(Terrain());
  // Rays that all hit, so an invalid lane returning a miss means something.
  std::vector<Ray> rays;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> xy(1, 19), jitter(-0.3f, 0.3f);
  for (int i = 0; i < 16 * 64; ++i) {
    rays.push_back(MakeRay({xy(rng), xy(rng), 8}, {jitter(rng), jitter(rng), -1}));
  }
  const std::vector<Ray> mixed = RandomRays(16 * 64, 9);
  rays.insert(rays.end(), mixed.begin(), mixed.end());

  int invalid_lanes_that_would_hit = 0;
  for (size_t p = 0; p < rays.size() / 16; ++p) {
    const Ray* packet = &rays[16 * p];
    std::array<bool, 16> valid;
    for (int i = 0; i < 16; ++i) valid[i] = ((i * 7 + p) % 5) != 0;  // some lanes off
    if (p % 9 == 0) valid.fill(true);
    if (p % 13 == 0) valid.fill(false);
    Hit hits[16];
    bool occluded[16];
    caster.Intersect16(packet, valid.data(), hits);
    caster.Occluded16(packet, valid.data(), occluded);
    for (int i = 0; i < 16; ++i) {
      const std::string where = "packet " + std::to_string(p) + " lane " + std::to_string(i);
      const Hit single = caster.Intersect(packet[i]);
      if (valid[i]) {
        ExpectSameHit(hits[i], single, where);
        EXPECT_EQ(occluded[i], caster.Occluded(packet[i])) << where;
      } else {
        EXPECT_FALSE(hits[i].hit()) << where;
        EXPECT_FALSE(occluded[i]) << where;
        invalid_lanes_that_would_hit += single.hit();
      }
    }
  }
  EXPECT_GT(invalid_lanes_that_would_hit, 100);
}

TEST(RayCaster, EmptyMeshThrowsBadInput) {
  EXPECT_THROW(RayCaster{Mesh{}}, BadInputError);
  Mesh no_triangles;
  no_triangles.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(RayCaster{no_triangles}, BadInputError);
  Mesh no_vertices;
  no_vertices.triangles = {{0, 1, 2}};
  EXPECT_THROW(RayCaster{no_vertices}, BadInputError);
}

TEST(RayCaster, KeepsNoReferenceToTheMesh) {
  auto mesh = std::make_unique<Mesh>(UnitSquare());
  const RayCaster caster(*mesh);
  mesh.reset();
  EXPECT_NEAR(caster.Intersect(MakeRay({0.5f, 0.2f, 1}, {0, 0, -1})).t, 1, 1e-6);
}

}  // namespace
}  // namespace aeroscan::scenes
