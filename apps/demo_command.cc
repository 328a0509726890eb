// aeroscan demo: the whole loop on a built-in scene. A first orbit flight
// gives a coarse mesh; on it the planner plans the optimized flight and the
// orbit and grid baselines at the same budget; the optimized plan goes out
// as every mission format and each file read back is verified; the
// simulator flies all three plans over the true scene, each photo set is
// reconstructed and measured against the truth, and the report compares them.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/cli_common.h"
#include "apps/demo_report.h"
#include "apps/plan_report.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/mission_format.h"
#include "drone_io/simulator.h"
#include "planner/flight_patterns.h"
#include "planner/plan_verifier.h"
#include "planner/planner.h"
#include "planner/reconstructability.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/pipeline.h"
#include "scenes/flight_plan.h"
#include "scenes/free_space.h"
#include "scenes/mesh_distance.h"
#include "scenes/mesh_io.h"
#include "scenes/ray_caster.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string scene = "block";
  unsigned seed = 1;
  bool quick = false;
  double budget_s = 0;  // 0 = the size's default
  std::string output = "aeroscan_demo";
  int threads = 0;
  std::string slants = "none";  // the final reconstructions' SGM slant hypotheses
  std::string planner_config;   // planner.json over the demo's planner options
  bool allow_unsafe = false;    // report plans unsafe against the true scene, do not fail
  bool no_free_space = false;   // plan against the coarse mesh only
  bool reuse_coarse = false;    // take OUT/coarse from an earlier run of the same scene and seed
  bool plans_only = false;      // stop after the plans and their check against the true scene
  std::string truth_obstacle;   // a mesh the first flight did not see, added to the truth check
  std::string command;          // as typed, for the report
};

// What changes between the default run and --quick: photo counts and sizes,
// and the planner's sampling. Everything else is the same code path.
struct DemoSize {
  double first_orbit_step_deg;
  int first_photo_width;
  int coarse_image_size;
  int photo_width;
  int max_features;
  double budget_s;
  int samples, candidates;
  double ilp_time_s;
  int target_faces;
  int fusion_step;      // fuse every n-th pixel
  int max_mesh_points;  // the fused cloud is thinned to this before meshing
  int known_pose_neighbors;
};

