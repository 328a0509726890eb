// SGM-Forest: a random forest that chooses among the scanline proposals.
//
// Schönberger, Sinha & Pollefeys, "Learning to Fuse Proposals from Multiple
// Scanline Optimizations in Semi-Global Matching", ECCV 2018. Each of SGM's
// k path directions proposes its own winner (ScanlineProposalRow); a
// classifier over the proposals and their path costs gives every proposal a
// probability of being right; the most probable is refined by the
// probability-weighted mean of the proposals that agree with it within 1 px,
// and its probability becomes the pixel's confidence.
//
// Unlike the paper's one k-class classifier per pixel, one binary forest
// judges each distinct proposal d of a pixel from features of d itself, so
// that what it learns of one path holds for every path (the k-class forest,
// measured first, chose worse than the summed paths on teddy: README).
// Features (5 + 3k per proposal, layout "candidate-v1"):
//   [0]  how many paths propose d;     [1] how many propose within 1 px of d;
//   [2]  d − the proposals' lower median;
//   [3]  S(d) − min over the proposals of S, S = Σ_i L_i: what SGM minimises;
//   [4]  how many proposals have a lower S;
//   [5 + i]       L_i(d) − L_i(d_i): how much more path i pays for d than for
//                 its own winner d_i;
//   [5 + k + i]   L_i(d_i): path i's own minimum (how well it matched);
//   [5 + 2k + i]  min(64, the steps path i has taken from the image's border
//                 to this pixel): a path that has just begun proposes from
//                 its matching cost alone.
// Costs are SGM's aggregated path costs in cost units, so a forest belongs to
// the matching cost and penalties it was trained with; the file records the
// path count and the layout, and loading refuses another.
//
// The trees are kept as flat arrays and evaluated by our own loop; they are
// trained with OpenCV's cv::ml::RTrees (stereo/forest_training.h), whose own
// prediction a test compares vote for vote.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stereo/image.h"
#include "stereo/sgm.h"

namespace aeroscan::stereo {

inline constexpr const char* kForestFeatureLayout = "candidate-v1";
inline int ForestFeatureCount(int num_paths) { return 5 + 3 * num_paths; }

// The forest that ships with aeroscan (stereo/models/ in the source tree),
// trained for SgmOptions' defaults with 8 paths (scripts/train_forest.sh).
std::string DefaultForestPath();

// One pixel's proposals with what the features of all of them share (the
// median, the sum at each proposal, the paths' border distances), computed
// once: a pixel's several proposals are judged one after the other.
class PixelProposals {
 public:
  PixelProposals(const ScanlineProposalRow& row, int x);
  // The features of proposal `lane` (one of the pixel's winners) into `out`
  // (ForestFeatureCount).
  void Features(int lane, float* out) const;

 private:
  int k_;
  const std::int16_t* winners_;
  const std::uint16_t* costs_;
  int median_ = 0;
  float sums_[16] = {}, steps_[16] = {};
  float least_ = 0;
};

// PixelProposals(row, x).Features(lane, out).
void ProposalFeatures(const ScanlineProposalRow& row, int x, int lane, float* out);

class SgmForest {
 public:
  // A split node sends a sample left when features[feature] <= threshold; a
  // leaf (feature < 0) votes for class `left`: 1 right, 0 wrong.
  struct Node {
    std::int32_t feature = -1;
    float threshold = 0;
    std::int32_t left = 0, right = 0;
  };

  SgmForest() = default;
  SgmForest(int num_paths, std::vector<Node> nodes, std::vector<std::int32_t> roots);

  // Reads a file written by Save. Throws BadInputError naming the file and
  // what is wrong: missing, not a forest, another version, another feature
  // layout or path count than `expected_paths` (0: any), or truncated.
  static SgmForest Load(const std::string& path, int expected_paths = 0);
  // Written atomically; Load gives back the same trees bit for bit.
  void Save(const std::string& path) const;

  int num_paths() const { return num_paths_; }
  int num_trees() const { return static_cast<int>(roots_.size()); }
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<std::int32_t>& roots() const { return roots_; }

  // votes[c] += the trees voting for class c (2 entries, not reset).
  void Vote(const float* features, int* votes) const;
  // The share of the trees that call the proposal right.
  float Probability(const float* features) const;

 private:
  int num_paths_ = 0;
  std::vector<Node> nodes_;
  std::vector<std::int32_t> roots_;
};

// Fusion of one pixel's proposals by their probabilities (probability[i]:
// of path i's winner): the most probable (the first path on ties), refined
// by the probability-weighted mean of the proposals within 1 px of it.
// Returns the disparity in pixels and sets *confidence to the chosen
// proposal's probability and *lane to its lane.
float FuseProposals(const ScanlineProposalRow& row, int x, const float* probability,
                    float* confidence, int* lane);

}  // namespace aeroscan::stereo
