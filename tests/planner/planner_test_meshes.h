// Small meshes for planner tests: a ground square and closed boxes.
#pragma once

#include <Eigen/Core>

#include "scenes/mesh.h"

namespace aeroscan::planner::testing {

// Ground square [-half, half]^2 at z = 0, normal up, cut into n x n cells.
inline scenes::Mesh Ground(double half, int n = 4) {
  scenes::Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.emplace_back(-half + 2 * half * i / n, -half + 2 * half * j / n, 0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      m.triangles.emplace_back(a, b, d);
      m.triangles.emplace_back(a, d, c);
    }
  return m;
}

// Closed axis-aligned box, outward normals.
inline scenes::Mesh Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  scenes::Mesh m;
  for (int k = 0; k < 8; ++k) {
    m.vertices.emplace_back((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(),
                            (k & 4) ? hi.z() : lo.z());
  }
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.emplace_back(f[0], f[1], f[2]);
    m.triangles.emplace_back(f[0], f[2], f[3]);
  }
  return m;
}

// A ground square with one building in the middle.
inline scenes::Mesh GroundWithBox(double half = 40, double height = 15) {
  scenes::Mesh m = Ground(half);
  m.Append(Box(Eigen::Vector3d(-8, -6, 0), Eigen::Vector3d(8, 6, height)));
  return m;
}

}  // namespace aeroscan::planner::testing
