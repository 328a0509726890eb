// Optimized (coverage + orienteering ILP, Roberts et al. ICCV 2017) against
// orbit and grid baselines at the same budget and camera, on the block and
// tower presets and the two real meshes of ../shared/data/meshes; then the
// verifier sweep: optimized plans for 50 random budgets and homes, every one
// checked. Prints one table; timings depend on the machine and its load.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "base/error.h"
#include "bench/bench_args.h"
#include "planner/planner.h"
#include "scenes/mesh_io.h"
#include "scenes/ray_caster.h"
#include "scenes/synthetic_scene.h"

namespace {

using aeroscan::planner::Planner;
using aeroscan::planner::PlannerOptions;
using aeroscan::planner::PlannerSummary;

struct Case {
  std::string name;
  std::string source;  // preset or file
  double budget_s;
};

std::string DataDir() {
  const char* env = std::getenv("AEROSCAN_DATA_DIR");
  return env ? env : AEROSCAN_DEFAULT_DATA_DIR;
}

aeroscan::scenes::Mesh LoadMesh(const Case& c) {
  return aeroscan::scenes::LoadOrGenerateScene(c.source, 1).mesh;
}

double Total(const PlannerSummary& s) {
  double t = 0;
  for (const auto& [k, v] : s.seconds) t += v;
  return t;
}

// Two budgets on the presets (the advantage of choosing views shrinks as
// the budget approaches what covering everything takes), and the shared
// meshes when present.
std::vector<Case> Cases() {
  const std::string meshes = DataDir() + "/meshes/";
  std::vector<Case> cases = {{"block", "block", 300},
                             {"block", "block", 600},
                             {"tower", "tower", 300},
                             {"tower", "tower", 600}};
  for (const auto& [name, file, budget] :
       {std::tuple<const char*, const char*, double>{"gazebo_school", "gazebo_school.ply", 300},
        {"delft", "delft_lod1_buildings_terrain.obj", 900}}) {
    if (std::filesystem::exists(meshes + file))
      cases.push_back({name, meshes + file, budget});
    else
      std::printf("skipping %s: %s not found (set AEROSCAN_DATA_DIR)\n", name,
                  (meshes + file).c_str());
  }
  return cases;
}

// One row of the table: the three strategies at one budget.
void TableRow(const Case& c, const PlannerOptions& base) {
  PlannerOptions o = base;
  o.budget_s = c.budget_s;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    Planner planner(LoadMesh(c), o);
    PlannerSummary opt, orbit, grid;
    planner.PlanOptimized(&opt);
    const double plan_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    planner.PlanOrbit(&orbit);
    planner.PlanGrid(&grid);
    const double best = std::max(orbit.coverage_m2, grid.coverage_m2);
    std::printf(
        "%-14s %6.0fs | %10.1f %10.1f %10.1f | %5.2fx | %5d %5d %5d | %8.1f %8.1f | %s, %.2f "
        "%%%s\n",
        c.name.c_str(), c.budget_s, opt.coverage_m2, orbit.coverage_m2, grid.coverage_m2,
        best > 0 ? opt.coverage_m2 / best : INFINITY, opt.photo_count, orbit.photo_count,
        grid.photo_count, plan_s, opt.seconds["ilp"], opt.ilp_status.c_str(), 100 * opt.ilp_gap,
        opt.verify.safe() && orbit.verify.safe() && grid.verify.safe() ? "" : "  VERIFY FAILED");
    std::printf("    stages (s):");
    for (const auto& [k, v] : opt.seconds) std::printf(" %s %.2f", k.c_str(), v);
    std::printf(
        " | total %.1f; durations opt/orbit/grid %.0f/%.0f/%.0f s; reachable %.1f m2, greedy "
        "bound %.1f m2; ILP %d nodes %d edges %d rounds %d cuts\n",
        Total(opt), opt.duration_s, orbit.duration_s, grid.duration_s, opt.reachable_max_m2,
        opt.greedy_bound_m2, opt.ilp_nodes, opt.ilp_edges, opt.ilp_rounds, opt.ilp_cuts);
    std::printf("    orbit: %s; grid: %s\n", orbit.fit.c_str(), grid.fit.c_str());
    std::fflush(stdout);
  } catch (const std::exception& e) {
    std::printf("%-14s failed: %s\n", c.name.c_str(), e.what());
  }
}

