#include "reconstruction/distance_queries.h"

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Simple_cartesian.h>
#include <omp.h>

#include <cmath>

#include "scenes/error.h"

namespace aeroscan::reconstruction {
namespace {

// Distances only, no constructions that need exactness: the plain double
// kernel is the fast and sufficient choice.
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using TriangleIterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, TriangleIterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;
using SearchTraits = CGAL::Search_traits_3<Kernel>;
using Search = CGAL::Orthogonal_k_neighbor_search<SearchTraits>;

Point ToCgal(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

int Threads(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

}  // namespace

struct MeshDistance::Impl {
  std::vector<Triangle> triangles;
  Tree tree;
};

MeshDistance::MeshDistance(const scenes::Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  if (mesh.triangles.empty()) throw BadInputError("distance to a mesh needs triangles; got none");
  impl_->triangles.reserve(mesh.triangles.size());
  for (const Eigen::Vector3i& f : mesh.triangles) {
    const Triangle t(ToCgal(mesh.vertices[f[0]]), ToCgal(mesh.vertices[f[1]]),
                     ToCgal(mesh.vertices[f[2]]));
    if (!t.is_degenerate()) impl_->triangles.push_back(t);
  }
  if (impl_->triangles.empty()) throw BadInputError("distance to a mesh: every triangle is degenerate");
  impl_->tree.insert(impl_->triangles.begin(), impl_->triangles.end());
  impl_->tree.accelerate_distance_queries();
}

MeshDistance::~MeshDistance() = default;

std::vector<double> MeshDistance::Distances(const std::vector<Eigen::Vector3d>& points,
                                            int threads) const {
  std::vector<double> out(points.size());
  const long n = static_cast<long>(points.size());
#pragma omp parallel for schedule(dynamic, 1024) num_threads(Threads(threads))
  for (long i = 0; i < n; ++i) {
    out[i] = std::sqrt(impl_->tree.squared_distance(ToCgal(points[i])));
  }
  return out;
}

struct PointSetDistance::Impl {
  std::unique_ptr<Search::Tree> tree;
};

PointSetDistance::PointSetDistance(const std::vector<Eigen::Vector3d>& points)
    : impl_(std::make_unique<Impl>()) {
  if (points.empty()) throw BadInputError("distance to a point set needs points; got none");
  std::vector<Point> cgal_points;
  cgal_points.reserve(points.size());
  for (const auto& p : points) cgal_points.push_back(ToCgal(p));
  impl_->tree = std::make_unique<Search::Tree>(cgal_points.begin(), cgal_points.end());
  impl_->tree->build();  // build once here; queries from threads only read it
}

PointSetDistance::~PointSetDistance() = default;

std::vector<double> PointSetDistance::Distances(const std::vector<Eigen::Vector3d>& queries,
                                                int threads) const {
  std::vector<double> out(queries.size());
  const long n = static_cast<long>(queries.size());
#pragma omp parallel for schedule(dynamic, 1024) num_threads(Threads(threads))
  for (long i = 0; i < n; ++i) {
    const Search search(*impl_->tree, ToCgal(queries[i]), 1);
    out[i] = std::sqrt(search.begin()->second);
  }
  return out;
}

}  // namespace aeroscan::reconstruction
