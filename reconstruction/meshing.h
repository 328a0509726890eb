// Surface meshes from dense point clouds, with CGAL.
//
// Advancing front (Cohen-Steiner and Da, The Visual Computer 2004) is the
// default: it interpolates the points, needs no normals, and leaves open
// surfaces open, which suits aerial scenes with no underside. Triangles that
// bridge gaps (an edge longer than a few point spacings) are removed.
//
// Screened Poisson (Kazhdan and Hoppe, ToG 2013, as CGAL implements it)
// needs normals and always closes the surface; over open terrain most of its
// vertices then lie on a bubble above the data, so its output is trimmed to
// the faces near input points.
#pragma once

#include "scenes/mesh.h"

namespace aeroscan::reconstruction {

enum class MeshingMethod { kAdvancingFront, kPoisson };

struct MeshingOptions {
  MeshingMethod method = MeshingMethod::kAdvancingFront;
  // The cloud is thinned on a regular grid to at most this many points
  // before meshing (0 = keep all). Advancing front grows faster than the
  // point count: on a real drone cloud 237k points took 83 s and 775k took
  // 14 minutes (one core, another job running).
  long max_points = 300'000;
  // Advancing front: CGAL's candidate filters (radius ratio bound, wedge
  // half-angle in radians), defaults as CGAL recommends.
  double radius_ratio_bound = 5.0;
  double beta = 0.52;
  // Advancing front: triangles with an edge longer than this many average
  // point spacings are gap bridges and are removed. > 1.
  double max_edge_spacings = 5.0;
  // Poisson: faces whose centroid lies farther than this many average
  // spacings from every input point are removed. > 0.
  double poisson_trim_spacings = 2.0;
  // Edge-collapse simplification to at most this many faces (0 = none).
  long target_faces = 0;
  int threads = 0;

  void Check() const;
};

struct MeshingSummary {
  long input_points = 0;
  long meshed_points = 0;  // after grid thinning
  double average_spacing_m = 0;
  long raw_faces = 0;      // as the method produced them
  long removed_faces = 0;  // long-edge or trimming removals
  long faces = 0;          // in the result
  double seconds = 0;
};

// `cloud` is a point cloud (Mesh without triangles; normals needed for
// Poisson, colours carried over when present). Throws BadInputError for an
// empty cloud or Poisson without normals, Error when CGAL fails.
scenes::Mesh MeshPointCloud(const scenes::Mesh& cloud, const MeshingOptions& options,
                            MeshingSummary* summary = nullptr);

// Edge-collapse simplification (Lindstrom-Turk placement) to at most
// `target_faces` faces; colours follow the nearest surviving vertex.
scenes::Mesh SimplifyMesh(const scenes::Mesh& mesh, long target_faces);

namespace internal {
// The CGAL-heavy stages, each in its own translation unit.
double AverageSpacing(const std::vector<Eigen::Vector3d>& points, int neighbours);
std::vector<int> GridThin(const std::vector<Eigen::Vector3d>& points, double cell_m);
std::vector<Eigen::Vector3i> AdvancingFront(const std::vector<Eigen::Vector3d>& points,
                                            double radius_ratio_bound, double beta);
scenes::Mesh PoissonSurface(const std::vector<Eigen::Vector3d>& points,
                            const std::vector<Eigen::Vector3f>& normals, double spacing);
}  // namespace internal

}  // namespace aeroscan::reconstruction
