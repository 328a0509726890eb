// The first flight's free space from its depth maps: every pixel with a
// depth is a ray from the photo's camera centre (free along it, occupied at
// the depth) in an OctoMap octree (scenes/free_space.h). Pixels without a
// depth (sky, failed stereo) say nothing, so what no ray crossed stays
// unknown: the planner treats it as an obstacle.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "reconstruction/fusion.h"
#include "scenes/free_space.h"

namespace aeroscan::reconstruction {

struct FreeSpaceOptions {
  // Voxel edge, metres; 0 = from the scene's size (FreeSpaceResolution).
  double resolution_m = 0;
  // Rays are cast through every n-th pixel, n chosen per photo so that
  // neighbouring endpoints at the photo's median depth lie this many voxels
  // apart (0.5: every surface voxel a photo sees gets about four endpoints).
  double endpoint_spacing_voxels = 0.5;
  // A depth beyond the site's box marks its ray free up to the box's face.
  bool free_beyond_box = true;
  // A voxel is free only where at least this many photos' rays crossed it
  // (and the log-odds say free); crossed by fewer, it stays unknown. >= 1.
  int min_free_photos = 1;
  int threads = 0;  // 0 = all cores
  void Check() const;
};

struct FreeSpaceSummary {
  double resolution_m = 0;
  int views = 0;
  long rays = 0;
  Eigen::Vector3d box_lo = Eigen::Vector3d::Zero(), box_hi = Eigen::Vector3d::Zero();
  scenes::SpaceVolumes volumes;  // inside the box
  double seconds = 0;
};

// 0.25–1 m: the box's longest horizontal side / 400, to 5 cm, so a 100 m
// site gets 0.25 m voxels and a 400 m one 1 m (the grid the planner derives
// from the map stays under about 50 million cells).
double FreeSpaceResolution(const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi);

// The map of `views` (world poses, depth along the camera z) over the box
// `box_lo`–`box_hi` (the site: its surface and the cameras), which also sets
// the resolution and the summary's volumes. Rays are cast in parallel over
// photos into a dense count of hits and misses per voxel, each voxel counted
// at most once per photo (occupied wins over free), then written into the
// octree as log-odds with OctoMap's sensor model.
scenes::FreeSpaceMap BuildFreeSpaceMap(const std::vector<DepthView>& views,
                                       const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi,
                                       const FreeSpaceOptions& options,
                                       FreeSpaceSummary* summary = nullptr);

}  // namespace aeroscan::reconstruction
