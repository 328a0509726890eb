#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "base/error.h"
#include "reconstruction/evaluation.h"
#include "scenes/mesh_io.h"
#include "scenes/surface_samples.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan::reconstruction {
namespace {

using Eigen::Vector3d;

// A 10 x 10 m square at z = 0.
scenes::Mesh Square(double x0 = 0, double x1 = 10) {
  scenes::Mesh m;
  m.vertices = {{x0, 0, 0}, {x1, 0, 0}, {x1, 10, 0}, {x0, 10, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

scenes::Mesh CloudOn(const scenes::Mesh& surface, double spacing, double lift = 0) {
  scenes::Mesh cloud;
  for (Vector3d p : scenes::SampleSurface(surface, spacing, 99).points) {
    p.z() += lift;
    cloud.vertices.push_back(p);
  }
  return cloud;
}

EvaluationOptions Options() {
  EvaluationOptions o;
  o.taus_m = {0.02, 0.05, 0.1};
  o.sample_spacing_m = 0.05;
  return o;
}

TEST(Evaluation, PerfectCloudScoresOneAtEveryTolerance) {
  const EvaluationResult r = Evaluate(Square(), CloudOn(Square(), 0.01), {}, Options());
  ASSERT_EQ(r.scores.size(), 3u);
  for (const auto& s : r.scores) {
    EXPECT_DOUBLE_EQ(s.precision, 1.0);
    // Random samples 1 cm apart leave the odd gap wider than 2 x 2 cm.
    EXPECT_GT(s.recall, 0.9999);
    EXPECT_GT(s.f_score, 0.9999);
  }
  EXPECT_NEAR(r.accuracy_median_m, 0, 1e-9);
  EXPECT_GT(r.truth_samples, 30000);
  EXPECT_EQ(r.truth_samples_seen, r.truth_samples);
}

TEST(Evaluation, OffsetCloudPassesOnlyTolerancesAboveTheOffset) {
  const EvaluationResult r = Evaluate(Square(), CloudOn(Square(), 0.01, 0.03), {}, Options());
  EXPECT_DOUBLE_EQ(r.scores[0].precision, 0.0);  // 2 cm < 3 cm offset
  EXPECT_DOUBLE_EQ(r.scores[0].recall, 0.0);
  EXPECT_DOUBLE_EQ(r.scores[1].precision, 1.0);  // 5 cm
  EXPECT_GT(r.scores[1].recall, 0.999);
  EXPECT_NEAR(r.accuracy_median_m, 0.03, 1e-9);
}

TEST(Evaluation, HalfCloudHasFullPrecisionAndHalfRecall) {
  const EvaluationResult r = Evaluate(Square(), CloudOn(Square(0, 5), 0.01), {}, Options());
  EXPECT_DOUBLE_EQ(r.scores[2].precision, 1.0);
  EXPECT_NEAR(r.scores[2].recall, 0.5, 0.02);
  EXPECT_NEAR(r.scores[2].f_score, 2 * 0.5 / 1.5, 0.02);
}

TEST(Evaluation, RecallCountsOnlySurfaceThePhotosSaw) {
  // One nadir camera over the left half sees only x < 5 (roughly).
  EvaluationView view;
  view.camera = scenes::Camera::FromFov(100, 200, 2 * std::atan(2.5 / 10));
  view.pose = scenes::PoseFromAttitude({{2.5, 5, 10}, 0, -scenes::kPi / 2});
  const EvaluationResult r = Evaluate(Square(), CloudOn(Square(0, 5), 0.01), {view}, Options());
  EXPECT_NEAR(static_cast<double>(r.truth_samples_seen) / r.truth_samples, 0.5, 0.03);
  EXPECT_GT(r.scores[2].recall, 0.99);
}

TEST(Evaluation, OccludedSurfaceDoesNotCountForRecall) {
  // A roof 1 m above the square hides it from a camera above.
  scenes::Mesh truth = Square();
  scenes::Mesh roof = Square();
  for (auto& v : roof.vertices) v.z() = 1;
  truth.Append(roof);
  EvaluationView view;
  view.camera = scenes::Camera::FromFov(200, 200, scenes::DegToRad(60));
  view.pose = scenes::PoseFromAttitude({{5, 5, 20}, 0, -scenes::kPi / 2});
  const EvaluationResult r = Evaluate(truth, CloudOn(roof, 0.01), {view}, Options());
  EXPECT_NEAR(static_cast<double>(r.truth_samples_seen) / r.truth_samples, 0.5, 0.02);
  EXPECT_GT(r.scores[1].recall, 0.99);
}

TEST(Evaluation, MeshModelIsSampledOnItsSurface) {
  scenes::Mesh lifted = Square();
  for (auto& v : lifted.vertices) v.z() = 0.04;
  const EvaluationResult r = Evaluate(Square(), lifted, {}, Options());
  EXPECT_DOUBLE_EQ(r.scores[0].precision, 0.0);
  EXPECT_DOUBLE_EQ(r.scores[1].precision, 1.0);
  EXPECT_DOUBLE_EQ(r.scores[1].recall, 1.0);
  EXPECT_GT(r.model_points, 30000);
}

TEST(Evaluation, RefusesBadOptionsAndEmptyInputs) {
  EvaluationOptions o = Options();
  o.taus_m = {0.1, 0.05};
  EXPECT_THROW(Evaluate(Square(), CloudOn(Square(), 0.1), {}, o), BadInputError);
  o.taus_m = {};
  EXPECT_THROW(Evaluate(Square(), CloudOn(Square(), 0.1), {}, o), BadInputError);
  EXPECT_THROW(Evaluate(Square(), scenes::Mesh{}, {}, Options()), BadInputError);
  EXPECT_THROW(Evaluate(CloudOn(Square(), 0.1), CloudOn(Square(), 0.1), {}, Options()),
               BadInputError);
}

TEST(Evaluation, CommandWritesScoresErrorCloudAndCompleteness) {
  testing::TempDir dir;
  scenes::WriteMesh(Square(), dir.File("truth.ply"));
  scenes::WriteMesh(CloudOn(Square(0, 5), 0.02, 0.01), dir.File("cloud.ply"));
  const auto r = testing::RunAeroscan(
      "evaluate --gt truth.ply --model cloud.ply --tau 0.005,0.05 -o eval.json --error-ply err.ply "
      "--completeness-ply missing.ply",
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(testing::ReadAll(dir.path() / "eval.json"));
  EXPECT_DOUBLE_EQ(j["scores"][0]["precision"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["scores"][1]["precision"].get<double>(), 1.0);
  EXPECT_NEAR(j["scores"][1]["recall"].get<double>(), 0.5, 0.03);
  EXPECT_TRUE(scenes::ReadPointCloud(dir.File("err.ply")).HasColors());
  // The truth's samples, coloured by distance to the cloud: dark red (at or
  // beyond the largest tau) where the cloud is missing (x > 5), another
  // colour where it lies (the cloud's random samples leave the odd wider gap).
  const scenes::Mesh missing = scenes::ReadPointCloud(dir.File("missing.ply"));
  ASSERT_TRUE(missing.HasColors());
  EXPECT_EQ(static_cast<long>(missing.vertices.size()), j["truth_samples_seen"].get<long>());
  int covered = 0, covered_found = 0, uncovered = 0, uncovered_found = 0;
  for (size_t i = 0; i < missing.vertices.size(); ++i) {
    const Eigen::Vector3f& c = missing.vertex_colors[i];
    const bool beyond = std::abs(c.x() - 0.5f) < 0.01f && c.y() == 0 && c.z() == 0;
    if (missing.vertices[i].x() < 4.9) {
      ++covered;
      covered_found += !beyond;
    } else if (missing.vertices[i].x() > 5.1) {
      ++uncovered;
      uncovered_found += !beyond;
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_GT(covered_found, 0.99 * covered);
  EXPECT_GT(uncovered, 1000);
  EXPECT_EQ(uncovered_found, 0);
  const auto bad =
      testing::RunAeroscan("evaluate --gt truth.ply --model none.ply -o e.json", dir.path());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("none.ply"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "e.json"));
}

}  // namespace
}  // namespace aeroscan::reconstruction
