#include "planner/planner_options.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::planner {

void PlannerOptions::Check() const {
  const OptionCheck check("PlannerOptions");
  if (camera.width > 0)
    camera.Check("PlannerOptions::camera");
  else
    ResolvedCamera();  // throws for an unknown preset
  check.Require(budget_s >= 0 && budget_s <= 36000, "budget_s", budget_s, "0 <= budget_s <= 36000");
  check.Require(budget_m >= 0 && std::isfinite(budget_m), "budget_m", budget_m,
                "budget_m >= 0, finite");
  check.Require(budget_s > 0 || budget_m > 0, "budget_s", budget_s, "budget_s > 0 or budget_m > 0");
  check.Require(cruise_speed_mps > 0 && cruise_speed_mps <= 30, "cruise_speed_mps",
                cruise_speed_mps, "0 < cruise_speed_mps <= 30");
  check.Require(hover_time_s >= 0 && hover_time_s <= 60, "hover_time_s", hover_time_s,
                "0 <= hover_time_s <= 60");
  check.Require(!home.hasNaN() || home.array().isNaN().all(), "home.x", home.x(),
                "all three coordinates finite, or all NaN (automatic)");
  check.Require(home.hasNaN() || home.allFinite(), "home.x", home.x(), "finite");
  check.Require(margin_m > 0 && margin_m <= 100, "margin_m", margin_m, "0 < margin_m <= 100");
  check.Require(std::isfinite(free_space_allowance_m) && free_space_allowance_m <= 100,
                "free_space_allowance_m", free_space_allowance_m,
                "must be <= 100 m (< 0: one voxel diagonal of the map)");
  check.Require(std::isfinite(alt_min_m) && alt_min_m >= 0, "alt_min_m", alt_min_m,
                "alt_min_m >= 0");
  check.Require(
      alt_max_m > alt_min_m && alt_max_m <= 10000, "alt_max_m", alt_max_m,
      "alt_min_m < alt_max_m <= 10000 (alt_min_m = " + FormatOptionValue(alt_min_m) + ")");
  check.Require(geofence.empty() || geofence.size() >= 3, "geofence.size()",
                double(geofence.size()), "empty or >= 3 corners");
  for (size_t i = 0; i < geofence.size(); ++i) {
    check.Require(geofence[i].allFinite(), "geofence[" + std::to_string(i) + "].x", geofence[i].x(),
                  "finite");
  }
  check.Require(gimbal_pitch_min_deg >= -90 && gimbal_pitch_min_deg < gimbal_pitch_max_deg,
                "gimbal_pitch_min_deg", gimbal_pitch_min_deg, "-90 <= min < gimbal_pitch_max_deg");
  check.Require(gimbal_pitch_max_deg <= 30, "gimbal_pitch_max_deg", gimbal_pitch_max_deg, "<= 30");
  check.Require(min_distance_m > 0 && std::isfinite(min_distance_m), "min_distance_m",
                min_distance_m, "min_distance_m > 0");
  check.Require(target_gsd_m >= 0 && target_gsd_m < 1, "target_gsd_m", target_gsd_m,
                "0 <= target_gsd_m < 1 (metres per pixel)");
  check.Require(ResolvedMaxDistance() > min_distance_m && ResolvedMaxDistance() <= 5000,
                target_gsd_m > 0 ? "target_gsd_m" : "max_distance_m",
                target_gsd_m > 0 ? target_gsd_m : max_distance_m,
                "min_distance_m < max distance <= 5000 m");
  check.Require(max_incidence_deg > 0 && max_incidence_deg < 90, "max_incidence_deg",
                max_incidence_deg, "0 < max_incidence_deg < 90");
  check.Require(sample_count >= 100 && sample_count <= 500000, "sample_count", sample_count,
                "100 <= sample_count <= 500000");
  check.Require(hemisphere_bins >= 8 && hemisphere_bins <= 64, "hemisphere_bins", hemisphere_bins,
                "8 <= hemisphere_bins <= 64");
  check.Require(views_per_bin == 1 || views_per_bin == 2, "views_per_bin", views_per_bin, "1 or 2");
  check.Require(views_per_bin == 1 || hemisphere_bins <= 32, "hemisphere_bins", hemisphere_bins,
                "at most 32 when views_per_bin = 2 (the second view's bits use the upper half)");
  check.Require(bin_radius_deg > 0 && bin_radius_deg < 90, "bin_radius_deg", bin_radius_deg,
                "0 < bin_radius_deg < 90");
  check.Require(strip_photos == 1 || (strip_photos >= 3 && strip_photos <= 5), "strip_photos",
                strip_photos, "1, 3, 4 or 5");
  check.Require(sample_bin_cap >= 0 && sample_bin_cap <= 64, "sample_bin_cap", sample_bin_cap,
                "0 <= sample_bin_cap <= 64");
  check.Require(strip_angle_deg >= 2 && strip_angle_deg <= 30, "strip_angle_deg", strip_angle_deg,
                "2 <= strip_angle_deg <= 30");
  check.Require(std::isnan(ground_z_m) || std::isfinite(ground_z_m), "ground_z_m", ground_z_m,
                "finite or NaN");
  check.Require(candidate_count >= 10 && candidate_count <= 100000, "candidate_count",
                candidate_count, "10 <= candidate_count <= 100000");
  check.Require(orientations_per_position >= 1 && orientations_per_position <= 14,
                "orientations_per_position", orientations_per_position, "1 <= value <= 14");
  check.Require(ilp_time_limit_s > 0 && ilp_time_limit_s <= 3600, "ilp_time_limit_s",
                ilp_time_limit_s, "0 < ilp_time_limit_s <= 3600");
  check.Require(ilp_relative_gap >= 0 && ilp_relative_gap < 1, "ilp_relative_gap", ilp_relative_gap,
                "0 <= ilp_relative_gap < 1");
  check.Require(ilp_max_nodes >= 1 && ilp_max_nodes <= 5000, "ilp_max_nodes", ilp_max_nodes,
                "1 <= ilp_max_nodes <= 5000");
  check.Require(ilp_neighbors >= 2 && ilp_neighbors <= 200, "ilp_neighbors", ilp_neighbors,
                "2 <= ilp_neighbors <= 200");
  check.Require(roadmap_neighbors >= 4 && roadmap_neighbors <= 100, "roadmap_neighbors",
                roadmap_neighbors, "4 <= roadmap_neighbors <= 100");
}

