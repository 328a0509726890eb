// The flights users fly without a planner, as first flights and as
// baselines: Pix4D-style orbits (rings of photos around a target) and
// lawnmower grids (strips over a rectangle, spacing from the camera footprint).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "scenes/flight_plan.h"

namespace aeroscan::planner {

struct OrbitRing {
  double radius_m = 40;           // horizontal distance from the target
  double altitude_m = 30;         // above take-off
  double gimbal_pitch_deg = -45;  // at every photo of the ring
};

struct OrbitOptions {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  // ENU target, metres
  std::vector<OrbitRing> rings = {OrbitRing{}};
  double photo_every_deg = 10;  // angular step between photos, (0, 90]
  // Point the camera at the target's axis (heading toward centre). When
  // false, headings are tangent to the circle (forward along the flight).
  bool face_center = true;
  bool clockwise = true;
  double start_angle_deg = 0;  // bearing from the centre of the first photo
  double speed_mps = 5;

  void Check() const;
};

struct GridOptions {
  Eigen::Vector2d min_corner = Eigen::Vector2d(-50, -50);  // ENU rectangle
  Eigen::Vector2d max_corner = Eigen::Vector2d(50, 50);
  double altitude_m = 60;         // above take-off
  double ground_height_m = 0;     // ground level the overlaps refer to
  double front_overlap = 0.80;    // [0, 0.95]
  double side_overlap = 0.70;     // [0, 0.95]
  double gimbal_pitch_deg = -90;  // -90 nadir; oblique e.g. -60
  double strip_heading_deg = 0;   // direction of the first strips (0 = north)
  bool crosshatch = false;        // second pass at 90 degrees
  double speed_mps = 5;

  void Check() const;
};

// Both return waypoints with capture at every photo point; the caller sets
// home, budget and georeference, or takes the defaults of `base`.
scenes::FlightPlan MakeOrbitPlan(const OrbitOptions& options, const scenes::FlightPlan& base);
scenes::FlightPlan MakeGridPlan(const GridOptions& options, const scenes::FlightPlan& base);

}  // namespace aeroscan::planner
