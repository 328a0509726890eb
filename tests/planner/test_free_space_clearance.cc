#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <random>

#include "base/error.h"
#include "planner/free_space_clearance.h"
#include "planner/plan_verifier.h"
#include "planner/planner.h"
#include "planner_test_meshes.h"
#include "scenes/mesh_distance.h"

namespace aeroscan::planner {
namespace {

// A room seen from its middle: ground at z = 0, walls at x, y = ±30 and a
// roof at z = 30, all one voxel thick (endpoints at voxel centres just
// outside the faces), every ray from (0, 0, 10).
scenes::FreeSpaceMap Room() {
  scenes::FreeSpaceMap map(0.5);
  std::vector<Eigen::Vector3d> ends;
  for (double u = -29.75; u <= 29.75; u += 0.25) {
    for (double v = -29.75; v <= 29.75; v += 0.25) {
      ends.emplace_back(u, v, -0.25);
      ends.emplace_back(u, v, 30.25);
    }
    for (double z = 0.25; z <= 29.75; z += 0.25) {
      ends.emplace_back(30.25, u, z);
      ends.emplace_back(-30.25, u, z);
      ends.emplace_back(u, 30.25, z);
      ends.emplace_back(u, -30.25, z);
    }
  }
  map.InsertScan(Eigen::Vector3d(0, 0, 10), ends, 200);
  return map;
}

class RoomFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { map_ = std::make_unique<scenes::FreeSpaceMap>(Room()); }
  static void TearDownTestSuite() { map_.reset(); }
  FreeSpaceClearance Clearance() const {
    return FreeSpaceClearance(*map_, {-40, -40, -5}, {40, 40, 40}, 30.5,
                              5);  // the roof is the mesh top
  }
  static inline std::unique_ptr<scenes::FreeSpaceMap> map_;
};

TEST_F(RoomFixture, TheRoomIsFreeAndItsWallsAndTheOutsideAreObstacles) {
  const FreeSpaceClearance c = Clearance();
  EXPECT_EQ(c.State({0, 0, 10}), scenes::SpaceState::kFree);
  EXPECT_EQ(c.State({30.25, 0, 10}), scenes::SpaceState::kOccupied);
  EXPECT_EQ(c.State({35, 0, 10}), scenes::SpaceState::kUnknown);
  // The ceiling: the mesh top (the roof, 30.5) plus a voxel.
  EXPECT_NEAR(c.ceiling_z(), 31.0, 1e-9);
  EXPECT_EQ(c.State({35, 0, 32}),
            scenes::SpaceState::kFree);  // above the ceiling, outside the room
  EXPECT_EQ(c.State({35, 0, 29}), scenes::SpaceState::kUnknown);
  // The lower bound never exceeds the true distance (here: to the faces).
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0, 0, 10), Eigen::Vector3d(20, 5, 15), Eigen::Vector3d(-25, 25, 5)}) {
    const double truth = std::min({30 - std::abs(p.x()), 30 - std::abs(p.y()), p.z(), 30 - p.z()});
    EXPECT_LE(c.DistanceLowerBound(p), truth + 1e-9) << p.transpose();
    EXPECT_GE(c.DistanceLowerBound(p), truth - std::sqrt(3.0) * 0.5 - 0.5 - 1e-9) << p.transpose();
  }
}

TEST_F(RoomFixture, SegmentsInsideAreClearAndOnesLeavingTheRoomAreNot) {
  const FreeSpaceClearance c = Clearance();
  EXPECT_TRUE(c.SegmentClear({-10, -10, 12}, {10, 10, 15}, 5));
  EXPECT_FALSE(c.SegmentClear({-10, -10, 12}, {45, -10, 12}, 5));  // through the wall into unknown
  EXPECT_FALSE(c.SegmentClear({0, 0, 12}, {0, 0, 2}, 5));          // too close to the ground
}

// The allowance grows every obstacle voxel: distances shrink by exactly it,
// and what is clear is what keeps radius + allowance from the voxels.
TEST_F(RoomFixture, TheAllowanceGrowsTheObstacleVoxels) {
  const FreeSpaceClearance plain = Clearance();
  const FreeSpaceClearance grown(*map_, {-40, -40, -5}, {40, 40, 40}, 30.5, 5, 1.5);
  EXPECT_EQ(grown.allowance_m(), 1.5);
  const Eigen::Vector3d a(0, 0, 12), b(20, 0, 12);  // 10 m from the wall at x = 30 at b
  EXPECT_NEAR(plain.SegmentDistanceUpTo(a, b, 20), 10.0, 1e-6);
  EXPECT_NEAR(grown.SegmentDistanceUpTo(a, b, 20), 8.5, 1e-6);
  EXPECT_EQ(grown.SegmentDistanceUpTo(a, b, 8), 8);  // nothing nearer than the radius
  EXPECT_NEAR(grown.DistanceLowerBound(b), std::max(0.0, plain.DistanceLowerBound(b) - 1.5), 1e-9);
  EXPECT_TRUE(plain.SegmentClear(a, b, 9));
  EXPECT_FALSE(grown.SegmentClear(a, b, 9));
  EXPECT_TRUE(grown.SegmentClear(a, b, 7.5));
  EXPECT_FALSE(grown.SegmentClear(a, b, 8.6));  // the bound never claims more than the truth
  EXPECT_THROW(FreeSpaceClearance(*map_, {-40, -40, -5}, {40, 40, 40}, 30.5, 5, -1), BadInputError);
}

