#include <gtest/gtest.h>

#include <random>

#include "planner/coverage.h"
#include "planner/planner.h"
#include "planner_test_meshes.h"
#include "scenes/ray_caster.h"

namespace aeroscan::planner {
namespace {

PlannerOptions SmallOptions() {
  PlannerOptions o;
  o.sample_count = 1500;
  o.candidate_count = 60;
  o.budget_s = 300;
  o.max_distance_m = 60;
  o.threads = 2;
  return o;
}

TEST(HemisphereBins, AreUnitAndInTheUpperHemisphere) {
  for (const auto& d : HemisphereBins(64)) {
    EXPECT_NEAR(d.norm(), 1, 1e-12);
    EXPECT_GT(d.z(), 0);
  }
}

TEST(SampleSurface, KeepsOnlySidesACameraCanSee) {
  const scenes::Mesh mesh = testing::GroundWithBox();
  const scenes::RayCaster caster(mesh);
  double area = 0;
  const auto samples = SampleSurface(mesh, caster, 3000, 0, 1, 2, &area);
  ASSERT_EQ(samples.size(), 3000u);
  int up_ground = 0;
  for (const auto& s : samples) {
    const Eigen::Vector3d& p = s.position;
    const bool inside_box = std::abs(p.x()) < 8 - 1e-6 && std::abs(p.y()) < 6 - 1e-6 &&
                            p.z() > 1e-6 && p.z() < 15 - 1e-6;
    EXPECT_FALSE(inside_box);
    // No sample faces down (ground underside, box floor, inner roof).
    EXPECT_GT(s.normal.z(), -0.5) << p.transpose();
    // Box walls: the normal points outward.
    if (std::abs(std::abs(p.x()) - 8) < 1e-6 && std::abs(p.y()) < 6)
      EXPECT_GT(s.normal.x() * p.x(), 0);
    if (p.z() < 1e-6) ++up_ground;
  }
  EXPECT_GT(up_ground, 0);
  // Visible area: ground (80^2) minus the footprint (16 x 12) plus roof and walls.
  const double expected = 80.0 * 80 - 16 * 12 + 16 * 12 + 2 * (16 + 12) * 15;
  EXPECT_NEAR(area, expected, 0.08 * expected);
}

class CoverageFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    planner_ = std::make_unique<Planner>(testing::GroundWithBox(), SmallOptions());
    candidates_ = &planner_->Candidates();
  }
  std::unique_ptr<Planner> planner_;
  const std::vector<CandidatePosition>* candidates_ = nullptr;
};

long SetValue(const std::vector<CandidatePosition>& c, const CoverageModel& model,
              const std::vector<ViewId>& views) {
  std::vector<BinMask> covered(model.sample_count(), 0);
  long bits = 0;
  for (const auto& v : views) bits += ApplyView(c[v.position], v.orientation, &covered);
  return bits;
}

TEST_F(CoverageFixture, FIsMonotoneAndSubmodularOnRandomViewSets) {
  const auto& c = *candidates_;
  const CoverageModel& model = planner_->model();
  std::vector<ViewId> all;
  for (int p = 0; p < static_cast<int>(c.size()); ++p)
    for (int o = 0; o < static_cast<int>(c[p].orientations.size()); ++o) all.push_back({p, o});
  ASSERT_GT(all.size(), 20u);
  std::mt19937 rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    std::shuffle(all.begin(), all.end(), rng);
    const int na = 1 + rng() % 5, nb = na + 1 + rng() % 8;
    const std::vector<ViewId> a(all.begin(), all.begin() + na), b(all.begin(), all.begin() + nb);
    const ViewId v = all[nb + rng() % (all.size() - nb)];
    std::vector<ViewId> av = a, bv = b;
    av.push_back(v);
    bv.push_back(v);
    const long fa = SetValue(c, model, a), fb = SetValue(c, model, b);
    EXPECT_LE(fa, fb);                                                    // monotone: A subset of B
    EXPECT_GE(SetValue(c, model, av) - fa, SetValue(c, model, bv) - fb);  // diminishing returns
  }
}

TEST_F(CoverageFixture, LazyGreedyEqualsPlainGreedy) {
  const GreedyResult lazy = LazyGreedy(*candidates_, planner_->model());
  const GreedyResult plain = PlainGreedy(*candidates_, planner_->model());
  ASSERT_EQ(lazy.chosen.size(), plain.chosen.size());
  for (size_t i = 0; i < lazy.chosen.size(); ++i) {
    EXPECT_EQ(lazy.chosen[i].position, plain.chosen[i].position);
    EXPECT_EQ(lazy.chosen[i].orientation, plain.chosen[i].orientation);
    EXPECT_EQ(lazy.gains_bits[i], plain.gains_bits[i]);
  }
  EXPECT_EQ(lazy.total_bits, plain.total_bits);
  EXPECT_LT(lazy.evaluations, plain.evaluations);
  // Gains never increase along greedy order (submodularity).
  for (size_t i = 1; i < lazy.gains_bits.size(); ++i)
    EXPECT_LE(lazy.gains_bits[i], lazy.gains_bits[i - 1]);
}

TEST_F(CoverageFixture, ViewCoverageAgreesWithPoseCoverage) {
  // A view's bins through the candidate tables equal Cover() of its pose.
  const auto& c = *candidates_;
  const CoverageModel& model = planner_->model();
  int checked = 0;
  for (int p = 0; p < static_cast<int>(c.size()) && checked < 10; ++p) {
    if (c[p].orientations.empty()) continue;
    std::vector<BinMask> table(model.sample_count(), 0);
    ApplyView(c[p], 0, &table);
    const auto direct = model.Cover({scenes::PoseFromAttitude(c[p].orientations[0])});
    EXPECT_EQ(model.Value(table), model.Value(direct));
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

}  // namespace
}  // namespace aeroscan::planner
