#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>
#include <utility>

#include "base/error.h"
#include "planner/planner.h"
#include "planner_test_meshes.h"
#include "scenes/mesh_io.h"
#include "scenes/synthetic_scene.h"
#include "tests/test_support.h"

namespace aeroscan::planner {
namespace {

using aeroscan::testing::ErrorMessage;

PlannerOptions SmallOptions() {
  PlannerOptions o;
  o.sample_count = 3000;
  o.candidate_count = 250;
  o.budget_s = 240;
  o.ilp_time_limit_s = 5;
  o.ilp_max_nodes = 60;
  o.threads = 2;
  return o;
}

TEST(Planner, SameSeedGivesSamePlan) {
  const scenes::Mesh mesh = testing::GroundWithBox();
  PlannerSummary s1, s2;
  Planner p1(mesh, SmallOptions()), p2(mesh, SmallOptions());
  const scenes::FlightPlan a = p1.PlanOptimized(&s1);
  const scenes::FlightPlan b = p2.PlanOptimized(&s2);
  EXPECT_EQ(scenes::FlightPlanToJson(a), scenes::FlightPlanToJson(b));
  EXPECT_EQ(s1.coverage_m2, s2.coverage_m2);
  EXPECT_GT(a.CaptureCount(), 0);
}

TEST(Planner, OptimizedBeatsBaselinesAtTheSameBudgetAndIsSafe) {
  scenes::SceneOptions so;
  so.preset = "block";
  const scenes::Scene scene = scenes::GenerateScene(so);
  Planner planner(scene.mesh, SmallOptions());
  PlannerSummary opt, orbit, grid;
  const scenes::FlightPlan po = planner.PlanOptimized(&opt);
  const scenes::FlightPlan pr = planner.PlanOrbit(&orbit);
  const scenes::FlightPlan pg = planner.PlanGrid(&grid);
  for (const auto* s : {&opt, &orbit, &grid}) {
    EXPECT_TRUE(s->verify.safe()) << s->BriefReport();
    EXPECT_LE(s->duration_s, 240 + 1e-6) << s->strategy;
    EXPECT_GT(s->coverage_m2, 0) << s->strategy;
    EXPECT_LE(s->coverage_m2, s->reachable_max_m2 + 1e-6);
  }
  EXPECT_GT(opt.coverage_m2, 1.3 * std::max(orbit.coverage_m2, grid.coverage_m2))
      << opt.BriefReport() << orbit.BriefReport() << grid.BriefReport();
  EXPECT_NEAR(planner.Coverage(po), opt.coverage_m2, 1e-9);
  EXPECT_FALSE(opt.ilp_status.empty());
  EXPECT_GE(opt.ilp_bound + 1e-9, opt.ilp_reward);
  // Orbit baselines use the budget: within 25 % of it.
  EXPECT_GT(orbit.duration_s, 0.75 * 240);
}

// A mesh that carries its own error keeps margin + error from it: a box
// whose every corner may be 3 m off is kept 3 m further away; with
// pad_by_mesh_error off, the plain margin.
TEST(Planner, KeepsTheMeshsOwnErrorOnTopOfTheMargin) {
  scenes::Mesh mesh = testing::Ground(40);
  mesh.vertex_errors.assign(mesh.vertices.size(), 0.0f);
  const scenes::Mesh box = testing::Box(Eigen::Vector3d(-8, -6, 0), Eigen::Vector3d(8, 6, 15));
  scenes::Mesh unsure_box = box;
  unsure_box.vertex_errors.assign(box.vertices.size(), 3.0f);
  mesh.Append(unsure_box);
  ASSERT_TRUE(mesh.HasErrors());
  const scenes::MeshDistance to_box(box);
  auto closest = [&](const scenes::FlightPlan& plan) {
    double best = INFINITY;
    Eigen::Vector3d previous = plan.home;
    for (const auto& w : plan.waypoints) {
      best = std::min(best, to_box.SegmentDistanceUpTo(previous, w.position, 100));
      previous = w.position;
    }
    return std::min(best, to_box.SegmentDistanceUpTo(previous, plan.home, 100));
  };
  PlannerOptions o = SmallOptions();
  o.max_distance_m = 10;  // views must come near the box: 5 to 10 m plain, 8 to 10 m padded
  PlannerSummary padded_summary, plain_summary;
  const scenes::FlightPlan padded = Planner(mesh, o).PlanOptimized(&padded_summary);
  EXPECT_TRUE(padded_summary.verify.safe()) << padded_summary.BriefReport();
  EXPECT_GT(padded.CaptureCount(), 5);
  EXPECT_NEAR(padded_summary.mesh_error_padding_max_m, 3, 1e-6);
  EXPECT_GE(closest(padded), o.margin_m + 3 - 1e-6);
  EXPECT_NE(padded_summary.BriefReport().find("padded per triangle"), std::string::npos);
  o.pad_by_mesh_error = false;
  const scenes::FlightPlan plain = Planner(mesh, o).PlanOptimized(&plain_summary);
  EXPECT_EQ(plain_summary.mesh_error_padding_max_m, 0);
  EXPECT_GT(plain.CaptureCount(), 5);
  EXPECT_GE(closest(plain), o.margin_m - 1e-6);
  EXPECT_LT(closest(plain), o.margin_m + 3);  // unpadded, it flies nearer than the padding allows
  // `verify` keeps the same distance: the plain plan breaks the padded margin.
  EXPECT_FALSE(
      VerifyPlan(plain, *MarginDistance(mesh, PlannerOptions()), VerifierOptions()).safe());
}

TEST(Planner, RefusesBadInputWithAHint) {
  const scenes::Mesh mesh = testing::GroundWithBox();
  PlannerOptions o = SmallOptions();
  // Wrong units: the same scene in kilometres and in millimetres.
  scenes::Mesh km = mesh, mm = mesh;
  for (auto& v : km.vertices) v /= 1000;
  for (auto& v : mm.vertices) v *= 1000;
  EXPECT_NE(ErrorMessage([&] { Planner p(km, o); }).find("kilometres"), std::string::npos);
  EXPECT_NE(ErrorMessage([&] { Planner p(mm, o); }).find("--allow-units"), std::string::npos);
  // Empty and NaN meshes.
  const std::string empty = ErrorMessage([&] { Planner p(scenes::Mesh(), o); });
  EXPECT_NE(empty.find("0 vertices and 0 triangles"), std::string::npos) << empty;
  scenes::Mesh nan_mesh = mesh;
  nan_mesh.vertices[3].x() = NAN;
  const std::string nan = ErrorMessage([&] { Planner p(nan_mesh, o); });
  EXPECT_NE(nan.find("vertex 3 has a NaN"), std::string::npos) << nan;
  // Home inside the building.
  PlannerOptions inside = o;
  inside.home = Eigen::Vector3d(0, 0, 1);
  EXPECT_NE(ErrorMessage([&] { Planner p(mesh, inside); }).find("inside or under"),
            std::string::npos);
  // Home 3 m beside a 15 m wall: the climb cannot keep the 5 m margin.
  PlannerOptions beside = o;
  beside.home = Eigen::Vector3d(11, 0, 0);
  EXPECT_NE(ErrorMessage([&] { Planner p(mesh, beside); }).find("closer than the margin"),
            std::string::npos);
  // A budget too small for one photo and back.
  PlannerOptions tiny = o;
  tiny.budget_s = 3;
  EXPECT_NE(ErrorMessage([&] { Planner p(mesh, tiny); }).find("too small"), std::string::npos);
}

// Stereo strips: every capture belongs to a run of three photos with one
// attitude, evenly spaced across the look direction; the plan keeps the
// budget and passes the verifier, and f of its photos is what was reported.
TEST(Planner, StripsComeAsThreeEvenlySpacedPhotosWithOneAttitude) {
  scenes::SceneOptions so;
  so.preset = "block";
  const scenes::Scene scene = scenes::GenerateScene(so);
  PlannerOptions o = SmallOptions();
  o.strip_photos = 3;
  Planner planner(scene.mesh, o);
  PlannerSummary s;
  const scenes::FlightPlan plan = planner.PlanOptimized(&s);
  EXPECT_TRUE(s.verify.safe()) << s.BriefReport();
  EXPECT_LE(s.duration_s, o.budget_s + 1e-6);
  std::vector<const scenes::Waypoint*> captures;
  for (const auto& w : plan.waypoints)
    if (w.capture) captures.push_back(&w);
  ASSERT_GE(captures.size(), 6u);
  ASSERT_EQ(captures.size() % 3, 0u);
  for (size_t i = 0; i < captures.size(); i += 3) {
    const auto &a = *captures[i], &b = *captures[i + 1], &c = *captures[i + 2];
    EXPECT_DOUBLE_EQ(a.heading_rad, b.heading_rad);
    EXPECT_DOUBLE_EQ(b.heading_rad, c.heading_rad);
    EXPECT_DOUBLE_EQ(a.gimbal_pitch_rad, c.gimbal_pitch_rad);
    const Eigen::Vector3d ab = b.position - a.position, bc = c.position - b.position;
    EXPECT_GT(ab.norm(), 0.5);
    EXPECT_NEAR(ab.norm(), bc.norm(), 1e-6);
    EXPECT_NEAR(ab.normalized().dot(bc.normalized()), 1, 1e-9);
    EXPECT_NEAR(ab.z(), 0, 1e-9);
    // Across the look: perpendicular to the heading.
    const Eigen::Vector3d forward(std::sin(a.heading_rad), std::cos(a.heading_rad), 0);
    EXPECT_NEAR(ab.normalized().dot(forward), 0, 1e-9);
  }
  EXPECT_NEAR(planner.Coverage(plan), s.coverage_m2, 1e-9);
}

// A pass-through point 0.33 m before a strip's first photo (seen in a 600 s
// plan on the default block's coarse mesh) makes Litchi refuse the mission.
TEST(DropCrowdedPassThroughs, LeavesOutCloseTransitPointsOnlyWhereTheSkipIsClear) {
  auto at = [](double x, bool capture) {
    scenes::Waypoint w;
    w.position = Eigen::Vector3d(x, 0, 10);
    w.capture = capture;
    return w;
  };
  const std::vector<scenes::Waypoint> flight = {
      at(0, false),                   // take-off column: stays
      at(0.2, false),                 // crowded, skip clear: dropped
      at(10, false),                  // roomy: stays
      at(19.7, false), at(20, true),  // crowded pass-through before a photo: dropped
      at(20.3, true),                 // a photo never goes
      at(30, false),   at(30.4, false), at(30.6, false),  // a crowded run: one stays
      at(40, false)};
  std::vector<scenes::Waypoint> w = flight;
  auto clear = [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return true; };
  DropCrowdedPassThroughs(&w, kMinWaypointSpacingM, clear);
  std::vector<double> xs;
  for (const auto& p : w) xs.push_back(p.position.x());
  EXPECT_EQ(xs, (std::vector<double>{0, 10, 20, 20.3, 30.6, 40}));
  for (size_t i = 1; i + 1 < w.size(); ++i) {
    if (!w[i].capture) {
      EXPECT_GE((w[i].position - w[i - 1].position).norm(), kMinWaypointSpacingM);
      EXPECT_GE((w[i].position - w[i + 1].position).norm(), kMinWaypointSpacingM);
    }
  }
  // Where the leg that would skip a point is not clear, the point stays.
  std::vector<scenes::Waypoint> kept = flight;
  DropCrowdedPassThroughs(&kept, kMinWaypointSpacingM,
                          [](const Eigen::Vector3d&, const Eigen::Vector3d&) { return false; });
  EXPECT_EQ(kept.size(), flight.size());
}

TEST(PlannerOptions, CheckNamesTheField) {
  PlannerOptions o;
  o.margin_m = -1;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("PlannerOptions::margin_m = -1: "),
            std::string::npos);
  o = PlannerOptions();
  o.alt_max_m = 5;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("alt_max_m"), std::string::npos);
  o = PlannerOptions();
  o.hemisphere_bins = 65;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("hemisphere_bins"), std::string::npos);
  o = PlannerOptions();
  o.strip_photos = 2;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("strip_photos"), std::string::npos);
  o = PlannerOptions();
  o.strip_angle_deg = 45;
  EXPECT_NE(ErrorMessage([&] { o.Check(); }).find("strip_angle_deg"), std::string::npos);
  EXPECT_NO_THROW(PlannerOptions().Check());
}