DemoSize SizeFor(const DemoArgs& args) {
  DemoSize s;
  if (args.quick) {
    s = {15, 800, 800, 480, 1024, 240, 6000, 600, 5, 60000, 2, 120000, 8};
  } else {
    s = {10, 1000, 1000, 1000, 2048, 300, 20000, 2000, 15, 200000, 1, 400000, 10};
  }
  if (args.budget_s > 0) s.budget_s = args.budget_s;
  return s;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Prints "[k/8] what" as each stage begins.
class Stages {
 public:
  void Begin(const std::string& title) {
    std::printf("[%d/8] %s\n", ++index_, title.c_str());
    std::fflush(stdout);
  }

 private:
  int index_ = 0;
};

// Mean ground sampling distance of a flight: distance to the surface along
// each photo's optical axis over its focal length in pixels.
double MeanGsd(const scenes::FlightPlan& plan, int photo_width, const scenes::RayCaster& caster) {
  const scenes::Camera camera = plan.camera.Scaled(photo_width);
  double sum = 0;
  int n = 0;
  for (const auto& w : plan.waypoints) {
    if (!w.capture) continue;
    const scenes::Pose pose = w.CameraPose();
    scenes::Ray ray;
    ray.origin = pose.Center().cast<float>();
    ray.direction = (pose.R.transpose() * Eigen::Vector3d::UnitZ()).cast<float>();
    const scenes::Hit hit = caster.Intersect(ray);
    if (!hit.hit()) continue;
    sum += hit.t / camera.fx;
    ++n;
  }
  return n ? sum / n : 0;
}

// A preset, or a mesh file Assimp reads (with FILE.geo.json or the default
// origin); faces without a material take the renderer's default one (the
// vertex colour under multi-scale noise), so SIFT and stereo find texture. Refused like `plan`
// refuses it.
scenes::Scene LoadDemoScene(const DemoArgs& args, bool preset) {
  if (preset) {
    scenes::SceneOptions scene_options;
    scene_options.preset = args.scene;
    scene_options.seed = args.seed;
    return scenes::GenerateScene(scene_options);
  }
  scenes::Scene scene = scenes::LoadScene(args.scene);
  scenes::ValidateMesh(scene.mesh, args.scene);
  try {
    planner::CheckMeshUnits(scene.mesh, false);
  } catch (const BadInputError& e) {
    throw BadInputError(args.scene + ": " + e.what());
  }
  return scene;
}

// The safety gate: a plan that would have broken the margin against the
// real structure fails the run, after the report (or plans_summary.json)
// shows where; with --allow-unsafe it is a warning.
void ApplySafetyGate(const std::vector<StrategyResult>& strategies, bool allow_unsafe) {
  for (const StrategyResult& result : strategies) {
    if (result.truth_violations.empty()) continue;
    const std::string what = result.name + " plan breaks the margin against the true scene: " +
                             result.truth_violations.front() + " (" +
                             std::to_string(result.truth_violations.size()) + " violation(s))";
    if (!allow_unsafe) throw Error(what + "; --allow-unsafe reports without failing");
    std::printf("  warning: %s\n", what.c_str());
  }
}

// An earlier run's coarse stage, from its summary.json (for --reuse-coarse).
reconstruction::ReconstructionSummary ReadCoarseSummary(const fs::path& coarse_dir) {
  const fs::path path = coarse_dir / "summary.json";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadText(path.string()));
  } catch (const nlohmann::json::exception& e) {
    throw BadInputError(path.string() + ": not a reconstruction summary (" + e.what() +
                        "); delete the folder to rebuild it");
  }
  if (j.contains("failed"))
    throw BadInputError(path.string() +
                        ": that coarse run failed; delete the folder to rebuild it");
  reconstruction::ReconstructionSummary s;
  s.photos = j.value("photos", 0);
  s.registered = j.value("registered", 0);
  s.mesh_faces = j.value("mesh_faces", 0L);
  s.mesh_path = (coarse_dir / "mesh.ply").string();
  for (const auto& stage : j.value("stages", nlohmann::json::array()))
    s.stages.push_back(
        {stage.value("name", ""), stage.value("seconds", 0.0), stage.value("details", "")});
  if (j.contains("free_space") && fs::is_regular_file(coarse_dir / "free_space.bt")) {
    const auto& f = j["free_space"];
    reconstruction::FreeSpaceSummary fs_summary;
    fs_summary.resolution_m = f.value("resolution_m", 0.0);
    fs_summary.views = f.value("views", 0);
    fs_summary.rays = f.value("rays", 0L);
    fs_summary.volumes.free_m3 = f.value("free_m3", 0.0);
    fs_summary.volumes.occupied_m3 = f.value("occupied_m3", 0.0);
    fs_summary.volumes.unknown_m3 = f.value("unknown_m3", 0.0);
    fs_summary.seconds = f.value("seconds", 0.0);
    s.free_space = fs_summary;
    s.free_space_path = (coarse_dir / "free_space.bt").string();
  }
  return s;
}