scenes::Camera PlannerOptions::ResolvedCamera() const {
  return camera.width > 0 ? camera : scenes::CameraPreset(camera_preset);
}

double PlannerOptions::ResolvedMaxDistance() const {
  return target_gsd_m > 0 ? target_gsd_m * ResolvedCamera().fx : max_distance_m;
}

double PlannerOptions::ResolvedFreeSpaceAllowance(double map_resolution_m) const {
  return free_space_allowance_m >= 0 ? free_space_allowance_m : std::sqrt(3.0) * map_resolution_m;
}

bool InsideGeofence(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p) {
  if (polygon.empty()) return true;
  bool inside = false;
  for (size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

PlannerOptions PlannerOptionsFromJson(const std::string& json_text, const std::string& source,
                                      const PlannerOptions& defaults) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const std::exception& e) {
    throw BadInputError(source + ": not valid JSON: " + e.what());
  }
  if (!j.is_object()) throw BadInputError(source + ": expected a JSON object of planner options");
  PlannerOptions o = defaults;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    const nlohmann::json& v = it.value();
    try {
      if (k == "camera_preset")
        o.camera_preset = v.get<std::string>();
      else if (k == "budget_s")
        o.budget_s = v.get<double>();
      else if (k == "budget_m")
        o.budget_m = v.get<double>();
      else if (k == "cruise_speed_mps")
        o.cruise_speed_mps = v.get<double>();
      else if (k == "hover_time_s")
        o.hover_time_s = v.get<double>();
      else if (k == "home")
        o.home =
            Eigen::Vector3d(v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>());
      else if (k == "margin_m")
        o.margin_m = v.get<double>();
      else if (k == "alt_min_m")
        o.alt_min_m = v.get<double>();
      else if (k == "alt_max_m")
        o.alt_max_m = v.get<double>();
      else if (k == "geofence") {
        o.geofence.clear();
        for (const auto& c : v)
          o.geofence.emplace_back(c.at(0).get<double>(), c.at(1).get<double>());
      } else if (k == "gimbal_pitch_min_deg")
        o.gimbal_pitch_min_deg = v.get<double>();
      else if (k == "gimbal_pitch_max_deg")
        o.gimbal_pitch_max_deg = v.get<double>();
      else if (k == "min_distance_m")
        o.min_distance_m = v.get<double>();
      else if (k == "max_distance_m")
        o.max_distance_m = v.get<double>();
      else if (k == "target_gsd_m")
        o.target_gsd_m = v.get<double>();
      else if (k == "max_incidence_deg")
        o.max_incidence_deg = v.get<double>();
      else if (k == "sample_count")
        o.sample_count = v.get<int>();
      else if (k == "hemisphere_bins")
        o.hemisphere_bins = v.get<int>();
      else if (k == "views_per_bin")
        o.views_per_bin = v.get<int>();
      else if (k == "bin_radius_deg")
        o.bin_radius_deg = v.get<double>();
      else if (k == "sample_bin_cap")
        o.sample_bin_cap = v.get<int>();
      else if (k == "strip_photos")
        o.strip_photos = v.get<int>();
      else if (k == "strip_angle_deg")
        o.strip_angle_deg = v.get<double>();
      else if (k == "ground_z_m")
        o.ground_z_m = v.is_null() ? NAN : v.get<double>();
      else if (k == "candidate_count")
        o.candidate_count = v.get<int>();
      else if (k == "orientations_per_position")
        o.orientations_per_position = v.get<int>();
      else if (k == "ilp_time_limit_s")
        o.ilp_time_limit_s = v.get<double>();
      else if (k == "ilp_relative_gap")
        o.ilp_relative_gap = v.get<double>();
      else if (k == "ilp_max_nodes")
        o.ilp_max_nodes = v.get<int>();
      else if (k == "ilp_neighbors")
        o.ilp_neighbors = v.get<int>();
      else if (k == "roadmap_neighbors")
        o.roadmap_neighbors = v.get<int>();
      else if (k == "threads")
        o.threads = v.get<int>();
      else if (k == "seed")
        o.seed = v.get<std::uint32_t>();
      else if (k == "allow_units")
        o.allow_units = v.get<bool>();
      else if (k == "pad_by_mesh_error")
        o.pad_by_mesh_error = v.get<bool>();
      else if (k == "free_space_allowance_m")
        o.free_space_allowance_m = v.get<double>();
      else
        throw BadInputError(source + ": unknown planner option '" + k + "'");
    } catch (const nlohmann::json::exception& e) {
      throw BadInputError(source + ": option '" + k + "' has the wrong type: " + e.what());
    }
  }
  return o;
}

