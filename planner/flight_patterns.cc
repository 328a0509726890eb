#include "planner/flight_patterns.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.h"
#include "base/option_check.h"
#include "scenes/pose.h"

namespace aeroscan::planner {
namespace {

using scenes::DegToRad;
using scenes::kPi;
using scenes::WrapTwoPi;

// Unit vector of a heading (clockwise from north) in the ENU plane.
Eigen::Vector2d HeadingDirection(double heading_rad) {
  return {std::sin(heading_rad), std::cos(heading_rad)};
}

scenes::FlightPlan EmptyPlanLike(const scenes::FlightPlan& base, const std::string& strategy) {
  scenes::FlightPlan plan;
  plan.camera = base.camera;
  plan.georeference = base.georeference;
  plan.home = base.home;
  plan.budget = base.budget;
  plan.summary.strategy = strategy;
  return plan;
}

// Appends one lawnmower pass with strips along `heading_rad`. Photo targets
// (where the optical axis meets the ground) lie on a regular grid covering the
// rectangle's bounding box in the strip frame; for an oblique camera the drone
// stands back from its target by H / tan|pitch| so the oblique grid covers the
// same ground as a nadir one.
void AppendGridPass(const GridOptions& options, const scenes::Camera& camera, double heading_rad,
                    std::vector<scenes::Waypoint>* waypoints) {
  const double height = options.altitude_m - options.ground_height_m;
  const double pitch = DegToRad(options.gimbal_pitch_deg);
  const double sin_pitch = std::sin(std::abs(pitch));
  // Footprint at the target point: the slant range replaces the height.
  const double slant = height / sin_pitch;
  const double side_spacing = slant * camera.width / camera.fx * (1 - options.side_overlap);
  const double photo_spacing = slant * camera.height / camera.fy * (1 - options.front_overlap);
  const double stand_back = height * std::cos(pitch) / sin_pitch;

  const Eigen::Vector2d along = HeadingDirection(heading_rad);
  const Eigen::Vector2d across(along.y(), -along.x());  // right of `along`
  double along_min = INFINITY, along_max = -INFINITY;
  double across_min = INFINITY, across_max = -INFINITY;
  for (int corner = 0; corner < 4; ++corner) {
    const Eigen::Vector2d p((corner & 1) ? options.max_corner.x() : options.min_corner.x(),
                            (corner & 2) ? options.max_corner.y() : options.min_corner.y());
    along_min = std::min(along_min, p.dot(along));
    along_max = std::max(along_max, p.dot(along));
    across_min = std::min(across_min, p.dot(across));
    across_max = std::max(across_max, p.dot(across));
  }
  const int strips = static_cast<int>(std::ceil((across_max - across_min) / side_spacing)) + 1;
  const int photos = static_cast<int>(std::ceil((along_max - along_min) / photo_spacing)) + 1;
  const double across_mid = 0.5 * (across_min + across_max);
  const double along_mid = 0.5 * (along_min + along_max);

  for (int s = 0; s < strips; ++s) {
    const bool forward = s % 2 == 0;
    const Eigen::Vector2d travel = forward ? along : Eigen::Vector2d(-along);
    const double strip_heading = WrapTwoPi(forward ? heading_rad : heading_rad + kPi);
    const double across_offset = across_mid + (s - 0.5 * (strips - 1)) * side_spacing;
    for (int i = 0; i < photos; ++i) {
      const int k = forward ? i : photos - 1 - i;
      const double along_offset = along_mid + (k - 0.5 * (photos - 1)) * photo_spacing;
      const Eigen::Vector2d target = along_offset * along + across_offset * across;
      const Eigen::Vector2d xy = target - stand_back * travel;
      scenes::Waypoint w;
      w.position = Eigen::Vector3d(xy.x(), xy.y(), options.altitude_m);
      w.heading_rad = strip_heading;
      w.gimbal_pitch_rad = pitch;
      w.speed_mps = options.speed_mps;
      w.capture = true;
      waypoints->push_back(w);
    }
  }
}

}  // namespace

void OrbitOptions::Check() const {
  // Conditions are written so that NaN fails them.
  const OptionCheck check("OrbitOptions");
  check.Require(center.allFinite(), "center.x", center.x(), "must be finite");
  check.Require(!rings.empty(), "rings.size()", rings.size(), "must be >= 1 (one ring at least)");
  for (size_t i = 0; i < rings.size(); ++i) {
    const std::string ring = fmt::format("rings[{}].", i);
    const OrbitRing& r = rings[i];
    check.Require(r.radius_m > 0 && std::isfinite(r.radius_m), ring + "radius_m", r.radius_m,
                  "must be > 0 and finite");
    check.Require(std::isfinite(r.altitude_m), ring + "altitude_m", r.altitude_m, "must be finite");
    check.Require(r.gimbal_pitch_deg >= -90 && r.gimbal_pitch_deg <= 30, ring + "gimbal_pitch_deg",
                  r.gimbal_pitch_deg, "must be in [-90, 30]");
  }
  check.Require(photo_every_deg > 0 && photo_every_deg <= 90, "photo_every_deg", photo_every_deg,
                "must be in (0, 90]");
  check.Require(std::isfinite(start_angle_deg), "start_angle_deg", start_angle_deg,
                "must be finite");
  check.Require(speed_mps > 0 && std::isfinite(speed_mps), "speed_mps", speed_mps,
                "must be > 0 and finite");
}

void GridOptions::Check() const {
  const OptionCheck check("GridOptions");
  check.Require(min_corner.allFinite(), "min_corner.x", min_corner.x(), "must be finite");
  check.Require(max_corner.allFinite(), "max_corner.x", max_corner.x(), "must be finite");
  check.Require(max_corner.x() > min_corner.x(), "max_corner.x", max_corner.x(),
                "must be > min_corner.x = " + FormatOptionValue(min_corner.x()));
  check.Require(max_corner.y() > min_corner.y(), "max_corner.y", max_corner.y(),
                "must be > min_corner.y = " + FormatOptionValue(min_corner.y()));
  check.Require(std::isfinite(ground_height_m), "ground_height_m", ground_height_m,
                "must be finite");
  check.Require(altitude_m > ground_height_m && std::isfinite(altitude_m), "altitude_m", altitude_m,
                "must be finite and > ground_height_m = " + FormatOptionValue(ground_height_m));
  check.Require(front_overlap >= 0 && front_overlap <= 0.95, "front_overlap", front_overlap,
                "must be in [0, 0.95]");
  check.Require(side_overlap >= 0 && side_overlap <= 0.95, "side_overlap", side_overlap,
                "must be in [0, 0.95]");
  check.Require(gimbal_pitch_deg >= -90 && gimbal_pitch_deg < 0, "gimbal_pitch_deg",
                gimbal_pitch_deg, "must be in [-90, 0)");
  check.Require(std::isfinite(strip_heading_deg), "strip_heading_deg", strip_heading_deg,
                "must be finite");
  check.Require(speed_mps > 0 && std::isfinite(speed_mps), "speed_mps", speed_mps,
                "must be > 0 and finite");
}

scenes::FlightPlan MakeOrbitPlan(const OrbitOptions& options, const scenes::FlightPlan& base) {
  options.Check();
  scenes::FlightPlan plan = EmptyPlanLike(base, "orbit");
  const int count = std::max(4, static_cast<int>(std::lround(360.0 / options.photo_every_deg)));
  const double step = 2 * kPi / count * (options.clockwise ? 1 : -1);
  const double start = DegToRad(options.start_angle_deg);
  // Travel direction is the bearing plus a quarter turn toward increasing
  // (clockwise) or decreasing bearings.
  const double tangent_offset = options.clockwise ? kPi / 2 : -kPi / 2;
  for (const OrbitRing& ring : options.rings) {
    for (int i = 0; i < count; ++i) {
      const double bearing = start + i * step;
      const Eigen::Vector2d xy = options.center + ring.radius_m * HeadingDirection(bearing);
      scenes::Waypoint w;
      w.position = Eigen::Vector3d(xy.x(), xy.y(), ring.altitude_m);
      w.heading_rad = WrapTwoPi(bearing + (options.face_center ? kPi : tangent_offset));
      w.gimbal_pitch_rad = DegToRad(ring.gimbal_pitch_deg);
      w.speed_mps = options.speed_mps;
      w.capture = true;
      plan.waypoints.push_back(w);
    }
  }
  plan.UpdateSummary();
  return plan;
}

scenes::FlightPlan MakeGridPlan(const GridOptions& options, const scenes::FlightPlan& base) {
  options.Check();
  base.camera.Check();
  scenes::FlightPlan plan = EmptyPlanLike(base, "grid");
  const double heading = DegToRad(options.strip_heading_deg);
  AppendGridPass(options, base.camera, heading, &plan.waypoints);
  if (options.crosshatch) AppendGridPass(options, base.camera, heading + kPi / 2, &plan.waypoints);
  plan.UpdateSummary();
  return plan;
}

}  // namespace aeroscan::planner
