// aeroscan plan | verify | coverage: the coverage planner (Roberts et al.,
// ICCV 2017) and its baselines, the plan verifier, and the coverage of any plan.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "apps/cli_common.h"
#include "apps/plan_report.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/mission_format.h"
#include "planner/plan_verifier.h"
#include "planner/planner.h"
#include "planner/planner_options.h"
#include "planner/reconstructability.h"
#include "scenes/flight_plan.h"
#include "scenes/free_space.h"
#include "scenes/mesh_distance.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::apps {
namespace {

// Options shared by the three commands; a flag given on the command line
// overrides --config, which overrides the defaults.
struct CommonArgs {
  std::string mesh;
  unsigned seed = 1;
  std::string config;
  double margin_m = 5, alt_min_m = 10, alt_max_m = 120;
  int threads = 0;
  bool allow_units = false;
  bool no_mesh_error = false;
  double free_space_allowance_m = -1;
  CLI::Option* margin_opt = nullptr;
  CLI::Option* allowance_opt = nullptr;
  CLI::Option* alt_min_opt = nullptr;
  CLI::Option* alt_max_opt = nullptr;
  CLI::Option* threads_opt = nullptr;
};

void AddCommon(CLI::App* cmd, CommonArgs& a) {
  cmd->add_option("--mesh", a.mesh, "mesh file, or a scene preset (block, tower)")->required();
  cmd->add_option("--seed", a.seed, "seed of a preset scene")->capture_default_str();
  cmd->add_option("--config", a.config, "planner.json: PlannerOptions fields by name");
  a.margin_opt = cmd->add_option("--margin", a.margin_m, "safety margin from the mesh, metres")
                     ->capture_default_str();
  a.alt_min_opt =
      cmd->add_option("--alt-min", a.alt_min_m, "lowest altitude above take-off, metres")
          ->capture_default_str();
  a.alt_max_opt =
      cmd->add_option("--alt-max", a.alt_max_m, "highest altitude above take-off, metres")
          ->capture_default_str();
  a.threads_opt =
      cmd->add_option("--threads", a.threads, "threads (0 = all cores)")->capture_default_str();
  cmd->add_flag("--allow-units", a.allow_units, "plan on a mesh whose size suggests km or mm");
  cmd->add_flag("--no-mesh-error", a.no_mesh_error,
                "keep the margin from the mesh's surface alone, without adding the error_m per "
                "vertex that `coarse` writes into its mesh");
  a.allowance_opt = cmd->add_option(
      "--free-space-allowance", a.free_space_allowance_m,
      "with --free-space: metres kept beyond the margin from the map's occupied and unknown "
      "voxels, for surface inside voxels the map calls free (default: one voxel diagonal; 0: "
      "none)");
}

planner::PlannerOptions OptionsFrom(const CommonArgs& a) {
  planner::PlannerOptions o;
  if (!a.config.empty()) o = planner::PlannerOptionsFromJson(ReadText(a.config), a.config);
  if (a.margin_opt->count()) o.margin_m = a.margin_m;
  if (a.alt_min_opt->count()) o.alt_min_m = a.alt_min_m;
  if (a.alt_max_opt->count()) o.alt_max_m = a.alt_max_m;
  if (a.threads_opt->count()) o.threads = a.threads;
  if (a.allow_units) o.allow_units = true;
  if (a.no_mesh_error) o.pad_by_mesh_error = false;
  if (a.allowance_opt->count()) o.free_space_allowance_m = a.free_space_allowance_m;
  return o;
}

struct PlanArgs {
  CommonArgs common;
  std::string strategy = "optimized";
  double budget_s = 600, budget_m = 0, speed = 5, hover = 2;
  std::string home, camera = "p4pro";
  int samples = 0, candidates = 0;
  double ilp_time = 0;
  std::string output, report;
  std::string free_space;  // the first flight's OctoMap .bt
  CLI::Option *budget_opt = nullptr, *budget_m_opt = nullptr, *speed_opt = nullptr,
              *hover_opt = nullptr, *camera_opt = nullptr;
};

void RunPlan(const PlanArgs& a) {
  planner::PlannerOptions o = OptionsFrom(a.common);
  if (a.budget_opt->count() || a.common.config.empty()) o.budget_s = a.budget_s;
  if (a.budget_m_opt->count()) o.budget_m = a.budget_m;
  if (a.speed_opt->count()) o.cruise_speed_mps = a.speed;
  if (a.hover_opt->count()) o.hover_time_s = a.hover;
  if (a.camera_opt->count()) o.camera_preset = a.camera;
  if (!a.home.empty()) o.home = ParseVector3(a.home, "--home");
  if (a.samples > 0) o.sample_count = a.samples;
  if (a.candidates > 0) o.candidate_count = a.candidates;
  if (a.ilp_time > 0) o.ilp_time_limit_s = a.ilp_time;
  o.Check();
  const scenes::Scene scene = scenes::LoadOrGenerateScene(a.common.mesh, a.common.seed);
  const std::string units = planner::CheckMeshUnits(scene.mesh, o.allow_units);
  if (!units.empty()) std::fprintf(stderr, "aeroscan: warning: %s\n", units.c_str());
  std::optional<scenes::FreeSpaceMap> free_space;
  if (!a.free_space.empty()) free_space = scenes::FreeSpaceMap::Read(a.free_space);
  std::unique_ptr<planner::Planner> planner_ptr;
  try {
    planner_ptr = std::make_unique<planner::Planner>(scene.mesh, o, ProgressBar(),
                                                     free_space ? &*free_space : nullptr);
  } catch (const BadInputError& e) {
    const std::string what = e.what();
    if (what.rfind("the free-space map", 0) == 0) throw BadInputError(a.free_space + ": " + what);
    throw;
  }
  planner::Planner& p = *planner_ptr;
  planner::PlannerSummary summary;
  scenes::FlightPlan plan = p.Plan(a.strategy, &summary);
  plan.georeference = scene.georeference;
  std::printf("%s", summary.BriefReport().c_str());
  if (!summary.verify.safe()) {
    throw Error("the " + a.strategy + " plan failed verification; not written");
  }
  scenes::WriteFlightPlan(plan, a.output);
  if (!a.report.empty()) WritePlanReport(p, plan, summary, a.report);
  std::printf("wrote %s%s%s\n", a.output.c_str(), a.report.empty() ? "" : ", report in ",
              a.report.c_str());
}

// plan.json, or any mission file drone_io reads (QGroundControl, MAVLink,
// Litchi, DJI KMZ, KML, GeoJSON), expressed in the scene's ENU frame.
scenes::FlightPlan ReadAnyPlan(const std::string& path, const scenes::Scene& scene) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".json") return scenes::ReadFlightPlan(path);
  drone_io::ImportOptions options;
  options.georeference = scene.georeference;
  const drone_io::ImportedMission mission = drone_io::ImportMission(path, options);
  for (const auto& note : mission.notes)
    std::fprintf(stderr, "note: %s: %s\n", path.c_str(), note.c_str());
  return mission.plan;
}