scenes::FlightPlan Loop(double x) {
  scenes::FlightPlan plan;
  plan.home = Eigen::Vector3d(0, 0, 0);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 15), Eigen::Vector3d(x, -10, 15),
                                   Eigen::Vector3d(x, 10, 15), Eigen::Vector3d(0, 0, 15)}) {
    scenes::Waypoint w;
    w.position = p;
    plan.waypoints.push_back(w);
  }
  return plan;
}

TEST_F(RoomFixture, TheExactVerifierCatchesALegOneCentimetreTooCloseAndPassesOneCentimetreClear) {
  const FreeSpaceClearance c = Clearance();
  // A mesh far away: only the map matters here.
  const scenes::MeshDistance far(testing::Box({500, 500, 0}, {510, 510, 10}));
  VerifierOptions options;
  options.margin_m = 5;
  options.alt_min_m = 5;
  // The wall's face is x = 30.
  const VerifyReport inside =
      VerifyPlan(Loop(30 - 5 - 0.01), far, options, &c);  // 5.01 m from the face
  EXPECT_TRUE(inside.safe()) << inside.BriefReport();
  EXPECT_NEAR(inside.min_clearance_m, 5, 1e-9);
  const VerifyReport outside = VerifyPlan(Loop(30 - 5 + 0.01), far, options, &c);  // 4.99 m
  ASSERT_FALSE(outside.safe());
  // The legs into and out of the wall-side leg end there too: three legs.
  ASSERT_EQ(outside.violations.size(), 3u) << outside.BriefReport();
  const Violation& v = outside.violations[1];
  EXPECT_EQ(v.waypoint, 2);
  EXPECT_EQ(v.near, "occupied space");
  EXPECT_NEAR(v.value, 4.99, 1e-6);
}

TEST_F(RoomFixture, TheVerifierNamesUnknownSpace) {
  const FreeSpaceClearance c = Clearance();
  const scenes::MeshDistance far(testing::Box({500, 500, 0}, {510, 510, 10}));
  VerifierOptions options;
  options.alt_min_m = 5;
  // Out through the wall (occupied), then along the unknown outside the
  // room, 15 m from the wall and below the ceiling.
  scenes::FlightPlan plan = Loop(0);
  plan.waypoints[1].position = Eigen::Vector3d(45, -10, 15);
  plan.waypoints[2].position = Eigen::Vector3d(45, 10, 15);
  const VerifyReport r = VerifyPlan(plan, far, options, &c);
  ASSERT_FALSE(r.safe());
  std::map<int, std::string> near;
  for (const auto& v : r.violations) near[v.waypoint] = v.near;
  EXPECT_EQ(near[2], "unknown space") << r.BriefReport();
  EXPECT_EQ(near.count(0), 0u) << r.BriefReport();  // the climb inside the room is clear
}

TEST_F(RoomFixture, RefusesAMapOfAnotherSite) {
  EXPECT_THROW(FreeSpaceClearance(*map_, {1000, 1000, 0}, {1100, 1100, 50}, 10, 5), BadInputError);
}

TEST_F(RoomFixture, APlannerRefusesATakeOffPointInUnknownSpaceAndSuggestsAFreeOne) {
  scenes::Mesh mesh = testing::Ground(28, 8);
  mesh.Append(testing::Box({-5, -5, 0}, {5, 5, 10}));
  PlannerOptions options;
  options.budget_s = 300;
  options.sample_count = 500;
  options.candidate_count = 50;
  options.home = Eigen::Vector3d(35, 0, 0);  // outside the room the first flight saw
  try {
    Planner planner(mesh, options, nullptr, map_.get());
    FAIL() << "took off from unknown space";
  } catch (const BadInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("did not see empty"), std::string::npos) << m;
    EXPECT_NE(m.find("nearest free take-off point"), std::string::npos) << m;
  }
  // Inside the room the same mesh plans, and every plan keeps the map's margin.
  options.home = Eigen::Vector3d(20, 0, 0);
  Planner planner(mesh, options, nullptr, map_.get());
  ASSERT_NE(planner.free_space(), nullptr);
  PlannerSummary summary;
  const scenes::FlightPlan plan = planner.Plan("optimized", &summary);
  EXPECT_TRUE(summary.verify.safe()) << summary.verify.BriefReport();
  EXPECT_EQ(summary.checked_against, "mesh and free-space map");
  for (const auto& w : plan.waypoints)
    EXPECT_TRUE(planner.free_space()->Clear(w.position, 0.1)) << w.position.transpose();
}

