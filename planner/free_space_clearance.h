// Clearance from what the first flight did not see empty. The planner may
// fly only where the free-space map (scenes/free_space.h) is free: occupied
// and unknown voxels are obstacles alike, up to the ceiling. The ceiling is
// the top of the coarse mesh (what three photos agreed on) plus one voxel;
// above it unknown counts as free. Every first-flight photo looks down on
// the site from above its structures, so a structure rising above the
// highest one seen would have been seen; the air above the rooftops is
// unknown only because no depth lies beyond it. Occupied voxels keep the
// margin at any height, above the ceiling too (a stray depth in the sky
// would otherwise lift the ceiling: seen at 51 m over a 36 m mesh).
//
// The map is rasterised over the planning box into a grid of the map's
// voxels (coarsened when the box would exceed 100 million cells) and an exact
// Euclidean distance transform of the blocked cell centres (Felzenszwalb and
// Huttenlocher, "Distance Transforms of Sampled Functions", 2012). For any
// point p in cell v, the distance to the nearest blocked cube is at least
// EDT(v) − √3·cell, a bound that holds over the whole cell, so walking a
// segment cell by cell proves it clear. The verifier's distance is exact:
// near a violation the blocked cubes around the segment are measured one by
// one (segment–box distance, convex along the segment).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scenes/free_space.h"

namespace aeroscan::planner {

class FreeSpaceClearance {
 public:
  // `box_lo`/`box_hi`: where the plan may fly; outside the box below the
  // ceiling counts as unknown. `solid_top_z`: the top of the coarse mesh.
  // `margin_m`: the largest
  // clearance asked of it (sizes the grid above the ceiling). `allowance_m`
  // (>= 0): how far the obstacle voxels are grown. Throws BadInputError when
  // the map does not overlap the box (another frame or site).
  FreeSpaceClearance(const scenes::FreeSpaceMap& map, const Eigen::Vector3d& box_lo,
                     const Eigen::Vector3d& box_hi, double solid_top_z, double margin_m,
                     double allowance_m = 0, int threads = 0);

  // A lower bound of the distance from p to the nearest obstacle voxel.
  double DistanceLowerBound(const Eigen::Vector3d& p) const;
  bool Clear(const Eigen::Vector3d& p, double radius) const {
    return DistanceLowerBound(p) >= radius;
  }
  // True when every point of a-b keeps `radius` by the lower bound.
  bool SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius) const;
  // The exact smallest distance from a-b to an obstacle voxel when it is
  // below `radius` (else `radius`), where on a-b it is (parameter in [0, 1])
  // and what the voxel is (occupied, or unknown).
  double SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                             double* where = nullptr, scenes::SpaceState* near = nullptr) const;
  // The state the planner sees at p (unknown above the ceiling reads free).
  scenes::SpaceState State(const Eigen::Vector3d& p) const;

  double ceiling_z() const { return ceiling_z_; }
  double allowance_m() const { return allowance_; }
  double cell_m() const { return cell_; }
  Eigen::Vector3i dims() const { return dims_; }

 private:
  // distance_ from state_: the exact Euclidean distance transform of the
  // blocked cells.
  void ComputeDistances(int threads);
  long Index(int x, int y, int z) const {
    return (static_cast<long>(z) * dims_.y() + y) * dims_.x() + x;
  }
  bool CellOf(const Eigen::Vector3d& p, Eigen::Vector3i* cell) const;
  // The lower bound that holds over the whole lattice cell c (inside the
  // grid or not).
  double CellBound(const Eigen::Vector3i& c) const;
  // Obstacle below the ceiling, for a point outside the grid.
  double OutsideBound(const Eigen::Vector3d& p) const;
  // The same queries to the voxels themselves, without the allowance.
  bool SegmentClearOfVoxels(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            double radius) const;
  double SegmentDistanceToVoxelsUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     double radius, double* where, scenes::SpaceState* near) const;

  Eigen::Vector3d origin_;  // lower corner of cell (0, 0, 0)
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  double cell_ = 1;
  double ceiling_z_ = 0;
  double allowance_ = 0;
  double blocked_top_ = 0;  // no obstacle cell above: the ceiling or the highest occupied voxel
  std::vector<std::uint8_t> state_;  // 0 free, 1 occupied, 2 unknown
  std::vector<float> distance_;      // metres from the cell centre to the nearest blocked centre
};

}  // namespace aeroscan::planner