struct VerifyArgs {
  CommonArgs common;
  std::string plan;
  std::string free_space;
};

void RunVerify(const VerifyArgs& a) {
  const planner::PlannerOptions o = OptionsFrom(a.common);
  scenes::Scene scene = scenes::LoadOrGenerateScene(a.common.mesh, a.common.seed);
  const scenes::FlightPlan plan = ReadAnyPlan(a.plan, scene);
  scenes::ValidateMesh(scene.mesh, a.common.mesh);
  planner::CheckMeshUnits(scene.mesh, o.allow_units);
  double mean_padding_m = 0;
  const std::unique_ptr<scenes::MeshDistance> distance =
      planner::MarginDistance(scene.mesh, o, &mean_padding_m);
  planner::VerifierOptions v;
  v.margin_m = o.margin_m;
  v.alt_min_m = o.alt_min_m;
  v.alt_max_m = o.alt_max_m;
  v.geofence = o.geofence;
  std::unique_ptr<planner::FreeSpaceClearance> clearance;
  if (!a.free_space.empty()) {
    // Where the plan flies and the mesh stands, from below the ground to
    // above the highest waypoint.
    Eigen::Vector3d lo = scene.mesh.BoundsMin().cwiseMin(plan.home),
                    hi = scene.mesh.BoundsMax().cwiseMax(plan.home);
    for (const auto& w : plan.waypoints) {
      lo = lo.cwiseMin(w.position);
      hi = hi.cwiseMax(w.position);
    }
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(2 * o.margin_m);
    try {
      const scenes::FreeSpaceMap map = scenes::FreeSpaceMap::Read(a.free_space);
      clearance = std::make_unique<planner::FreeSpaceClearance>(
          map, lo - pad, hi + pad, scene.mesh.BoundsMax().z(), o.margin_m,
          o.ResolvedFreeSpaceAllowance(map.resolution()), o.threads);
    } catch (const BadInputError& e) {
      const std::string what = e.what();
      throw BadInputError(what.rfind(a.free_space, 0) == 0 ? what : a.free_space + ": " + what);
    }
  }
  const planner::VerifyReport report = planner::VerifyPlan(plan, *distance, v, clearance.get());
  std::printf("%s: %s", a.plan.c_str(), report.BriefReport().c_str());
  if (distance->max_padding_m() > 0)
    std::printf(
        "  (the margin padded per triangle by the mesh's error_m: mean %.2f m, largest %.2f m; "
        "--no-mesh-error checks the surface alone)\n",
        mean_padding_m, distance->max_padding_m());
  if (!clearance)
    std::printf(
        "  (checked against the mesh only: --free-space FILE.bt adds the first flight's map)\n");
  else if (clearance->allowance_m() > 0)
    std::printf(
        "  (the margin kept %.2f m beyond the map's occupied and unknown voxels; "
        "--free-space-allowance 0 checks the voxels as they are)\n",
        clearance->allowance_m());
  std::fflush(stdout);
  if (!report.safe()) std::exit(3);
}

