#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "base/error.h"
#include "planner/flight_patterns.h"
#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::planner {
namespace {

using scenes::DegToRad;
using scenes::kPi;
using scenes::RadToDeg;
using scenes::Waypoint;

scenes::FlightPlan BasePlan() {
  scenes::FlightPlan base;
  base.camera = scenes::Camera::FromFov(4000, 3000, DegToRad(84));
  return base;
}

// Bearing from the centre, degrees in [0, 360).
double BearingDeg(const Eigen::Vector3d& p, const Eigen::Vector2d& center) {
  return RadToDeg(scenes::WrapTwoPi(std::atan2(p.x() - center.x(), p.y() - center.y())));
}

// Signed angle difference a - b in (-180, 180].
double AngleDiffDeg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180) d -= 360;
  if (d <= -180) d += 360;
  return d;
}

void ExpectBadInput(const std::function<void()>& f, const std::string& field) {
  try {
    f();
    ADD_FAILURE() << "no BadInputError for " << field;
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

// Runs of consecutive waypoints with the same heading: one per strip.
std::vector<std::vector<Waypoint>> Strips(const std::vector<Waypoint>& waypoints) {
  std::vector<std::vector<Waypoint>> strips;
  for (const Waypoint& w : waypoints) {
    if (strips.empty() ||
        std::abs(AngleDiffDeg(RadToDeg(w.heading_rad),
                              RadToDeg(strips.back().back().heading_rad))) > 1e-6) {
      strips.emplace_back();
    }
    strips.back().push_back(w);
  }
  return strips;
}

// Whether a ground point at `height` in the rectangle is inside some photo.
bool SeenBySomePhoto(const scenes::FlightPlan& plan, const Eigen::Vector3d& point) {
  for (const Waypoint& w : plan.waypoints) {
    const Eigen::Vector3d pc = w.CameraPose().ToCamera(point);
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d px = plan.camera.Project(pc);
    if (px.x() >= 0 && px.x() <= plan.camera.width && px.y() >= 0 && px.y() <= plan.camera.height) {
      return true;
    }
  }
  return false;
}

void ExpectRectangleCovered(const GridOptions& options, const scenes::FlightPlan& plan) {
  constexpr int kSamples = 25;
  for (int i = 0; i <= kSamples; ++i) {
    for (int j = 0; j <= kSamples; ++j) {
      const Eigen::Vector2d t(double(i) / kSamples, double(j) / kSamples);
      const Eigen::Vector2d xy =
          options.min_corner + t.cwiseProduct(options.max_corner - options.min_corner);
      const Eigen::Vector3d point(xy.x(), xy.y(), options.ground_height_m);
      EXPECT_TRUE(SeenBySomePhoto(plan, point)) << "unseen " << point.transpose();
    }
  }
}

TEST(OrbitPlan, PhotosLieOnRingAndFaceCentre) {
  OrbitOptions options;
  options.center = Eigen::Vector2d(12, -7);
  options.rings = {OrbitRing{40, 30, -45}};
  options.photo_every_deg = 10;
  const scenes::FlightPlan plan = MakeOrbitPlan(options, BasePlan());
  ASSERT_EQ(plan.waypoints.size(), 36u);
  EXPECT_EQ(plan.summary.strategy, "orbit");
  const Eigen::Vector3d target(options.center.x(), options.center.y(), 0);
  for (const Waypoint& w : plan.waypoints) {
    EXPECT_NEAR((w.position.head<2>() - options.center).norm(), 40, 1e-9);
    EXPECT_NEAR(w.position.z(), 30, 1e-9);
    EXPECT_NEAR(w.gimbal_pitch_rad, DegToRad(-45), 1e-12);
    EXPECT_TRUE(w.capture);
    EXPECT_EQ(w.speed_mps, options.speed_mps);
    // The target's vertical axis projects onto the image's vertical centre line.
    const Eigen::Vector3d pc = w.CameraPose().ToCamera(target);
    ASSERT_GT(pc.z(), 0);
    EXPECT_NEAR(plan.camera.Project(pc).x(), plan.camera.cx, 1e-6);
  }
}

TEST(OrbitPlan, ClockwiseIncreasesBearingFromStartAngle) {
  OrbitOptions options;
  options.start_angle_deg = 30;
  options.photo_every_deg = 15;
  for (bool clockwise : {true, false}) {
    options.clockwise = clockwise;
    const scenes::FlightPlan plan = MakeOrbitPlan(options, BasePlan());
    ASSERT_EQ(plan.waypoints.size(), 24u);
    EXPECT_NEAR(BearingDeg(plan.waypoints[0].position, options.center), 30, 1e-9);
    for (size_t i = 1; i < plan.waypoints.size(); ++i) {
      const double step = AngleDiffDeg(BearingDeg(plan.waypoints[i].position, options.center),
                                       BearingDeg(plan.waypoints[i - 1].position, options.center));
      EXPECT_NEAR(step, clockwise ? 15 : -15, 1e-9);
    }
  }
}

TEST(OrbitPlan, TangentHeadingPointsAlongTravel) {
  OrbitOptions options;
  options.face_center = false;
  for (bool clockwise : {true, false}) {
    options.clockwise = clockwise;
    const scenes::FlightPlan plan = MakeOrbitPlan(options, BasePlan());
    for (size_t i = 0; i + 1 < plan.waypoints.size(); ++i) {
      const Eigen::Vector3d d = plan.waypoints[i + 1].position - plan.waypoints[i].position;
      const double chord = RadToDeg(std::atan2(d.x(), d.y()));
      // The chord turns half a step past the tangent at its start.
      EXPECT_NEAR(AngleDiffDeg(chord, RadToDeg(plan.waypoints[i].heading_rad)), clockwise ? 5 : -5,
                  1e-9);
    }
  }
}

TEST(OrbitPlan, RingsAreConcatenatedInOrder) {
  OrbitOptions options;
  options.rings = {OrbitRing{50, 20, -20}, OrbitRing{30, 45, -60}};
  options.start_angle_deg = 90;
  const scenes::FlightPlan plan = MakeOrbitPlan(options, BasePlan());
  ASSERT_EQ(plan.waypoints.size(), 72u);
  EXPECT_EQ(plan.summary.photo_count, 72);
  for (size_t i = 0; i < plan.waypoints.size(); ++i) {
    const OrbitRing& ring = options.rings[i / 36];
    const Waypoint& w = plan.waypoints[i];
    EXPECT_NEAR(w.position.head<2>().norm(), ring.radius_m, 1e-9);
    EXPECT_NEAR(w.position.z(), ring.altitude_m, 1e-9);
    EXPECT_NEAR(w.gimbal_pitch_rad, DegToRad(ring.gimbal_pitch_deg), 1e-12);
  }
  EXPECT_NEAR(BearingDeg(plan.waypoints[36].position, options.center), 90, 1e-9);
}

TEST(OrbitPlan, KeepsAtLeastFourPhotosPerRing) {
  OrbitOptions options;
  options.photo_every_deg = 90;
  EXPECT_EQ(MakeOrbitPlan(options, BasePlan()).waypoints.size(), 4u);
}

TEST(OrbitPlan, CopiesBaseAndSummarises) {
  scenes::FlightPlan base = BasePlan();
  base.home = Eigen::Vector3d(3, 4, 0);
  base.budget.max_time_s = 900;
  const scenes::FlightPlan plan = MakeOrbitPlan(OrbitOptions{}, base);
  EXPECT_EQ(plan.home, base.home);
  EXPECT_EQ(plan.budget.max_time_s, 900);
  EXPECT_EQ(plan.camera.width, base.camera.width);
  EXPECT_EQ(plan.summary.photo_count, 36);
  EXPECT_GT(plan.summary.length_m, 2 * kPi * 40 * 0.99);
}

TEST(OrbitPlan, RejectsBadOptionsNamingTheField) {
  const scenes::FlightPlan base = BasePlan();
  auto with = [&](const std::function<void(OrbitOptions&)>& edit) {
    OrbitOptions options;
    edit(options);
    return [options, &base] { MakeOrbitPlan(options, base); };
  };
  ExpectBadInput(with([](OrbitOptions& o) { o.rings.clear(); }), "OrbitOptions::rings");
  ExpectBadInput(with([](OrbitOptions& o) { o.rings[0].radius_m = 0; }), "rings[0].radius_m");
  ExpectBadInput(with([](OrbitOptions& o) { o.rings[0].altitude_m = NAN; }), "rings[0].altitude_m");
  ExpectBadInput(with([](OrbitOptions& o) { o.rings[0].gimbal_pitch_deg = 45; }),
                 "rings[0].gimbal_pitch_deg");
  ExpectBadInput(with([](OrbitOptions& o) { o.photo_every_deg = 0; }),
                 "OrbitOptions::photo_every_deg = 0: must be in (0, 90]");
  ExpectBadInput(with([](OrbitOptions& o) { o.photo_every_deg = 120; }), "photo_every_deg");
  ExpectBadInput(with([](OrbitOptions& o) { o.speed_mps = -1; }), "OrbitOptions::speed_mps");
}

GridOptions NadirGrid() {
  GridOptions options;
  options.min_corner = Eigen::Vector2d(-60, -40);
  options.max_corner = Eigen::Vector2d(80, 50);
  options.altitude_m = 55;
  options.ground_height_m = 5;
  options.front_overlap = 0.8;
  options.side_overlap = 0.7;
  options.strip_heading_deg = 30;
  return options;
}

TEST(GridPlan, SideAndFrontSpacingMatchOverlap) {
  const GridOptions options = NadirGrid();
  const scenes::FlightPlan plan = MakeGridPlan(options, BasePlan());
  EXPECT_EQ(plan.summary.strategy, "grid");
  const scenes::Camera& camera = plan.camera;
  const double height = options.altitude_m - options.ground_height_m;
  const double footprint_width = height * camera.width / camera.fx;    // across track
  const double footprint_height = height * camera.height / camera.fy;  // along track
  const auto strips = Strips(plan.waypoints);
  ASSERT_GE(strips.size(), 3u);
  const Eigen::Vector2d along(std::sin(DegToRad(30)), std::cos(DegToRad(30)));
  for (size_t s = 0; s < strips.size(); ++s) {
    ASSERT_GE(strips[s].size(), 2u);
    for (size_t i = 1; i < strips[s].size(); ++i) {
      const double spacing = (strips[s][i].position - strips[s][i - 1].position).norm();
      EXPECT_NEAR(spacing / footprint_height, 1 - options.front_overlap, 1e-9);
    }
    if (s == 0) continue;
    const Eigen::Vector2d d = (strips[s][0].position - strips[s - 1][0].position).head<2>();
    const double across = std::abs(d.x() * along.y() - d.y() * along.x());
    EXPECT_NEAR(across / footprint_width, 1 - options.side_overlap, 1e-9);
  }
}

TEST(GridPlan, SerpentineHeadingsFollowStrips) {
  const GridOptions options = NadirGrid();
  const scenes::FlightPlan plan = MakeGridPlan(options, BasePlan());
  const auto strips = Strips(plan.waypoints);
  for (size_t s = 0; s < strips.size(); ++s) {
    const double expected = s % 2 == 0 ? 30 : 210;
    const Eigen::Vector3d d = strips[s].back().position - strips[s].front().position;
    EXPECT_NEAR(AngleDiffDeg(RadToDeg(std::atan2(d.x(), d.y())), expected), 0, 1e-9);
    for (const Waypoint& w : strips[s]) {
      EXPECT_NEAR(AngleDiffDeg(RadToDeg(w.heading_rad), expected), 0, 1e-9);
      EXPECT_NEAR(w.position.z(), options.altitude_m, 1e-12);
      EXPECT_NEAR(w.gimbal_pitch_rad, -kPi / 2, 1e-12);
      EXPECT_TRUE(w.capture);
    }
  }
}

TEST(GridPlan, NadirPhotosCoverRectangle) {
  GridOptions options = NadirGrid();
  // Nearly the tightest case (footprints just overlap), clear of round-off.
  options.front_overlap = 0.02;
  options.side_overlap = 0.02;
  ExpectRectangleCovered(options, MakeGridPlan(options, BasePlan()));
  options.strip_heading_deg = 0;
  ExpectRectangleCovered(options, MakeGridPlan(options, BasePlan()));
}

TEST(GridPlan, ObliquePhotosFaceForwardAndCoverRectangle) {
  GridOptions options = NadirGrid();
  options.gimbal_pitch_deg = -60;
  const scenes::FlightPlan plan = MakeGridPlan(options, BasePlan());
  for (const auto& strip : Strips(plan.waypoints)) {
    const Eigen::Vector3d d = strip.back().position - strip.front().position;
    const Eigen::Vector3d forward = strip.front().CameraPose().Forward();
    EXPECT_GT(forward.head<2>().dot(d.head<2>()), 0);  // camera looks along travel
    EXPECT_NEAR(forward.z(), -std::sin(DegToRad(60)), 1e-9);
  }
  ExpectRectangleCovered(options, plan);
}

TEST(GridPlan, CrosshatchDoublesStripsAtRightAngles) {
  GridOptions options = NadirGrid();
  options.min_corner = Eigen::Vector2d(-50, -50);
  options.max_corner = Eigen::Vector2d(50, 50);  // square: both passes alike
  options.strip_heading_deg = 0;
  const scenes::FlightPlan single = MakeGridPlan(options, BasePlan());
  options.crosshatch = true;
  const scenes::FlightPlan crossed = MakeGridPlan(options, BasePlan());
  const auto strips = Strips(single.waypoints);
  const auto crossed_strips = Strips(crossed.waypoints);
  ASSERT_EQ(crossed_strips.size(), 2 * strips.size());
  EXPECT_EQ(crossed.waypoints.size(), 2 * single.waypoints.size());
  for (size_t s = 0; s < crossed_strips.size(); ++s) {
    const double heading = RadToDeg(crossed_strips[s].front().heading_rad);
    const double pass_heading = s < strips.size() ? 0 : 90;
    // Either along the pass heading or against it.
    EXPECT_NEAR(std::abs(std::abs(AngleDiffDeg(heading, pass_heading)) - 90), 90, 1e-9)
        << "strip " << s;
  }
}

TEST(GridPlan, RejectsBadOptionsNamingTheField) {
  const scenes::FlightPlan base = BasePlan();
  auto with = [&](const std::function<void(GridOptions&)>& edit) {
    GridOptions options;
    edit(options);
    return [options, &base] { MakeGridPlan(options, base); };
  };
  ExpectBadInput(with([](GridOptions& o) { o.front_overlap = 0.96; }),
                 "GridOptions::front_overlap = 0.96: must be in [0, 0.95]");
  ExpectBadInput(with([](GridOptions& o) { o.side_overlap = -0.1; }), "GridOptions::side_overlap");
  ExpectBadInput(with([](GridOptions& o) { o.altitude_m = -5; }), "GridOptions::altitude_m");
  ExpectBadInput(with([](GridOptions& o) { o.gimbal_pitch_deg = 0; }),
                 "GridOptions::gimbal_pitch_deg");
  ExpectBadInput(with([](GridOptions& o) { o.gimbal_pitch_deg = -95; }),
                 "GridOptions::gimbal_pitch_deg");
  ExpectBadInput(with([](GridOptions& o) { o.max_corner.x() = o.min_corner.x(); }),
                 "GridOptions::max_corner.x");
  ExpectBadInput(with([](GridOptions& o) { o.max_corner.y() = -60; }), "GridOptions::max_corner.y");
  ExpectBadInput(with([](GridOptions& o) { o.speed_mps = 0; }), "GridOptions::speed_mps");
  // An unset camera is caught before it divides by a zero focal length.
  const scenes::FlightPlan no_camera;
  EXPECT_THROW(MakeGridPlan(GridOptions{}, no_camera), BadInputError);
}

}  // namespace
}  // namespace aeroscan::planner
