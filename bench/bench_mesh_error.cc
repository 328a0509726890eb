// How well the coarse mesh's own error estimate (reconstruction/mesh_error.h)
// covers where the true surface really is. For each demo run folder (its
// scene.ply, coarse/fused.ply and coarse/coarse.ply) it estimates the error
// per vertex from the fused points, samples the true surface, and for the
// true samples within --seen metres of the coarse mesh (the surface it
// reconstructed at all; farther ones are missing, and the air there is
// unknown to the free-space map) prints how far each lies beyond the
// coarse mesh and beyond the padded mesh. A plan that keeps the margin from
// the padded mesh comes at most that excess closer than the margin to the
// true surface (distance is 1-Lipschitz), so the padded excess is what the
// padding leaves uncovered. With the run's coarse/free_space.bt it also
// prints what neither covers: the excess of true samples that lie in air
// the map calls free (the planner keeps the margin from occupied and
// unknown voxels too, so a true sample inside one eats nothing), over every
// true sample below the map's ceiling.
//
//   bench_mesh_error RUN_DIR... [--spacing M] [--seen M] [--json FILE]
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "planner/free_space_clearance.h"
#include "planner/planner.h"
#include "reconstruction/dense_maps.h"
#include "reconstruction/free_space_mapping.h"
#include "reconstruction/mesh_error.h"
#include "reconstruction/sparse_model.h"
#include "scenes/mesh_distance.h"
#include "scenes/mesh_io.h"
#include "scenes/surface_samples.h"

namespace fs = std::filesystem;
using namespace aeroscan;

namespace {

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * v.size()));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

struct Excess {
  double p99 = 0, p999 = 0, max = 0, within_10cm = 0;  // within_10cm: share with excess <= 0.1 m
};

Excess Summarise(const std::vector<double>& e) {
  Excess out;
  out.p99 = Quantile(e, 0.99);
  out.p999 = Quantile(e, 0.999);
  out.max = e.empty() ? 0 : *std::max_element(e.begin(), e.end());
  long ok = 0;
  for (double x : e) ok += x <= 0.1;
  out.within_10cm = e.empty() ? 0 : double(ok) / e.size();
  return out;
}

// The run's map, or (rebuild) a new one from the coarse stage's depth maps
// with `options`, over the box the coarse stage used (fused points and
// cameras).
scenes::FreeSpaceMap RunMap(const fs::path& coarse, const scenes::Mesh& fused, bool rebuild,
                            const reconstruction::FreeSpaceOptions& options,
                            scenes::SpaceVolumes* volumes) {
  if (!rebuild) return scenes::FreeSpaceMap::Read((coarse / "free_space.bt").string());
  const reconstruction::SparseModel model =
      reconstruction::ReadSparseModel((coarse / "sparse").string());
  reconstruction::DenseMapPaths paths;
  paths.depth_dir = (coarse / "dense" / "stereo" / "depth_maps").string();
  const std::vector<reconstruction::DepthView> views = reconstruction::LoadDepthViews(model, paths);
  Eigen::Vector3d lo = fused.BoundsMin(), hi = fused.BoundsMax();
  for (const auto& v : views) {
    lo = lo.cwiseMin(v.pose.Center());
    hi = hi.cwiseMax(v.pose.Center());
  }
  reconstruction::FreeSpaceSummary summary;
  scenes::FreeSpaceMap map = reconstruction::BuildFreeSpaceMap(views, lo, hi, options, &summary);
  *volumes = summary.volumes;
  return map;
}

