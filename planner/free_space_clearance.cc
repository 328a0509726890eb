#include "planner/free_space_clearance.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/error.h"

namespace aeroscan::planner {
namespace {

constexpr double kSqrt3 = 1.7320508075688772;
constexpr long kMaxCells = 100l * 1000 * 1000;
constexpr std::uint8_t kFree = 0, kOccupied = 1, kUnknown = 2;

// One pass of the 1-D squared distance transform of sampled function f
// (lower envelope of parabolas), n samples with unit spacing, in place.
void DistanceTransform1d(float* f, int n, long stride, std::vector<float>& d, std::vector<int>& v,
                         std::vector<float>& z) {
  const float inf = std::numeric_limits<float>::infinity();
  d.resize(n);
  v.resize(n);
  z.resize(n + 1);
  int k = -1;
  for (int q = 0; q < n; ++q) {
    const float fq = f[q * stride];
    if (fq == inf) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    float s;
    while (true) {
      const int p = v[k];
      s = ((fq + float(q) * q) - (f[p * stride] + float(p) * p)) / (2.0f * (q - p));
      if (s <= z[k] && k > 0) {
        --k;
      } else {
        break;
      }
    }
    if (s <= z[k]) {  // k == 0 and the new parabola hides the first one
      v[0] = q;
      z[0] = -inf;
      z[1] = inf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = inf;
  }
  if (k < 0) return;  // nothing finite on this line
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const float dq = float(q - v[j]);
    d[q] = dq * dq + f[v[j] * stride];
  }
  for (int q = 0; q < n; ++q) f[q * stride] = d[q];
}

// Distance from a-b to the box [lo, hi] and its parameter: the distance to
// a convex set is convex along a line, so golden-section search finds the
// minimum to float precision.
double SegmentBoxDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                          const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double* where) {
  auto f = [&](double t) {
    const Eigen::Vector3d p = a + t * (b - a);
    return (p.cwiseMax(lo).cwiseMin(hi) - p).norm();
  };
  const double g = 0.6180339887498949;
  double x0 = 0, x1 = 1;
  double c = x1 - g * (x1 - x0), d = x0 + g * (x1 - x0);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < 64; ++i) {
    if (fc <= fd) {
      x1 = d;
      d = c;
      fd = fc;
      c = x1 - g * (x1 - x0);
      fc = f(c);
    } else {
      x0 = c;
      c = d;
      fc = fd;
      d = x0 + g * (x1 - x0);
      fd = f(d);
    }
  }
  double best_t = 0.5 * (x0 + x1), best = f(best_t);
  for (double t : {0.0, 1.0}) {
    const double v = f(t);
    if (v < best) {
      best = v;
      best_t = t;
    }
  }
  *where = best_t;
  return best;
}

double PointSegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

}  // namespace

