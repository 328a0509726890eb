// CGAL Poisson surface reconstruction (its own translation unit: the
// implicit-function and meshing headers are the heaviest we use).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/poisson_surface_reconstruction.h>

#include <map>
#include <string>
#include <utility>

#include "reconstruction/meshing.h"
#include "scenes/error.h"

namespace aeroscan::reconstruction::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using PointWithNormal = std::pair<Point, Vector>;
using Polyhedron = CGAL::Polyhedron_3<Kernel>;

}  // namespace

scenes::Mesh PoissonSurface(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<Eigen::Vector3f>& normals, double spacing) {
  std::vector<PointWithNormal> input;
  input.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    input.emplace_back(Point(points[i].x(), points[i].y(), points[i].z()),
                       Vector(normals[i].x(), normals[i].y(), normals[i].z()));
  }
  // Eigen's conjugate gradient sums in thread order, and CGAL's surface
  // mesher can then trip over a point it already inserted on some runs; one
  // thread makes the result repeatable. The mesher's approximation distance
  // is nudged once or twice if it still trips.
  const int eigen_threads = Eigen::nbThreads();
  Eigen::setNbThreads(1);
  Polyhedron output;
  std::string failure;
  bool ok = false;
  for (double sm_distance : {0.375, 0.33, 0.42}) {
    output.clear();
    try {
      ok = CGAL::poisson_surface_reconstruction_delaunay(
          input.begin(), input.end(), CGAL::First_of_pair_property_map<PointWithNormal>(),
          CGAL::Second_of_pair_property_map<PointWithNormal>(), output, spacing, 20.0, 30.0, sm_distance);
      if (ok) break;
      failure = "CGAL found no implicit surface; check the normals";
    } catch (const CGAL::Failure_exception& e) {
      failure = e.what();
    }
  }
  Eigen::setNbThreads(eigen_threads);
  if (!ok) throw Error("Poisson reconstruction failed: " + failure);
  scenes::Mesh mesh;
  std::map<Polyhedron::Vertex_const_handle, int> index;
  for (auto v = output.vertices_begin(); v != output.vertices_end(); ++v) {
    index[v] = static_cast<int>(mesh.vertices.size());
    const Point& p = v->point();
    mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (auto f = output.facets_begin(); f != output.facets_end(); ++f) {
    auto h = f->facet_begin();
    const int a = index[h->vertex()];
    ++h;
    const int b = index[h->vertex()];
    ++h;
    const int c = index[h->vertex()];
    mesh.triangles.emplace_back(a, b, c);
  }
  return mesh;
}

}  // namespace aeroscan::reconstruction::internal
