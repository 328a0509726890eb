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
#include "base/fingerprint.h"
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
#include "stereo/forest.h"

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
  std::string slants = "none";        // the final reconstructions' SGM slant hypotheses
  std::string stereo_fusion = "sum";  // the final reconstructions' SGM fusion
  std::string forest = stereo::DefaultForestPath();
  std::string planner_config;  // planner.json over the demo's planner options
  bool allow_unsafe = false;   // report plans unsafe against the true scene, do not fail
  bool no_free_space = false;  // plan against the coarse mesh only
  bool reuse_coarse = false;   // take OUT/coarse from an earlier run of the same scene and seed
  bool plans_only = false;     // stop after the plans and their check against the true scene
  std::string truth_obstacle;  // a mesh the first flight did not see, added to the truth check
  bool colmap_poses = false;   // also reconstruct each photo set without known poses
  bool resume = false;         // keep flights and reconstruction stages an earlier run finished
  std::string command;         // as typed, for the report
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

// Prints "[k/N] what" as each stage begins.
class Stages {
 public:
  explicit Stages(int count) : count_(count) {}
  void Begin(const std::string& title) {
    std::printf("[%d/%d] %s\n", ++index_, count_, title.c_str());
    std::fflush(stdout);
  }

 private:
  int index_ = 0;
  int count_;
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

// What a simulated flight was rendered from: the program, the scene file,
// the plan and the simulator's settings (threads aside). --resume keeps a flight whose
// folder's flown.json holds the same fingerprint.
std::string FlightFingerprint(const std::string& scene_path, const scenes::FlightPlan& plan,
                              const drone_io::SimulatorOptions& sim) {
  Fingerprint f;
  f.Add(ProgramFingerprint());  // another build may render otherwise
  f.AddFile(scene_path).AddFile(scenes::SceneInfoPathFor(scene_path));
  f.Add(scenes::FlightPlanToJson(plan));
  const scenes::RenderOptions& r = sim.render;
  f.Add(r.samples_per_pixel).Add(r.sun_azimuth_deg).Add(r.sun_elevation_deg).Add(r.noise_sigma);
  f.Add(static_cast<std::int64_t>(r.seed)).Add(r.cast_shadows);
  for (int c = 0; c < 3; ++c) f.Add(static_cast<double>(r.sky_color[c]));
  f.Add(sim.image_width).Add(sim.jpeg_quality).Add(sim.write_depth).Add(sim.start_datetime);
  return f.Hex();
}

// Renders a flight into `dir`, or with `resume` keeps the one an earlier
// run rendered there from the same inputs; flown.json is written last, so
// a run killed while rendering renders again.
drone_io::SimulationSummary FlyOrKeep(const scenes::Scene& scene, const std::string& scene_path,
                                      const scenes::FlightPlan& plan,
                                      const drone_io::SimulatorOptions& sim, const fs::path& dir,
                                      bool resume) {
  const fs::path record = dir / "flown.json";
  const std::string fingerprint = FlightFingerprint(scene_path, plan, sim);
  if (resume && fs::is_regular_file(record)) {
    try {
      const nlohmann::json j = nlohmann::json::parse(ReadText(record.string()));
      if (j.at("fingerprint").get<std::string>() == fingerprint) {
        drone_io::SimulationSummary kept;
        kept.photos = j.at("photos").get<int>();
        kept.seconds = j.at("seconds").get<double>();
        kept.images_dir = (dir / "images").string();
        std::printf("  kept the flight an earlier run rendered in %s\n", dir.c_str());
        return kept;
      }
    } catch (const nlohmann::json::exception&) {
      // Not a record this build wrote: render again.
    }
  }
  fs::remove(record);
  const drone_io::SimulationSummary flown =
      drone_io::SimulateFlight(scene, plan, sim, dir.string(), ProgressBar());
  const nlohmann::json j = {
      {"fingerprint", fingerprint}, {"photos", flown.photos}, {"seconds", flown.seconds}};
  WriteFileAtomically(record.string(), [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  return flown;
}

// Refuses bad arguments before any work; returns the final
// reconstructions' slant hypotheses.
std::vector<float> CheckDemoArgs(const DemoArgs& args, bool preset) {
  if (!preset && !fs::is_regular_file(args.scene)) {
    throw BadInputError("--scene " + args.scene +
                        ": neither a preset (block, tower) nor a mesh file");
  }
  if (args.budget_s < 0) throw BadInputError("--budget-s must be positive (0 = the default)");
  const std::vector<float> slants = ParseSlants(args.slants, "--slants");
  reconstruction::MvsOptions check;  // refuses bad slants or forests before any work
  check.sgm.slant_hypotheses = slants;
  SetStereoFusion(args.stereo_fusion, args.forest, "--stereo-fusion", &check.sgm);
  check.Check();
  return slants;
}

// The first flight: one orbit ring that sees facades and roofs.
scenes::FlightPlan FirstFlightPlan(const scenes::Scene& scene, const DemoSize& size) {
  scenes::FlightPlan first_base;
  first_base.camera = scenes::CameraPreset("p4pro");
  first_base.georeference = scene.georeference;
  planner::OrbitOptions orbit;
  const double radius = scene.ground_half_extent_m + 10;
  const double altitude = std::max(40.0, scene.max_height_m + 25);
  orbit.rings = {planner::OrbitRing{
      radius, altitude, -scenes::RadToDeg(std::atan2(altitude - scene.max_height_m / 3, radius))}};
  orbit.photo_every_deg = size.first_orbit_step_deg;
  return planner::MakeOrbitPlan(orbit, first_base);
}

// The coarse stage's reconstruction: COLMAP poses georegistered to the
// photos' GPS, as with a real first flight, and the free-space map.
reconstruction::ReconstructOptions CoarseOptions(const DemoArgs& args, const DemoSize& size,
                                                 const std::string& images_dir,
                                                 const std::string& coarse_dir,
                                                 const scenes::Georeference& georeference) {
  reconstruction::ReconstructOptions o;
  std::printf("  %s\n", UsePhotoPriors(images_dir, coarse_dir, georeference, &o).c_str());
  // Rendered photos have an exact pinhole: EXIF's intrinsics stay fixed.
  o.colmap.camera_model = "PINHOLE";
  o.colmap.refine_intrinsics = false;
  o.max_image_size = size.coarse_image_size;
  o.texture = false;  // the planner needs shape only
  o.colmap.max_num_features = size.max_features;
  o.colmap.spatial_max_neighbors = 10;  // GPS neighbours: faster, as good on an orbit
  o.colmap.threads = args.threads;
  o.mvs.threads = args.threads;
  o.fusion.pixel_step = 2;
  o.meshing.target_faces = 100000;
  o.free_space_map = true;
  o.mesh_error = true;  // the planner pads its margin by the mesh's own error
  return o;
}

// The demo's planner: stereo strips under capped coverage.
planner::PlannerOptions DemoPlannerOptions(const DemoArgs& args, const DemoSize& size) {
  planner::PlannerOptions o;
  o.budget_s = size.budget_s;
  o.sample_count = size.samples;
  o.candidate_count = size.candidates;
  o.ilp_time_limit_s = size.ilp_time_s;
  o.threads = args.threads;
  o.seed = args.seed;
  // The photos feed multi-view stereo, which gives a pixel a depth only where
  // a reference photo and two sources agree: each candidate view is a strip
  // of three photos 5 degrees apart, credited with what all three see, and a
  // sample counts at most six direction bins (about two strips' worth), so
  // the budget goes to surface no strip has reconstructed yet. Measured in
  // the closed loop (README, "Stereo strips").
  o.strip_photos = 3;
  o.strip_angle_deg = 5;
  o.sample_bin_cap = 6;
  o.views_per_bin = 1;
  o.hemisphere_bins = 32;
  if (!args.planner_config.empty())
    o = planner::PlannerOptionsFromJson(ReadText(args.planner_config), args.planner_config, o);
  o.Check();
  return o;
}

// A strategy's photo set: reconstructed with the simulator's poses (as with
// RTK).
reconstruction::ReconstructOptions FinalOptions(const DemoArgs& args, const DemoSize& size,
                                                const std::vector<float>& slants,
                                                const std::string& flight_dir) {
  reconstruction::ReconstructOptions o;
  o.known_poses_dir = (fs::path(flight_dir) / "true" / "sparse").string();
  o.colmap.max_num_features = size.max_features;
  // With poses known, sparse points only bound each pair's disparities and
  // guide view selection: SIFT at the photos' own size (not doubled) does
  // that at 0.6 times the sparse stage's time, at the same F.
  o.colmap.sift_first_octave = 0;
  o.colmap.threads = args.threads;
  o.mvs.threads = args.threads;
  o.mvs.sgm.slant_hypotheses = slants;
  SetStereoFusion(args.stereo_fusion, args.forest, "--stereo-fusion", &o.mvs.sgm);
  o.meshing.target_faces = size.target_faces;
  o.meshing.max_points = size.max_mesh_points;
  o.fusion.pixel_step = size.fusion_step;
  o.colmap.known_pose_neighbors = size.known_pose_neighbors;
  return o;
}

// --colmap-poses: the same photo set as a user without RTK reconstructs it,
// poses from COLMAP's mapper georegistered to the photos' EXIF GPS (aligned
// only: the simulator's photos carry no RTK flag, and the priors are not held
// in bundle adjustment). The simulator's camera is an exact pinhole, so
// EXIF's intrinsics stay fixed as in the coarse stage; SIFT starts at
// COLMAP's doubled octave, since registration needs the finest features.
reconstruction::ReconstructOptions FromPhotosOptions(const DemoArgs& args, const DemoSize& size,
                                                     const std::vector<float>& slants,
                                                     const std::string& flight_dir,
                                                     const std::string& out_dir,
                                                     const scenes::Georeference& georeference) {
  reconstruction::ReconstructOptions o = FinalOptions(args, size, slants, flight_dir);
  o.known_poses_dir.clear();
  o.colmap.sift_first_octave = -1;
  o.colmap.camera_model = "PINHOLE";
  o.colmap.refine_intrinsics = false;
  std::printf("    %s\n", UsePhotoPriors((fs::path(flight_dir) / "images").string(), out_dir,
                                         georeference, &o, false)
                              .c_str());
  return o;
}

// One run of the demo, stage by stage; each stage's results stay here for
// the next and for the report.
class DemoRun {
 public:
  explicit DemoRun(const DemoArgs& args)
      : args_(args),
        size_(SizeFor(args)),
        dir_(args.output),
        run_start_(Clock::now()),
        stages_(args.colmap_poses ? 9 : 8) {
    const std::vector<std::string> presets = scenes::ScenePresetNames();
    preset_ = std::find(presets.begin(), presets.end(), args.scene) != presets.end();
    slants_ = CheckDemoArgs(args, preset_);
    report_.scene_name = args.scene;
    report_.command = args.command;
    report_.machine = DescribeMachine();
    report_.threads = args.threads;
  }

  void Run() {
    FirstFlightAndCoarseMesh();
    Plan();
    CheckAgainstTheTruth();
    if (args_.plans_only) {
      WritePlansSummary();
      ApplySafetyGate(report_.strategies, args_.allow_unsafe);
      return;
    }
    ExportMissions();
    ChooseTolerances();
    Fly();
    ReconstructEach();
    Evaluate();
    if (args_.colmap_poses) ReconstructFromPhotosAlone();
    WriteReport();
  }

 private:
  using Clock = std::chrono::steady_clock;

  // 1-2. The scene (a mesh file is checked as `plan` checks one before any
  // folder is made), the first flight over it and the coarse mesh from its
  // photos, or an earlier run's coarse stage with --reuse-coarse.
  void FirstFlightAndCoarseMesh() {
    auto t = Clock::now();
    scene_ = LoadDemoScene(args_, preset_);
    MakeDirectories(dir_.string());
    const std::string scene_path = (dir_ / "scene.ply").string();
    scenes::WriteMesh(scene_.mesh, scene_path);
    scenes::WriteSceneInfo(scene_, scenes::SceneInfoPathFor(scene_path));
    report_.scene_mesh_path = scene_path;
    stages_.Begin("first flight: orbit over the " + scene_.name + " scene (" +
                  std::to_string(scene_.mesh.triangles.size()) + " triangles)");
    const scenes::FlightPlan first_plan = FirstFlightPlan(scene_, size_);
    const fs::path first_dir = dir_ / "first_flight";
    const fs::path coarse_dir = dir_ / "coarse";
    sim_.render.threads = args_.threads;
    sim_.render.seed = args_.seed;
    sim_.image_width = size_.first_photo_width;
    reuse_ = args_.reuse_coarse && fs::is_regular_file(coarse_dir / "summary.json") &&
             fs::is_regular_file(coarse_dir / "coarse.ply");
    if (reuse_) {
      // The same scene and seed's first flight, made by an earlier run here.
      coarse_ = ReadCoarseSummary(coarse_dir);
      std::printf("  reusing %s (from an earlier run of this scene and seed)\n",
                  coarse_dir.c_str());
      stages_.Begin("coarse mesh: reused");
    } else {
      MakeDirectories(first_dir.string());
      scenes::WriteFlightPlan(first_plan, (first_dir / "plan.json").string());
      const drone_io::SimulationSummary first =
          FlyOrKeep(scene_, scene_path, first_plan, sim_, first_dir, args_.resume);
      std::printf("  %d photos, %d px wide, in %.1f s -> %s\n", first.photos, sim_.image_width,
                  first.seconds, first.images_dir.c_str());
      report_.shared_timings.push_back({"first flight (simulated)", Seconds(t)});
      stages_.Begin("coarse mesh from the first flight's photos (COLMAP + SGM stereo)");
      t = Clock::now();
      reconstruction::ReconstructOptions options =
          CoarseOptions(args_, size_, first.images_dir, coarse_dir.string(), scene_.georeference);
      options.resume = args_.resume;
      coarse_ = reconstruction::Reconstruct(first.images_dir, coarse_dir.string(), options,
                                            ProgressBar());
      report_.shared_timings.push_back({"coarse mesh", Seconds(t)});
    }
    const std::string coarse_path = (coarse_dir / "coarse.ply").string();
    coarse_mesh_ = scenes::ReadMesh(reuse_ ? coarse_path : coarse_.mesh_path);
    if (!reuse_) scenes::WriteMesh(coarse_mesh_, coarse_path);
    report_.coarse_mesh_path = coarse_path;
    std::printf("  %d of %d photos registered, %ld faces -> %s\n", coarse_.registered,
                coarse_.photos, coarse_.mesh_faces, coarse_path.c_str());
  }

  // 3. Plans on the coarse mesh: optimized, orbit and grid at one budget,
  // each flying only where the first flight saw empty air, and each one's
  // predicted recall.
  void Plan() {
    stages_.Begin("plans on the coarse mesh at a " +
                  std::to_string(static_cast<int>(size_.budget_s)) +
                  " s budget: optimized, orbit, grid");
    const auto t = Clock::now();
    plan_options_ = DemoPlannerOptions(args_, size_);
    if (!args_.no_free_space && !coarse_.free_space_path.empty()) {
      free_space_ = scenes::FreeSpaceMap::Read(coarse_.free_space_path);
      const auto& v = coarse_.free_space->volumes;
      std::printf(
          "  free space %s (%.2f m voxels): %.0f m3 free, %.0f occupied, %.0f unknown in the "
          "site's box\n",
          coarse_.free_space_path.c_str(), coarse_.free_space->resolution_m, v.free_m3,
          v.occupied_m3, v.unknown_m3);
    }
    planner_ = std::make_unique<planner::Planner>(coarse_mesh_, plan_options_, ProgressBar(),
                                                  free_space_ ? &*free_space_ : nullptr);
    for (const std::string& strategy : kStrategies) PlanOne(strategy);
    PredictRecall();
    report_.shared_timings.push_back({"planning", Seconds(t)});
  }

  void PlanOne(const std::string& strategy) {
    const auto plan_start = Clock::now();
    planner::PlannerSummary summary;
    scenes::FlightPlan plan = planner_->Plan(strategy, &summary);
    plan.georeference = scene_.georeference;
    const fs::path strategy_dir = dir_ / strategy;
    MakeDirectories(strategy_dir.string());
    const std::string plan_path = (strategy_dir / "plan.json").string();
    if (!summary.verify.safe())
      throw Error("the " + strategy + " plan failed verification; not written");
    scenes::WriteFlightPlan(plan, plan_path);
    WritePlanReport(*planner_, plan, summary, (strategy_dir / "plan_report").string());
    StrategyResult result;
    result.name = strategy;
    result.budget_s = size_.budget_s;
    result.flight_time_s = plan.summary.duration_s;
    result.path_length_m = plan.summary.length_m;
    result.photos = plan.CaptureCount();
    result.coverage_m2 = summary.coverage_m2;
    result.coverage_fraction = summary.coverage_share;
    result.plan_path = plan_path;
    result.plan_report_dir = (strategy_dir / "plan_report").string();
    result.checked_against = summary.checked_against;
    result.margin_m = plan_options_.margin_m;
    result.timings.push_back({"plan", Seconds(plan_start)});
    std::printf("  %-9s %3d photos, %5.0f s of %.0f s, coverage %.0f m2 (%.1f %% of reachable)\n",
                strategy.c_str(), result.photos, result.flight_time_s, size_.budget_s,
                result.coverage_m2, 100 * result.coverage_fraction);
    report_.strategies.push_back(result);
    plans_.push_back(plan);
  }

  // Predicted before any of them flies, over what any of them sees.
  void PredictRecall() {
    std::vector<std::vector<scenes::Pose>> photo_sets;
    for (const auto& plan : plans_) {
      photo_sets.emplace_back();
      for (const auto& w : plan.waypoints)
        if (w.capture) photo_sets.back().push_back(w.CameraPose());
    }
    const std::vector<double> predicted =
        planner::PredictRecall(planner_->model(), photo_sets, planner::ReconstructabilityOptions());
    for (size_t i = 0; i < plans_.size(); ++i) {
      report_.strategies[i].predicted_recall = predicted[i];
      std::printf("  %-9s predicted recall %.3f\n", kStrategies[i].c_str(), predicted[i]);
    }
  }

  // Each plan against the true scene: what a real flight would have risked
  // (the plans were made on the coarse mesh and the first flight's map).
  void CheckAgainstTheTruth() {
    verifier_.margin_m = plan_options_.margin_m;
    verifier_.alt_min_m = plan_options_.alt_min_m;
    verifier_.alt_max_m = plan_options_.alt_max_m;
    scenes::Mesh truth_mesh = scene_.mesh;
    if (!args_.truth_obstacle.empty()) {
      // Something that was not there for the first flight (a crane, a new
      // mast): the plans are checked against the truth with it.
      scenes::Mesh obstacle = scenes::ReadMesh(args_.truth_obstacle);
      scenes::ValidateMesh(obstacle, args_.truth_obstacle);
      truth_mesh.Append(obstacle);
      std::printf("  the true scene is checked with %s added (%zu triangles, not rendered)\n",
                  args_.truth_obstacle.c_str(), obstacle.triangles.size());
    }
    const scenes::MeshDistance true_distance(truth_mesh);
    for (size_t i = 0; i < plans_.size(); ++i) {
      truth_.push_back(planner::VerifyPlan(plans_[i], true_distance, verifier_));
      report_.strategies[i].true_clearance_m = truth_.back().min_clearance_m;
      for (const auto& v : truth_.back().violations)
        report_.strategies[i].truth_violations.push_back(v.message);
    }
  }

  // --plans-only: the plans' check against the truth, as plans_summary.json.
  void WritePlansSummary() const {
    nlohmann::json j = {{"scene", args_.scene},
                        {"seed", args_.seed},
                        {"budget_s", size_.budget_s},
                        {"margin_m", plan_options_.margin_m},
                        {"free_space", free_space_.has_value()},
                        {"coarse_reused", reuse_}};
    double coarse_seconds = 0;
    for (const auto& stage : coarse_.stages) coarse_seconds += stage.seconds;
    j["coarse_seconds"] = coarse_seconds;
    j["free_space_seconds"] = coarse_.free_space ? coarse_.free_space->seconds : 0.0;
    j["strategies"] = nlohmann::json::array();
    for (size_t i = 0; i < plans_.size(); ++i) {
      int unsafe_legs = 0;
      for (const auto& v : truth_[i].violations)
        unsafe_legs += v.kind == planner::Violation::Kind::kClearance;
      const StrategyResult& r = report_.strategies[i];
      j["strategies"].push_back(
          {{"name", r.name},
           {"photos", r.photos},
           {"flight_time_s", r.flight_time_s},
           {"legs", truth_[i].legs_checked},
           {"unsafe_legs", unsafe_legs},
           {"true_clearance_m", truth_[i].min_clearance_m},
           {"plan_seconds", r.timings.empty() ? 0.0 : r.timings.front().seconds},
           {"predicted_recall", r.predicted_recall},
           {"checked_against", r.checked_against}});
      std::printf("  %-9s against the true scene: %s", r.name.c_str(),
                  truth_[i].BriefReport().c_str());
    }
    WriteFileAtomically((dir_ / "plans_summary.json").string(),
                        [&](std::ostream& o) { o << j.dump(2) << "\n"; });
    std::printf("  %s\n", (dir_ / "plans_summary.json").c_str());
  }

  // 4. Mission files of the optimized plan, each read back and verified
  // against the coarse mesh with the planner's limits.
  void ExportMissions() {
    stages_.Begin("mission files of the optimized plan, each read back and verified");
    const auto t = Clock::now();
    const fs::path mission_dir = dir_ / "optimized" / "missions";
    const scenes::FlightPlan& optimized = plans_[0];
    for (drone_io::MissionFormat format : drone_io::AllMissionFormats()) {
      drone_io::CheckExport(optimized, format);
    }
    drone_io::ImportOptions read_back;
    read_back.georeference = scene_.georeference;
    read_back.camera = optimized.camera;
    read_back.takeoff_enu = optimized.home;  // for the formats that do not store it (Litchi)
    for (drone_io::MissionFormat format : drone_io::AllMissionFormats()) {
      // Split parts (Litchi) are flown one after the other, each starting
      // where the last ended: they are checked joined, as flown.
      const std::vector<std::string> files =
          drone_io::ExportMission(optimized, format, mission_dir.string());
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
          planner::VerifyPlan(flown, planner_->distance(), verifier_, planner_->free_space());
      std::printf("  %-8s %s: %s", drone_io::MissionFormatName(format).c_str(), what.c_str(),
                  check.BriefReport().c_str());
      if (!check.safe()) throw Error(what + " read back breaks the planner's limits; see above");
    }
    report_.shared_timings.push_back({"mission files", Seconds(t)});
  }

  // The headline tolerance is three ground sampling distances, as ETH3D and
  // Tanks and Temples scale theirs; a finer and two coarser ones beside it.
  void ChooseTolerances() {
    const scenes::RayCaster caster(scene_.mesh);
    double gsd_sum = 0;
    for (const auto& plan : plans_) gsd_sum += MeanGsd(plan, size_.photo_width, caster);
    const double gsd = gsd_sum / plans_.size();
    headline_ = std::round(3 * gsd * 100) / 100;
    report_.headline_tau = headline_;
    taus_ = {std::max(0.01, headline_ / 2), headline_, 2 * headline_, 4 * headline_};
  }

  // 5. Each plan flown over the true scene.
  void Fly() {
    stages_.Begin("the three plans flown over the true scene");
    for (size_t i = 0; i < plans_.size(); ++i) {
      const auto t = Clock::now();
      const fs::path flight_dir = dir_ / kStrategies[i] / "flight";
      sim_.image_width = size_.photo_width;
      const drone_io::SimulationSummary flown =
          FlyOrKeep(scene_, report_.scene_mesh_path, plans_[i], sim_, flight_dir, args_.resume);
      flight_dirs_.push_back(flight_dir.string());
      std::printf("  %-9s %d photos in %.1f s; against the true scene: %s", kStrategies[i].c_str(),
                  flown.photos, flown.seconds, truth_[i].BriefReport().c_str());
      report_.strategies[i].timings.push_back({"simulate", Seconds(t)});
    }
  }

  // 6. Each photo set reconstructed; a failure is reported, not thrown, so
  // the others are still measured.
  void ReconstructEach() {
    stages_.Begin(
        "reconstruction of each photo set (COLMAP triangulation with known poses, SGM stereo, "
        "fusion, mesh)");
    models_.assign(plans_.size(), "");
    for (size_t i = 0; i < plans_.size(); ++i) {
      StrategyResult& result = report_.strategies[i];
      reconstruction::ReconstructOptions options =
          FinalOptions(args_, size_, slants_, flight_dirs_[i]);
      options.georeference = scene_.georeference;  // fused.las in the site's UTM zone
      options.resume = args_.resume;
      const fs::path out = dir_ / kStrategies[i] / "reconstruction";
      std::printf("  %s\n", kStrategies[i].c_str());
      try {
        const reconstruction::ReconstructionSummary rs =
            reconstruction::Reconstruct((fs::path(flight_dirs_[i]) / "images").string(),
                                        out.string(), options, ProgressBar(), StagePrinter("    "));
        for (const auto& stage : rs.stages) result.timings.push_back({stage.name, stage.seconds});
        models_[i] = rs.mesh_path;
        result.model_path = rs.mesh_path;
        result.viewer_model_path = rs.textured_preview_path;
        // The files for the user's own tools, relative to the demo folder.
        for (const std::string& path :
             {rs.georeferenced ? rs.georeferenced->las_path : std::string(),
              rs.georeferenced ? rs.georeferenced->dsm_path : std::string(),
              rs.orthophoto ? rs.orthophoto->path : std::string(), rs.textured_obj_path,
              rs.textured_glb_path})
          if (!path.empty() && fs::is_regular_file(path))
            result.outputs.emplace_back(fs::path(path).filename().string(),
                                        fs::relative(path, dir_).string());
      } catch (const Error& e) {
        result.failure = std::string("reconstruction: ") + e.what();
        std::printf("    failed: %s\n", e.what());
      }
    }
  }

  // 7. Recall counts the true surface that some photo of any of the three
  // flights saw, so the strategies are scored over the same surface.
  void Evaluate() {
    stages_.Begin("evaluation against the true scene (tau " + std::to_string(headline_) +
                  " m = 3 x GSD)");
    for (const std::string& flight : flight_dirs_) {
      const auto v =
          reconstruction::EvaluationViewsFromModel((fs::path(flight) / "true" / "sparse").string());
      views_.insert(views_.end(), v.begin(), v.end());
    }
    for (size_t i = 0; i < plans_.size(); ++i) {
      StrategyResult& result = report_.strategies[i];
      if (models_[i].empty()) continue;
      result.taus = taus_;
      const auto t = Clock::now();
      const reconstruction::EvaluationResult eval = Score(models_[i]);
      for (const auto& s : eval.scores) {
        result.precision.push_back(s.precision);
        result.recall.push_back(s.recall);
        result.fscore.push_back(s.f_score);
      }
      result.error_ply = (dir_ / kStrategies[i] / "error.ply").string();
      scenes::WriteMesh(reconstruction::ErrorColoredPoints(eval, taus_.back()), result.error_ply);
      scenes::WriteMesh(reconstruction::CompletenessColoredPoints(eval, taus_.back()),
                        (dir_ / kStrategies[i] / "missing.ply").string());
      result.timings.push_back({"evaluate", Seconds(t)});
      const size_t h = 1;  // the headline tau's index
      std::printf("  %-9s precision %.3f  recall %.3f  F %.3f at %.2f m\n", kStrategies[i].c_str(),
                  result.precision[h], result.recall[h], result.fscore[h], taus_[h]);
    }
  }

  // A model against the true scene over what any of the three flights saw.
  reconstruction::EvaluationResult Score(const std::string& model_path) const {
    reconstruction::EvaluationOptions options;
    options.taus_m = taus_;
    options.threads = args_.threads;
    return reconstruction::Evaluate(scene_.mesh, scenes::ReadPointCloud(model_path), views_,
                                    options);
  }

  // 8 of 9 with --colmap-poses. Each photo set again without known poses,
  // scored the same way; a failure is reported beside the known-pose score.
  void ReconstructFromPhotosAlone() {
    stages_.Begin(
        "reconstruction of each photo set from its photos alone (COLMAP mapper, EXIF GPS "
        "georegistration)");
    for (size_t i = 0; i < plans_.size(); ++i) {
      auto& c = report_.strategies[i].colmap_poses;
      const auto t = Clock::now();
      const fs::path out = dir_ / kStrategies[i] / "reconstruction_colmap_poses";
      std::printf("  %s\n", kStrategies[i].c_str());
      c.photos = report_.strategies[i].photos;
      try {
        reconstruction::ReconstructOptions options = FromPhotosOptions(
            args_, size_, slants_, flight_dirs_[i], out.string(), scene_.georeference);
        options.resume = args_.resume;
        const reconstruction::ReconstructionSummary rs = reconstruction::Reconstruct(
            (fs::path(flight_dirs_[i]) / "images").string(), out.string(), options, ProgressBar());
        c.photos = rs.photos;
        c.registered = rs.registered;
        c.gps_rms_m = rs.reference_rms_m;
        if (report_.strategies[i].taus.empty()) {
          // Scores line up with the known-pose ones, which this strategy lacks.
          c.failure = "not scored: the known-pose reconstruction failed";
          c.seconds = Seconds(t);
          continue;
        }
        const reconstruction::EvaluationResult eval = Score(rs.mesh_path);
        for (const auto& s : eval.scores) {
          c.precision.push_back(s.precision);
          c.recall.push_back(s.recall);
          c.fscore.push_back(s.f_score);
        }
        std::printf("    %d of %d registered (%.3f m RMS to GPS); F %.3f at %.2f m\n", c.registered,
                    c.photos, c.gps_rms_m, c.fscore[1], taus_[1]);
      } catch (const Error& e) {
        c.failure = e.what();
        std::printf("    failed: %s\n", e.what());
      }
      c.seconds = Seconds(t);
    }
  }

  // 8. The report; then a failed reconstruction or an unsafe plan fails the
  // run.
  void WriteReport() {
    stages_.Begin("report");
    report_.shared_timings.push_back({"total", Seconds(run_start_)});
    const fs::path report_dir = dir_ / "report";
    const DemoReportSummary written = WriteDemoReport(report_, report_dir.string());
    for (const std::string& note : written.notes) std::printf("  note: %s\n", note.c_str());
    std::printf("  best F-score at %.2f m: %s\n  %s\n  %s\ndone in %.1f min\n", headline_,
                written.winner.empty() ? "a tie or none" : written.winner.c_str(),
                written.index_html.c_str(), (report_dir / "summary.json").c_str(),
                Seconds(run_start_) / 60);
    for (const StrategyResult& result : report_.strategies) {
      if (!result.failure.empty())
        throw Error(result.name + ": " + result.failure + " (the report shows the rest)");
    }
    ApplySafetyGate(report_.strategies, args_.allow_unsafe);
  }

  inline static const std::vector<std::string> kStrategies = {"optimized", "orbit", "grid"};

  const DemoArgs& args_;
  const DemoSize size_;
  const fs::path dir_;
  const Clock::time_point run_start_;
  bool preset_ = false;
  std::vector<float> slants_;
  Stages stages_;
  DemoReportInput report_;
  scenes::Scene scene_;
  drone_io::SimulatorOptions sim_;
  bool reuse_ = false;
  reconstruction::ReconstructionSummary coarse_;
  scenes::Mesh coarse_mesh_;
  planner::PlannerOptions plan_options_;
  std::optional<scenes::FreeSpaceMap> free_space_;
  std::unique_ptr<planner::Planner> planner_;
  std::vector<scenes::FlightPlan> plans_;
  planner::VerifierOptions verifier_;
  std::vector<planner::VerifyReport> truth_;
  double headline_ = 0;
  std::vector<double> taus_;
  std::vector<reconstruction::EvaluationView> views_;  // the three flights' true cameras
  std::vector<std::string> flight_dirs_, models_;
};

void RunDemo(const DemoArgs& args) { DemoRun(args).Run(); }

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
  cmd->add_option("--stereo-fusion", demo->stereo_fusion,
                  "SGM fusion of the final reconstructions: sum or forest (as reconstruct "
                  "--stereo-fusion)")
      ->capture_default_str();
  cmd->add_option("--forest", demo->forest, "the forest for --stereo-fusion forest")
      ->capture_default_str();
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
  cmd->add_flag("--colmap-poses", demo->colmap_poses,
                "also reconstruct each photo set without known poses (COLMAP's mapper, "
                "georegistered to EXIF GPS) and report registered photos and F beside the "
                "known-pose F");
  cmd->add_flag("--resume", demo->resume,
                "keep what an earlier run into OUTPUT finished from the same inputs: its "
                "simulated flights and reconstruction stages (a killed run goes on where it "
                "stopped)");
  cmd->add_flag("--no-free-space", demo->no_free_space,
                "plan against the coarse mesh only, without the first flight's free-space map");
  cmd->callback([demo] { RunDemo(*demo); });
}

}  // namespace aeroscan::apps
