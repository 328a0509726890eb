// Exact point-to-mesh and segment-to-mesh distance over Embree's BVH (point
// queries). Both the planner's safety margin (candidate positions, roadmap
// legs, the plan verifier: "is any triangle closer than r?") and the
// evaluation (each fused point's distance to the true surface, each true
// sample's distance to the model) rest on it. Distances are computed in
// double on the mesh's own vertices (Ericson, Real-Time Collision Detection,
// 5.1.5 and 5.1.9); the BVH, built in float, only prunes, with a slack that
// covers float rounding. Embree stays inside mesh_distance.cc.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::scenes {

class MeshDistance {
 public:
  // Keeps a copy of the triangle corners. Throws BadInputError for a mesh
  // without triangles or whose every triangle has zero area.
  explicit MeshDistance(const Mesh& mesh);
  // Each triangle thickened by its own padding (metres >= 0, one per
  // triangle in the mesh's order): every query below measures to the padded
  // surface, min over triangles of max(0, distance - padding). The planner
  // pads the coarse mesh by its own error estimate. Throws BadInputError for
  // a padding of the wrong length or a negative or non-finite entry.
  MeshDistance(const Mesh& mesh, std::vector<double> triangle_padding_m);
  ~MeshDistance();
  MeshDistance(const MeshDistance&) = delete;
  MeshDistance& operator=(const MeshDistance&) = delete;

  // Exact distance from `p` to the nearest triangle.
  double Distance(const Eigen::Vector3d& p) const;
  // Exact distance from `p` to the nearest triangle when it is below
  // `radius`, else `radius` (the query looks no further).
  double DistanceUpTo(const Eigen::Vector3d& p, double radius) const;
  // True when no triangle lies within `radius` of `p`.
  bool Clear(const Eigen::Vector3d& p, double radius) const {
    return DistanceUpTo(p, radius) >= radius;
  }
  // Distances of many points, parallel over points (threads <= 0: all cores).
  std::vector<double> Distances(const std::vector<Eigen::Vector3d>& points, int threads = 0) const;

  // The exact smallest distance from segment a-b to the mesh when it is
  // below `radius`, else `radius`; `where` gets its parameter in [0, 1].
  double SegmentDistanceUpTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                             double* where = nullptr) const;
  // True when every point of segment a-b keeps `radius`, tested on samples
  // every `step` metres that must each keep radius + step / 2, which bounds
  // the distance between samples (distance is 1-Lipschitz). Stricter than
  // the exact test by up to step / 2; the planner's roadmap uses it.
  bool SegmentClear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                    double step) const;
  // Smallest distance (capped at `radius`) over samples every `step` metres
  // on a-b, and the parameter in [0, 1] where it occurs.
  double SegmentMinDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                            double step, double* where = nullptr) const;

  int triangle_count() const;
  double max_padding_m() const;  // 0 without padding

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Exact squared distance from p to triangle abc.
double PointTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c);

// Exact squared distance from segment p-q to triangle abc; `where` gets the
// parameter on p-q of a closest point.
double SegmentTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& q,
                                      const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                      const Eigen::Vector3d& c, double* where = nullptr);

}  // namespace aeroscan::scenes
