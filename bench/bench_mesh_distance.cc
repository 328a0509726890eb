// Point-to-mesh and segment-to-mesh distance, the queries the planner, the
// verifier and the evaluation make, timed on aeroscan's distance
// (`scenes::MeshDistance`, Embree's BVH) against CGAL's AABB tree in the
// same run, with the largest disagreement between them:
//   - clearance: is anything within the 5 m margin of a point? (candidate
//     positions and the roadmap's sampled legs), points anywhere in the
//     scene's box up to 10 m above it;
//   - verifier: the exact distance of 1000 random legs, 2-60 m long, that
//     start within 8 m of the surface, up to the margin (ours only: CGAL's
//     tree answers points, not segments; the reference is dense sampling);
//   - evaluation: unbounded distances of points scattered 0.5 m about the
//     surface (fused points against the true mesh), on one thread and on all.
//
//   bench_mesh_distance [--scene block|tower|FILE] [--points N] [--threads T]
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "scenes/mesh_distance.h"
#include "scenes/surface_samples.h"
#include "scenes/synthetic_scene.h"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The baseline: CGAL's AABB tree with its accelerated distance queries.
class CgalDistance {
 public:
  using Kernel = CGAL::Simple_cartesian<double>;
  using Triangle = Kernel::Triangle_3;
  using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
  using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

  explicit CgalDistance(const aeroscan::scenes::Mesh& mesh) {
    for (const Eigen::Vector3i& f : mesh.triangles) {
      const Triangle t(Point(mesh.vertices[f[0]]), Point(mesh.vertices[f[1]]),
                       Point(mesh.vertices[f[2]]));
      if (!t.is_degenerate()) triangles_.push_back(t);
    }
    tree_.insert(triangles_.begin(), triangles_.end());
    tree_.accelerate_distance_queries();
  }
  double Distance(const Eigen::Vector3d& p) const {
    return std::sqrt(tree_.squared_distance(Point(p)));
  }
  // The tree has no bounded query: a clearance test is a full query.
  bool Clear(const Eigen::Vector3d& p, double radius) const { return Distance(p) >= radius; }

 private:
  static Kernel::Point_3 Point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
  std::vector<Triangle> triangles_;
  Tree tree_;
};

}  // namespace

int main(int argc, char** argv) {
  std::string scene_name = "block";
  long points = 400000;
  int threads = omp_get_max_threads();
  CLI::App app{"Distance to a mesh: ours (Embree BVH) against CGAL's AABB tree",
               "bench_mesh_distance"};
  app.add_option("--scene", scene_name, "block, tower or a mesh file")->capture_default_str();
  app.add_option("--points", points, "points of the evaluation row")
      ->check(CLI::Range(1000L, 100000000L))
      ->capture_default_str();
  app.add_option("--threads", threads, "threads of the parallel rows")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  aeroscan::bench::ParseOrExit(app, argc, argv);
  const aeroscan::scenes::Scene scene = aeroscan::scenes::LoadOrGenerateScene(scene_name, 1);
  const aeroscan::scenes::Mesh& mesh = scene.mesh;
  std::printf("mesh: %s, %zu triangles; %d threads for the parallel rows\n", scene_name.c_str(),
              mesh.triangles.size(), threads);

  auto t = Clock::now();
  const aeroscan::scenes::MeshDistance ours(mesh);
  const double ours_build = Since(t);
  t = Clock::now();
  const CgalDistance cgal(mesh);
  const double cgal_build = Since(t);
  std::printf("%-44s %10s %10s %8s %12s\n", "query", "ours s", "CGAL s", "ratio", "max |diff| m");
  std::printf("%-44s %10.3f %10.3f %8.2f %12s\n", "build", ours_build, cgal_build,
              cgal_build / ours_build, "");

  std::mt19937 rng(7);
  const Eigen::Vector3d lo = mesh.BoundsMin(), hi = mesh.BoundsMax();
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()),
      uz(lo.z(), hi.z() + 10);
  const double margin = 5;

  // Clearance at the margin, one thread, as the planner asks it.
  std::vector<Eigen::Vector3d> box_points(points / 4);
  for (auto& p : box_points) p = Eigen::Vector3d(ux(rng), uy(rng), uz(rng));
  t = Clock::now();
  long ours_clear = 0;
  for (const auto& p : box_points) ours_clear += ours.Clear(p, margin);
  const double ours_clear_s = Since(t);
  t = Clock::now();
  long cgal_clear = 0;
  for (const auto& p : box_points) cgal_clear += cgal.Clear(p, margin);
  const double cgal_clear_s = Since(t);
  char label[96];
  std::snprintf(label, sizeof label, "clearance at %.0f m, %zu points, 1 thread", margin,
                box_points.size());
  std::printf("%-44s %10.3f %10.3f %8.2f %12s\n", label, ours_clear_s, cgal_clear_s,
              cgal_clear_s / ours_clear_s, ours_clear == cgal_clear ? "same" : "DIFFERENT");

  // The verifier's exact leg distance, against dense sampling every 1 cm.
  std::uniform_real_distribution<double> len(2, 60), dir(-1, 1);
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> legs;
  while (legs.size() < 1000) {
    const Eigen::Vector3d a(ux(rng), uy(rng), uz(rng));
    const double d = ours.DistanceUpTo(a, 8);
    if (d >= 8 || d < 0.5) continue;
    const Eigen::Vector3d v = Eigen::Vector3d(dir(rng), dir(rng), 0.4 * dir(rng)).normalized();
    legs.push_back({a, a + len(rng) * v});
  }
  t = Clock::now();
  std::vector<double> exact(legs.size());
  for (size_t i = 0; i < legs.size(); ++i)
    exact[i] = ours.SegmentDistanceUpTo(legs[i].first, legs[i].second, margin);
  const double exact_s = Since(t);
  double worst_excess = 0;
  for (size_t i = 0; i < legs.size(); ++i) {
    const double dense = ours.SegmentMinDistance(legs[i].first, legs[i].second, margin, 0.01);
    worst_excess = std::max(worst_excess, exact[i] - dense);  // > 0: exact missed something
  }
  std::printf("%-44s %10.3f %10s %8s %12.1e\n", "verifier: 1000 legs, exact, 1 thread", exact_s,
              "-", "-", worst_excess);

  // Evaluation: unbounded distances of points near the surface.
  const aeroscan::scenes::SurfaceSamples samples =
      aeroscan::scenes::SampleSurface(mesh, aeroscan::scenes::SpacingForCount(mesh, points), 3);
  std::normal_distribution<double> noise(0, 0.5);
  std::vector<Eigen::Vector3d> near = samples.points;
  for (auto& p : near) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  for (int row_threads : {1, threads}) {
    t = Clock::now();
    const std::vector<double> a = ours.Distances(near, row_threads);
    const double ours_s = Since(t);
    t = Clock::now();
    std::vector<double> b(near.size());
    const long n = static_cast<long>(near.size());
#pragma omp parallel for schedule(dynamic, 1024) num_threads(row_threads)
    for (long i = 0; i < n; ++i) b[i] = cgal.Distance(near[i]);
    const double cgal_s = Since(t);
    double diff = 0;
    for (size_t i = 0; i < a.size(); ++i) diff = std::max(diff, std::abs(a[i] - b[i]));
    std::snprintf(label, sizeof label, "evaluation: %zu points, %d thread%s", near.size(),
                  row_threads, row_threads == 1 ? "" : "s");
    std::printf("%-44s %10.3f %10.3f %8.2f %12.1e\n", label, ours_s, cgal_s, cgal_s / ours_s, diff);
  }
  return 0;
}
