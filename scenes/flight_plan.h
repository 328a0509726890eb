// A flight plan: ordered waypoints in the local ENU frame with the camera and
// georeference they belong to. Stored as plan.json (schema in README.md).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/georeference.h"
#include "scenes/pose.h"

namespace aeroscan::scenes {

struct Waypoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // ENU metres, z above take-off
  double heading_rad = 0;                              // clockwise from north
  double gimbal_pitch_rad = 0;                         // 0 horizontal, −π/2 straight down
  double speed_mps = 0;  // speed on the leg arriving here; 0 = plan default
  bool capture = false;  // take one photo here (hovering)

  DroneAttitude Attitude() const { return {position, heading_rad, gimbal_pitch_rad}; }
  Pose CameraPose() const { return PoseFromAttitude(Attitude()); }
};

// Limits and figures a plan was made under and achieves. Budget fields are
// zero when not set.
struct FlightBudget {
  double max_time_s = 0;          // flight-time budget
  double max_length_m = 0;        // path-length budget
  double cruise_speed_mps = 5.0;  // default leg speed
  double hover_time_s = 2.0;      // per photo (stop, stabilise, shoot)
};

struct PlanSummary {
  std::string strategy;   // "orbit", "grid", "optimized", "imported", ...
  double length_m = 0;    // path from home through every waypoint and back
  double duration_s = 0;  // length / speeds + hover per photo
  int photo_count = 0;
  std::optional<double> coverage;  // coverage objective, when computed
};

struct FlightPlan {
  static constexpr int kSchemaVersion = 1;

  Camera camera;
  Georeference georeference;
  Eigen::Vector3d home = Eigen::Vector3d::Zero();  // take-off and landing, ENU
  std::vector<Waypoint> waypoints;
  FlightBudget budget;
  PlanSummary summary;

  int CaptureCount() const;
  // Path length home → waypoints → home, metres.
  double PathLength() const;
  // Time to fly the path at each leg's speed (cruise where 0) plus hovers.
  double Duration() const;
  // Recomputes length, duration and photo count into summary.
  void UpdateSummary();
};

// plan.json I/O. Reading checks the schema version and every field (a bad
// field is named with its waypoint index); writing is atomic.
FlightPlan ReadFlightPlan(const std::string& path);
void WriteFlightPlan(const FlightPlan& plan, const std::string& path);
// The same as strings, for tests and for embedding.
FlightPlan FlightPlanFromJson(const std::string& json_text, const std::string& source);
std::string FlightPlanToJson(const FlightPlan& plan);

}  // namespace aeroscan::scenes
