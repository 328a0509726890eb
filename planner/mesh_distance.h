// Exact point-to-mesh distance and clearance tests over a uniform grid of
// triangles. The planner's safety margin rests on these: candidate positions,
// roadmap edges and the plan verifier all ask "is any triangle closer than r?".
// Each triangle is registered in every cell its bounding box overlaps, so a
// query visits only the cells a ball of radius r overlaps and computes exact
// point-triangle distances there (Ericson, Real-Time Collision Detection, 5.1.5).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::planner {

class MeshDistance {
 public:
  // Keeps a copy of the triangle corners. `cell_m` <= 0 picks a cell size
  // from the mesh (about 4 triangles per occupied cell, at least 1 m).
  explicit MeshDistance(const scenes::Mesh& mesh, double cell_m = 0);

  // Exact distance from `p` to the nearest triangle when it is below `radius`,
  // else `radius` (the query looks no further).
  double DistanceUpTo(const Eigen::Vector3d& p, double radius) const;
  // True when no triangle lies within `radius` of `p`.
  bool Clear(const Eigen::Vector3d& p, double radius) const {
    return DistanceUpTo(p, radius) >= radius;
  }
  // True when every point of segment a-b keeps `radius`: the segment is
  // sampled every `step` metres and each sample must keep radius + step / 2,
  // which bounds the distance between samples (distance is 1-Lipschitz).
  bool SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                    double step) const;
  // Smallest distance (capped at `radius`) over samples every `step` metres on
  // a-b, and the parameter in [0, 1] where it occurs.
  double SegmentMinDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                            double step, double* where = nullptr) const;

  // The exact smallest distance from segment a-b to the mesh when it is
  // below `radius`, else `radius`; `where` gets its parameter in [0, 1].
  double SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                             double* where = nullptr) const;

  int triangle_count() const { return static_cast<int>(a_.size()); }

 private:
  Eigen::Vector3i CellOf(const Eigen::Vector3d& p) const;
  std::vector<Eigen::Vector3d> a_, b_, c_;
  Eigen::Vector3d origin_;
  Eigen::Vector3i dims_;
  double cell_ = 1;
  std::vector<int> cell_start_;  // CSR over cells
  std::vector<int> cell_items_;
};

// Exact squared distance from segment p-q to triangle abc; `where` gets the
// parameter on p-q of a closest point.
double SegmentTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                      const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c, double* where = nullptr);

// Exact squared distance from p to triangle abc.
double PointTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace aeroscan::planner