nlohmann::json RunOne(const fs::path& dir, double spacing, double seen, bool write_uncovered,
                      bool rebuild, const reconstruction::FreeSpaceOptions& map_options) {
  const auto t0 = std::chrono::steady_clock::now();
  const scenes::Mesh truth = scenes::ReadMesh((dir / "scene.ply").string());
  scenes::Mesh coarse = scenes::ReadMesh((dir / "coarse" / "coarse.ply").string());
  const scenes::Mesh fused = scenes::ReadPointCloud((dir / "coarse" / "fused.ply").string());
  reconstruction::MeshErrorSummary estimate;
  coarse.vertex_errors = reconstruction::EstimateMeshError(coarse, fused, {}, &estimate);
  // Padded as the planner pads it.
  const scenes::MeshDistance plain(coarse);
  const std::unique_ptr<scenes::MeshDistance> padded_distance =
      planner::MarginDistance(coarse, planner::PlannerOptions());
  const scenes::MeshDistance& padded = *padded_distance;
  const scenes::SurfaceSamples samples = scenes::SampleSurface(truth, spacing, 1);
  const std::vector<double> d = plain.Distances(samples.points);
  std::vector<Eigen::Vector3d> near;
  std::vector<double> bare;
  for (size_t i = 0; i < d.size(); ++i) {
    if (d[i] > seen) continue;
    near.push_back(samples.points[i]);
    bare.push_back(d[i]);
  }
  const std::vector<double> beyond = padded.Distances(near);
  const Excess a = Summarise(bare), b = Summarise(beyond);
  // Vertices the estimate is least sure of.
  long over_half = 0, over_one = 0, over_two = 0;
  for (float e : coarse.vertex_errors) {
    over_half += e > 0.5f;
    over_one += e > 1.0f;
    over_two += e > 2.0f;
  }
  // What the map leaves: every true sample in air it calls free, with how
  // far it lies beyond both the padded (or the plain) mesh and the nearest
  // occupied or unknown voxel.
  nlohmann::json map_json;
  const fs::path map_path = dir / "coarse" / "free_space.bt";
  std::string map_cells = "— | — | — | —";
  if (rebuild || fs::is_regular_file(map_path)) {
    scenes::SpaceVolumes volumes;
    const scenes::FreeSpaceMap map = RunMap(dir / "coarse", fused, rebuild, map_options, &volumes);
    if (rebuild)
      std::fprintf(stderr, "%s: rebuilt map: %.0f m3 free, %.0f occupied, %.0f unknown\n",
                   dir.c_str(), volumes.free_m3, volumes.occupied_m3, volumes.unknown_m3);
    const Eigen::Vector3d pad = Eigen::Vector3d::Constant(10);
    const planner::FreeSpaceClearance clearance(
        map, truth.BoundsMin() - pad, truth.BoundsMax() + pad, coarse.BoundsMax().z(), 5.0);
    std::vector<Eigen::Vector3d> in_free;
    std::vector<double> in_free_bare;
    long below_ceiling = 0;
    for (size_t i = 0; i < samples.points.size(); ++i) {
      const Eigen::Vector3d& p = samples.points[i];
      if (p.z() > clearance.ceiling_z()) continue;
      ++below_ceiling;
      if (clearance.State(p) != scenes::SpaceState::kFree) continue;
      in_free.push_back(p);
      in_free_bare.push_back(d[i]);
    }
    std::vector<double> in_free_padded = padded.Distances(in_free);
    // The planner keeps the margin from the padded mesh and from occupied
    // and unknown voxels alike, so a true sample eats into it only as far as
    // the nearer of the two lies from it (exact distance to the voxel boxes).
    // To the voxels alone: what the planner's free-space allowance (one
    // voxel diagonal by default) must cover, whatever the mesh does.
    std::vector<double> in_free_voxel(in_free.size());
    for (size_t i = 0; i < in_free.size(); ++i) {
      const double to_voxel = clearance.SegmentDistanceUpTo(in_free[i], in_free[i], 20);
      in_free_voxel[i] = to_voxel;
      in_free_bare[i] = std::min(in_free_bare[i], to_voxel);
      in_free_padded[i] = std::min(in_free_padded[i], to_voxel);
    }
    if (write_uncovered) {
      // The true samples in free air more than 0.1 m beyond the padded mesh,
      // for a look in a viewer.
      scenes::Mesh cloud;
      for (size_t i = 0; i < in_free.size(); ++i)
        if (in_free_padded[i] > 0.1) cloud.vertices.push_back(in_free[i]);
      if (!cloud.vertices.empty())
        scenes::WriteMesh(cloud, (dir / "coarse" / "uncovered_true_surface.ply").string());
    }
    // Every other sample below the ceiling eats nothing: zeros complete the
    // distribution over all of them.
    auto over_all = [&](std::vector<double> v) {
      v.resize(static_cast<size_t>(below_ceiling), 0.0);
      return Summarise(v);
    };
    const Excess fa = over_all(in_free_bare), fb = over_all(in_free_padded),
                 fv = over_all(in_free_voxel);
    map_cells = fmt::format(
        "{:.1f} % | {:.2f} / {:.2f} / {:.2f} | {:.2f} / {:.2f} / {:.2f} | {:.2f} / {:.2f} of "
        "{:.2f}",
        100.0 * in_free.size() / std::max(1L, below_ceiling), fa.p999, Quantile(in_free_bare, 0.99),
        fa.max, fb.p999, Quantile(in_free_padded, 0.99), fb.max, fv.p999, fv.max,
        std::sqrt(3.0) * map.resolution());
    map_json = {{"true_samples_below_ceiling", below_ceiling},
                {"in_free_air", in_free.size()},
                {"excess_over_mesh_p999_m", fa.p999},
                {"excess_over_mesh_max_m", fa.max},
                {"excess_over_padded_mesh_p999_m", fb.p999},
                {"excess_over_padded_mesh_max_m", fb.max},
                {"beyond_blocked_voxels_p999_m", fv.p999},
                {"beyond_blocked_voxels_max_m", fv.max},
                {"voxel_diagonal_m", std::sqrt(3.0) * map.resolution()}};
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "| %s | %zu | %.3f | %.2f / %.2f / %.2f | %.2f / %.2f / %.2f | %.1f %% / %.1f %% | "
      "%.2f / %.2f / %.2f | %ld / %ld / %ld of %zu | %s | %.0f |\n",
      dir.filename().c_str(), near.size(), double(near.size()) / d.size(), a.p99, a.p999, a.max,
      b.p99, b.p999, b.max, 100 * a.within_10cm, 100 * b.within_10cm, estimate.mean_m,
      estimate.p95_m, estimate.max_m, over_half, over_one, over_two, coarse.vertices.size(),
      map_cells.c_str(), secs);
  std::fflush(stdout);
  auto excess = [](const Excess& e) {
    return nlohmann::json{
        {"p99_m", e.p99}, {"p999_m", e.p999}, {"max_m", e.max}, {"within_10cm", e.within_10cm}};
  };
  return {{"run", dir.string()},
          {"true_samples", d.size()},
          {"seen_samples", near.size()},
          {"excess_over_mesh", excess(a)},
          {"excess_over_padded_mesh", excess(b)},
          {"padding",
           {{"mean_m", estimate.mean_m},
            {"p95_m", estimate.p95_m},
            {"max_m", estimate.max_m},
            {"vertices_over_0.5_m", over_half},
            {"vertices_over_1_m", over_one},
            {"vertices_over_2_m", over_two}}},
          {"free_space", map_json},
          {"seconds", secs}};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> runs;
  double spacing = 0.25, seen = 2.0;
  std::string json_path;
  CLI::App app{"The coarse mesh's own error estimate against the true surface", "bench_mesh_error"};
  app.add_option("runs", runs, "demo run folders (scene.ply, coarse/coarse.ply, coarse/fused.ply)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--spacing", spacing, "true-surface sample spacing, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seen", seen, "true samples within this of the coarse mesh count, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the rows as JSON");
  bool write_uncovered = false;
  app.add_flag("--write-uncovered", write_uncovered,
               "write RUN/coarse/uncovered_true_surface.ply: true samples in free air more than "
               "0.1 m beyond the padded mesh");
  bool rebuild = false, no_free_beyond_box = false;
  reconstruction::FreeSpaceOptions map_options;
  app.add_flag("--rebuild-map", rebuild,
               "build the map again from the coarse stage's depth maps (with the options below) "
               "instead of reading coarse/free_space.bt");
  app.add_flag("--no-free-beyond-box", no_free_beyond_box,
               "rebuilt map: depths beyond the site's box mark nothing free");
  app.add_option("--min-free-photos", map_options.min_free_photos,
                 "rebuilt map: photos whose rays must cross a voxel for it to be free")
      ->capture_default_str();
  bench::ParseOrExit(app, argc, argv);
  map_options.free_beyond_box = !no_free_beyond_box;
  std::printf(
      "| run | true samples seen | share of the true surface | beyond the mesh p99 / p99.9 / max "
      "m | beyond the padded mesh p99 / p99.9 / max m | within 0.1 m: mesh / padded | padding "
      "mean / p95 / max m | vertices padded > 0.5 / 1 / 2 m | true surface in air the map calls "
      "free | beyond the mesh and every blocked voxel, p99.9 of all / p99 of those / max m | "
      "beyond the padded mesh and every blocked voxel | beyond every blocked voxel p99.9 of all / "
      "max, of the voxel diagonal m | s "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  nlohmann::json all = nlohmann::json::array();
  for (const std::string& run : runs) {
    try {
      all.push_back(RunOne(run, spacing, seen, write_uncovered, rebuild, map_options));
    } catch (const std::exception& e) {
      std::printf("| %s | failed: %s |\n", run.c_str(), e.what());
      all.push_back({{"run", run}, {"failure", e.what()}});
    }
  }
  if (!json_path.empty()) std::ofstream(json_path) << all.dump(2) << "\n";
  return 0;
}
