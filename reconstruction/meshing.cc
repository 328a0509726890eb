#include "reconstruction/meshing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/internal/distance_queries.h"

namespace aeroscan::reconstruction {
namespace {

// Keeps the listed points (and their attributes) in order.
scenes::Mesh Subset(const scenes::Mesh& cloud, const std::vector<int>& keep) {
  scenes::Mesh out;
  out.vertices.reserve(keep.size());
  for (int i : keep) {
    out.vertices.push_back(cloud.vertices[i]);
    if (cloud.HasColors()) out.vertex_colors.push_back(cloud.vertex_colors[i]);
    if (cloud.HasNormals()) out.vertex_normals.push_back(cloud.vertex_normals[i]);
  }
  return out;
}

// Drops vertices no triangle uses, renumbering the triangles.
void RemoveUnusedVertices(scenes::Mesh& mesh) {
  std::vector<int> remap(mesh.vertices.size(), -1);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) remap[t[k]] = 0;
  }
  scenes::Mesh out;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (remap[i] < 0) continue;
    remap[i] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(mesh.vertices[i]);
    if (mesh.HasColors()) out.vertex_colors.push_back(mesh.vertex_colors[i]);
  }
  for (const auto& t : mesh.triangles)
    out.triangles.emplace_back(remap[t[0]], remap[t[1]], remap[t[2]]);
  mesh = std::move(out);
}

}  // namespace

void MeshingOptions::Check() const {
  const OptionCheck check("MeshingOptions");
  if (max_points < 0)
    check.Fail("max_points", static_cast<double>(max_points), "must be >= 0 (0 = all)");
  if (!(radius_ratio_bound > 0))
    check.Fail("radius_ratio_bound", radius_ratio_bound, "must be > 0");
  if (!(beta > 0 && beta < 1.57)) check.Fail("beta", beta, "must be in (0, pi/2) radians");
  if (!(max_edge_spacings > 1)) check.Fail("max_edge_spacings", max_edge_spacings, "must be > 1");
  if (!(poisson_trim_spacings > 0))
    check.Fail("poisson_trim_spacings", poisson_trim_spacings, "must be > 0");
  if (target_faces < 0)
    check.Fail("target_faces", static_cast<double>(target_faces), "must be >= 0 (0 = keep all)");
}

scenes::Mesh MeshPointCloud(const scenes::Mesh& cloud, const MeshingOptions& options,
                            MeshingSummary* summary) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  if (cloud.vertices.size() < 3) {
    throw BadInputError("meshing needs at least 3 points; the cloud has " +
                        std::to_string(cloud.vertices.size()));
  }
  if (options.method == MeshingMethod::kPoisson && !cloud.HasNormals()) {
    throw BadInputError(
        "Poisson meshing needs a normal per point; the cloud has none (use advancing front)");
  }
  MeshingSummary s;
  s.input_points = static_cast<long>(cloud.vertices.size());
  scenes::Mesh points = cloud;
  points.triangles.clear();
  points.face_materials.clear();
  // Thin on a grid until the budget holds. A surface's point count falls
  // with the square of the cell size, which sets the first guess.
  if (options.max_points > 0 && static_cast<long>(points.vertices.size()) > options.max_points) {
    double cell = internal::AverageSpacing(points.vertices, 6) *
                  std::sqrt(static_cast<double>(points.vertices.size()) / options.max_points);
    for (int round = 0; round < 8 && static_cast<long>(points.vertices.size()) > options.max_points;
         ++round) {
      points = Subset(points, internal::GridThin(points.vertices, cell));
      cell *= 1.25;
    }
  }
  s.meshed_points = static_cast<long>(points.vertices.size());
  s.average_spacing_m = internal::AverageSpacing(points.vertices, 6);
  scenes::Mesh mesh;
  if (options.method == MeshingMethod::kAdvancingFront) {
    mesh.vertices = points.vertices;
    mesh.vertex_colors = points.vertex_colors;
    const auto triangles =
        internal::AdvancingFront(points.vertices, options.radius_ratio_bound, options.beta);
    s.raw_faces = static_cast<long>(triangles.size());
    const double max_edge = options.max_edge_spacings * s.average_spacing_m;
    for (const auto& t : triangles) {
      const auto& a = mesh.vertices[t[0]];
      const auto& b = mesh.vertices[t[1]];
      const auto& c = mesh.vertices[t[2]];
      if ((a - b).norm() > max_edge || (b - c).norm() > max_edge || (c - a).norm() > max_edge) {
        ++s.removed_faces;
        continue;
      }
      mesh.triangles.push_back(t);
    }
  } else {
    const scenes::Mesh closed =
        internal::PoissonSurface(points.vertices, points.vertex_normals, s.average_spacing_m);
    s.raw_faces = static_cast<long>(closed.triangles.size());
    std::vector<Eigen::Vector3d> centroids;
    centroids.reserve(closed.triangles.size());
    for (const auto& t : closed.triangles) {
      centroids.push_back((closed.vertices[t[0]] + closed.vertices[t[1]] + closed.vertices[t[2]]) /
                          3);
    }
    const std::vector<double> gap =
        PointSetDistance(points.vertices).Distances(centroids, options.threads);
    mesh.vertices = closed.vertices;
    const double limit = options.poisson_trim_spacings * s.average_spacing_m;
    for (size_t i = 0; i < closed.triangles.size(); ++i) {
      if (gap[i] > limit) {
        ++s.removed_faces;
        continue;
      }
      mesh.triangles.push_back(closed.triangles[i]);
    }
    if (points.HasColors() && !mesh.vertices.empty()) {
      for (int k :
           PointSetDistance(points.vertices).NearestIndices(mesh.vertices, options.threads)) {
        mesh.vertex_colors.push_back(points.vertex_colors[k]);
      }
    }
  }
  RemoveUnusedVertices(mesh);
  if (mesh.triangles.empty()) {
    throw Error("meshing produced no triangles from " + std::to_string(s.meshed_points) +
                " points (too sparse or all on a line?)");
  }
  if (options.target_faces > 0) mesh = SimplifyMesh(mesh, options.target_faces);
  s.faces = static_cast<long>(mesh.triangles.size());
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return mesh;
}

}  // namespace aeroscan::reconstruction
