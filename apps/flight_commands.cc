// aeroscan orbit | grid | simulate: first flights and the simulator.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "apps/cli_common.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/simulator.h"
#include "planner/flight_patterns.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;

struct PlanBaseArgs {
  std::string camera = "p4pro";
  std::string scene;  // optional: georeference and extents come from it
  unsigned seed = 1;
  double cruise_speed_mps = 5;
  double hover_time_s = 2;
  std::string output;
};

void AddPlanBaseOptions(CLI::App* cmd, PlanBaseArgs& args) {
  cmd->add_option("--camera", args.camera, "camera preset: mavic3e, p4pro, p4m")
      ->capture_default_str();
  cmd->add_option("--scene", args.scene, "scene preset or mesh: its georeference is used");
  cmd->add_option("--seed", args.seed, "seed of a preset scene")->capture_default_str();
  cmd->add_option("--speed", args.cruise_speed_mps, "cruise speed, m/s")->capture_default_str();
  cmd->add_option("--hover", args.hover_time_s, "hover time per photo, s")->capture_default_str();
  cmd->add_option("-o,--output", args.output, "plan.json to write")->required();
}

scenes::FlightPlan PlanBase(const PlanBaseArgs& args, scenes::Scene* scene_out = nullptr) {
  scenes::FlightPlan base;
  base.camera = scenes::CameraPreset(args.camera);
  if (!args.scene.empty()) {
    scenes::Scene scene = scenes::LoadOrGenerateScene(args.scene, args.seed);
    base.georeference = scene.georeference;
    if (scene_out) *scene_out = std::move(scene);
  }
  if (!(args.cruise_speed_mps > 0 && args.cruise_speed_mps <= 30)) {
    throw BadInputError("--speed " + std::to_string(args.cruise_speed_mps) +
                        ": must be in (0, 30] m/s");
  }
  if (!(args.hover_time_s >= 0 && args.hover_time_s <= 60)) {
    throw BadInputError("--hover " + std::to_string(args.hover_time_s) + ": must be in [0, 60] s");
  }
  base.budget.cruise_speed_mps = args.cruise_speed_mps;
  base.budget.hover_time_s = args.hover_time_s;
  return base;
}

void PrintPlan(const scenes::FlightPlan& plan, const std::string& path) {
  std::printf(
      "%s plan: %d photos, %.0f m, %.0f s (%.1f min) at %.1f m/s with %.1f s per photo\n  %s\n",
      plan.summary.strategy.c_str(), plan.summary.photo_count, plan.summary.length_m,
      plan.summary.duration_s, plan.summary.duration_s / 60, plan.budget.cruise_speed_mps,
      plan.budget.hover_time_s, path.c_str());
}

struct OrbitArgs {
  PlanBaseArgs base;
  std::string center = "0,0";
  std::vector<std::string> rings;
  double target_height_m = 0;
  double step_deg = 10;
  bool counter_clockwise = false;
  double start_deg = 0;
};

// "radius,altitude[,pitch]"; without a pitch the camera aims at the target
// axis at target height, as Pix4D's circular missions do.
planner::OrbitRing ParseRing(const std::string& text, double target_height) {
  const std::vector<double> v = ParseNumberList(text, 0, "--ring");
  if (v.size() != 2 && v.size() != 3) {
    throw BadInputError("--ring '" + text + "': expected radius,altitude or radius,altitude,pitch");
  }
  planner::OrbitRing ring;
  ring.radius_m = v[0];
  ring.altitude_m = v[1];
  ring.gimbal_pitch_deg =
      v.size() == 3 ? v[2] : -scenes::RadToDeg(std::atan2(v[1] - target_height, v[0]));
  return ring;
}

