// The coverage planner end to end, after Roberts et al., "Submodular
// Trajectory Optimization for Aerial 3D Scanning" (ICCV 2017):
//   1. surface samples with normals (coverage.h), candidate positions in free
//      space (offset shells along the normals and layers above, at least the
//      margin from every triangle, within altitude limits and geofence);
//   2. per position, the samples it sees (Embree) and a few orientations;
//   3. lazy greedy over all views, one orientation per position; each
//      position's reward = its marginal gain in greedy order;
//   4. a collision-checked roadmap over the positions and the take-off column,
//      its metric closure (Dijkstra) over the best-rewarded positions, and the
//      orienteering ILP on CBC (orienteering.h) under the flight budget;
//   5. greedy orientations again over the chosen positions, a local search
//      with exact gains (insert by gain per second, drop-and-refill), the tour expanded
//      into roadmap waypoints, the exact f of the final photos, and the plan
//      verifier (plan_verifier.h).
// With strip_photos > 1 every candidate view is a stereo strip (coverage.h):
// the ILP charges its worst-case flight, and the time the expanded tour
// leaves over goes back to the exact-gain fill. Every plan's summary holds
// its predicted recall (reconstructability.h).
// Baselines at the same budget and camera: orbit rings and an oblique double
// grid (flight_patterns.h), fitted to the budget, scored with the same f.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "base/progress.h"
#include "planner/coverage.h"
#include "planner/free_space_clearance.h"
#include "planner/orienteering.h"
#include "planner/plan_verifier.h"
#include "planner/planner_options.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh.h"
#include "scenes/mesh_distance.h"
#include "scenes/ray_caster.h"

namespace aeroscan::planner {

struct PlannerSummary {
  std::string strategy;         // "optimized", "orbit", "grid", "imported"
  double coverage_m2 = 0;       // exact f of the plan's photos
  double reachable_max_m2 = 0;  // f of every candidate view together
  double greedy_bound_m2 = 0;   // greedy f over all positions, no budget
  double coverage_share = 0;    // coverage / reachable max
  // Predicted recall over the mesh's visible surface (reconstructability.h).
  double predicted_recall = 0;
  double length_m = 0, duration_s = 0;
  int photo_count = 0;
  int sample_count = 0, candidate_count = 0, roadmap_edges = 0;
  // Orienteering (optimized only).
  std::string ilp_status;  // see OrienteeringResult::status
  double ilp_gap = 0, ilp_bound = 0, ilp_reward = 0;
  int ilp_nodes = 0, ilp_edges = 0, ilp_rounds = 0, ilp_cuts = 0;
  // f gained by the exact-gain local search after the ILP, square metres.
  double local_search_gain = 0;
  // What the baselines were fitted to (human-readable).
  std::string fit;
  std::map<std::string, double> seconds;  // per stage
  std::vector<std::string> warnings;
  // What the plan's safety was checked against: "mesh" or "mesh and free-space map".
  std::string checked_against = "mesh";
  // The mesh's own error added to the margin per triangle (pad_by_mesh_error),
  // metres: mean over triangles and largest; both 0 when the mesh has none.
  double mesh_error_padding_mean_m = 0, mesh_error_padding_max_m = 0;
  // What the plan keeps beyond the margin from the map's obstacle voxels.
  double free_space_allowance_m = 0;
  VerifyReport verify;