FreeSpaceClearance::FreeSpaceClearance(const scenes::FreeSpaceMap& map,
                                       const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi,
                                       double solid_top_z, double margin_m, double allowance_m,
                                       int threads)
    : allowance_(allowance_m) {
  if (!(box_hi.array() > box_lo.array()).all() || !box_lo.allFinite() || !box_hi.allFinite())
    throw BadInputError("free-space clearance: the planning box is empty");
  if (!(allowance_m >= 0) || !std::isfinite(allowance_m))
    throw BadInputError(
        fmt::format("free-space allowance {} m: must be a finite distance >= 0", allowance_m));
  Eigen::Vector3d known_lo, known_hi;
  if (!map.KnownBounds(&known_lo, &known_hi))
    throw BadInputError(
        "the free-space map is empty (no voxel known); rebuild it from the first flight");
  if ((known_hi.array() < box_lo.array()).any() || (known_lo.array() > box_hi.array()).any())
    throw BadInputError(
        "the free-space map does not overlap the mesh (another site or frame?): its known voxels "
        "span (" +
        std::to_string(known_lo.x()) + ", " + std::to_string(known_lo.y()) + ") to (" +
        std::to_string(known_hi.x()) + ", " + std::to_string(known_hi.y()) +
        ") m; use the map `coarse` wrote beside this mesh");
  const double res = map.resolution();
  // The ceiling: the top of the mesh, plus one voxel. Occupied voxels above
  // it are single stray depths (a real structure reaches the mesh: fusion
  // keeps what three photos agree on) or masts the mesh lost; either way
  // they stay obstacles, they only do not lift the ceiling.
  const double top = solid_top_z;
  double occupied_top = top;
  map.ForEachLeaf(box_lo, box_hi,
                  [&](const Eigen::Vector3d& corner, double size, scenes::SpaceState s) {
                    if (s == scenes::SpaceState::kOccupied)
                      occupied_top = std::max(occupied_top, corner.z() + size);
                  });
  // Cells: the map's voxels, coarsened by 2 or 4 on very large boxes.
  int factor = 1;
  cell_ = res;
  // Above the ceiling nothing is blocked: the grid needs only the queries'
  // reach (a few margins) above it.
  const double grid_top_wanted =
      std::max(top, occupied_top) + 5 * (margin_m + allowance_m) + 4 * res;
  auto size_for = [&](double cell) {
    const Eigen::Vector3d hi(box_hi.x(), box_hi.y(), std::min(box_hi.z(), grid_top_wanted));
    const Eigen::Vector3d lo = (box_lo / cell).array().floor() * cell - cell;
    Eigen::Vector3i n = (((hi - lo) / cell).array().ceil()).cast<int>() + 1;
    return std::make_pair(lo, n);
  };
  auto [lo, n] = size_for(cell_);
  while (static_cast<double>(n.x()) * n.y() * n.z() > kMaxCells && factor < 4) {
    factor *= 2;
    cell_ = res * factor;
    std::tie(lo, n) = size_for(cell_);
  }
  origin_ = lo;
  dims_ = n.cwiseMax(3);
  // On the cell lattice, so "above the ceiling" is whole cells.
  ceiling_z_ = origin_.z() + std::ceil((top + res - origin_.z()) / cell_) * cell_;
  blocked_top_ =
      std::max(ceiling_z_, origin_.z() + std::ceil((occupied_top - origin_.z()) / cell_) * cell_);
  const long total = static_cast<long>(dims_.x()) * dims_.y() * dims_.z();
  state_.assign(total, kUnknown);
  // A cell is free when all its voxels are: count free voxels per cell.
  std::vector<std::uint8_t> free_count(factor > 1 ? total : 0, 0);
  const int per_cell = factor * factor * factor;
  auto border = [&](int x, int y, int z) {
    return x == 0 || y == 0 || z == 0 || x == dims_.x() - 1 || y == dims_.y() - 1 ||
           z == dims_.z() - 1;
  };
  const Eigen::Vector3d grid_hi = origin_ + dims_.cast<double>() * cell_;
  map.ForEachLeaf(origin_, grid_hi,
                  [&](const Eigen::Vector3d& corner, double size, scenes::SpaceState s) {
                    const int k = std::max(1, static_cast<int>(std::lround(size / res)));
                    const Eigen::Vector3d first = (corner - origin_) / res;  // in voxels
                    const Eigen::Vector3i v0 = first.array().round().cast<int>();
                    for (int dz = 0; dz < k; ++dz)
                      for (int dy = 0; dy < k; ++dy)
                        for (int dx = 0; dx < k; ++dx) {
                          const int vx = v0.x() + dx, vy = v0.y() + dy, vz = v0.z() + dz;
                          if (vx < 0 || vy < 0 || vz < 0) continue;
                          const int cx = vx / factor, cy = vy / factor, cz = vz / factor;
                          if (cx >= dims_.x() || cy >= dims_.y() || cz >= dims_.z()) continue;
                          const long i = Index(cx, cy, cz);
                          if (s == scenes::SpaceState::kOccupied) {
                            state_[i] = kOccupied;
                          } else if (factor == 1) {
                            if (state_[i] == kUnknown) state_[i] = kFree;
                          } else {
                            ++free_count[i];
                          }
                        }
                  });
  for (int z = 0; z < dims_.z(); ++z) {
    const bool above = origin_.z() + z * cell_ >= ceiling_z_ - 1e-9;
    for (int y = 0; y < dims_.y(); ++y)
      for (int x = 0; x < dims_.x(); ++x) {
        const long i = Index(x, y, z);
        if (factor > 1 && state_[i] == kUnknown && free_count[i] >= per_cell) state_[i] = kFree;
        if (state_[i] == kOccupied) continue;
        if (above) {
          state_[i] = kFree;
        } else if (border(x, y, z)) {
          state_[i] = kUnknown;  // outside the box: never seen
        }
      }
  }
  ComputeDistances(threads);
}