void RunDemo(const DemoArgs& args) {
  const std::vector<std::string> presets = scenes::ScenePresetNames();
  const bool preset = std::find(presets.begin(), presets.end(), args.scene) != presets.end();
  if (!preset && !fs::is_regular_file(args.scene)) {
    throw BadInputError("--scene " + args.scene +
                        ": neither a preset (block, tower) nor a mesh file");
  }
  if (args.budget_s < 0) throw BadInputError("--budget-s must be positive (0 = the default)");
  const std::vector<float> slants = ParseSlants(args.slants, "--slants");
  {
    reconstruction::MvsOptions check;  // refuses bad slants before any work
    check.sgm.slant_hypotheses = slants;
    check.Check();
  }
  const auto run_start = std::chrono::steady_clock::now();
  const DemoSize size = SizeFor(args);
  const fs::path dir(args.output);
  Stages stages;
  DemoReportInput report;
  report.scene_name = args.scene;
  report.command = args.command;
  report.machine = DescribeMachine();
  report.threads = args.threads;

  // 1. The scene and the first flight: an orbit that sees facades and roofs.
  // A mesh file is checked as `plan` checks one before any folder is made.
  auto t = std::chrono::steady_clock::now();
  const scenes::Scene scene = LoadDemoScene(args, preset);
  MakeDirectories(dir.string());
  const std::string scene_path = (dir / "scene.ply").string();
  scenes::WriteMesh(scene.mesh, scene_path);
  scenes::WriteSceneInfo(scene, scenes::SceneInfoPathFor(scene_path));
  report.scene_mesh_path = scene_path;
  stages.Begin("first flight: orbit over the " + scene.name + " scene (" +
               std::to_string(scene.mesh.triangles.size()) + " triangles)");
  scenes::FlightPlan first_base;
  first_base.camera = scenes::CameraPreset("p4pro");
  first_base.georeference = scene.georeference;
  planner::OrbitOptions orbit;
  const double radius = scene.ground_half_extent_m + 10;
  const double altitude = std::max(40.0, scene.max_height_m + 25);
  orbit.rings = {planner::OrbitRing{
      radius, altitude, -scenes::RadToDeg(std::atan2(altitude - scene.max_height_m / 3, radius))}};
  orbit.photo_every_deg = size.first_orbit_step_deg;
  const scenes::FlightPlan first_plan = planner::MakeOrbitPlan(orbit, first_base);
  const fs::path first_dir = dir / "first_flight";
  const fs::path coarse_dir = dir / "coarse";
  drone_io::SimulatorOptions sim;
  sim.render.threads = args.threads;
  sim.render.seed = args.seed;
  sim.image_width = size.first_photo_width;
  reconstruction::ReconstructionSummary coarse;
  const bool reuse = args.reuse_coarse && fs::is_regular_file(coarse_dir / "summary.json") &&
                     fs::is_regular_file(coarse_dir / "coarse.ply");
  if (reuse) {
    // The same scene and seed's first flight, made by an earlier run here.
    coarse = ReadCoarseSummary(coarse_dir);
    std::printf("  reusing %s (from an earlier run of this scene and seed)\n", coarse_dir.c_str());
    stages.Begin("coarse mesh: reused");
  } else {
    MakeDirectories(first_dir.string());
    scenes::WriteFlightPlan(first_plan, (first_dir / "plan.json").string());
    const drone_io::SimulationSummary first =
        drone_io::SimulateFlight(scene, first_plan, sim, first_dir.string(), ProgressBar());
    std::printf("  %d photos, %d px wide, in %.1f s -> %s\n", first.photos, sim.image_width,
                first.seconds, first.images_dir.c_str());
    report.shared_timings.push_back({"first flight (simulated)", Seconds(t)});

    // 2. The coarse mesh: COLMAP poses georegistered to the photos' GPS, as
    // with a real first flight.
    stages.Begin("coarse mesh from the first flight's photos (COLMAP + SGM stereo)");
    t = std::chrono::steady_clock::now();
    reconstruction::ReconstructOptions coarse_options;
    std::printf("  %s\n", UsePhotoPriors(first.images_dir, coarse_dir.string(), scene.georeference,
                                         &coarse_options)
                              .c_str());
    // Rendered photos have an exact pinhole: EXIF's intrinsics stay fixed.
    coarse_options.colmap.camera_model = "PINHOLE";
    coarse_options.colmap.refine_intrinsics = false;
    coarse_options.max_image_size = size.coarse_image_size;
    coarse_options.colmap.max_num_features = size.max_features;
    coarse_options.colmap.spatial_max_neighbors =
        10;  // GPS neighbours: faster, as good on an orbit
    coarse_options.colmap.threads = args.threads;
    coarse_options.mvs.threads = args.threads;
    coarse_options.fusion.pixel_step = 2;
    coarse_options.meshing.target_faces = 100000;
    coarse_options.free_space_map = true;
    coarse = reconstruction::Reconstruct(first.images_dir, coarse_dir.string(), coarse_options,
                                         ProgressBar());
    report.shared_timings.push_back({"coarse mesh", Seconds(t)});
  }
  const std::string coarse_path = (coarse_dir / "coarse.ply").string();
  const scenes::Mesh coarse_mesh = scenes::ReadMesh(reuse ? coarse_path : coarse.mesh_path);
  if (!reuse) scenes::WriteMesh(coarse_mesh, coarse_path);
  report.coarse_mesh_path = coarse_path;
  std::printf("  %d of %d photos registered, %ld faces -> %s\n", coarse.registered, coarse.photos,
              coarse.mesh_faces, coarse_path.c_str());

  // 3. Plans on the coarse mesh: optimized, orbit and grid at one budget.
  stages.Begin("plans on the coarse mesh at a " + std::to_string(static_cast<int>(size.budget_s)) +
               " s budget: optimized, orbit, grid");
  t = std::chrono::steady_clock::now();
  planner::PlannerOptions plan_options;
  plan_options.budget_s = size.budget_s;
  plan_options.sample_count = size.samples;
  plan_options.candidate_count = size.candidates;
  plan_options.ilp_time_limit_s = size.ilp_time_s;
  plan_options.threads = args.threads;
  plan_options.seed = args.seed;
  // The photos feed multi-view stereo, which gives a pixel a depth only where
  // a reference photo and two sources agree: each candidate view is a strip
  // of three photos 5 degrees apart, credited with what all three see, and a
  // sample counts at most six direction bins (about two strips' worth), so
  // the budget goes to surface no strip has reconstructed yet. Measured in
  // the closed loop (README, "Stereo strips").
  plan_options.strip_photos = 3;
  plan_options.strip_angle_deg = 5;
  plan_options.sample_bin_cap = 6;
  plan_options.views_per_bin = 1;
  plan_options.hemisphere_bins = 32;
  if (!args.planner_config.empty())
    plan_options = planner::PlannerOptionsFromJson(ReadText(args.planner_config),
                                                   args.planner_config, plan_options);
  plan_options.Check();
  // The first flight's free space: the plans fly only where it saw empty air.
  std::optional<scenes::FreeSpaceMap> free_space;
  if (!args.no_free_space && !coarse.free_space_path.empty()) {
    free_space = scenes::FreeSpaceMap::Read(coarse.free_space_path);
    const auto& v = coarse.free_space->volumes;
    std::printf(
        "  free space %s (%.2f m voxels): %.0f m3 free, %.0f occupied, %.0f unknown in the site's "
        "box\n",
        coarse.free_space_path.c_str(), coarse.free_space->resolution_m, v.free_m3, v.occupied_m3,
        v.unknown_m3);
  }
  planner::Planner planner(coarse_mesh, plan_options, ProgressBar(),
                           free_space ? &*free_space : nullptr);
  const std::vector<std::string> strategies = {"optimized", "orbit", "grid"};
  std::vector<scenes::FlightPlan> plans;
  for (const std::string& strategy : strategies) {
    const auto plan_start = std::chrono::steady_clock::now();
    planner::PlannerSummary summary;
    scenes::FlightPlan plan = planner.Plan(strategy, &summary);
    plan.georeference = scene.georeference;
    const fs::path strategy_dir = dir / strategy;
    MakeDirectories(strategy_dir.string());
    const std::string plan_path = (strategy_dir / "plan.json").string();
    if (!summary.verify.safe())
      throw Error("the " + strategy + " plan failed verification; not written");
    scenes::WriteFlightPlan(plan, plan_path);
    WritePlanReport(planner, plan, summary, (strategy_dir / "plan_report").string());
    StrategyResult result;
    result.name = strategy;
    result.budget_s = size.budget_s;
    result.flight_time_s = plan.summary.duration_s;
    result.path_length_m = plan.summary.length_m;
    result.photos = plan.CaptureCount();
    result.coverage_m2 = summary.coverage_m2;
    result.coverage_fraction = summary.coverage_share;
    result.plan_path = plan_path;
    result.plan_report_dir = (strategy_dir / "plan_report").string();
    result.checked_against = summary.checked_against;
    result.margin_m = plan_options.margin_m;
    result.timings.push_back({"plan", Seconds(plan_start)});
    std::printf("  %-9s %3d photos, %5.0f s of %.0f s, coverage %.0f m2 (%.1f %% of reachable)\n",
                strategy.c_str(), result.photos, result.flight_time_s, size.budget_s,
                result.coverage_m2, 100 * result.coverage_fraction);
    report.strategies.push_back(result);
    plans.push_back(plan);
  }
  {
    // Predicted before any of them flies, over what any of them sees.
    std::vector<std::vector<scenes::Pose>> photo_sets;
    for (const auto& plan : plans) {
      photo_sets.emplace_back();
      for (const auto& w : plan.waypoints)
        if (w.capture) photo_sets.back().push_back(w.CameraPose());
    }
    const std::vector<double> predicted =
        planner::PredictRecall(planner.model(), photo_sets, planner::ReconstructabilityOptions());
    for (size_t i = 0; i < plans.size(); ++i) {
      report.strategies[i].predicted_recall = predicted[i];
      std::printf("  %-9s predicted recall %.3f\n", strategies[i].c_str(), predicted[i]);
    }
  }
  report.shared_timings.push_back({"planning", Seconds(t)});

  // Each plan against the true scene: what a real flight would have risked
  // (the plans were made on the coarse mesh and the first flight's map).
  planner::VerifierOptions verifier;
  verifier.margin_m = plan_options.margin_m;
  verifier.alt_min_m = plan_options.alt_min_m;
  verifier.alt_max_m = plan_options.alt_max_m;
  scenes::Mesh truth_mesh = scene.mesh;
  if (!args.truth_obstacle.empty()) {
    // Something that was not there for the first flight (a crane, a new
    // mast): the plans are checked against the truth with it.
    scenes::Mesh obstacle = scenes::ReadMesh(args.truth_obstacle);
    scenes::ValidateMesh(obstacle, args.truth_obstacle);
    truth_mesh.Append(obstacle);
    std::printf("  the true scene is checked with %s added (%zu triangles, not rendered)\n",
                args.truth_obstacle.c_str(), obstacle.triangles.size());
  }
  const scenes::MeshDistance true_distance(truth_mesh);
  std::vector<planner::VerifyReport> truth;
  for (size_t i = 0; i < plans.size(); ++i) {
    truth.push_back(planner::VerifyPlan(plans[i], true_distance, verifier));
    report.strategies[i].true_clearance_m = truth.back().min_clearance_m;
    for (const auto& v : truth.back().violations)
      report.strategies[i].truth_violations.push_back(v.message);
  }
  if (args.plans_only) {
    nlohmann::json j = {{"scene", args.scene},
                        {"seed", args.seed},
                        {"budget_s", size.budget_s},
                        {"margin_m", plan_options.margin_m},
                        {"free_space", free_space.has_value()},
                        {"coarse_reused", reuse}};
    double coarse_seconds = 0;
    for (const auto& stage : coarse.stages) coarse_seconds += stage.seconds;
    j["coarse_seconds"] = coarse_seconds;
    j["free_space_seconds"] = coarse.free_space ? coarse.free_space->seconds : 0.0;
    j["strategies"] = nlohmann::json::array();
    for (size_t i = 0; i < plans.size(); ++i) {
      int unsafe_legs = 0;
      for (const auto& v : truth[i].violations)
        unsafe_legs += v.kind == planner::Violation::Kind::kClearance;
      const StrategyResult& r = report.strategies[i];
      j["strategies"].push_back(
          {{"name", r.name},
           {"photos", r.photos},
           {"flight_time_s", r.flight_time_s},
           {"legs", truth[i].legs_checked},
           {"unsafe_legs", unsafe_legs},
           {"true_clearance_m", truth[i].min_clearance_m},
           {"plan_seconds", r.timings.empty() ? 0.0 : r.timings.front().seconds},
           {"predicted_recall", r.predicted_recall},
           {"checked_against", r.checked_against}});
      std::printf("  %-9s against the true scene: %s", r.name.c_str(),
                  truth[i].BriefReport().c_str());
    }
    WriteFileAtomically((dir / "plans_summary.json").string(),
                        [&](std::ostream& o) { o << j.dump(2) << "\n"; });
    std::printf("  %s\n", (dir / "plans_summary.json").c_str());
    ApplySafetyGate(report.strategies, args.allow_unsafe);
    return;
  }

  // 4. Mission files of the optimized plan, each read back and verified
  // against the coarse mesh with the planner's limits.
  stages.Begin("mission files of the optimized plan, each read back and verified");
  t = std::chrono::steady_clock::now();
  const fs::path mission_dir = dir / "optimized" / "missions";
  for (drone_io::MissionFormat format : drone_io::AllMissionFormats()) {
    drone_io::CheckExport(plans[0], format);
  }
  drone_io::ImportOptions read_back;
  read_back.georeference = scene.georeference;
  read_back.camera = plans[0].camera;
  read_back.takeoff_enu = plans[0].home;  // for the formats that do not store it (Litchi)
  for (drone_io::MissionFormat format : drone_io::AllMissionFormats()) {
    // Split parts (Litchi) are flown one after the other, each starting
    // where the last ended: they are checked joined, as flown.
    const std::vector<std::string> files =
        drone_io::ExportMission(plans[0], format, mission_dir.string());
    scenes::FlightPlan flown;
    for (const std::string& file : files) {
      scenes::FlightPlan part = drone_io::ImportMission(file, read_back).plan;
      if (flown.waypoints.empty()) {
        flown = std::move(part);
      } else {
        flown.waypoints.insert(flown.waypoints.end(), part.waypoints.begin() + 1,
                               part.waypoints.end());
      }
    }
    flown.UpdateSummary();
    const std::string what =
        files.size() == 1
            ? files.front()
            : files.front() + " to " + fs::path(files.back()).filename().string() + " joined";
    const planner::VerifyReport check =
        planner::VerifyPlan(flown, planner.distance(), verifier, planner.free_space());
    std::printf("  %-8s %s: %s", drone_io::MissionFormatName(format).c_str(), what.c_str(),
                check.BriefReport().c_str());
    if (!check.safe()) throw Error(what + " read back breaks the planner's limits; see above");
  }
  report.shared_timings.push_back({"mission files", Seconds(t)});

  // 5-7. Each plan flown over the true scene, reconstructed with the
  // simulator's poses (as with RTK) and measured against the truth.
  const scenes::RayCaster caster(scene.mesh);
  double gsd_sum = 0;
  for (const auto& plan : plans) gsd_sum += MeanGsd(plan, size.photo_width, caster);
  const double gsd = gsd_sum / plans.size();
  // The headline tolerance is three ground sampling distances, as ETH3D
  // and Tanks and Temples scale theirs; a finer and two coarser ones beside it.
  const double headline = std::round(3 * gsd * 100) / 100;
  report.headline_tau = headline;
  const std::vector<double> taus = {std::max(0.01, headline / 2), headline, 2 * headline,
                                    4 * headline};

  stages.Begin("the three plans flown over the true scene");
  std::vector<std::string> flight_dirs;
  for (size_t i = 0; i < plans.size(); ++i) {
    t = std::chrono::steady_clock::now();
    const fs::path flight_dir = dir / strategies[i] / "flight";
    sim.image_width = size.photo_width;
    const drone_io::SimulationSummary flown =
        drone_io::SimulateFlight(scene, plans[i], sim, flight_dir.string(), ProgressBar());
    flight_dirs.push_back(flight_dir.string());
    std::printf("  %-9s %d photos in %.1f s; against the true scene: %s", strategies[i].c_str(),
                flown.photos, flown.seconds, truth[i].BriefReport().c_str());
    report.strategies[i].timings.push_back({"simulate", Seconds(t)});
  }

  stages.Begin(
      "reconstruction of each photo set (COLMAP triangulation with known poses, SGM stereo, "
      "fusion, mesh)");
  std::vector<std::string> models(plans.size());
  for (size_t i = 0; i < plans.size(); ++i) {
    StrategyResult& result = report.strategies[i];
    reconstruction::ReconstructOptions options;
    options.known_poses_dir = (fs::path(flight_dirs[i]) / "true" / "sparse").string();
    options.colmap.max_num_features = size.max_features;
    // With poses known, sparse points only bound each pair's disparities and
    // guide view selection: SIFT at the photos' own size (not doubled) does
    // that at 0.6 times the sparse stage's time, at the same F.
    options.colmap.sift_first_octave = 0;
    options.colmap.threads = args.threads;
    options.mvs.threads = args.threads;
    options.mvs.sgm.slant_hypotheses = slants;
    options.meshing.target_faces = size.target_faces;
    options.meshing.max_points = size.max_mesh_points;
    options.fusion.pixel_step = size.fusion_step;
    options.colmap.known_pose_neighbors = size.known_pose_neighbors;
    const fs::path out = dir / strategies[i] / "reconstruction";
    std::printf("  %s\n", strategies[i].c_str());
    try {
      const reconstruction::ReconstructionSummary rs = reconstruction::Reconstruct(
          (fs::path(flight_dirs[i]) / "images").string(), out.string(), options, ProgressBar());
      for (const auto& stage : rs.stages) {
        result.timings.push_back({stage.name, stage.seconds});
        std::printf("    %-8s %7.1f s  %s\n", stage.name.c_str(), stage.seconds,
                    stage.details.c_str());
      }
      models[i] = rs.mesh_path;
      result.model_path = rs.mesh_path;
    } catch (const Error& e) {
      result.failure = std::string("reconstruction: ") + e.what();
      std::printf("    failed: %s\n", e.what());
    }
  }

  // Recall counts the true surface that some photo of any of the three
  // flights saw, so the strategies are scored over the same surface.
  stages.Begin("evaluation against the true scene (tau " + std::to_string(headline) +
               " m = 3 x GSD)");
  std::vector<reconstruction::EvaluationView> views;
  for (const std::string& flight : flight_dirs) {
    const auto v =
        reconstruction::EvaluationViewsFromModel((fs::path(flight) / "true" / "sparse").string());
    views.insert(views.end(), v.begin(), v.end());
  }
  reconstruction::EvaluationOptions eval_options;
  eval_options.taus_m = taus;
  eval_options.threads = args.threads;
  for (size_t i = 0; i < plans.size(); ++i) {
    StrategyResult& result = report.strategies[i];
    if (models[i].empty()) continue;
    result.taus = taus;
    t = std::chrono::steady_clock::now();
    const scenes::Mesh model = scenes::ReadPointCloud(models[i]);
    const reconstruction::EvaluationResult eval =
        reconstruction::Evaluate(scene.mesh, model, views, eval_options);
    for (const auto& s : eval.scores) {
      result.precision.push_back(s.precision);
      result.recall.push_back(s.recall);
      result.fscore.push_back(s.f_score);
    }
    result.error_ply = (dir / strategies[i] / "error.ply").string();
    scenes::WriteMesh(reconstruction::ErrorColoredPoints(eval, taus.back()), result.error_ply);
    scenes::WriteMesh(reconstruction::CompletenessColoredPoints(eval, taus.back()),
                      (dir / strategies[i] / "missing.ply").string());
    result.timings.push_back({"evaluate", Seconds(t)});
    const size_t h = 1;  // the headline tau's index
    std::printf("  %-9s precision %.3f  recall %.3f  F %.3f at %.2f m\n", strategies[i].c_str(),
                result.precision[h], result.recall[h], result.fscore[h], taus[h]);
  }

  stages.Begin("report");
  report.shared_timings.push_back({"total", Seconds(run_start)});
  const fs::path report_dir = dir / "report";
  const DemoReportSummary written = WriteDemoReport(report, report_dir.string());
  for (const std::string& note : written.notes) std::printf("  note: %s\n", note.c_str());
  std::printf("  best F-score at %.2f m: %s\n  %s\n  %s\ndone in %.1f min\n", headline,
              written.winner.empty() ? "a tie or none" : written.winner.c_str(),
              written.index_html.c_str(), (report_dir / "summary.json").c_str(),
              Seconds(run_start) / 60);
  for (const StrategyResult& result : report.strategies) {
    if (!result.failure.empty())
      throw Error(result.name + ": " + result.failure + " (the report shows the rest)");
  }
  ApplySafetyGate(report.strategies, args.allow_unsafe);
}

}  // namespace

