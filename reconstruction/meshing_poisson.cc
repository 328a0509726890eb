// CGAL Poisson surface reconstruction (its own translation unit: the
// implicit-function and meshing headers are the heaviest we use).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/Poisson_reconstruction_function.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/facets_in_complex_3_to_triangle_mesh.h>
#include <CGAL/make_mesh_3.h>
#include <CGAL/property_map.h>

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "base/error.h"
#include "reconstruction/meshing.h"

namespace aeroscan::reconstruction::internal {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Vector = Kernel::Vector_3;
using PointWithNormal = std::pair<Point, Vector>;
using Polyhedron = CGAL::Polyhedron_3<Kernel>;
using ImplicitFunction = CGAL::Poisson_reconstruction_function<Kernel>;
using Domain = CGAL::Labeled_mesh_domain_3<Kernel>;
using Triangulation = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using Complex = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;

// Surface facets: no angle below 20°, Delaunay balls at most 30 spacings
// wide, and at most 0.375 spacings from the implicit surface (CGAL's
// defaults for Poisson, relative to the point spacing).
constexpr double kFacetAngleDeg = 20.0;
constexpr double kFacetSizeSpacings = 30.0;
constexpr double kFacetDistanceSpacings = 0.375;

}  // namespace

scenes::Mesh PoissonSurface(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<Eigen::Vector3f>& normals, double spacing) {
  std::vector<PointWithNormal> input;
  input.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    input.emplace_back(Point(points[i].x(), points[i].y(), points[i].z()),
                       Vector(normals[i].x(), normals[i].y(), normals[i].z()));
  }
  // Eigen's conjugate gradient sums in thread order: one thread makes the
  // implicit function, and so the mesh, the same on every run.
  struct OneEigenThread {
    int before = Eigen::nbThreads();
    OneEigenThread() { Eigen::setNbThreads(1); }
    ~OneEigenThread() { Eigen::setNbThreads(before); }
  } one_thread;
  Polyhedron output;
  std::string failure;
  try {
    ImplicitFunction function(input.begin(), input.end(),
                              CGAL::First_of_pair_property_map<PointWithNormal>(),
                              CGAL::Second_of_pair_property_map<PointWithNormal>());
    if (function.compute_implicit_function()) {
      // The zero level set is contoured with Mesh_3 inside a sphere five
      // times the points' bounding sphere (the bubble the caller trims). Its
      // refinement is sequential and its random draws seeded, so the mesh
      // is repeatable; the older surface mesher drew from a clock-seeded
      // generator and could stop on "a point already inserted on surface".
      const Point centre = function.get_inner_point();
      const double radius = 5.0 * std::sqrt(function.bounding_sphere().squared_radius());
      const double dichotomy_error = kFacetDistanceSpacings * spacing / 1000.0;
      Domain domain = Domain::create_implicit_mesh_domain(
          function, Kernel::Sphere_3(centre, radius * radius),
          // The domain scales the bound by half its box's diagonal, sqrt(3) radii.
          CGAL::parameters::relative_error_bound = dichotomy_error / (std::sqrt(3.0) * radius));
      const Criteria criteria(CGAL::parameters::facet_angle = kFacetAngleDeg,
                              CGAL::parameters::facet_size = kFacetSizeSpacings * spacing,
                              CGAL::parameters::facet_distance = kFacetDistanceSpacings * spacing);
      const Complex complex = CGAL::make_mesh_3<Complex>(
          domain, criteria, CGAL::parameters::no_perturb(), CGAL::parameters::no_exude(),
          CGAL::parameters::manifold_with_boundary());
      CGAL::facets_in_complex_3_to_triangle_mesh(complex, output);
      if (output.size_of_facets() == 0) failure = "the implicit surface has no facets";
    } else {
      failure = "CGAL found no implicit surface; check the normals";
    }
  } catch (const CGAL::Failure_exception& e) {
    failure = e.what();
  }
  if (!failure.empty()) throw Error("Poisson reconstruction failed: " + failure);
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
