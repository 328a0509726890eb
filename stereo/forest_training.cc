#include "stereo/forest_training.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/core.hpp>
#include <opencv2/ml.hpp>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::stereo {

void ForestTrainingOptions::Check() const {
  const OptionCheck check("ForestTrainingOptions");
  check.Require(trees >= 1 && trees <= 500, "trees", trees, "1 <= trees <= 500");
  check.Require(max_depth >= 1 && max_depth <= 25, "max_depth", max_depth, "1 <= max_depth <= 25");
  check.Require(min_leaf_samples >= 1, "min_leaf_samples", min_leaf_samples, "must be >= 1");
  check.Require(active_features >= 0, "active_features", active_features, "must be >= 0");
  check.Require(samples_per_pair >= 1, "samples_per_pair", samples_per_pair, "must be >= 1");
  check.Require(tolerance_px > 0 && tolerance_px <= 10, "tolerance_px", tolerance_px,
                "0 < tolerance_px <= 10");
}

ForestSamples CollectForestSamples(const ForestTrainingPair& pair, const SgmOptions& sgm,
                                   const ForestTrainingOptions& options, std::size_t* drawn) {
  options.Check();
  const int w = pair.left.width, h = pair.left.height;
  if (pair.truth.width != w || pair.truth.height != h) {
    throw BadInputError(pair.name + ": the true disparity is " + std::to_string(pair.truth.width) +
                        "x" + std::to_string(pair.truth.height) + ", the photos " +
                        std::to_string(w) + "x" + std::to_string(h));
  }
  if (!pair.mask.empty() && pair.mask.size() != static_cast<std::size_t>(w) * h) {
    throw BadInputError(pair.name + ": the mask is not the photos' size");
  }
  // Draw the pixels first (deterministic for a seed).
  std::vector<std::size_t> known;
  for (std::size_t i = 0; i < pair.truth.data.size(); ++i) {
    const float t = pair.truth.data[i];
    if (std::isfinite(t) && t > 0 && (pair.mask.empty() || pair.mask[i] != 0)) known.push_back(i);
  }
  std::mt19937 rng(options.seed);
  std::shuffle(known.begin(), known.end(), rng);
  known.resize(std::min<std::size_t>(known.size(), options.samples_per_pair));
  std::vector<std::int32_t> slot(static_cast<std::size_t>(w) * h, -1);
  for (std::size_t s = 0; s < known.size(); ++s) slot[known[s]] = static_cast<std::int32_t>(s);
  SgmOptions o = sgm;
  o.min_disparity = pair.min_disparity;
  o.num_disparities = pair.num_disparities;
  const int k = o.num_paths, nf = ForestFeatureCount(k);
  // Per drawn pixel its distinct proposals, each a sample: rows come in any
  // order, so each pixel's samples are kept by its slot and joined in slot
  // order afterwards (deterministic for a seed).
  std::vector<std::vector<float>> features(known.size());
  std::vector<std::vector<std::int32_t>> labels(known.size());
  ComputeDisparityWithProposals(pair.left, pair.right, o, [&](const ScanlineProposalRow& row) {
    for (int x = 0; x < row.width; ++x) {
      const std::int32_t s = slot[static_cast<std::size_t>(row.y) * w + x];
      if (s < 0) continue;
      const float truth = pair.truth.at(x, row.y);
      const std::int16_t* win = row.winners + static_cast<std::size_t>(x) * k;
      const PixelProposals pixel(row, x);
      for (int i = 0; i < k; ++i) {
        if (std::find(win, win + i, win[i]) != win + i) continue;  // judged once
        const double err = std::abs(row.min_disparity + win[i] - truth);
        labels[s].push_back(err <= options.tolerance_px ? 1 : 0);
        features[s].resize(features[s].size() + nf);
        pixel.Features(win[i], features[s].data() + features[s].size() - nf);
      }
    }
  });
  ForestSamples out;
  out.num_paths = k;
  for (std::size_t s = 0; s < known.size(); ++s) {
    out.labels.insert(out.labels.end(), labels[s].begin(), labels[s].end());
    out.features.insert(out.features.end(), features[s].begin(), features[s].end());
  }
  if (drawn != nullptr) *drawn = known.size();
  return out;
}

struct ForestTrainer::Impl {
  ForestTrainingOptions options;
  cv::Ptr<cv::ml::RTrees> trees;
  int num_paths = 0;
};

ForestTrainer::ForestTrainer(const ForestTrainingOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  impl_->options = options;
}

ForestTrainer::~ForestTrainer() = default;

