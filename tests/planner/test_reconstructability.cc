#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "base/error.h"
#include "planner/planner.h"
#include "planner/reconstructability.h"
#include "planner_test_meshes.h"
#include "scenes/pose.h"

namespace aeroscan::planner {
namespace {

// A ground square seen from above, and photos looking straight down from a
// 40 m high row along x, `spacing` metres apart.
class Prediction : public ::testing::Test {
 protected:
  void SetUp() override {
    PlannerOptions o;
    o.sample_count = 800;
    o.candidate_count = 10;
    o.budget_s = 300;
    o.threads = 2;
    planner_ = std::make_unique<Planner>(testing::Ground(40), o);
  }
  static scenes::Pose Nadir(double x) {
    scenes::DroneAttitude a;
    a.center = Eigen::Vector3d(x, 0, 40);
    a.heading_rad = 0;
    a.pitch_rad = -scenes::kPi / 2;
    return scenes::PoseFromAttitude(a);
  }
  static std::vector<scenes::Pose> Row(int n, double spacing) {
    std::vector<scenes::Pose> row;
    for (int i = 0; i < n; ++i) row.push_back(Nadir((i - 0.5 * (n - 1)) * spacing));
    return row;
  }
  double Mean(const std::vector<scenes::Pose>& photos) const {
    const SamplePrediction p =
        PredictSamples(planner_->model(), photos, ReconstructabilityOptions());
    double sum = 0;
    for (float v : p.probability) sum += v;
    return sum / p.probability.size();
  }
  std::unique_ptr<Planner> planner_;
};

TEST_F(Prediction, ZeroForOneViewAndForPairsOutsideTheAngleBand) {
  EXPECT_EQ(Mean({Nadir(0)}), 0);
  // Two views: one partner each, two are needed.
  EXPECT_EQ(Mean(Row(2, 6)), 0);
  // Three views 0.5 m apart: under 1 degree at 40 m, below the 4 degree floor.
  EXPECT_EQ(Mean(Row(3, 0.5)), 0);
  // Three views 6 m apart: about 8.5 degrees between neighbours, reconstructs.
  EXPECT_GT(Mean(Row(3, 6)), 0.05);
}

TEST_F(Prediction, MonotoneInAddedViewsAndSaturating) {
  const ReconstructabilityOptions options;
  double previous = 0;
  for (int n = 3; n <= 9; ++n) {
    const SamplePrediction p = PredictSamples(planner_->model(), Row(n, 6), options);
    const double mean = Mean(Row(n, 6));
    EXPECT_GE(mean + 1e-12, previous) << n;
    previous = mean;
    for (float v : p.probability) {
      EXPECT_GE(v, 0);
      EXPECT_LE(v, 1);
    }
  }
  // Many frontal photos: the probability tends to one, never beyond.
  EXPECT_GT(previous, 0.3);
}

TEST_F(Prediction, FusionNeedsThreeSuccessfulPhotos) {
  // Four frontal photos, each succeeding with 0.5: P(at least 3 of 4) =
  // 5/16 for a sample all four see with partners.
  ReconstructabilityOptions options;
  options.success_frontal = 0.5;
  const SamplePrediction p = PredictSamples(planner_->model(), Row(4, 6), options);
  const float best = *std::max_element(p.probability.begin(), p.probability.end());
  EXPECT_NEAR(best, 5.0 / 16, 1e-6);
  // Fusion content with one depth map: P(at least 1 of 4) = 15/16.
  options.min_views = 1;
  const SamplePrediction one = PredictSamples(planner_->model(), Row(4, 6), options);
  EXPECT_NEAR(*std::max_element(one.probability.begin(), one.probability.end()), 15.0 / 16, 1e-6);
}

// A photo's success falls with its ground sampling distance against tau:
// at the photos' own tolerance (3 x their GSD) the row reconstructs; at a
// tolerance whose full-success range is a quarter of the height it cannot.
TEST_F(Prediction, FallsWithGroundSamplingDistanceAgainstTheTolerance) {
  ReconstructabilityOptions options;
  const auto mean = [&](const ReconstructabilityOptions& o) {
    const SamplePrediction p = PredictSamples(planner_->model(), Row(5, 6), o);
    double sum = 0;
    for (float v : p.probability) sum += v;
    return sum / p.probability.size();
  };
  const double own = mean(options);
  EXPECT_GT(own, 0.05);
  const double fx = planner_->model().camera().fx;
  // Full success up to 10 m and none past 20 m: every photo is 40 m or more away.
  options.tolerance_m = 3 * 10 / (options.distance_full_gsd_ratio * fx);
  EXPECT_EQ(mean(options), 0);
  // Halfway down the ramp (30 m full range): less than at the own tolerance, more than none.
  options.tolerance_m = 3 * 30 / (options.distance_full_gsd_ratio * fx);
  const double half = mean(options);
  EXPECT_GT(half, 0);
  EXPECT_LT(half, own);
}

// Photos in a line along their own look (a grid line flown looking ahead,
// 30 degrees down): the baselines tilt 60 degrees from across the look, past
// the 50 that stereo was measured to tolerate, so no photo has a partner;
// allowing any tilt, the same photos reconstruct.
TEST_F(Prediction, ForwardMotionPairsDoNotCount) {
  std::vector<scenes::Pose> ahead;
  for (int i = 0; i < 5; ++i) {
    scenes::DroneAttitude a;
    a.center = Eigen::Vector3d(-60 + 12.0 * i, 0, 25);
    a.heading_rad = scenes::kPi / 2;  // east, along the line
    a.pitch_rad = -scenes::kPi / 6;
    ahead.push_back(scenes::PoseFromAttitude(a));
  }
  ReconstructabilityOptions options;
  const auto mean = [&](const ReconstructabilityOptions& o) {
    const SamplePrediction p = PredictSamples(planner_->model(), ahead, o);
    double sum = 0;
    for (float v : p.probability) sum += v;
    return sum / p.probability.size();
  };
  EXPECT_EQ(mean(options), 0);
  options.max_baseline_tilt_deg = 90;
  EXPECT_GT(mean(options), 0.01);
}

// The tilt is the baseline's from across each photo's ray to the sample, not
// from across its optical axis: three photos 15 m apart along a line,
// looking ahead 45 degrees down (the axis 45 degrees of tilt from every
// baseline, inside the 50 allowed), reconstruct nothing far ahead, where
// every ray runs within 35 degrees of the line (more than 55 of tilt) and a
// forward pair's rectification degenerates; allowing any tilt, they do.
TEST_F(Prediction, TiltIsMeasuredAlongTheRayToTheSample) {
  std::vector<scenes::Pose> line;
  for (int i = 0; i < 3; ++i) {
    scenes::DroneAttitude a;
    a.center = Eigen::Vector3d(-40 + 15.0 * i, 0, 30);
    a.heading_rad = scenes::kPi / 2;  // east, along the line
    a.pitch_rad = -scenes::kPi / 4;
    line.push_back(scenes::PoseFromAttitude(a));
  }
  const auto& samples = planner_->model().samples();
  std::vector<char> ahead(samples.size(), 0);  // every ray tilted more than 55 degrees
  for (size_t s = 0; s < samples.size(); ++s) {
    ahead[s] = 1;
    for (const auto& pose : line) {
      const double t = std::abs((pose.Center() - samples[s].position).normalized().x());
      if (t < std::sin(55 * scenes::kPi / 180)) ahead[s] = 0;
    }
  }
  const auto mean_ahead = [&](const ReconstructabilityOptions& o) {
    const SamplePrediction p = PredictSamples(planner_->model(), line, o);
    double sum = 0;
    int count = 0;
    for (size_t s = 0; s < samples.size(); ++s) {
      if (!ahead[s] || !p.seen[s]) continue;
      sum += p.probability[s];
      ++count;
    }
    EXPECT_GT(count, 5);
    return sum / std::max(1, count);
  };
  ReconstructabilityOptions options;
  EXPECT_EQ(mean_ahead(options), 0);
  options.max_baseline_tilt_deg = 90;
  EXPECT_GT(mean_ahead(options), 0.3);
}

TEST_F(Prediction, RecallSharesOneDenominator) {
  const std::vector<double> r =
      PredictRecall(planner_->model(), {Row(3, 6), {Nadir(0)}}, ReconstructabilityOptions());
  ASSERT_EQ(r.size(), 2u);
  EXPECT_GT(r[0], 0);
  EXPECT_EQ(r[1], 0);
  // A set that sees nothing more leaves the other's share unchanged.
  const std::vector<double> alone =
      PredictRecall(planner_->model(), {Row(3, 6)}, ReconstructabilityOptions());
  EXPECT_NEAR(alone[0], r[0], 1e-12);
}

TEST(ReconstructabilityOptions, CheckNamesTheField) {
  ReconstructabilityOptions o;
  o.min_angle_deg = 50;
  try {
    o.Check();
    FAIL();
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("min_angle_deg"), std::string::npos);
  }
}

// The defaults are the fit scripts/fit_reconstructability.py made of the
// committed stereo measurements (its own test checks that it reproduces it).
TEST(ReconstructabilityOptions, DefaultsAreTheCommittedFitToMeasuredStereo) {
  std::ifstream in(std::string(AEROSCAN_SOURCE_DIR) +
                   "/docs/calibration/reconstructability_fit.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json fit = nlohmann::json::parse(in);
  const ReconstructabilityOptions o;
  EXPECT_DOUBLE_EQ(o.min_angle_deg, fit["min_angle_deg"].get<double>());
  EXPECT_DOUBLE_EQ(o.max_angle_deg, fit["max_angle_deg"].get<double>());
  EXPECT_DOUBLE_EQ(o.max_baseline_tilt_deg, fit["max_baseline_tilt_deg"].get<double>());
  EXPECT_DOUBLE_EQ(o.success_frontal, fit["success_frontal"].get<double>());
  EXPECT_DOUBLE_EQ(o.incidence_full_deg, fit["incidence_full_deg"].get<double>());
  EXPECT_DOUBLE_EQ(o.incidence_zero_deg, fit["incidence_zero_deg"].get<double>());
  EXPECT_DOUBLE_EQ(o.distance_full_gsd_ratio, fit["distance_full_gsd_ratio"].get<double>());
}

}  // namespace
}  // namespace aeroscan::planner