// A map at 1 m voxels, known free over [-60, 60]² × [0, 60] above an
// occupied ground layer, except where `unknown` (left unseen) or `occupied`
// say otherwise.
template <class Unknown, class Occupied>
scenes::FreeSpaceMap SiteMap(Unknown unknown, Occupied occupied) {
  scenes::FreeSpaceMap map(1.0);
  for (int x = -60; x < 60; ++x)
    for (int y = -60; y < 60; ++y)
      for (int z = -1; z < 60; ++z) {
        const Eigen::Vector3d c(x + 0.5, y + 0.5, z + 0.5);
        if (z < 0 || occupied(c))
          map.SetLogOdds({x, y, z}, scenes::FreeSpaceMap::MaxLogOdds());
        else if (!unknown(c))
          map.SetLogOdds({x, y, z}, scenes::FreeSpaceMap::MinLogOdds());
      }
  map.FinishUpdates();
  return map;
}

PlannerOptions SmallSiteOptions() {
  PlannerOptions options;
  options.budget_s = 300;
  options.sample_count = 1500;
  options.candidate_count = 100;
  options.home = Eigen::Vector3d(-30, -30, 0);
  return options;
}

TEST(OrbitUnderAMap, LeavesOutThePhotosInUnseenAirAndFliesTheRestAsOneArc) {
  // A 40 m tower whose first flight never saw one wedge of air beside it
  // (+x, up to the altitude limit): a pilot flies the orbit's rings as a
  // "C" past it instead of detouring round it.
  scenes::Mesh mesh = testing::Ground(50, 8);
  mesh.Append(testing::Box({-5, -5, 0}, {5, 5, 40}));
  const auto pocket = [](const Eigen::Vector3d& c) { return c.x() > 8 && std::abs(c.y()) < 6; };
  const scenes::FreeSpaceMap map = SiteMap(pocket, [](const Eigen::Vector3d&) { return false; });
  PlannerOptions options = SmallSiteOptions();
  options.alt_max_m = 38;  // every ring below the ceiling
  PlannerSummary without_map, with_map;
  Planner plain(mesh, options);
  const scenes::FlightPlan reference = plain.Plan("orbit", &without_map);
  Planner planner(mesh, options, nullptr, &map);
  const scenes::FlightPlan orbit = planner.Plan("orbit", &with_map);
  EXPECT_TRUE(with_map.verify.safe()) << with_map.verify.BriefReport();
  for (const auto& w : orbit.waypoints) EXPECT_FALSE(pocket(w.position)) << w.position.transpose();
  // The pocket costs the photos in it, not the ring: most of the photos stay.
  EXPECT_GE(orbit.CaptureCount(), 0.75 * reference.CaptureCount())
      << with_map.fit << " against " << without_map.fit;
  EXPECT_LE(with_map.duration_s, options.budget_s);
}

TEST(TransitUnderAMap, GoesThroughTheDoorOfAWallItCannotCrossOrClimb) {
  // An occupied wall across the site at x in [0, 1], higher than the
  // altitude limit, with a 30 m door at y in [10, 40]. A mast in a corner
  // lifts the ceiling above the altitude limit, so the unknown air beyond
  // the wall's ends is no way round.
  scenes::Mesh mesh = testing::Ground(50, 8);
  mesh.Append(testing::Box({-45, -45, 0}, {-40, -40, 55}));
  const auto wall = [](bool door) {
    return [door](const Eigen::Vector3d& c) {
      return c.x() > 0 && c.x() < 1 && !(door && c.y() > 10 && c.y() < 40);
    };
  };
  const auto none = [](const Eigen::Vector3d&) { return false; };
  PlannerOptions options = SmallSiteOptions();
  options.alt_max_m = 50;
  const Eigen::Vector3d a(-15, 0, 20), b(15, 0, 20);
  {
    const scenes::FreeSpaceMap map = SiteMap(none, wall(true));
    Planner planner(mesh, options, nullptr, &map);
    bool ok = false;
    const std::vector<scenes::Waypoint> via = planner.Connect(a, b, &ok);
    ASSERT_TRUE(ok);
    ASSERT_FALSE(via.empty());
    std::vector<Eigen::Vector3d> path = {a};
    for (const auto& w : via) path.push_back(w.position);
    path.push_back(b);
    double length = 0;
    for (size_t i = 0; i + 1 < path.size(); ++i) {
      EXPECT_TRUE(planner.free_space()->SegmentClear(path[i], path[i + 1], options.margin_m))
          << path[i].transpose() << " -> " << path[i + 1].transpose();
      length += (path[i + 1] - path[i]).norm();
    }
    // Through the door (its middle is 25 m off the straight line), and
    // shortened by line of sight: well under a lattice path's zigzag.
    EXPECT_GT(length, 2 * std::hypot(15.0, 16.7) - 1);
    EXPECT_LT(length, 2 * std::hypot(15.0, 33.3) + 10);
  }
  {
    const scenes::FreeSpaceMap map = SiteMap(none, wall(false));
    Planner planner(mesh, options, nullptr, &map);
    bool ok = true;
    planner.Connect(a, b, &ok);
    EXPECT_FALSE(ok) << "crossed a wall with no door";
  }
}

}  // namespace
}  // namespace aeroscan::planner
