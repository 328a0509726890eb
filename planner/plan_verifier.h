// Safety check of a flight plan against a mesh (and the first flight's
// free-space map, when there is one): every leg keeps the margin from every
// triangle and every occupied or unknown voxel, every waypoint lies within
// the altitude limits and the geofence, and the tour fits the budget. The planner runs it on every
// plan it writes; `aeroscan verify` runs it on any plan.json.
//
// Take-off and landing: the drone starts on the ground, so the vertical column
// above home (within 0.5 m horizontally) is exempt from the margin up to
// 1.5 margins above home (plus the free-space allowance, with a map, so the
// climb out of it keeps the same room from the ground) and from alt_min; it
// must still be unobstructed.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planner/free_space_clearance.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_distance.h"

namespace aeroscan::planner {

// Height of the take-off column above home, metres.
inline double TakeOffColumnHeightFor(double margin_m, const FreeSpaceClearance* free_space) {
  return 1.5 * margin_m + (free_space ? free_space->allowance_m() : 0.0);
}

struct VerifierOptions {
  double margin_m = 5;                    // clearance from the mesh, metres, > 0
  double alt_min_m = 10;                  // above home z, metres
  double alt_max_m = 120;                 // above home z, metres, > alt_min_m
  std::vector<Eigen::Vector2d> geofence;  // empty = none
  // Geofence sampling step along each leg, metres; 0 = margin / 8.
  double step_m = 0;
  // Budget tolerance, seconds or metres (float round-off of summed legs).
  double budget_tolerance = 1e-6;
  // Clearance and altitude tolerance, metres: mission files round positions
  // to about a millimetre, and a plan that touches a limit exactly must
  // still pass when read back from one. [0, 0.01].
  double limit_tolerance_m = 1e-3;

  void Check() const;
};

struct Violation {
  enum class Kind { kClearance, kAltitude, kGeofence, kBudgetTime, kBudgetLength, kTakeOff };
  Kind kind = Kind::kClearance;
  // The waypoint concerned; for a leg, the waypoint it arrives at
  // (waypoints.size() = the leg back home); -1 for the whole plan.
  int waypoint = -1;
  double value = 0;  // distance to the mesh, altitude, seconds, metres
  double limit = 0;  // the limit it broke
  Eigen::Vector3d where = Eigen::Vector3d::Zero();
  // What a clearance or take-off violation came near: "mesh", "occupied
  // space" or "unknown space" (the free-space map's voxels).
  std::string near;
  std::string message;
};

struct VerifyReport {
  std::vector<Violation> violations;
  double min_clearance_m = 0;  // smallest distance found (capped at the margin)
  int legs_checked = 0;
  bool safe() const { return violations.empty(); }
  std::string BriefReport() const;
};

// Clearance is exact: each leg's true smallest distance to the mesh
// (segment–triangle) and, with `free_space`, to its occupied and unknown
// voxels (segment–box); the take-off column must be free in the map.
VerifyReport VerifyPlan(const scenes::FlightPlan& plan, const scenes::MeshDistance& distance,
                        const VerifierOptions& options,
                        const FreeSpaceClearance* free_space = nullptr);

const char* ViolationKindName(Violation::Kind kind);

}  // namespace aeroscan::planner
