// SGM-Forest: a random forest that chooses among the scanline proposals.
//
// Schönberger, Sinha & Pollefeys, "Learning to Fuse Proposals from Multiple
// Scanline Optimizations in Semi-Global Matching", ECCV 2018. Each of SGM's
// k path directions proposes its own winner (ScanlineProposalRow); a
// classifier over the winners and their path costs gives every proposal a
// probability of being right; the most probable is refined by the
// probability-weighted mean of the proposals that agree with it within 1 px,
// and the probability mass of those becomes the pixel's confidence.
//
// Features (3k + k² per pixel, layout "relative-v1"):
//   [i]             d_i − d_med: path i's winner less the proposals' lower
//                   median (disparities in pixels), so that the forest sees
//                   the proposals' agreement, not a scene's disparity range;
//   [k + i·k + j]   L_i(d_j) − L_i(d_i) for j ≠ i: how much more path i pays
//                   for path j's proposal than for its own;
//   [k + i·k + i]   L_i(d_i): path i's own minimum (how well it matched);
//   [k + k² + j]    S(d_j) − min_m S(d_m), S = Σ_i L_i: the sum's excess
//                   cost at proposal j. The paper's layout stops at k + k²;
//                   these k column sums are what SGM itself minimises, which
//                   axis-parallel splits cannot add up from the k² costs, and
//                   with them the forest does no worse than the sum's choice
//                   among the proposals (bench_stereo);
//   [2k + k² + i]   min(64, the steps path i has taken from the image's
//                   border to this pixel): a path that has just begun
//                   proposes from its matching cost alone, which near the
//                   bottom and right borders made the forest trust paths
//                   that had seen nothing yet.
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

inline constexpr const char* kForestFeatureLayout = "relative-v1";
inline int ForestFeatureCount(int num_paths) { return 3 * num_paths + num_paths * num_paths; }

// The forest that ships with aeroscan (stereo/models/ in the source tree),
// trained for SgmOptions' defaults with 8 paths (scripts/train_forest.sh).
std::string DefaultForestPath();

// The features of pixel x of a proposal row into `out` (ForestFeatureCount).
void ProposalFeatures(const ScanlineProposalRow& row, int x, float* out);

class SgmForest {
 public:
  // A split node sends a sample left when features[feature] <= threshold; a
  // leaf (feature < 0) votes for class `left` (a path index).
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

  // votes[c] += the trees voting for class c (num_paths entries, not reset).
  void Vote(const float* features, int* votes) const;

 private:
  int num_paths_ = 0;
  std::vector<Node> nodes_;
  std::vector<std::int32_t> roots_;
};

// Fusion of one pixel's proposals by the forest's votes: the most probable
// disparity (each proposal with the votes of those within 1 px), refined by the
// vote-weighted mean of the proposals within 1 px of it. Returns the
// disparity in pixels and sets *confidence to the share of votes behind it
// and *lane to the chosen proposal's lane.
float FuseProposals(const ScanlineProposalRow& row, int x, const int* votes, int num_trees,
                    float* confidence, int* lane);

}  // namespace aeroscan::stereo
