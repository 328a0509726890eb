// A reconstructed mesh's estimate of its own error, per vertex: how far the
// true surface may lie from it, from the fused points it was meshed from.
// The planner adds it to its margin where the mesh is unsure (issue: a plan
// held at the margin from a mesh 1 m off comes 1 m closer to the real wall).
//
// Two things make a mesh wrong where it was reconstructed at all. The
// fused points scatter about the true surface (depth noise, which grows
// with distance and grazing angle), and the mesh passes through them
// smoothed and simplified. Both show as the spread of the fused points about
// the mesh: per vertex, a high quantile of the points' distances to the mesh
// over the points nearest the vertex and its one-ring. Where the mesh spans
// air no point supports (a vertex farther than a few point spacings from
// every point), the distance to the nearest point says how far off it may
// be. The error is the larger of the two.
#pragma once

#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::reconstruction {

struct MeshErrorOptions {
  // Quantile of the fused points' distances to the mesh about each vertex,
  // (0, 1]. 0.95: a few outliers do not inflate it, and most of the spread
  // is inside it.
  double quantile = 0.95;
  // Fewer points than this about a vertex (its own and its one-ring's
  // nearest points) give no spread of their own; the vertex takes the
  // largest spread of its neighbours, or the mesh's median. >= 1.
  int min_points = 8;
  // A vertex farther than this many point spacings (the median distance of
  // a point to its nearest neighbour) from every point is unsupported, and
  // its error is at least that distance: meshing interpolates the points and
  // drops edges longer than 5 spacings, so only simplification moves a
  // vertex that far from the data. Nearer, the distance is the cloud's
  // sampling and says nothing (on randomly scattered points 1 vertex in
  // 60 000 has none within 4 spacings, 1 in 80 none within 2.5). > 0.
  double gap_spacings = 4;
  int threads = 0;  // <= 0: all cores

  void Check() const;
};

struct MeshErrorSummary {
  double mean_m = 0, p95_m = 0, max_m = 0;  // over vertices
  long thin_vertices = 0;                   // vertices with fewer than min_points about them
  long unsupported_vertices = 0;            // vertices in a gap of the cloud
  double point_spacing_m = 0;               // median nearest-neighbour distance of the cloud
  double seconds = 0;
};

// Per vertex of `mesh`, metres >= 0, from `fused` (a point cloud in the
// mesh's frame). Throws BadInputError for a mesh without triangles or an
// empty cloud.
std::vector<float> EstimateMeshError(const scenes::Mesh& mesh, const scenes::Mesh& fused,
                                     const MeshErrorOptions& options = {},
                                     MeshErrorSummary* summary = nullptr);

}  // namespace aeroscan::reconstruction