void AddDemoCommand(CLI::App& app, const std::string& command_line) {
  auto demo = std::make_shared<DemoArgs>();
  demo->command = command_line;
  CLI::App* cmd = app.add_subcommand(
      "demo",
      "The whole loop on a built-in scene: first flight, coarse mesh, optimized plan against orbit "
      "and "
      "grid at the same budget, simulated flights, reconstructions, evaluation, report");
  cmd->add_option("--scene", demo->scene,
                  "block, tower, or a mesh file (metres, Z up; FILE.geo.json gives its origin)")
      ->capture_default_str();
  cmd->add_option("--seed", demo->seed, "scene, planner and sensor-noise seed")
      ->capture_default_str();
  cmd->add_option("--budget-s", demo->budget_s,
                  "flight budget of each plan, seconds (default 300, quick 240)");
  cmd->add_flag("--quick", demo->quick, "fewer, smaller photos: about 5 minutes on 2 cores");
  cmd->add_option("--threads", demo->threads, "threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--slants", demo->slants,
                  "SGM slant hypotheses of the final reconstructions (as reconstruct --slants)")
      ->capture_default_str();
  cmd->add_option("--planner-config", demo->planner_config,
                  "planner.json: PlannerOptions fields over the demo's (as plan --config)");
  cmd->add_option("-o,--output", demo->output, "output folder")->capture_default_str();
  cmd->add_flag(
      "--allow-unsafe", demo->allow_unsafe,
      "report plans that break the margin against the true scene instead of failing the run");
  cmd->add_flag("--reuse-coarse", demo->reuse_coarse,
                "reuse OUTPUT/coarse from an earlier run of the same scene and seed (skips the "
                "first flight)");
  cmd->add_flag("--plans-only", demo->plans_only,
                "stop after the three plans and their check against the true scene "
                "(OUTPUT/plans_summary.json)");
  cmd->add_option("--truth-obstacle", demo->truth_obstacle,
                  "a mesh the first flight did not see (an obstacle that arrived since), added to "
                  "the true scene "
                  "when the plans are checked against it (not rendered)");
  cmd->add_flag("--no-free-space", demo->no_free_space,
                "plan against the coarse mesh only, without the first flight's free-space map");
  cmd->callback([demo] { RunDemo(*demo); });
}

}  // namespace aeroscan::apps