struct CoverageArgs {
  CommonArgs common;
  std::string plan, json;
};

void RunCoverage(const CoverageArgs& a) {
  planner::PlannerOptions o = OptionsFrom(a.common);
  const scenes::Scene scene = scenes::LoadOrGenerateScene(a.common.mesh, a.common.seed);
  const scenes::FlightPlan plan = ReadAnyPlan(a.plan, scene);
  o.home = plan.home;
  if (plan.camera.width > 0) o.camera = plan.camera;
  o.budget_s = 36000;  // the budget plays no part in the coverage
  o.budget_m = 0;
  planner::Planner p(scene.mesh, o, ProgressBar());
  const double f = p.Coverage(plan);
  const double reachable = p.ReachableMaximum();
  const double share = reachable > 0 ? f / reachable : 0;
  std::printf(
      "%s: coverage %.2f m2, %.1f %% of the reachable maximum %.2f m2 (%d photos, %d samples, %d "
      "candidates)\n",
      a.plan.c_str(), f, 100 * share, reachable, plan.CaptureCount(), p.model().sample_count(),
      static_cast<int>(p.Candidates().size()));
  if (!a.json.empty()) {
    nlohmann::json j;
    j["coverage"] = f;
    j["reachable_max"] = reachable;
    j["share_of_reachable"] = share;
    j["photo_count"] = plan.CaptureCount();
    j["sample_count"] = p.model().sample_count();
    j["unit"] = "m2";
    WriteFileAtomically(a.json, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  }
}

struct PredictArgs {
  CommonArgs common;
  std::vector<std::string> plans;
  int samples = 20000;
  planner::ReconstructabilityOptions model;
  std::string json;
  std::string samples_csv;
};

// Predicted recall of each plan over the surface any of them sees, as the
// demo reports it; the model's constants are options so that it can be
// calibrated against flown and reconstructed plans.
void RunPredict(const PredictArgs& a) {
  a.model.Check();
  planner::PlannerOptions o = OptionsFrom(a.common);
  const scenes::Scene scene = scenes::LoadOrGenerateScene(a.common.mesh, a.common.seed);
  std::vector<std::vector<scenes::Pose>> sets;
  std::vector<int> photos;
  for (const std::string& path : a.plans) {
    const scenes::FlightPlan plan = ReadAnyPlan(path, scene);
    // The planner's own take-off point, not the plan's: the prediction does
    // not depend on it, and a plan's home need not suit another mesh of the
    // site (the true scene's ground may lie above the coarse mesh's).
    if (sets.empty() && plan.camera.width > 0) o.camera = plan.camera;
    sets.emplace_back();
    for (const auto& w : plan.waypoints)
      if (w.capture) sets.back().push_back(w.CameraPose());
    photos.push_back(static_cast<int>(sets.back().size()));
  }
  o.budget_s = 36000;  // the budget plays no part in the prediction
  o.budget_m = 0;
  o.sample_count = a.samples;
  o.Check();
  planner::Planner p(scene.mesh, o, ProgressBar());
  const std::vector<planner::SamplePrediction> each =
      planner::PredictSampleSets(p.model(), sets, a.model);
  const std::vector<double> recall = planner::RecallOverAnySeen(each);
  nlohmann::json j = nlohmann::json::array();
  for (size_t i = 0; i < a.plans.size(); ++i) {
    std::printf("%s: predicted recall %.3f (%d photos)\n", a.plans[i].c_str(), recall[i],
                photos[i]);
    j.push_back({{"plan", a.plans[i]}, {"predicted_recall", recall[i]}, {"photos", photos[i]}});
  }
  if (!a.json.empty())
    WriteFileAtomically(a.json, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
  if (!a.samples_csv.empty()) {
    // Where each flight is predicted to fail: one row per surface sample
    // (CloudCompare and GIS tools read it as a point cloud).
    WriteFileAtomically(a.samples_csv, [&](std::ostream& out) {
      out << "x,y,z,nx,ny,nz";
      for (size_t k = 0; k < sets.size(); ++k) out << ",seen_" << k << ",p_" << k;
      out << "\n";
      const auto& samples = p.model().samples();
      char line[64];
      for (size_t s = 0; s < samples.size(); ++s) {
        const auto& x = samples[s];
        std::snprintf(line, sizeof line, "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", x.position.x(),
                      x.position.y(), x.position.z(), x.normal.x(), x.normal.y(), x.normal.z());
        out << line;
        for (const auto& e : each) {
          std::snprintf(line, sizeof line, ",%d,%.4f", e.seen[s] ? 1 : 0, e.probability[s]);
          out << line;
        }
        out << "\n";
      }
    });
  }
}

}  // namespace

void AddPlannerCommands(CLI::App& app) {
  auto plan = std::make_shared<PlanArgs>();
  CLI::App* plan_cmd = app.add_subcommand(
      "plan", "Plan a scanning flight over a mesh: optimized (coverage + ILP), orbit or grid");
  AddCommon(plan_cmd, plan->common);
  plan_cmd->add_option("--strategy", plan->strategy, "optimized, orbit or grid")
      ->check(CLI::IsMember({"optimized", "orbit", "grid"}))
      ->capture_default_str();
  plan->budget_opt =
      plan_cmd->add_option("--budget-s", plan->budget_s, "flight time budget, seconds")
          ->capture_default_str();
  plan->budget_m_opt = plan_cmd->add_option(
      "--budget-m", plan->budget_m,
      "path length budget, metres (0 = none; with --budget-s 0 the only budget)");
  plan->speed_opt =
      plan_cmd->add_option("--speed", plan->speed, "cruise speed, m/s")->capture_default_str();
  plan->hover_opt = plan_cmd->add_option("--hover", plan->hover, "hover time per photo, s")
                        ->capture_default_str();
  plan_cmd->add_option("--home", plan->home,
                       "take-off point X,Y,Z in ENU metres (default: a clear mesh corner)");
  plan->camera_opt =
      plan_cmd->add_option("--camera", plan->camera, "camera preset: mavic3e, p4pro, p4m")
          ->capture_default_str();
  plan_cmd->add_option("--samples", plan->samples, "surface samples (default 20000)");
  plan_cmd->add_option("--candidates", plan->candidates, "candidate positions (default 2000)");
  plan_cmd->add_option("--ilp-time", plan->ilp_time, "ILP time limit, seconds (default 15)");
  plan_cmd->add_option("-o,--output", plan->output, "plan.json to write")->required();
  plan_cmd->add_option("--report", plan->report,
                       "folder for coverage.ply, top.png, oblique.png, summary.json");
  plan_cmd->add_option("--free-space", plan->free_space,
                       "the first flight's free-space map (coarse's free_space.bt): fly only where "
                       "it saw empty air");
  plan_cmd->callback([plan] { RunPlan(*plan); });

  auto verify = std::make_shared<VerifyArgs>();
  CLI::App* verify_cmd = app.add_subcommand(
      "verify",
      "Check a plan against a mesh: margin, altitude, geofence, budget (exit 0 safe, 3 unsafe)");
  AddCommon(verify_cmd, verify->common);
  verify_cmd
      ->add_option(
          "--plan", verify->plan,
          "plan.json or a mission file (.plan, .waypoints, Litchi .csv, .kmz, .kml, .geojson)")
      ->required();
  verify_cmd->add_option(
      "--free-space", verify->free_space,
      "free-space map (.bt): also keep the margin from its occupied and unknown voxels");
  verify_cmd->callback([verify] { RunVerify(*verify); });

  auto coverage = std::make_shared<CoverageArgs>();
  CLI::App* coverage_cmd = app.add_subcommand(
      "coverage", "Coverage f of any plan over a mesh, and its share of the reachable maximum");
  AddCommon(coverage_cmd, coverage->common);
  coverage_cmd->add_option("--plan", coverage->plan, "plan.json")->required();
  coverage_cmd->add_option("--json", coverage->json,
                           "write the figures as JSON (top-level numeric 'coverage')");
  coverage_cmd->callback([coverage] { RunCoverage(*coverage); });

  auto predict = std::make_shared<PredictArgs>();
  CLI::App* predict_cmd = app.add_subcommand(
      "predict", "Predicted recall of plans before flying, over the mesh surface any of them sees");
  AddCommon(predict_cmd, predict->common);
  predict_cmd
      ->add_option("--plan", predict->plans, "plan.json or a mission file; repeat to compare")
      ->required();
  predict_cmd->add_option("--samples", predict->samples, "surface samples")->capture_default_str();
  predict_cmd
      ->add_option("--success", predict->model.success_frontal,
                   "success of one photo at frontal incidence")
      ->capture_default_str();
  predict_cmd->add_option("--incidence-full", predict->model.incidence_full_deg, "degrees")
      ->capture_default_str();
  predict_cmd->add_option("--incidence-zero", predict->model.incidence_zero_deg, "degrees")
      ->capture_default_str();
  predict_cmd
      ->add_option(
          "--distance-full", predict->model.distance_full_gsd_ratio,
          "GSD, in units of tau / 3, up to which a photo's success holds (zero at twice it)")
      ->capture_default_str();
  predict_cmd
      ->add_option("--tolerance", predict->model.tolerance_m,
                   "tau, metres (0 = three times the plans' mean GSD)")
      ->capture_default_str();
  predict_cmd->add_option("--min-views", predict->model.min_views, "depth maps fusion needs")
      ->capture_default_str();
  predict_cmd
      ->add_option("--min-angle", predict->model.min_angle_deg, "partner angle window, degrees")
      ->capture_default_str();
  predict_cmd
      ->add_option("--max-angle", predict->model.max_angle_deg, "partner angle window, degrees")
      ->capture_default_str();
  predict_cmd
      ->add_option("--min-partners", predict->model.min_partners, "partners a reference needs")
      ->capture_default_str();
  predict_cmd
      ->add_option("--max-baseline-tilt", predict->model.max_baseline_tilt_deg,
                   "degrees a partner's baseline may tilt from across the ray toward the sample")
      ->capture_default_str();
  predict_cmd->add_option("--json", predict->json, "write the figures as JSON");
  predict_cmd->add_option(
      "--samples-csv", predict->samples_csv,
      "write each surface sample with, per plan, whether it is seen and its probability");
  predict_cmd->callback([predict] { RunPredict(*predict); });
}

}  // namespace aeroscan::apps
