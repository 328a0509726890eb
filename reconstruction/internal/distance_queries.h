// Nearest-point queries over a point set (CGAL k-d tree): meshing's trims
// and colour transfer, and evaluation against a model without triangles.
// Point-to-mesh distance is scenes::MeshDistance. CGAL stays inside
// distance_queries.cc.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

namespace aeroscan::reconstruction {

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
  // Distance of each query to its k-th nearest point (k >= 1; the last one
  // when the set holds fewer). For queries from the set itself, k = 2 is
  // the distance to the nearest other point: the local spacing.
  std::vector<double> KthDistances(const std::vector<Eigen::Vector3d>& queries, int k,
                                   int threads = 0) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aeroscan::reconstruction
