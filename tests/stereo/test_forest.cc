// SGM-Forest: the trained trees, their file, their votes against OpenCV's,
// the fusion of proposals, and the matcher with kForest fusion.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.h"
#include "stereo/forest.h"
#include "stereo/forest_training.h"
#include "stereo/sgm.h"
#include "tests/stereo/synthetic_pairs.h"

namespace aeroscan::stereo {
namespace {

namespace fs = std::filesystem;

SgmOptions Matcher(int num_paths = 8) {
  SgmOptions o;
  o.num_paths = num_paths;
  o.threads = 2;
  return o;
}

// Slanted, noisy planes: SGM's paths disagree on them, and a right
// proposal exists for most pixels.
ForestTrainingPair Plane(unsigned seed, double a, double b, double c, double noise) {
  const testing::Texture tex(seed, 1.8, 50);
  testing::SyntheticPair p = testing::PlanePair(120, 80, a, b, c, tex, noise, seed);
  ForestTrainingPair t;
  t.name = "plane" + std::to_string(seed);
  t.left = p.left;
  t.right = p.right;
  t.truth = p.disparity;
  t.min_disparity = 0;
  t.num_disparities = 48;
  return t;
}

ForestSamples TrainingSamples(const ForestTrainingOptions& o) {
  ForestSamples all;
  const unsigned seeds[] = {11, 12, 13, 14};
  const double slopes[][3] = {{12, 0.1, 0.05}, {30, -0.12, 0.08}, {20, 0.0, 0.15}, {8, 0.2, -0.02}};
  for (int i = 0; i < 4; ++i) {
    const ForestSamples s = CollectForestSamples(
        Plane(seeds[i], slopes[i][0], slopes[i][1], slopes[i][2], 9.0), Matcher(), o);
    all.num_paths = s.num_paths;
    all.features.insert(all.features.end(), s.features.begin(), s.features.end());
    all.labels.insert(all.labels.end(), s.labels.begin(), s.labels.end());
  }
  return all;
}

ForestTrainingOptions SmallForest() {
  ForestTrainingOptions o;
  o.trees = 12;
  o.max_depth = 10;
  o.samples_per_pair = 4000;
  return o;
}

// Every distinct proposal of every pixel of a pair, labels unused.
ForestSamples EveryProposal(const ForestTrainingPair& p, const SgmOptions& sgm) {
  SgmOptions o = sgm;
  o.num_disparities = p.num_disparities;
  ForestSamples s;
  s.num_paths = o.num_paths;
  const int k = o.num_paths, nf = ForestFeatureCount(k);
  std::vector<std::vector<float>> rows(p.left.height);
  ComputeDisparityWithProposals(p.left, p.right, o, [&](const ScanlineProposalRow& row) {
    std::vector<float>& f = rows[row.y];
    for (int x = 0; x < row.width; ++x) {
      const std::int16_t* win = row.winners + x * k;
      for (int i = 0; i < k; ++i) {
        if (std::find(win, win + i, win[i]) != win + i) continue;
        f.resize(f.size() + nf);
        ProposalFeatures(row, x, win[i], f.data() + f.size() - nf);
      }
    }
  });
  for (const std::vector<float>& f : rows) s.features.insert(s.features.end(), f.begin(), f.end());
  s.labels.assign(s.features.size() / nf, 0);
  return s;
}

TEST(SgmForest, FlatVotesEqualOpenCvsOnEveryProposalOfATestPair) {
  const ForestTrainingOptions o = SmallForest();
  ForestTrainer trainer(o);
  trainer.Train(TrainingSamples(o));
  const SgmForest forest = trainer.Forest();
  EXPECT_EQ(forest.num_trees(), o.trees);
  const ForestSamples test = EveryProposal(Plane(99, 18, 0.08, 0.1, 6.0), Matcher());
  ASSERT_GT(test.size(), 9600u);  // at least one proposal per pixel
  const std::vector<int> reference = trainer.OpenCvVotes(test);
  const int nf = ForestFeatureCount(test.num_paths);
  std::size_t differing = 0;
  for (std::size_t s = 0; s < test.size(); ++s) {
    int votes[2] = {0, 0};
    forest.Vote(test.features.data() + s * nf, votes);
    for (int c = 0; c < 2; ++c) differing += votes[c] != reference[s * 2 + c] ? 1 : 0;
  }
  EXPECT_EQ(differing, 0u) << "of " << test.size() << " proposals";
}

// Random proposals and path costs where path 5's winner is always the
// truth: the forest must learn that a proposal path 5 pays nothing extra for
// is right, and the fusion must then pick path 5's winner.
TEST(SgmForest, LearnsToPickTheOneDirectionThatIsAlwaysRight) {
  std::mt19937 rng(3);
  const int k = 8, nf = ForestFeatureCount(k);
  std::vector<std::int16_t> winners(k);
  std::vector<std::uint16_t> costs(k * k);
  ScanlineProposalRow row;
  row.width = 1;
  row.height = 1;
  row.num_paths = k;
  row.winners = winners.data();
  row.costs = costs.data();
  row.cost_stride = k * k;
  auto draw = [&] {
    for (auto& w : winners) w = static_cast<std::int16_t>(rng() % 40);
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < k; ++j) {
        costs[i * k + j] =
            static_cast<std::uint16_t>(winners[j] == winners[i] ? 20 : 21 + rng() % 60);
      }
    }
  };
  ForestSamples train;
  train.num_paths = k;
  std::vector<float> f(nf);
  for (int s = 0; s < 3000; ++s) {
    draw();
    for (int i = 0; i < k; ++i) {
      ProposalFeatures(row, 0, winners[i], f.data());
      train.features.insert(train.features.end(), f.begin(), f.end());
      train.labels.push_back(winners[i] == winners[5] ? 1 : 0);
    }
  }
  ForestTrainer trainer(SmallForest());
  trainer.Train(train);
  const SgmForest forest = trainer.Forest();
  int right = 0;
  for (int s = 0; s < 200; ++s) {
    draw();
    std::vector<float> probability(k);
    for (int i = 0; i < k; ++i) {
      ProposalFeatures(row, 0, winners[i], f.data());
      probability[i] = forest.Probability(f.data());
    }
    float confidence = 0;
    int lane = -1;
    FuseProposals(row, 0, probability.data(), &confidence, &lane);
    right += lane == winners[5] ? 1 : 0;
  }
  EXPECT_GE(right, 196);
}

