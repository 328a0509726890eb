// Exact nearest-distance queries, the geometry under evaluation: point to
// triangle mesh (CGAL AABB tree) and point to point set (CGAL k-d tree).
// CGAL stays inside distance_queries.cc.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::reconstruction {

class MeshDistance {
 public:
  // Throws BadInputError for a mesh without triangles.
  explicit MeshDistance(const scenes::Mesh& mesh);
  ~MeshDistance();
  MeshDistance(const MeshDistance&) = delete;
  MeshDistance& operator=(const MeshDistance&) = delete;

  // Distances of many points, parallel over points (threads <= 0: all cores).
  std::vector<double> Distances(const std::vector<Eigen::Vector3d>& points, int threads = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class PointSetDistance {
 public:
  // Throws BadInputError for an empty set.
  explicit PointSetDistance(const std::vector<Eigen::Vector3d>& points);
  ~PointSetDistance();
  PointSetDistance(const PointSetDistance&) = delete;
  PointSetDistance& operator=(const PointSetDistance&) = delete;

  std::vector<double> Distances(const std::vector<Eigen::Vector3d>& queries, int threads = 0) const;
  // Index (into the constructor's points) of each query's nearest point.
  std::vector<int> NearestIndices(const std::vector<Eigen::Vector3d>& queries,
                                  int threads = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aeroscan::reconstruction
