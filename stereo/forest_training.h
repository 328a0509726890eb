// Training SGM-Forest (stereo/forest.h): labelled scanline proposals from
// pairs with a true disparity, and OpenCV's random forest (cv::ml::RTrees)
// over them, flattened into an SgmForest.
//
// Samples are drawn pixels with a known disparity (inside the pair's mask,
// if it has one); each of a pixel's distinct proposals is one sample,
// labelled right (1) when it lies within ForestTrainingOptions::tolerance_px
// of the truth, else wrong (0).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "stereo/forest.h"
#include "stereo/image.h"
#include "stereo/sgm.h"

namespace aeroscan::stereo {

struct ForestTrainingPair {
  std::string name;
  Image left, right;
  FloatImage truth;                // left view's disparity; non-finite or <= 0: unknown
  std::vector<std::uint8_t> mask;  // non-zero where a pixel may be sampled; empty: every known one
  int min_disparity = 0, num_disparities = 0;
};

struct ForestTrainingOptions {
  int trees = 8;                 // [1, 500]; inference time grows with it
  int max_depth = 12;            // [1, 25]
  int min_leaf_samples = 20;     // OpenCV's MinSampleCount, >= 1
  int active_features = 0;       // features tried at each split; 0: √(feature count)
  int samples_per_pair = 20000;  // at most, drawn at random among the pixels with a truth
  double tolerance_px = 1.0;     // a proposal this close to the truth is right, (0, 10]
  unsigned seed = 1;
  void Check() const;  // throws BadInputError naming the field
};

struct ForestSamples {
  int num_paths = 0;
  std::vector<float> features;       // ForestFeatureCount(num_paths) per sample
  std::vector<std::int32_t> labels;  // 1: the proposal is right, 0: wrong
  std::size_t size() const { return labels.size(); }
};

// The labelled samples of one pair under `sgm` (its disparity range is the
// pair's). Also counts, when given, the pixels drawn.
ForestSamples CollectForestSamples(const ForestTrainingPair& pair, const SgmOptions& sgm,
                                   const ForestTrainingOptions& options,
                                   std::size_t* drawn = nullptr);

class ForestTrainer {
 public:
  explicit ForestTrainer(const ForestTrainingOptions& options);
  ~ForestTrainer();
  // Trains on the samples (labels 0 and 1).
  void Train(const ForestSamples& samples);
  // The trained trees as flat arrays.
  SgmForest Forest() const;
  // OpenCV's own votes for each sample, 2 a sample (wrong, right): the
  // reference that SgmForest::Vote must equal.
  std::vector<int> OpenCvVotes(const ForestSamples& samples) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aeroscan::stereo