  std::string BriefReport() const;
  std::string ToJson() const;
};

// DJI's waypoint rules (Litchi, DJI WPML) refuse consecutive waypoints
// closer than this.
inline constexpr double kMinWaypointSpacingM = 0.5;

// Leaves out each pass-through waypoint (no photo) closer than
// `min_spacing_m` to a neighbour, where `clear_leg` passes the leg that skips
// it; the first and last waypoints (the take-off column) always stay. Such a
// point only adds a stop, and flight software refuses it.
void DropCrowdedPassThroughs(
    std::vector<scenes::Waypoint>* waypoints, double min_spacing_m,
    const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& clear_leg);

// The distance the margin is kept from: the mesh's own, or with
// pad_by_mesh_error and a mesh that carries error_m per vertex, each
// triangle padded by the largest error of its corners (`mean_padding_m`
// gets the mean padding over triangles, 0 without). The planner and
// `verify` use the same.
std::unique_ptr<scenes::MeshDistance> MarginDistance(const scenes::Mesh& mesh,
                                                     const PlannerOptions& options,
                                                     double* mean_padding_m = nullptr);

class Planner {
 public:
  // Validates the mesh (units, home, emptiness) and builds samples, ray
  // caster and distance grid. Throws BadInputError with a hint.
  // With `free_space` (the first flight's map, scenes/free_space.h) every
  // candidate, leg and take-off column must also keep the margin from its
  // occupied and unknown voxels (free_space_clearance.h); without it the plan
  // is checked against the mesh only.
  Planner(const scenes::Mesh& mesh, const PlannerOptions& options,
          ProgressCallback progress = nullptr, const scenes::FreeSpaceMap* free_space = nullptr);
  ~Planner();

  scenes::FlightPlan PlanOptimized(PlannerSummary* summary);
  scenes::FlightPlan PlanOrbit(PlannerSummary* summary);
  scenes::FlightPlan PlanGrid(PlannerSummary* summary);
  scenes::FlightPlan Plan(const std::string& strategy, PlannerSummary* summary);

  // Exact f of a plan's photos (square metres) and per-sample bins.
  std::vector<BinMask> CoverPlan(const scenes::FlightPlan& plan) const;
  double Coverage(const scenes::FlightPlan& plan) const;
  // f of every candidate view together (builds the candidates once).
  double ReachableMaximum();
  // The verifier with this planner's limits; the plan's own budget applies.
  VerifyReport Verify(const scenes::FlightPlan& plan) const;

  const CoverageModel& model() const { return *model_; }
  const scenes::Mesh& mesh() const { return mesh_; }
  const Eigen::Vector3d& home() const { return home_; }
  const PlannerOptions& options() const { return options_; }
  const scenes::MeshDistance& distance() const { return *distance_; }
  // The free-space clearance, or null when planning against the mesh only.
  const FreeSpaceClearance* free_space() const { return free_space_.get(); }
  // Candidate views (built on first use).
  const std::vector<CandidatePosition>& Candidates();
  // A plan with this planner's camera, home and budget and no waypoints.
  scenes::FlightPlan BasePlan(const std::string& strategy) const;
  // The waypoints a baseline flies between two points that keep the margin:
  // none when the straight leg is clear, else a climb over the site, else
  // (with a map) a path through known-free space. `ok` false when none is clear.
  std::vector<scenes::Waypoint> Connect(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        bool* ok) const {
    return SafeConnect(a, b, ok);
  }