TEST(PlannerOptions, JsonRoundTripAndUnknownKeys) {
  PlannerOptions o;
  o.margin_m = 7;
  o.geofence = {{0, 0}, {10, 0}, {10, 10}};
  o.home = Eigen::Vector3d(1, 2, 3);
  o.strip_photos = 3;
  o.strip_angle_deg = 10;
  const PlannerOptions back = PlannerOptionsFromJson(PlannerOptionsToJson(o), "test");
  EXPECT_EQ(back.margin_m, 7);
  EXPECT_EQ(back.geofence.size(), 3u);
  EXPECT_EQ(back.home, o.home);
  EXPECT_EQ(back.strip_photos, 3);
  EXPECT_EQ(back.strip_angle_deg, 10);
  EXPECT_NE(ErrorMessage([] {
              PlannerOptionsFromJson("{\"margni_m\": 3}", "cfg.json");
            }).find("margni_m"),
            std::string::npos);
}

TEST(Geofence, EvenOddInside) {
  const std::vector<Eigen::Vector2d> square = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  EXPECT_TRUE(InsideGeofence(square, {5, 5}));
  EXPECT_FALSE(InsideGeofence(square, {15, 5}));
  EXPECT_TRUE(InsideGeofence({}, {1e6, 1e6}));
}

}  // namespace
}  // namespace aeroscan::planner