std::string PlannerOptionsToJson(const PlannerOptions& o) {
  nlohmann::json j;
  j["camera_preset"] = o.camera_preset;
  j["budget_s"] = o.budget_s;
  j["budget_m"] = o.budget_m;
  j["cruise_speed_mps"] = o.cruise_speed_mps;
  j["hover_time_s"] = o.hover_time_s;
  if (o.home.allFinite()) j["home"] = {o.home.x(), o.home.y(), o.home.z()};
  j["margin_m"] = o.margin_m;
  j["pad_by_mesh_error"] = o.pad_by_mesh_error;
  j["free_space_allowance_m"] = o.free_space_allowance_m;
  j["alt_min_m"] = o.alt_min_m;
  j["alt_max_m"] = o.alt_max_m;
  j["geofence"] = nlohmann::json::array();
  for (const auto& c : o.geofence) j["geofence"].push_back({c.x(), c.y()});
  j["gimbal_pitch_min_deg"] = o.gimbal_pitch_min_deg;
  j["gimbal_pitch_max_deg"] = o.gimbal_pitch_max_deg;
  j["min_distance_m"] = o.min_distance_m;
  j["max_distance_m"] = o.max_distance_m;
  j["target_gsd_m"] = o.target_gsd_m;
  j["max_incidence_deg"] = o.max_incidence_deg;
  j["sample_count"] = o.sample_count;
  j["hemisphere_bins"] = o.hemisphere_bins;
  j["views_per_bin"] = o.views_per_bin;
  j["bin_radius_deg"] = o.bin_radius_deg;
  j["sample_bin_cap"] = o.sample_bin_cap;
  j["strip_photos"] = o.strip_photos;
  j["strip_angle_deg"] = o.strip_angle_deg;
  if (std::isfinite(o.ground_z_m)) j["ground_z_m"] = o.ground_z_m;
  j["candidate_count"] = o.candidate_count;
  j["orientations_per_position"] = o.orientations_per_position;
  j["ilp_time_limit_s"] = o.ilp_time_limit_s;
  j["ilp_relative_gap"] = o.ilp_relative_gap;
  j["ilp_max_nodes"] = o.ilp_max_nodes;
  j["ilp_neighbors"] = o.ilp_neighbors;
  j["roadmap_neighbors"] = o.roadmap_neighbors;
  j["threads"] = o.threads;
  j["seed"] = o.seed;
  j["allow_units"] = o.allow_units;
  return j.dump(2);
}

}  // namespace aeroscan::planner