scenes::FlightPlan MakeOrbit(const OrbitArgs& args, const scenes::FlightPlan& base) {
  planner::OrbitOptions options;
  options.center = ParseVector2(args.center, "--center");
  options.rings.clear();
  for (const auto& r : args.rings) options.rings.push_back(ParseRing(r, args.target_height_m));
  if (options.rings.empty()) options.rings.push_back(ParseRing("85,60", args.target_height_m));
  options.photo_every_deg = args.step_deg;
  options.clockwise = !args.counter_clockwise;
  options.start_angle_deg = args.start_deg;
  options.speed_mps = base.budget.cruise_speed_mps;
  return planner::MakeOrbitPlan(options, base);
}

void RunOrbit(const OrbitArgs& args) {
  const scenes::FlightPlan plan = MakeOrbit(args, PlanBase(args.base));
  scenes::WriteFlightPlan(plan, args.base.output);
  PrintPlan(plan, args.base.output);
}

struct GridArgs {
  PlanBaseArgs base;
  std::string min_corner = "-60,-60";
  std::string max_corner = "60,60";
  double altitude_m = 60;
  double front = 0.8, side = 0.7;
  double pitch_deg = -90;
  double heading_deg = 0;
  bool crosshatch = false;
};

void RunGrid(const GridArgs& args) {
  planner::GridOptions options;
  options.min_corner = ParseVector2(args.min_corner, "--min");
  options.max_corner = ParseVector2(args.max_corner, "--max");
  options.altitude_m = args.altitude_m;
  options.front_overlap = args.front;
  options.side_overlap = args.side;
  options.gimbal_pitch_deg = args.pitch_deg;
  options.strip_heading_deg = args.heading_deg;
  options.crosshatch = args.crosshatch;
  const scenes::FlightPlan base = PlanBase(args.base);
  options.speed_mps = base.budget.cruise_speed_mps;
  const scenes::FlightPlan plan = planner::MakeGridPlan(options, base);
  scenes::WriteFlightPlan(plan, args.base.output);
  PrintPlan(plan, args.base.output);
}

struct SimulateArgs {
  std::string scene = "block";
  unsigned seed = 1;
  std::string plan;
  std::string output;
  int image_width = 1600;
  int spp = 4;
  int quality = 92;
  double noise = 1.0;
  double sun_azimuth = 135, sun_elevation = 50;
  bool no_depth = false;
  int threads = 0;
};

drone_io::SimulatorOptions SimulatorOptionsFrom(const SimulateArgs& args) {
  drone_io::SimulatorOptions options;
  options.image_width = args.image_width;
  options.jpeg_quality = args.quality;
  options.write_depth = !args.no_depth;
  options.render.samples_per_pixel = args.spp;
  options.render.noise_sigma = args.noise;
  options.render.sun_azimuth_deg = args.sun_azimuth;
  options.render.sun_elevation_deg = args.sun_elevation;
  options.render.threads = args.threads;
  options.render.seed = args.seed;
  options.Check();
  return options;
}

void RunSimulate(const SimulateArgs& args) {
  const drone_io::SimulatorOptions options = SimulatorOptionsFrom(args);
  const scenes::FlightPlan plan = scenes::ReadFlightPlan(args.plan);
  const scenes::Scene scene = scenes::LoadOrGenerateScene(args.scene, args.seed);
  if (plan.CaptureCount() == 0) throw BadInputError(args.plan + ": the plan takes no photos");
  const drone_io::SimulationSummary summary =
      drone_io::SimulateFlight(scene, plan, options, args.output, ProgressBar());
  std::printf("simulated %d photos in %.1f s (%.2f s per photo) into %s\n", summary.photos,
              summary.seconds, summary.seconds / std::max(1, summary.photos),
              summary.images_dir.c_str());
}

}  // namespace

