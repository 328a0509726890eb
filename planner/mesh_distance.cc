#include "planner/mesh_distance.h"

#include <algorithm>
#include <cmath>

#include "scenes/error.h"

namespace aeroscan::planner {

double PointTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Ericson 5.1.5: closest point by Voronoi regions of the triangle.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return (p - (a + v * ab)).squaredNorm();
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return (p - (a + w * ac)).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (p - (b + w * (c - b))).squaredNorm();
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return (p - (a + ab * v + ac * w)).squaredNorm();
}

MeshDistance::MeshDistance(const scenes::Mesh& mesh, double cell_m) {
  if (mesh.triangles.empty()) throw BadInputError("MeshDistance: the mesh has no triangles");
  for (const Eigen::Vector3i& t : mesh.triangles) {
    a_.push_back(mesh.vertices[t[0]]);
    b_.push_back(mesh.vertices[t[1]]);
    c_.push_back(mesh.vertices[t[2]]);
  }
  const Eigen::Vector3d lo = mesh.BoundsMin(), hi = mesh.BoundsMax();
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-3);
  if (cell_m <= 0) {
    // Mean triangle size, bounded so the grid stays small (<= 4M cells).
    double mean_edge = 0;
    for (size_t i = 0; i < a_.size(); ++i)
      mean_edge += (b_[i] - a_[i]).norm() + (c_[i] - a_[i]).norm();
    mean_edge /= 2.0 * a_.size();
    cell_m = std::max(1.0, 2 * mean_edge);
    while (std::ceil(extent.x() / cell_m) * std::ceil(extent.y() / cell_m) *
               std::ceil(extent.z() / cell_m) >
           4e6) {
      cell_m *= 1.5;
    }
  }
  cell_ = cell_m;
  origin_ = lo;
  for (int k = 0; k < 3; ++k)
    dims_[k] = std::max(1, static_cast<int>(std::ceil(extent[k] / cell_)));
  const size_t cells = static_cast<size_t>(dims_.x()) * dims_.y() * dims_.z();
  std::vector<int> count(cells + 1, 0);
  auto for_cells = [&](size_t i, auto&& visit) {
    const Eigen::Vector3d tlo = a_[i].cwiseMin(b_[i]).cwiseMin(c_[i]);
    const Eigen::Vector3d thi = a_[i].cwiseMax(b_[i]).cwiseMax(c_[i]);
    const Eigen::Vector3i l = CellOf(tlo), h = CellOf(thi);
    for (int z = l.z(); z <= h.z(); ++z)
      for (int y = l.y(); y <= h.y(); ++y)
        for (int x = l.x(); x <= h.x(); ++x)
          visit((static_cast<size_t>(z) * dims_.y() + y) * dims_.x() + x);
  };
  for (size_t i = 0; i < a_.size(); ++i) for_cells(i, [&](size_t c) { ++count[c + 1]; });
  for (size_t c = 0; c < cells; ++c) count[c + 1] += count[c];
  cell_start_ = count;
  cell_items_.resize(count[cells]);
  std::vector<int> fill(count.begin(), count.end() - 1);
  for (size_t i = 0; i < a_.size(); ++i)
    for_cells(i, [&](size_t c) { cell_items_[fill[c]++] = static_cast<int>(i); });
}

Eigen::Vector3i MeshDistance::CellOf(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k) {
    const double f = std::floor((p[k] - origin_[k]) / cell_);
    c[k] = static_cast<int>(std::clamp(f, 0.0, double(dims_[k] - 1)));
  }
  return c;
}

double MeshDistance::DistanceUpTo(const Eigen::Vector3d& p, double radius) const {
  const Eigen::Vector3d r = Eigen::Vector3d::Constant(radius);
  const Eigen::Vector3d grid_hi = origin_ + dims_.cast<double>() * cell_;
  // A ball entirely outside the grid touches no triangle.
  if (((p + r).array() < origin_.array()).any() || ((p - r).array() > grid_hi.array()).any()) {
    return radius;
  }
  const Eigen::Vector3i l = CellOf(p - r), h = CellOf(p + r);
  double best = radius * radius;
  for (int z = l.z(); z <= h.z(); ++z) {
    for (int y = l.y(); y <= h.y(); ++y) {
      for (int x = l.x(); x <= h.x(); ++x) {
        const size_t c = (static_cast<size_t>(z) * dims_.y() + y) * dims_.x() + x;
        for (int k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const int i = cell_items_[k];
          best = std::min(best, PointTriangleDistanceSquared(p, a_[i], b_[i], c_[i]));
        }
      }
    }
  }
  return std::min(radius, std::sqrt(best));
}

double MeshDistance::SegmentMinDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                        double radius, double step, double* where) const {
  const double length = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(step, 1e-3))));
  double best = radius;
  double best_t = 0;
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    const double d = DistanceUpTo(a + t * (b - a), radius);
    if (d < best) {
      best = d;
      best_t = t;
    }
  }
  if (where) *where = best_t;
  return best;
}

bool MeshDistance::SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                                double step) const {
  const double length = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / std::max(step, 1e-3))));
  const double h = length / n;
  const double need = radius + 0.5 * h;
  // Ends first, then the middle out: blocked edges fail early.
  for (int i = 0; i <= n; ++i) {
    const double t = double(i) / n;
    if (!Clear(a + t * (b - a), need)) return false;
  }
  return true;
}

}  // namespace aeroscan::planner
