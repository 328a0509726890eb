#include "planner/mesh_distance.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "base/error.h"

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

namespace {

// Ericson 5.1.9: closest points of segments p1-q1 and p2-q2; `s` is the
// parameter on the first.
double SegmentSegmentDistanceSquared(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1,
                                     const Eigen::Vector3d& p2, const Eigen::Vector3d& q2,
                                     double* s_out) {
  constexpr double kEps = 1e-18;
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= kEps && e <= kEps) {
  } else if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  *s_out = s;
  return (p1 + d1 * s - (p2 + d2 * t)).squaredNorm();
}

}  // namespace

double SegmentTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                      const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c, double* where) {
  // Two convex sets: either the segment crosses the triangle, or a closest
  // pair has an end of the segment or a point on an edge of the triangle.
  const Eigen::Vector3d e1 = b - a, e2 = c - a, d = q - p;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) > 1e-14 * e1.norm() * e2.norm() * std::max(d.norm(), 1e-12)) {
    const double inv = 1.0 / det;
    const Eigen::Vector3d sv = p - a;
    const double u = inv * sv.dot(h);
    const Eigen::Vector3d qv = sv.cross(e1);
    const double v = inv * d.dot(qv), t = inv * e2.dot(qv);
    if (u >= 0 && v >= 0 && u + v <= 1 && t >= 0 && t <= 1) {
      if (where) *where = t;
      return 0;
    }
  }
  double best = PointTriangleDistanceSquared(p, a, b, c), best_t = 0;
  const double at_q = PointTriangleDistanceSquared(q, a, b, c);
  if (at_q < best) {
    best = at_q;
    best_t = 1;
  }
  const Eigen::Vector3d* corners[3] = {&a, &b, &c};
  for (int k = 0; k < 3; ++k) {
    double s = 0;
    const double e = SegmentSegmentDistanceSquared(p, q, *corners[k], *corners[(k + 1) % 3], &s);
    if (e < best) {
      best = e;
      best_t = s;
    }
  }
  if (where) *where = best_t;
  return best;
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

double MeshDistance::SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                         double radius, double* where) const {
  // Triangles in the cells within `radius` of the segment, gathered piece
  // by piece (short pieces keep the boxes tight on long diagonal legs).
  const double length = (b - a).norm();
  const double piece_m = std::max(cell_, radius);
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / piece_m)));
  const Eigen::Vector3d grid_hi = origin_ + dims_.cast<double>() * cell_;
  const double reach = radius + 0.5 * std::sqrt(3.0) * cell_;
  std::vector<int> near;
  for (int piece = 0; piece < pieces; ++piece) {
    const Eigen::Vector3d p0 = a + (b - a) * (double(piece) / pieces);
    const Eigen::Vector3d p1 = a + (b - a) * (double(piece + 1) / pieces);
    const Eigen::Vector3d lo = p0.cwiseMin(p1) - Eigen::Vector3d::Constant(radius);
    const Eigen::Vector3d hi = p0.cwiseMax(p1) + Eigen::Vector3d::Constant(radius);
    if ((hi.array() < origin_.array()).any() || (lo.array() > grid_hi.array()).any()) continue;
    const Eigen::Vector3i l = CellOf(lo), h = CellOf(hi);
    const Eigen::Vector3d d = p1 - p0;
    const double len2 = d.squaredNorm();
    for (int z = l.z(); z <= h.z(); ++z)
      for (int y = l.y(); y <= h.y(); ++y)
        for (int x = l.x(); x <= h.x(); ++x) {
          const Eigen::Vector3d centre =
              origin_ + (Eigen::Vector3d(x, y, z) + Eigen::Vector3d::Constant(0.5)) * cell_;
          const double t = len2 > 0 ? std::clamp((centre - p0).dot(d) / len2, 0.0, 1.0) : 0.0;
          if ((p0 + t * d - centre).norm() > reach) continue;
          const size_t c = (static_cast<size_t>(z) * dims_.y() + y) * dims_.x() + x;
          near.insert(near.end(), cell_items_.begin() + cell_start_[c],
                      cell_items_.begin() + cell_start_[c + 1]);
        }
  }
  std::sort(near.begin(), near.end());
  near.erase(std::unique(near.begin(), near.end()), near.end());
  double best = radius * radius, best_t = 0;
  for (int i : near) {
    double t = 0;
    const double d2 = SegmentTriangleDistanceSquared(a, b, a_[i], b_[i], c_[i], &t);
    if (d2 < best) {
      best = d2;
      best_t = t;
    }
  }
  if (where) *where = best_t;
  return std::min(radius, std::sqrt(best));
}

}  // namespace aeroscan::planner
