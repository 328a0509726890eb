// Depth-map fusion: every pixel whose depth agrees with enough other views
// becomes one 3D point (the mean of the agreeing back-projections, with the
// mean colour and normal), as COLMAP's stereo_fusion checks it: relative
// depth error, reprojection error and normal angle against each other view.
//
// Parallel over reference views; a surface element seen by several views
// is emitted once, by the lowest-numbered view among those that agree.
#pragma once

#include <cstdint>
#include <vector>

#include "scenes/camera.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {

struct DepthView {
  scenes::Camera camera;
  scenes::Pose pose;
  std::vector<float> depth;              // camera z per pixel; <= 0 or non-finite = none
  std::vector<Eigen::Vector3f> normals;  // world unit normals, optional (empty)
  std::vector<std::uint8_t> rgb;         // 3 bytes per pixel, optional (empty)
};

struct FusionOptions {
  // Views that must agree, the reference included. >= 1 (1 = no check).
  int min_views = 3;
  double max_relative_depth_error = 0.01;  // |z' − z| / z, > 0
  double max_reprojection_error_px = 2.0;  // > 0
  double max_normal_error_deg = 10.0;      // (0, 180]; ignored without normals
  int pixel_step = 1;                      // take every n-th pixel in x and y, >= 1
  // Where the caller knows the sparse model (the pipeline, `fuse`), a
  // view's pixels are checked only against the views sharing at least
  // neighbour_min_shared_points sparse points with it (CovisibleViews), at
  // most max_neighbours of them, most shared first; 0: against every view.
  // Every view against every other costs the square of their number, but
  // the limit loses agreement: on the 60-photo block set, 20 neighbours took
  // fusion from 45 s to 23 s and recall at 3 × GSD from 0.867 to 0.860
  // (30: 31 s), so by default every view is checked.
  int max_neighbours = 0;
  int neighbour_min_shared_points = 10;  // >= 1
  int threads = 0;
  void Check() const;
};

struct FusionSummary {
  long candidate_pixels = 0;  // reference pixels with a depth
  long points = 0;
  double seconds = 0;
};

// `neighbours[i]` lists the views checked against view i (all others when
// the list is empty). Returns a point cloud (a Mesh without triangles) with
// normals (from the maps, else from local depth gradients) and colours when
// the views carry them.
scenes::Mesh FuseDepthMaps(const std::vector<DepthView>& views,
                           const std::vector<std::vector<int>>& neighbours,
                           const FusionOptions& options, FusionSummary* summary = nullptr);

}  // namespace aeroscan::reconstruction