// 50 optimized plans at random budgets and homes over the meshes, each
// checked by the verifier.
void VerifierSweep(const std::vector<Case>& all, const PlannerOptions& base) {
  std::printf("\nverifier sweep: 50 optimized plans, random budgets (120-900 s) and homes, %s\n",
              "2000 samples / 250 candidates / ILP 2 s each");
  std::mt19937 rng(2017);
  int runs = 0, violations = 0, unsafe_plans = 0, refused_homes = 0;
  std::vector<aeroscan::scenes::Mesh> loaded;
  std::vector<Case> cases;
  for (const Case& c : all) {
    bool seen = false;
    for (const Case& d : cases) seen = seen || d.source == c.source;
    if (!seen) cases.push_back(c);
  }
  for (const Case& c : cases) loaded.push_back(LoadMesh(c));
  while (runs < 50) {
    const int k = rng() % cases.size();
    const aeroscan::scenes::Mesh& mesh = loaded[k];
    const Eigen::Vector3d lo = mesh.BoundsMin(), hi = mesh.BoundsMax();
    std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), ub(120, 900);
    PlannerOptions o = base;
    o.sample_count = 2000;
    o.candidate_count = 250;
    o.ilp_time_limit_s = 2;
    o.ilp_max_nodes = 80;
    o.budget_s = ub(rng);
    o.seed = rng();
    // A random ground point: the highest surface under a random x, y.
    aeroscan::scenes::RayCaster caster(mesh);
    aeroscan::scenes::Ray ray;
    const double x = ux(rng), y = uy(rng);
    ray.origin = Eigen::Vector3f(x, y, hi.z() + 5);
    ray.direction = -Eigen::Vector3f::UnitZ();
    const auto hit = caster.Intersect(ray);
    o.home = Eigen::Vector3d(x, y, hit.hit() ? hi.z() + 5 - hit.t : lo.z());
    try {
      Planner planner(mesh, o);
      PlannerSummary s;
      planner.PlanOptimized(&s);
      ++runs;
      violations += static_cast<int>(s.verify.violations.size());
      if (!s.verify.safe()) {
        ++unsafe_plans;
        std::printf("  UNSAFE %s budget %.0f home (%.1f, %.1f, %.1f):\n%s", cases[k].name.c_str(),
                    o.budget_s, o.home.x(), o.home.y(), o.home.z(), s.verify.BriefReport().c_str());
      }
    } catch (const aeroscan::BadInputError& e) {
      ++refused_homes;  // home on a roof edge, under a bridge, too close to a wall: refused, as
                        // it should be
    }
  }
  std::printf(
      "verifier sweep: %d plans, %d unsafe, %d violations (%d random homes refused as bad "
      "input)\n",
      runs, unsafe_plans, violations, refused_homes);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int ilp_nodes = 0;
  std::string only;
  CLI::App app{
      "Optimized against orbit and grid at the same budget on four meshes, then the verifier sweep",
      "bench_planner"};
  app.add_flag("--quick", quick, "fewer samples and candidates");
  app.add_option("--only", only, "one mesh of the table");
  app.add_option("--ilp-nodes", ilp_nodes, "ILP node limit (0: the planner's default)")
      ->check(CLI::NonNegativeNumber);
  bool no_sweep = false, sweep_only = false;
  app.add_flag("--no-sweep", no_sweep, "the table only");
  app.add_flag("--sweep-only", sweep_only, "the verifier sweep only");
  aeroscan::bench::ParseOrExit(app, argc, argv);
  const std::vector<Case> cases = Cases();
  PlannerOptions base;
  base.sample_count = quick ? 5000 : 20000;
  base.candidate_count = quick ? 500 : 2000;
  if (ilp_nodes > 0) base.ilp_max_nodes = ilp_nodes;
  std::printf(
      "planner benchmark: %d samples, %d candidates, ILP limit %.0f s gap %.0f %%, %d max ILP "
      "nodes, "
      "margin %.0f m, altitude %.0f-%.0f m, %.0f m/s, %.0f s per photo, camera %s, %d threads\n",
      base.sample_count, base.candidate_count, base.ilp_time_limit_s, 100 * base.ilp_relative_gap,
      base.ilp_max_nodes, base.margin_m, base.alt_min_m, base.alt_max_m, base.cruise_speed_mps,
      base.hover_time_s, base.camera_preset.c_str(), omp_get_max_threads());
  if (!sweep_only) {
    std::printf("\n%-14s %7s | %10s %10s %10s | %6s | %5s %5s %5s | %8s %8s | %s\n", "mesh",
                "budget", "f_opt m2", "f_orbit", "f_grid", "ratio", "n_opt", "n_orb", "n_grd",
                "plan s", "ilp s", "ILP status, gap");
    for (const Case& c : cases) {
      if (only.empty() || c.name == only) TableRow(c, base);
    }
  }
  if (!no_sweep) VerifierSweep(cases, base);
  return 0;
}
