// Depth and normal maps on disk in COLMAP's dense layout
// (dense/stereo/depth_maps/NAME.geometric.bin: ASCII "W&H&C&" then float32
// planes), loaded with the poses of a sparse model for fusion.
#pragma once

#include <string>
#include <vector>

#include "reconstruction/fusion.h"
#include "reconstruction/sparse_model.h"

namespace aeroscan::reconstruction {

struct DenseMapPaths {
  std::string depth_dir;                        // required
  std::string depth_suffix = ".geometric.bin";  // file = NAME + suffix
  std::string normal_dir;                       // optional: NAME + normal_suffix, 3 channels
  std::string normal_suffix = ".geometric.bin";
  std::string image_dir;  // optional: colours from NAME there
};

// One DepthView per registered image that has a depth map (images without
// one are listed in `missing`). A map whose size differs from its camera is
// refused, naming the file.
std::vector<DepthView> LoadDepthViews(const SparseModel& model, const DenseMapPaths& paths,
                                      std::vector<std::string>* names = nullptr,
                                      std::vector<std::string>* missing = nullptr);

}  // namespace aeroscan::reconstruction
