// Edge-collapse simplification on a CGAL Surface_mesh (its own translation
// unit). Meshes from reconstruction are polygon soups that may be
// non-manifold; they are oriented and split at non-manifold vertices first.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <array>

#include "base/error.h"
#include "reconstruction/internal/distance_queries.h"
#include "reconstruction/meshing.h"

namespace aeroscan::reconstruction {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;

}  // namespace

scenes::Mesh SimplifyMesh(const scenes::Mesh& mesh, long target_faces) {
  if (target_faces <= 0)
    throw BadInputError("mesh simplification target = " + std::to_string(target_faces) +
                        " faces: must be > 0");
  if (static_cast<long>(mesh.triangles.size()) <= target_faces) return mesh;
  std::vector<Point> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    polygons.push_back({std::size_t(t[0]), std::size_t(t[1]), std::size_t(t[2])});
  SurfaceMesh sm;
  try {
    PMP::repair_polygon_soup(points, polygons);
    PMP::orient_polygon_soup(points, polygons);
    PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
    // Count_stop_predicate counts edges: a triangle mesh has about 1.5 per face.
    SMS::Count_stop_predicate<SurfaceMesh> stop(static_cast<std::size_t>(1.5 * target_faces));
    SMS::edge_collapse(sm, stop);
    sm.collect_garbage();
  } catch (const CGAL::Failure_exception& e) {
    throw Error(std::string("mesh simplification failed in CGAL: ") + e.what());
  }
  scenes::Mesh out;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  for (const auto v : sm.vertices()) {
    index[v.idx()] = static_cast<int>(out.vertices.size());
    const Point& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  for (const auto f : sm.faces()) {
    std::array<int, 3> corner{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) corner[k] = index[v.idx()];
      ++k;
    }
    if (k == 3) out.triangles.emplace_back(corner[0], corner[1], corner[2]);
  }
  if (mesh.HasColors() && !out.vertices.empty()) {
    // Each surviving vertex takes the colour of the nearest original vertex.
    const std::vector<int> source = PointSetDistance(mesh.vertices).NearestIndices(out.vertices);
    for (int s : source) out.vertex_colors.push_back(mesh.vertex_colors[s]);
  }
  return out;
}

}  // namespace aeroscan::reconstruction
