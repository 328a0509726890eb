// Options of the coverage planner (Roberts et al., "Submodular Trajectory
// Optimization for Aerial 3D Scanning", ICCV 2017), one struct for the whole
// pipeline: surface samples, candidate views, the coverage model, greedy
// orientation selection, the orienteering ILP and the baselines. The CLI and
// planner.json map onto these fields one to one (see PlannerOptionsFromJson).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "scenes/camera.h"

namespace aeroscan::planner {

struct PlannerOptions {
  // --- camera ---------------------------------------------------------------
  // Preset name (scenes::CameraPreset) used when `camera.width` is 0.
  std::string camera_preset = "p4pro";
  // Explicit intrinsics; width 0 = take the preset.
  scenes::Camera camera;

  // --- budget -----------------------------------------------------------------
  // Flight time budget, seconds, (0, 36000]; 0 = use budget_m only.
  double budget_s = 600;
  // Path length budget, metres, >= 0; 0 = none. At least one budget is set.
  double budget_m = 0;
  double cruise_speed_mps = 5;  // (0, 30]
  double hover_time_s = 2;      // per photo, [0, 60]

  // --- safety and limits ----------------------------------------------------------
  // Take-off and landing point, ENU metres. NaN = automatic: the ground point
  // at the south-west corner of the mesh's bounds, inset by 2 margins.
  Eigen::Vector3d home = Eigen::Vector3d::Constant(NAN);
  // Minimum distance from any triangle along the whole path, metres, (0, 100].
  double margin_m = 5;
  // When the mesh carries its own error per vertex (error_m, as `coarse`
  // writes it), each triangle keeps margin_m plus the largest error of its
  // corners: where the mesh may be a metre off, the plan stays a metre
  // further away.
  bool pad_by_mesh_error = true;
  // With a free-space map: how far the true surface may lie inside air the
  // map calls free, metres; the plan keeps margin_m plus this from every
  // occupied or unknown voxel. A surface inside a free voxel (a ray crossed
  // its corner, or a depth overshot the surface) lies within a voxel
  // diagonal of the obstacle voxel behind it. < 0 = one voxel diagonal of
  // the map (sqrt(3) x its resolution); 0 = the voxels as they are.
  double free_space_allowance_m = -1;
  // Flight altitude limits, metres above take-off (home z), alt_min < alt_max.
  // Only the vertical take-off and landing column is below alt_min.
  double alt_min_m = 10;
  double alt_max_m = 120;
  // Optional geofence: a simple polygon in ENU x,y (>= 3 corners), or empty.
  std::vector<Eigen::Vector2d> geofence;
  // Gimbal pitch range, degrees, -90 (down) <= min < max <= 30.
  double gimbal_pitch_min_deg = -90;
  double gimbal_pitch_max_deg = 0;

  // --- capture ------------------------------------------------------------------
  // A view sees a sample between these distances, metres. 0 < min < max.
  double min_distance_m = 2;
  double max_distance_m = 100;
  // Alternative to max_distance_m: target ground sampling distance in metres
  // per pixel (0 = unused); max distance = gsd * fx.
  double target_gsd_m = 0;
  // Largest angle between a sample's normal and the direction to the camera,
  // degrees, (0, 90). 70: steeper views give little usable texture.
  double max_incidence_deg = 70;

  // --- coverage model -----------------------------------------------------------
  int sample_count = 20000;  // surface samples, [100, 500000]
  // Direction bins per sample hemisphere, [8, 64] (one 64-bit word per sample).
  int hemisphere_bins = 64;
  // A view covers the bins within this angle of its direction, degrees,
  // (0, 90). 25: about 10 of 64 bins, so full credit needs several views
  // from different sides, as multi-view stereo does.
  double bin_radius_deg = 25;
  // Photos a bin needs to count fully, 1 or 2. 1: Roberts et al.'s
  // coverage. 2: a first photo from a direction counts half and a second
  // the other half, so the objective rewards the overlapping views that
  // multi-view stereo matches (still monotone and submodular: a sum of
  // min(count, 2)). 2 needs hemisphere_bins <= 32.
  int views_per_bin = 1;
  // Covered bits a sample counts at most, [0, 64]; 0 = all (Roberts et
  // al.'s f). Recall asks that each sample be reconstructed once, not seen
  // from every direction: with a cap of about two views' bins, a sample
  // seen from two sides is done and the next view earns more on samples no
  // one has seen (still monotone submodular: a capped coverage function).
  int sample_bin_cap = 0;
  // Ground level, metres ENU; NaN = the lowest vertex of the mesh. Samples
  // below ground - 0.5 m are dropped (buried faces).
  double ground_z_m = NAN;

  // --- stereo strips ----------------------------------------------------------
  // Photos per candidate view, 1, 3, 4 or 5. 3 and more: a view is a short
  // horizontal strip of photos with one attitude, evenly spaced across the
  // look direction, and it covers only the samples that three neighbouring
  // photos of it all see. Multi-view stereo gives a pixel a depth only where a
  // reference photo and two source photos agree, so a strip is the smallest
  // unit that reconstructs on its own; single views scattered over the
  // scene are credited by coverage but left without stereo partners.
  int strip_photos = 1;
  // Triangulation angle between neighbouring photos of a strip at the
  // view's median sample distance, degrees, [2, 30]. 8: the outer pair then
  // spans 16 degrees, both inside multi-view stereo's 3-45 degree window
  // and near its preferred 15 (reconstruction::ViewSelectionOptions).
  double strip_angle_deg = 8;

  // --- candidates -------------------------------------------------------------
  int candidate_count = 2000;  // positions, [10, 100000]
  // Orientations per position, [1, 14]: up to 9 aimed at visible samples,
  // then nadir and four -60 degree obliques when more are allowed.
  int orientations_per_position = 14;

  // --- orienteering ILP ----------------------------------------------------------
  double ilp_time_limit_s = 15;    // CBC wall time over all rounds, (0, 3600]
  double ilp_relative_gap = 0.05;  // stop when (bound - best) / bound below, [0, 1)
  // Positions with the highest rewards in the ILP (and the local search), [1, 5000].
  int ilp_max_nodes = 800;
  int ilp_neighbors = 10;      // k of the sparse k-NN graph in the metric closure, [2, 200]
  int roadmap_neighbors = 12;  // k of the collision-checked roadmap, [4, 100]

  // --- misc -----------------------------------------------------------------------
  int threads = 0;  // <= 0: all cores
  std::uint32_t seed = 1;
  // Accept a mesh whose size suggests kilometres or millimetres.
  bool allow_units = false;

  // Throws BadInputError "PlannerOptions::x = v: rule" (base/option_check.h).
  void Check() const;
  // The camera in use (preset or explicit).
  scenes::Camera ResolvedCamera() const;
  // max_distance_m, or target_gsd_m * fx when set.
  double ResolvedMaxDistance() const;
  // free_space_allowance_m, or one voxel diagonal of a map of this
  // resolution when it is negative.
  double ResolvedFreeSpaceAllowance(double map_resolution_m) const;
};

// planner.json: the same field names as the struct; unknown keys are refused.
PlannerOptions PlannerOptionsFromJson(const std::string& json_text, const std::string& source,
                                      const PlannerOptions& defaults = PlannerOptions());
std::string PlannerOptionsToJson(const PlannerOptions& options);

// True when (x, y) lies inside the polygon (even-odd rule); an empty polygon
// contains everything.
bool InsideGeofence(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p);

}  // namespace aeroscan::planner