void FreeSpaceClearance::ComputeDistances(int threads) {
  // Squared distance (in cells) from each centre to the nearest blocked one,
  // one dimension at a time (Felzenszwalb and Huttenlocher), then metres.
  const long total = static_cast<long>(dims_.x()) * dims_.y() * dims_.z();
  const float inf = std::numeric_limits<float>::infinity();
  distance_.resize(total);
  for (long i = 0; i < total; ++i) distance_[i] = state_[i] == kFree ? inf : 0.0f;
  const int nt = threads > 0 ? threads : omp_get_max_threads();
  const int X = dims_.x(), Y = dims_.y(), Z = dims_.z();
#pragma omp parallel num_threads(nt)
  {
    std::vector<float> d, zb;
    std::vector<int> v;
#pragma omp for schedule(static)
    for (long line = 0; line < static_cast<long>(Y) * Z; ++line)
      DistanceTransform1d(&distance_[line * X], X, 1, d, v, zb);
#pragma omp for schedule(static)
    for (long line = 0; line < static_cast<long>(X) * Z; ++line) {
      const long x = line % X, z = line / X;
      DistanceTransform1d(&distance_[Index(x, 0, z)], Y, X, d, v, zb);
    }
#pragma omp for schedule(static)
    for (long line = 0; line < static_cast<long>(X) * Y; ++line)
      DistanceTransform1d(&distance_[line], Z, static_cast<long>(X) * Y, d, v, zb);
#pragma omp for schedule(static)
    for (long i = 0; i < total; ++i)
      distance_[i] = std::sqrt(distance_[i]) * static_cast<float>(cell_);
  }
}

bool FreeSpaceClearance::CellOf(const Eigen::Vector3d& p, Eigen::Vector3i* cell) const {
  const Eigen::Vector3d q = (p - origin_) / cell_;
  *cell = q.array().floor().cast<int>();
  return (cell->array() >= 0).all() && (cell->array() < dims_.array()).all();
}

double FreeSpaceClearance::OutsideBound(const Eigen::Vector3d& p) const {
  return std::max(0.0, p.z() - blocked_top_);
}

double FreeSpaceClearance::CellBound(const Eigen::Vector3i& c) const {
  const double above = origin_.z() + c.z() * cell_ - blocked_top_;
  if ((c.array() < 0).any() || (c.array() >= dims_.array()).any()) return std::max(0.0, above);
  return std::max({0.0, distance_[Index(c.x(), c.y(), c.z())] - kSqrt3 * cell_, above});
}

double FreeSpaceClearance::DistanceLowerBound(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  double to_voxels = 0;
  if (!CellOf(p, &c)) {
    to_voxels = OutsideBound(p);
  } else {
    const double edt = distance_[Index(c.x(), c.y(), c.z())] - kSqrt3 * cell_;
    to_voxels = std::max({0.0, edt, p.z() - blocked_top_});
  }
  return std::max(0.0, to_voxels - allowance_);
}

scenes::SpaceState FreeSpaceClearance::State(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  if (!CellOf(p, &c))
    return p.z() >= ceiling_z_ ? scenes::SpaceState::kFree : scenes::SpaceState::kUnknown;
  switch (state_[Index(c.x(), c.y(), c.z())]) {
    case kFree:
      return scenes::SpaceState::kFree;
    case kOccupied:
      return scenes::SpaceState::kOccupied;
    default:
      return scenes::SpaceState::kUnknown;
  }
}

namespace {

// Walks a-b cell by cell; `visit(t_enter, t_exit, bound)` gets each cell's
// span of the segment and the lower bound that holds over the whole cell,
// and returns how far (metres) the walk may skip past t_enter (a clear
// cell's bound minus the radius), or a negative value to stop.
template <typename Bound, typename Visit>
void WalkCells(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& origin,
               double cell, Bound bound, Visit visit) {
  const Eigen::Vector3d d = b - a;
  const double length = d.norm();
  double t = 0;
  for (int guard = 0; guard < 10000000; ++guard) {
    const Eigen::Vector3d p = a + t * d;
    const Eigen::Vector3i c = ((p - origin) / cell).array().floor().cast<int>();
    double t_exit = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      if (d[k] > 0) t_exit = std::min(t_exit, (origin[k] + (c[k] + 1) * cell - a[k]) / d[k]);
      if (d[k] < 0) t_exit = std::min(t_exit, (origin[k] + c[k] * cell - a[k]) / d[k]);
    }
    t_exit = std::min(std::max(t_exit, t), 1.0);
    const double skip = visit(t, t_exit, bound(c));
    if (skip < 0 || t_exit >= 1.0) return;  // stopped, or this cell holds b
    // Points within `skip` of p(t) are clear too: jump past them.
    const double next = std::max(t_exit, t + skip / length);
    if (next >= 1.0) return;
    t = next + 1e-9;
  }
}

}  // namespace

