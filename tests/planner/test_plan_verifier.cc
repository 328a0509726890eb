#include <gtest/gtest.h>

#include "planner/plan_verifier.h"
#include "planner_test_meshes.h"

namespace aeroscan::planner {
namespace {

scenes::FlightPlan PlanThrough(const std::vector<Eigen::Vector3d>& points) {
  scenes::FlightPlan plan;
  plan.home = Eigen::Vector3d(-30, -30, 0);
  for (const auto& p : points) {
    scenes::Waypoint w;
    w.position = p;
    w.capture = true;
    plan.waypoints.push_back(w);
  }
  return plan;
}

class VerifierFixture : public ::testing::Test {
 protected:
  VerifierFixture() : distance_(testing::GroundWithBox()) {}
  scenes::MeshDistance distance_;
  VerifierOptions options_;
};

TEST_F(VerifierFixture, SafePlanPasses) {
  const scenes::FlightPlan plan =
      PlanThrough({{-30, -30, 25}, {-20, 0, 25}, {0, 20, 30}, {-30, -30, 25}});
  const VerifyReport r = VerifyPlan(plan, distance_, options_);
  EXPECT_TRUE(r.safe()) << r.BriefReport();
  EXPECT_EQ(r.legs_checked, 5);
}

TEST_F(VerifierFixture, RejectsSegmentThroughWall) {
  // Waypoints 1 -> 2 cross the box at 10 m (the roof is at 15 m).
  const scenes::FlightPlan plan =
      PlanThrough({{-30, -30, 20}, {-30, 0, 12}, {30, 0, 12}, {-30, -30, 20}});
  const VerifyReport r = VerifyPlan(plan, distance_, options_);
  ASSERT_FALSE(r.safe());
  bool found = false;
  for (const auto& v : r.violations) {
    if (v.kind != Violation::Kind::kClearance || v.waypoint != 2) continue;
    found = true;
    EXPECT_LT(v.value, 1.0);
    EXPECT_NE(v.message.find("waypoint 2"), std::string::npos) << v.message;
  }
  EXPECT_TRUE(found) << r.BriefReport();
}

TEST_F(VerifierFixture, RejectsWaypointAboveCeiling) {
  options_.alt_max_m = 50;
  const scenes::FlightPlan plan = PlanThrough({{-30, -30, 25}, {-30, 0, 60}, {-30, -30, 25}});
  const VerifyReport r = VerifyPlan(plan, distance_, options_);
  ASSERT_EQ(r.violations.size(), 1u) << r.BriefReport();
  EXPECT_EQ(r.violations[0].kind, Violation::Kind::kAltitude);
  EXPECT_EQ(r.violations[0].waypoint, 1);
  EXPECT_NEAR(r.violations[0].value, 60, 1e-9);
  EXPECT_NE(r.violations[0].message.find("ceiling"), std::string::npos);
}

TEST_F(VerifierFixture, RejectsOverBudgetAndOutsideGeofence) {
  scenes::FlightPlan plan = PlanThrough({{-30, -30, 25}, {-30, 30, 25}, {-30, -30, 25}});
  plan.budget.max_time_s = 10;
  options_.geofence = {{-35, -35}, {0, -35}, {0, 0}, {-35, 0}};
  const VerifyReport r = VerifyPlan(plan, distance_, options_);
  int time = 0, fence = 0;
  for (const auto& v : r.violations) {
    time += v.kind == Violation::Kind::kBudgetTime;
    fence += v.kind == Violation::Kind::kGeofence;
  }
  EXPECT_EQ(time, 1);
  EXPECT_GE(fence, 1);
}

TEST_F(VerifierFixture, TakeOffColumnIsExemptButNotBeyond) {
  // Straight climb from the ground: fine. A low leg along the ground: not.
  EXPECT_TRUE(VerifyPlan(PlanThrough({{-30, -30, 20}}), distance_, options_).safe());
  const VerifyReport r =
      VerifyPlan(PlanThrough({{-30, -30, 20}, {-10, -30, 2}, {-30, -30, 20}}), distance_, options_);
  EXPECT_FALSE(r.safe());
}

}  // namespace
}  // namespace aeroscan::planner
