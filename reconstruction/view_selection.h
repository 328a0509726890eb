// Source views for multi-view stereo, chosen per reference image from the
// sparse model: images that see many of the same 3D points from a useful
// triangulation angle (too small gives no depth resolution, too large no
// matching), as COLMAP's and openMVS's view selection do.
#pragma once

#include <string>
#include <vector>

#include "reconstruction/sparse_model.h"

namespace aeroscan::reconstruction {

struct ViewSelectionOptions {
  int min_sources = 2;           // fewer candidates: the image is skipped, >= 1
  int max_sources = 4;           // >= min_sources
  int min_shared_points = 30;    // 3D points both images observe, >= 1
  double min_angle_deg = 3.0;    // median triangulation angle of a pair, (0, 90)
  double max_angle_deg = 45.0;   // (min_angle_deg, 90)
  double best_angle_deg = 15.0;  // the angle a pair is rewarded most for
  void Check() const;
};

struct SourceView {
  int image_id = 0;
  int shared_points = 0;
  double median_angle_deg = 0;
  double score = 0;
};

struct ViewSelection {
  int reference_id = 0;
  std::vector<SourceView> sources;  // best first
};

// One entry per registered image that has at least min_sources candidates.
std::vector<ViewSelection> SelectViews(const SparseModel& model,
                                       const ViewSelectionOptions& options);

// For each image named in `names` (registered in `model`), the indices into
// `names` of the other images that observe at least min_shared_points of
// its sparse points, most shared first, at most max_neighbours (>= 1): the
// views fusion checks its pixels against, as COLMAP's fusion checks only a
// view's overlapping images. An image that shares too little with any
// other gets an empty list.
std::vector<std::vector<int>> CovisibleViews(const SparseModel& model,
                                             const std::vector<std::string>& names,
                                             int min_shared_points, int max_neighbours);

}  // namespace aeroscan::reconstruction