bool FreeSpaceClearance::SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      double radius) const {
  return SegmentClearOfVoxels(a, b, radius + allowance_);
}

double FreeSpaceClearance::SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                               double radius, double* where,
                                               scenes::SpaceState* near) const {
  const double d = SegmentDistanceToVoxelsUpTo(a, b, radius + allowance_, where, near);
  return std::min(radius, std::max(0.0, d - allowance_));
}

bool FreeSpaceClearance::SegmentClearOfVoxels(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                              double radius) const {
  bool clear = true;
  auto bound = [&](const Eigen::Vector3i& c) { return CellBound(c); };
  WalkCells(a, b, origin_, cell_, bound, [&](double, double, double lb) {
    if (lb < radius) {
      clear = false;
      return -1.0;
    }
    return lb - radius;
  });
  return clear;
}

double FreeSpaceClearance::SegmentDistanceToVoxelsUpTo(const Eigen::Vector3d& a,
                                                       const Eigen::Vector3d& b, double radius,
                                                       double* where,
                                                       scenes::SpaceState* near) const {
  // Spans of the segment whose cells' bound falls below the radius: only
  // there can an obstacle come closer.
  std::vector<std::pair<double, double>> spans;
  auto bound = [&](const Eigen::Vector3i& c) { return CellBound(c); };
  WalkCells(a, b, origin_, cell_, bound, [&](double t0, double t1, double lb) {
    if (lb >= radius) return lb - radius;
    if (!spans.empty() && t0 <= spans.back().second + 1e-6) {
      spans.back().second = std::max(spans.back().second, t1);
    } else {
      spans.emplace_back(t0, t1);
    }
    return 0.0;
  });
  double best = radius, best_t = 0;
  scenes::SpaceState best_state = scenes::SpaceState::kFree;
  const double length = (b - a).norm();
  const double half_diagonal = 0.5 * kSqrt3 * cell_;
  for (auto [t0, t1] : spans) {
    // Pieces of at most two radii, so the boxes searched stay small.
    const int pieces = std::max(1, static_cast<int>(std::ceil((t1 - t0) * length / (2 * radius))));
    for (int piece = 0; piece < pieces; ++piece) {
      const double s0 = t0 + (t1 - t0) * piece / pieces, s1 = t0 + (t1 - t0) * (piece + 1) / pieces;
      const Eigen::Vector3d p0 = a + s0 * (b - a), p1 = a + s1 * (b - a);
      const Eigen::Vector3d lo = p0.cwiseMin(p1) - Eigen::Vector3d::Constant(best);
      const Eigen::Vector3d hi = p0.cwiseMax(p1) + Eigen::Vector3d::Constant(best);
      const Eigen::Vector3i c0 = ((lo - origin_) / cell_).array().floor().cast<int>();
      const Eigen::Vector3i c1 = ((hi - origin_) / cell_).array().floor().cast<int>();
      for (int z = c0.z(); z <= c1.z(); ++z) {
        const double bottom = origin_.z() + z * cell_;
        if (bottom >= blocked_top_ - 1e-9) break;  // nothing blocked higher
        for (int y = c0.y(); y <= c1.y(); ++y)
          for (int x = c0.x(); x <= c1.x(); ++x) {
            const Eigen::Vector3i c(x, y, z);
            const bool inside = (c.array() >= 0).all() && (c.array() < dims_.array()).all();
            const std::uint8_t s = inside                       ? state_[Index(x, y, z)]
                                   : bottom < ceiling_z_ - 1e-9 ? kUnknown
                                                                : kFree;
            if (s == kFree) continue;
            const Eigen::Vector3d box_lo = origin_ + c.cast<double>() * cell_;
            const Eigen::Vector3d centre = box_lo + Eigen::Vector3d::Constant(cell_ / 2);
            if (PointSegmentDistance(centre, p0, p1) - half_diagonal >= best) continue;
            double t_local = 0;
            const double dist = SegmentBoxDistance(
                p0, p1, box_lo, box_lo + Eigen::Vector3d::Constant(cell_), &t_local);
            if (dist < best) {
              best = dist;
              best_t = s0 + (s1 - s0) * t_local;
              best_state =
                  s == kOccupied ? scenes::SpaceState::kOccupied : scenes::SpaceState::kUnknown;
            }
          }
      }
    }
  }
  if (where) *where = best_t;
  if (near) *near = best_state;
  return best;
}

}  // namespace aeroscan::planner