TEST(SgmForest, RefinementOfIdenticalProposalsReturnsThemUnchanged) {
  const int k = 8;
  std::vector<std::int16_t> winners(k, 17);
  std::vector<std::uint16_t> costs(k * k, 40);
  ScanlineProposalRow row;
  row.width = 1;
  row.num_paths = k;
  row.min_disparity = -3;
  row.winners = winners.data();
  row.costs = costs.data();
  row.cost_stride = k * k;
  const float same[k] = {0.6f, 0.6f, 0.6f, 0.6f, 0.6f, 0.6f, 0.6f, 0.6f};
  float confidence = 0;
  int lane = 0;
  EXPECT_EQ(FuseProposals(row, 0, same, &confidence, &lane), 14.0f);
  EXPECT_EQ(lane, 17);
  EXPECT_FLOAT_EQ(confidence, 0.6f);
  // The most probable wins; those within 1 px of it refine it by their
  // probabilities; the outliers do not move it.
  winners = {10, 11, 30, 10, 11, 10, 30, 30};
  const float p[k] = {0.5f, 0.25f, 0.125f, 0.5f, 0.25f, 0.5f, 0.125f, 0.125f};
  const float d = FuseProposals(row, 0, p, &confidence, &lane);
  EXPECT_EQ(lane, 10);
  EXPECT_FLOAT_EQ(d, -3.0f + (1.5f * 10 + 0.5f * 11) / 2.0f);
  EXPECT_FLOAT_EQ(confidence, 0.5f);
}

class ForestFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("aeroscan_forest_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  static void Write(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
  }
  // The message of the BadInputError that loading throws.
  static std::string LoadError(const std::string& path, int paths = 0) {
    try {
      SgmForest::Load(path, paths);
    } catch (const BadInputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(ForestFile, RoundTripsBitExactly) {
  ForestTrainer trainer(SmallForest());
  trainer.Train(TrainingSamples(SmallForest()));
  const SgmForest forest = trainer.Forest();
  forest.Save(Path("a.forest"));
  const SgmForest back = SgmForest::Load(Path("a.forest"), 8);
  ASSERT_EQ(back.roots(), forest.roots());
  ASSERT_EQ(back.nodes().size(), forest.nodes().size());
  for (std::size_t i = 0; i < forest.nodes().size(); ++i) {
    const SgmForest::Node &a = forest.nodes()[i], &b = back.nodes()[i];
    EXPECT_EQ(a.feature, b.feature);
    EXPECT_EQ(std::memcmp(&a.threshold, &b.threshold, sizeof(float)), 0);
    EXPECT_EQ(a.left, b.left);
    EXPECT_EQ(a.right, b.right);
  }
  back.Save(Path("b.forest"));
  EXPECT_EQ(Read(Path("a.forest")), Read(Path("b.forest")));
}

TEST_F(ForestFile, BadFilesAreRefusedNamingTheFileAndWhatDiffers) {
  ForestTrainingOptions o = SmallForest();
  o.trees = 2;
  ForestTrainer trainer(o);
  trainer.Train(TrainingSamples(o));
  trainer.Forest().Save(Path("good.forest"));
  const std::string good = Read(Path("good.forest"));

  EXPECT_NE(LoadError(Path("missing.forest")).find("missing.forest: cannot open"),
            std::string::npos);
  Write(Path("truncated.forest"), good.substr(0, good.size() / 2));
  EXPECT_NE(LoadError(Path("truncated.forest")).find("truncated"), std::string::npos);
  std::string v2 = good;
  v2.replace(v2.find(" 1\n"), 3, " 2\n");
  Write(Path("v2.forest"), v2);
  EXPECT_NE(LoadError(Path("v2.forest")).find("version 2"), std::string::npos);
  std::string layout = good;
  layout.replace(layout.find("candidate-v1"), 12, "absolute-v0");
  Write(Path("layout.forest"), layout);
  EXPECT_NE(LoadError(Path("layout.forest")).find("feature layout absolute-v0"), std::string::npos);
  EXPECT_NE(LoadError(Path("good.forest"), 16).find("trained for 8 paths"), std::string::npos);
  Write(Path("text.forest"), "hello\n");
  EXPECT_NE(LoadError(Path("text.forest")).find("not an aeroscan SGM forest"), std::string::npos);
}

TEST(SgmForest, MatcherWithForestFusionChoosesGoodProposals) {
  ForestTrainer trainer(SmallForest());
  trainer.Train(TrainingSamples(SmallForest()));
  auto forest = std::make_shared<SgmForest>(trainer.Forest());
  const ForestTrainingPair test = Plane(77, 16, 0.1, 0.06, 8.0);
  SgmOptions o = Matcher();
  o.num_disparities = test.num_disparities;
  o.speckle_size = 0;
  o.median_filter = false;
  const SgmResult sum = ComputeDisparity(test.left, test.right, o);
  o.fusion = Fusion::kForest;
  o.forest = forest;
  const SgmResult fused = ComputeDisparity(test.left, test.right, o);
  auto bad2 = [&](const FloatImage& d) {
    int bad = 0, n = 0;
    for (int y = 8; y < test.truth.height - 8; ++y) {
      for (int x = 60; x < test.truth.width - 8; ++x) {  // away from the left border
        ++n;
        const float v = d.at(x, y);
        bad += !std::isfinite(v) || std::abs(v - test.truth.at(x, y)) > 2 ? 1 : 0;
      }
    }
    return static_cast<double>(bad) / n;
  };
  EXPECT_LT(bad2(fused.disparity), 0.10);
  EXPECT_LT(bad2(fused.disparity), bad2(sum.disparity) + 0.05);
  for (std::size_t i = 0; i < fused.confidence.data.size(); ++i) {
    EXPECT_GE(fused.confidence.data[i], 0.0f);
    EXPECT_LE(fused.confidence.data[i], 1.0f);
  }
  // Without a forest, or one of another path count, the options are refused.
  o.forest = nullptr;
  EXPECT_THROW(o.Check(), BadInputError);
  o.num_paths = 4;
  o.forest = forest;
  EXPECT_THROW(o.Check(), BadInputError);
}

// The forest that ships in stereo/models/ is read and runs on the default
// options' 8 paths.
TEST(SgmForest, TheShippedForestLoads) {
  const SgmForest forest = SgmForest::Load(DefaultForestPath(), 8);
  EXPECT_GE(forest.num_trees(), 1);
  EXPECT_EQ(forest.num_paths(), 8);
}

}  // namespace
}  // namespace aeroscan::stereo
