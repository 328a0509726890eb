// Ray casting over a Mesh on Embree 3: closest hits and occlusion, one ray or
// batches spread over threads. Embree stays inside ray_caster.cc.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <vector>

#include "scenes/mesh.h"

namespace aeroscan::scenes {

struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();  // need not be unit
  float t_near = 0;
  float t_far = std::numeric_limits<float>::infinity();
};

struct Hit {
  static constexpr int kNone = -1;
  int triangle = kNone;  // index into Mesh::triangles, kNone on a miss
  // Ray parameter of the hit: distance in units of |direction|.
  float t = std::numeric_limits<float>::infinity();
  float u = 0, v = 0;  // barycentrics: point = (1-u-v) a + u b + v c
  bool hit() const { return triangle != kNone; }
};

class RayCaster {
 public:
  // Builds the acceleration structure (high quality BVH). Keeps no reference
  // to `mesh`. Throws BadInputError for an empty mesh.
  explicit RayCaster(const Mesh& mesh);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  Hit Intersect(const Ray& ray) const;
  // True when something lies on the ray within (t_near, t_far).
  bool Occluded(const Ray& ray) const;
  // True when the open segment between a and b is blocked. The ends are
  // shrunk by `epsilon` metres so surfaces the points lie on do not count.
  bool Occluded(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double epsilon = 1e-3) const;

  // Batches, parallel over rays with OpenMP (threads <= 0: all cores).
  // Coherent batches (image tiles) go through Embree's stream API.
  std::vector<Hit> Intersect(const std::vector<Ray>& rays, int threads = 0) const;
  std::vector<char> Occluded(const std::vector<Ray>& rays, int threads = 0) const;

  // Packet of 16 rays, for coherent callers (the renderer). valid[i] false
  // marks unused lanes; their hits come back as misses.
  void Intersect16(const Ray* rays, const bool* valid, Hit* hits) const;
  void Occluded16(const Ray* rays, const bool* valid, bool* occluded) const;

  int triangle_count() const { return triangle_count_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int triangle_count_ = 0;
};

}  // namespace aeroscan::scenes