 private:
  void BuildCandidates();
  // The take-off point: the options' home, checked, or the first ground point
  // at the mesh's corners (with a map, walked in towards the centre) whose
  // column is clear and seen empty. Throws with a hint when there is none.
  void ChooseHome();
  // The climb above the exempt column keeps the margin; the budget affords
  // one photo and the way back.
  void CheckClimbAndBudget() const;
  double GroundBelow(const Eigen::Vector2d& xy) const;  // ground height under xy
  // Where the take-off column's exemption from the margin ends above home.
  double TakeOffColumnHeight() const;
  bool ColumnClear(const Eigen::Vector3d& h) const;  // nothing of the mesh above h
  bool FreeColumn(const Eigen::Vector3d& h) const;   // the map's column above h free
  bool TakeOffOk(const Eigen::Vector3d& h) const;
  // Clearance from the mesh and, with a map, from its obstacle voxels.
  bool ClearAt(const Eigen::Vector3d& p, double radius) const;
  bool ClearLeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                double step) const;
  // ClearLeg at the margin, as a callable.
  std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)> ClearLegAtMargin() const;
  std::vector<scenes::Waypoint> SafeConnect(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                            bool* ok) const;
  // With a map, when neither the straight leg nor the climb over the site
  // is clear: a shortest path through known-free space (A*), shortened by
  // line of sight. `ok` false when there is none.
  std::vector<scenes::Waypoint> TransitThroughFreeSpace(const Eigen::Vector3d& a,
                                                        const Eigen::Vector3d& b, bool* ok) const;
  scenes::FlightPlan WithTransit(const scenes::FlightPlan& pattern, bool* ok) const;
  // A baseline's photos that keep the margin from the mesh and the map's
  // obstacles; the others are left out, as interval shooting skips them.
  std::vector<scenes::Waypoint> ClearPhotos(const std::vector<scenes::Waypoint>& waypoints) const;
  // An orbit of rings of `photos_per_ring` photos, its photos within the
  // margin left out, each ring flown as an arc that starts after its widest
  // broken leg (so a careful pilot's "C" round air the first flight never
  // saw, not a detour), and each ring from the end nearer the last one's.
  scenes::FlightPlan OrbitAroundGaps(const scenes::FlightPlan& pattern, int photos_per_ring) const;
  // PlanOptimized's stages, in order: each position's greedy reward; the
  // roadmap of clear legs; the orienteering problem over the best-rewarded
  // reachable positions; after the ILP, orientations chosen again over its
  // tour, the exact-gain local search, the tour expanded into waypoints, and
  // the budget the ILP's worst-case strip costs left over spent by the fill.
  struct Roadmap;
  struct TourProblem;
  std::vector<double> GreedyRewards(PlannerSummary* s) const;
  Roadmap BuildRoadmap() const;
  TourProblem MakeTourProblem(const Roadmap& roadmap, const std::vector<double>& reward) const;
  std::vector<int> ReselectOrientations(const TourProblem& tp, const std::vector<int>& tour) const;
  void ImproveTour(const TourProblem& tp, const OrienteeringProblem& problem,
                   std::vector<int>* tour, std::vector<int>* orientation, PlannerSummary* s) const;
  scenes::FlightPlan ExpandTour(const Roadmap& roadmap, const TourProblem& tp,
                                const std::vector<int>& tour,
                                const std::vector<int>& orientation) const;
  scenes::FlightPlan SpendLeftoverBudget(const Roadmap& roadmap, const TourProblem& tp,
                                         scenes::FlightPlan plan, std::vector<int>* tour,
                                         std::vector<int>* orientation, PlannerSummary* s) const;
  void FinishSummary(const scenes::FlightPlan& plan, PlannerSummary* summary);
  // The common end of a fitted baseline: refuse when nothing fitted, else
  // summarise and verify it.
  scenes::FlightPlan FinishBaseline(scenes::FlightPlan best, bool fitted, const std::string& kind,
                                    PlannerSummary* s);

  scenes::Mesh mesh_;
  PlannerOptions options_;
  scenes::Camera camera_;
  ProgressCallback progress_;
  std::unique_ptr<scenes::RayCaster> caster_;
  std::unique_ptr<scenes::MeshDistance> distance_;
  double padding_mean_m_ = 0;  // mean of the mesh-error padding over triangles
  std::unique_ptr<FreeSpaceClearance> free_space_;
  std::unique_ptr<CoverageModel> model_;
  Eigen::Vector3d home_;
  Eigen::Vector3d bounds_lo_, bounds_hi_;  // the mesh's
  double ground_z_ = 0;
  double climb_m_ = 0;  // height of the first take-off column node above home
  std::vector<CandidatePosition> candidates_;
  bool candidates_built_ = false;
  double reachable_max_ = -1;
  std::map<std::string, double> setup_seconds_;
};

// "8.1 m x 3.2 m"-style check of a mesh's size: throws BadInputError when the
// largest extent suggests millimetres (> 5 km) or kilometres (< 1 m), unless
// `allow`; returns a warning line (or "") otherwise.
std::string CheckMeshUnits(const scenes::Mesh& mesh, bool allow);

}  // namespace aeroscan::planner
