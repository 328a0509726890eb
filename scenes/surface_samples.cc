#include "scenes/surface_samples.h"

#include <cmath>
#include <random>
#include <string>

#include "base/error.h"

namespace aeroscan::scenes {

SurfaceSamples SampleSurface(const Mesh& mesh, double spacing_m, std::uint64_t seed) {
  if (!(spacing_m > 0) || !std::isfinite(spacing_m)) {
    throw BadInputError("surface sample spacing = " + std::to_string(spacing_m) +
                        " m: must be > 0");
  }
  const double per_area = 1.0 / (spacing_m * spacing_m);
  SurfaceSamples samples;
  for (int t = 0; t < static_cast<int>(mesh.triangles.size()); ++t) {
    const Eigen::Vector3d n = mesh.FaceNormal(t);
    const double area = 0.5 * n.norm();
    if (area <= 0) continue;
    std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(t));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    const double expected = area * per_area;
    long count = static_cast<long>(std::floor(expected));
    if (u01(rng) < expected - count) ++count;
    const Eigen::Vector3i& f = mesh.triangles[t];
    const Eigen::Vector3d &a = mesh.vertices[f[0]], &b = mesh.vertices[f[1]],
                          &c = mesh.vertices[f[2]];
    const Eigen::Vector3f normal = (n / (2 * area)).cast<float>();
    for (long k = 0; k < count; ++k) {
      // Uniform on the triangle: fold the unit square onto it.
      double r1 = u01(rng), r2 = u01(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      samples.points.push_back(a + r1 * (b - a) + r2 * (c - a));
      samples.normals.push_back(normal);
      samples.triangles.push_back(t);
    }
  }
  return samples;
}

double SpacingForCount(const Mesh& mesh, long count) {
  if (count <= 0)
    throw BadInputError("surface sample count = " + std::to_string(count) + ": must be > 0");
  return std::sqrt(mesh.SurfaceArea() / static_cast<double>(count));
}

}  // namespace aeroscan::scenes