void AddFlightCommands(CLI::App& app) {
  auto orbit = std::make_shared<OrbitArgs>();
  CLI::App* orbit_cmd =
      app.add_subcommand("orbit", "Circular mission: rings of photos around a target (plan.json)");
  AddPlanBaseOptions(orbit_cmd, orbit->base);
  orbit_cmd->add_option("--center", orbit->center, "target east,north in metres")
      ->capture_default_str();
  orbit_cmd->add_option(
      "--ring", orbit->rings,
      "radius,altitude[,pitch] in metres/degrees; repeat for more rings (default 85,60)");
  orbit_cmd
      ->add_option("--target-height", orbit->target_height_m,
                   "height the camera aims at when a ring gives no pitch, metres")
      ->capture_default_str();
  orbit_cmd->add_option("--step", orbit->step_deg, "degrees between photos")->capture_default_str();
  orbit_cmd->add_flag("--counter-clockwise", orbit->counter_clockwise,
                      "fly counter-clockwise seen from above");
  orbit_cmd
      ->add_option("--start", orbit->start_deg,
                   "bearing of the first photo from the target, degrees")
      ->capture_default_str();
  orbit_cmd->callback([orbit] { RunOrbit(*orbit); });

  auto grid = std::make_shared<GridArgs>();
  CLI::App* grid_cmd = app.add_subcommand("grid", "Lawnmower mission over a rectangle (plan.json)");
  AddPlanBaseOptions(grid_cmd, grid->base);
  grid_cmd->add_option("--min", grid->min_corner, "rectangle corner east,north (m)")
      ->capture_default_str();
  grid_cmd->add_option("--max", grid->max_corner, "opposite corner east,north (m)")
      ->capture_default_str();
  grid_cmd->add_option("--altitude", grid->altitude_m, "above take-off, metres")
      ->capture_default_str();
  grid_cmd->add_option("--front-overlap", grid->front, "0..0.95")->capture_default_str();
  grid_cmd->add_option("--side-overlap", grid->side, "0..0.95")->capture_default_str();
  grid_cmd->add_option("--pitch", grid->pitch_deg, "gimbal pitch, degrees (-90 nadir)")
      ->capture_default_str();
  grid_cmd->add_option("--heading", grid->heading_deg, "strip direction, degrees from north")
      ->capture_default_str();
  grid_cmd->add_flag("--crosshatch", grid->crosshatch, "second pass at 90 degrees");
  grid_cmd->callback([grid] { RunGrid(*grid); });

  auto sim = std::make_shared<SimulateArgs>();
  CLI::App* sim_cmd = app.add_subcommand(
      "simulate", "Fly a plan over a scene: photos with EXIF/XMP, true poses and depth");
  sim_cmd->add_option("--scene", sim->scene, "scene preset or mesh file")->capture_default_str();
  sim_cmd->add_option("--seed", sim->seed, "seed of a preset scene and of sensor noise")
      ->capture_default_str();
  sim_cmd->add_option("--plan", sim->plan, "plan.json to fly")->required();
  sim_cmd->add_option("-o,--output", sim->output, "output folder")->required();
  sim_cmd
      ->add_option("--image-width", sim->image_width,
                   "photo width in pixels (0 = camera's full size)")
      ->capture_default_str();
  sim_cmd->add_option("--spp", sim->spp, "samples per pixel: 1, 4, 9 or 16")->capture_default_str();
  sim_cmd->add_option("--quality", sim->quality, "JPEG quality 1..100")->capture_default_str();
  sim_cmd->add_option("--noise", sim->noise, "sensor noise sigma, 8-bit levels")
      ->capture_default_str();
  sim_cmd->add_option("--sun-azimuth", sim->sun_azimuth, "degrees from north")
      ->capture_default_str();
  sim_cmd->add_option("--sun-elevation", sim->sun_elevation, "degrees above horizon")
      ->capture_default_str();
  sim_cmd->add_flag("--no-depth", sim->no_depth, "skip the true depth maps");
  sim_cmd->add_option("--threads", sim->threads, "threads (0 = all cores)")->capture_default_str();
  sim_cmd->callback([sim] { RunSimulate(*sim); });
}

}  // namespace aeroscan::apps
