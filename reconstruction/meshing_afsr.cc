// CGAL advancing front, average spacing and grid thinning (one translation
// unit: these share the Delaunay and point-set headers).
#include <CGAL/Advancing_front_surface_reconstruction.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/compute_average_spacing.h>
#include <CGAL/grid_simplify_point_set.h>

#include <array>
#include <numeric>

#include "reconstruction/meshing.h"

namespace aeroscan::reconstruction::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

std::vector<Point> ToCgal(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Point> out;
  out.reserve(points.size());
  for (const auto& p : points) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

// Reads the point of an index, so grid thinning can work on indices.
struct IndexPointMap {
  using key_type = int;
  using value_type = Point;
  using reference = const Point&;
  using category = boost::readable_property_map_tag;
  const std::vector<Point>* points = nullptr;
  friend reference get(const IndexPointMap& map, key_type i) { return (*map.points)[i]; }
};

}  // namespace

double AverageSpacing(const std::vector<Eigen::Vector3d>& points, int neighbours) {
  const std::vector<Point> cgal = ToCgal(points);
  return CGAL::compute_average_spacing<CGAL::Sequential_tag>(cgal, neighbours);
}

std::vector<int> GridThin(const std::vector<Eigen::Vector3d>& points, double cell_m) {
  // Thin indices so the caller keeps colours and normals of the survivors.
  std::vector<int> indices(points.size());
  std::iota(indices.begin(), indices.end(), 0);
  const std::vector<Point> cgal = ToCgal(points);
  IndexPointMap map;
  map.points = &cgal;
  const auto kept_end =
      CGAL::grid_simplify_point_set(indices, cell_m, CGAL::parameters::point_map(map));
  indices.erase(kept_end, indices.end());
  return indices;
}

std::vector<Eigen::Vector3i> AdvancingFront(const std::vector<Eigen::Vector3d>& points,
                                            double radius_ratio_bound, double beta) {
  const std::vector<Point> cgal = ToCgal(points);
  std::vector<std::array<std::size_t, 3>> facets;
  CGAL::advancing_front_surface_reconstruction(cgal.begin(), cgal.end(), std::back_inserter(facets),
                                               radius_ratio_bound, beta);
  std::vector<Eigen::Vector3i> triangles;
  triangles.reserve(facets.size());
  for (const auto& f : facets) {
    triangles.emplace_back(static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2]));
  }
  return triangles;
}

}  // namespace aeroscan::reconstruction::internal
