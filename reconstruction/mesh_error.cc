#include "reconstruction/mesh_error.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/internal/distance_queries.h"
#include "scenes/mesh_distance.h"

namespace aeroscan::reconstruction {

void MeshErrorOptions::Check() const {
  const OptionCheck check("MeshErrorOptions");
  if (!(quantile > 0 && quantile <= 1)) check.Fail("quantile", quantile, "must be in (0, 1]");
  if (min_points < 1) check.Fail("min_points", min_points, "must be >= 1");
  if (!(gap_spacings > 0)) check.Fail("gap_spacings", gap_spacings, "must be > 0");
}

namespace {

// Each vertex's neighbours across the mesh's edges.
std::vector<std::vector<int>> OneRings(const scenes::Mesh& mesh) {
  std::vector<std::vector<int>> ring(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      ring[t[k]].push_back(t[(k + 1) % 3]);
      ring[t[k]].push_back(t[(k + 2) % 3]);
    }
  }
  for (auto& r : ring) {
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  return ring;
}

double Quantile(std::vector<double>* values, double q) {
  const size_t n = values->size();
  const size_t k = std::clamp<size_t>(static_cast<size_t>(std::ceil(q * n)), 1, n) - 1;
  std::nth_element(values->begin(), values->begin() + static_cast<long>(k), values->end());
  return (*values)[k];
}

// The spread of the fused points about the mesh near each vertex: the
// quantile of the distances of the points nearest the vertex and its
// one-ring; NaN where fewer than min_points are there.
std::vector<double> Spread(const scenes::Mesh& mesh, const std::vector<double>& point_distance,
                           const std::vector<int>& nearest_vertex,
                           const std::vector<std::vector<int>>& ring,
                           const MeshErrorOptions& options, long* thin) {
  std::vector<std::vector<double>> own(mesh.vertices.size());
  for (size_t p = 0; p < nearest_vertex.size(); ++p)
    own[nearest_vertex[p]].push_back(point_distance[p]);
  std::vector<double> spread(mesh.vertices.size(), NAN);
  *thin = 0;
  std::vector<double> pool;
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    pool = own[v];
    for (int n : ring[v]) pool.insert(pool.end(), own[n].begin(), own[n].end());
    if (static_cast<int>(pool.size()) < options.min_points) {
      ++*thin;
      continue;
    }
    spread[v] = Quantile(&pool, options.quantile);
  }
  return spread;
}

// Vertices without a spread of their own take their neighbours' largest,
// ring by ring; any left (an island without points) the median spread.
void FillThin(const std::vector<std::vector<int>>& ring, std::vector<double>* spread) {
  std::vector<double> known;
  for (double s : *spread)
    if (!std::isnan(s)) known.push_back(s);
  const double median = known.empty() ? 0.0 : Quantile(&known, 0.5);
  for (int round = 0; round < 8; ++round) {
    std::vector<double> next = *spread;
    bool any = false;
    for (size_t v = 0; v < spread->size(); ++v) {
      if (!std::isnan((*spread)[v])) continue;
      for (int n : ring[v])
        if (!std::isnan((*spread)[n]))
          next[v] = std::isnan(next[v]) ? (*spread)[n] : std::max(next[v], (*spread)[n]);
      any |= std::isnan(next[v]);
    }
    *spread = std::move(next);
    if (!any) break;
  }
  for (double& s : *spread)
    if (std::isnan(s)) s = median;
}

}  // namespace

std::vector<float> EstimateMeshError(const scenes::Mesh& mesh, const scenes::Mesh& fused,
                                     const MeshErrorOptions& options, MeshErrorSummary* summary) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  if (fused.vertices.empty())
    throw BadInputError("mesh error: the fused cloud is empty; nothing to estimate it from");
  const scenes::MeshDistance to_mesh(mesh);  // refuses a mesh without triangles
  const std::vector<double> point_distance = to_mesh.Distances(fused.vertices, options.threads);
  const std::vector<int> nearest_vertex =
      PointSetDistance(mesh.vertices).NearestIndices(fused.vertices, options.threads);
  const PointSetDistance to_points(fused.vertices);
  const std::vector<double> support = to_points.Distances(mesh.vertices, options.threads);
  // The cloud's spacing from up to 5000 of its points, evenly through it.
  std::vector<Eigen::Vector3d> probes;
  const size_t stride = std::max<size_t>(1, fused.vertices.size() / 5000);
  for (size_t i = 0; i < fused.vertices.size(); i += stride) probes.push_back(fused.vertices[i]);
  std::vector<double> spacing = to_points.KthDistances(probes, 2, options.threads);
  const double point_spacing = Quantile(&spacing, 0.5);
  const double gap = options.gap_spacings * point_spacing;
  const std::vector<std::vector<int>> ring = OneRings(mesh);
  MeshErrorSummary s;
  s.point_spacing_m = point_spacing;
  std::vector<double> spread =
      Spread(mesh, point_distance, nearest_vertex, ring, options, &s.thin_vertices);
  FillThin(ring, &spread);
  std::vector<float> error(mesh.vertices.size());
  double sum = 0;
  for (size_t v = 0; v < error.size(); ++v) {
    const bool unsupported = support[v] > gap;
    s.unsupported_vertices += unsupported;
    error[v] = static_cast<float>(unsupported ? std::max(spread[v], support[v]) : spread[v]);
    sum += error[v];
    s.max_m = std::max(s.max_m, static_cast<double>(error[v]));
  }
  if (!error.empty()) {
    s.mean_m = sum / error.size();
    std::vector<double> all(error.begin(), error.end());
    s.p95_m = Quantile(&all, 0.95);
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return error;
}

}  // namespace aeroscan::reconstruction
