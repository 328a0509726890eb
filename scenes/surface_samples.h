// Area-uniform point samples on a mesh, with the face normal and triangle of
// each: what coverage planning and reconstruction evaluation both measure
// the surface by.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::scenes {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3f> normals;  // unit face normals (mesh winding)
  std::vector<int> triangles;            // source triangle of each sample
};

// About one sample per spacing² of area: each triangle gets
// floor(area / spacing²) samples plus one more with the remaining
// probability, at uniform random barycentric positions. The random stream
// of each triangle depends only on (seed, triangle), so the result does not
// depend on the thread count. Throws BadInputError for spacing <= 0.
SurfaceSamples SampleSurface(const Mesh& mesh, double spacing_m, std::uint64_t seed);

// The spacing that gives about `count` samples over the mesh's area.
double SpacingForCount(const Mesh& mesh, long count);

}  // namespace aeroscan::scenes