void ForestTrainer::Train(const ForestSamples& samples) {
  const int k = samples.num_paths, nf = ForestFeatureCount(k);
  if (samples.size() < 2) throw BadInputError("SGM forest training: fewer than 2 samples");
  const ForestTrainingOptions& o = impl_->options;
  cv::theRNG().state = o.seed;
  cv::Ptr<cv::ml::RTrees> rt = cv::ml::RTrees::create();
  rt->setMaxDepth(o.max_depth);
  rt->setMinSampleCount(o.min_leaf_samples);
  rt->setRegressionAccuracy(0);
  rt->setUseSurrogates(false);
  rt->setMaxCategories(2);
  rt->setCVFolds(0);
  rt->setCalculateVarImportance(false);
  rt->setActiveVarCount(o.active_features);  // 0: √features, the usual choice
  rt->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, o.trees, 0));
  const cv::Mat x(static_cast<int>(samples.size()), nf, CV_32F,
                  const_cast<float*>(samples.features.data()));
  const cv::Mat y(static_cast<int>(samples.size()), 1, CV_32S,
                  const_cast<std::int32_t*>(samples.labels.data()));
  cv::Mat types(nf + 1, 1, CV_8U, cv::Scalar(cv::ml::VAR_ORDERED));
  types.at<std::uint8_t>(nf) = cv::ml::VAR_CATEGORICAL;
  const cv::Ptr<cv::ml::TrainData> data = cv::ml::TrainData::create(
      x, cv::ml::ROW_SAMPLE, y, cv::noArray(), cv::noArray(), cv::noArray(), types);
  if (!rt->train(data)) throw Error("SGM forest training: OpenCV's RTrees did not train");
  impl_->trees = rt;
  impl_->num_paths = k;
}

SgmForest ForestTrainer::Forest() const {
  if (!impl_->trees) throw Error("SGM forest: not trained");
  const cv::ml::RTrees& rt = *impl_->trees;
  const std::vector<int>& roots = rt.getRoots();
  const std::vector<cv::ml::DTrees::Node>& cv_nodes = rt.getNodes();
  const std::vector<cv::ml::DTrees::Split>& splits = rt.getSplits();
  std::vector<SgmForest::Node> nodes;
  std::vector<std::int32_t> flat_roots;
  // Pre-order, so that children come after their parent. OpenCV sends a
  // sample left when value <= c, the other way round for an inversed split.
  struct Pending {
    int cv_node;
    std::int32_t parent;  // flat index, -1 for a root
    bool is_left;
  };
  for (const int root : roots) {
    flat_roots.push_back(static_cast<std::int32_t>(nodes.size()));
    std::vector<Pending> todo = {{root, -1, false}};
    while (!todo.empty()) {
      const Pending p = todo.back();
      todo.pop_back();
      const auto at = static_cast<std::int32_t>(nodes.size());
      if (p.parent >= 0) (p.is_left ? nodes[p.parent].left : nodes[p.parent].right) = at;
      const cv::ml::DTrees::Node& n = cv_nodes[p.cv_node];
      SgmForest::Node f;
      if (n.split < 0) {  // a leaf: its value is the class, a path index
        f.left = static_cast<std::int32_t>(std::lround(n.value));
        nodes.push_back(f);
        continue;
      }
      const cv::ml::DTrees::Split& s = splits[n.split];
      f.feature = s.varIdx;
      f.threshold = s.c;
      nodes.push_back(f);
      todo.push_back({s.inversed ? n.left : n.right, at, false});  // value > c
      todo.push_back({s.inversed ? n.right : n.left, at, true});   // value <= c
    }
  }
  return SgmForest(impl_->num_paths, std::move(nodes), std::move(flat_roots));
}

std::vector<int> ForestTrainer::OpenCvVotes(const ForestSamples& samples) const {
  if (!impl_->trees) throw Error("SGM forest: not trained");
  const int k = samples.num_paths, nf = ForestFeatureCount(k);
  const cv::Mat x(static_cast<int>(samples.size()), nf, CV_32F,
                  const_cast<float*>(samples.features.data()));
  cv::Mat votes;
  impl_->trees->getVotes(x, votes, 0);
  // Row 0 holds the class labels; row 1 + s the votes of sample s.
  std::vector<int> out(samples.size() * 2, 0);
  for (int c = 0; c < votes.cols; ++c) {
    const int label = votes.at<int>(0, c);
    for (std::size_t s = 0; s < samples.size(); ++s) {
      out[s * 2 + label] = votes.at<int>(static_cast<int>(s) + 1, c);
    }
  }
  return out;
}

}  // namespace aeroscan::stereo
