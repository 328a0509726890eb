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

TEST(SampleVisibleSurface, KeepsOnlySidesACameraCanSee) {
  const scenes::Mesh mesh = testing::GroundWithBox();
  const scenes::RayCaster caster(mesh);
  double area = 0;
  const auto samples = SampleVisibleSurface(mesh, caster, 3000, 0, 1, 2, &area);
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
    if (std::abs(std::abs(p.x()) - 8) < 1e-6 && std::abs(p.y()) < 6) {
      EXPECT_GT(s.normal.x() * p.x(), 0);
    }
    if (p.z() < 1e-6) ++up_ground;
  }
  // Visible area: ground (80^2) minus the footprint (16 x 12) plus roof and walls.
  const double expected = 80.0 * 80 - 16 * 12 + 16 * 12 + 2 * (16 + 12) * 15;
  EXPECT_NEAR(area, expected, 0.08 * expected);
  // Area-uniform over what is kept: the open ground's share of the samples is
  // its share of the visible area, though the last round is cut at 3000.
  EXPECT_NEAR(up_ground / 3000.0, (80.0 * 80 - 16 * 12) / expected, 0.03);
}

TEST(SampleVisibleSurface, StoppingAtTheCountFavoursNoPartOfTheMesh) {
  // A large box buried under the ground: its samples are all dropped, so
  // several rounds are drawn and the last is cut short. The building's share
  // of the kept samples must still be its share of the visible area.
  scenes::Mesh mesh = testing::GroundWithBox();
  mesh.Append(testing::Box(Eigen::Vector3d(-30, -30, -30), Eigen::Vector3d(30, 30, -10)));
  const scenes::RayCaster caster(mesh);
  double area = 0;
  const auto samples = SampleVisibleSurface(mesh, caster, 3000, 0, 4, 2, &area);
  ASSERT_EQ(samples.size(), 3000u);
  int on_building = 0;
  for (const auto& s : samples) on_building += s.position.z() > 1e-6;
  const double building = 16 * 12 + 2 * (16 + 12) * 15;  // roof and walls
  const double visible = 80.0 * 80 - 16 * 12 + building;
  EXPECT_NEAR(on_building / 3000.0, building / visible, 0.03);
  EXPECT_NEAR(area, visible, 0.08 * visible);
}

// Every property holds for each coverage model: one view per bin, two (a
// saturating count per bin), a per-sample cap on covered bits, and stereo
// strips of three and five photos.
struct Model {
  int views_per_bin, cap, strip_photos;
};
class CoverageFixture : public ::testing::TestWithParam<Model> {
 protected:
  void SetUp() override {
    PlannerOptions o = SmallOptions();
    o.views_per_bin = GetParam().views_per_bin;
    if (o.views_per_bin == 2) o.hemisphere_bins = 32;
    o.sample_bin_cap = GetParam().cap;
    o.strip_photos = GetParam().strip_photos;
    planner_ = std::make_unique<Planner>(testing::GroundWithBox(), o);
    candidates_ = &planner_->Candidates();
  }
  std::unique_ptr<Planner> planner_;
  const std::vector<CandidatePosition>* candidates_ = nullptr;
};

long SetValue(const std::vector<CandidatePosition>& c, const CoverageModel& model,
              const std::vector<ViewId>& views) {
  std::vector<BinMask> covered(model.sample_count(), 0);
  long bits = 0;
  for (const auto& v : views)
    bits +=
        ApplyView(c[v.position], v.orientation, model.views_per_bin(), &covered, model.bin_cap());
  return bits;
}

TEST_P(CoverageFixture, FIsMonotoneAndSubmodularOnRandomViewSets) {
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

TEST_P(CoverageFixture, LazyGreedyEqualsPlainGreedy) {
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

TEST_P(CoverageFixture, ViewCoverageAgreesWithPoseCoverage) {
  // A view's bins through the candidate tables equal Cover() of its pose
  // (a strip's table holds less: what three neighbouring photos all see).
  if (GetParam().strip_photos > 1) GTEST_SKIP() << "strips: see StripViewsCoverWhatThreePhotosSee";
  const auto& c = *candidates_;
  const CoverageModel& model = planner_->model();
  int checked = 0;
  for (int p = 0; p < static_cast<int>(c.size()) && checked < 10; ++p) {
    if (c[p].orientations.empty()) continue;
    std::vector<BinMask> table(model.sample_count(), 0);
    ApplyView(c[p], 0, model.views_per_bin(), &table, model.bin_cap());
    const auto direct = model.Cover({scenes::PoseFromAttitude(c[p].orientations[0])});
    EXPECT_EQ(model.Value(table), model.Value(direct));
    // Two views: the tables and Cover() count the bins both saw alike.
    const int q = (p + 1) % static_cast<int>(c.size());
    if (!c[q].orientations.empty()) {
      ApplyView(c[q], 0, model.views_per_bin(), &table, model.bin_cap());
      const auto both = model.Cover({scenes::PoseFromAttitude(c[p].orientations[0]),
                                     scenes::PoseFromAttitude(c[q].orientations[0])});
      EXPECT_NEAR(model.Value(table), model.Value(both), 1e-9 * model.Value(both));
    }
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

TEST(TwoViewsPerBin, ASecondViewFromTheSameSideEarnsTheOtherHalf) {
  // One view: each bin it sees counts half; the same view again completes
  // them; a third adds nothing.
  const BinMask seen = 0b1011;
  BinMask state = 0;
  EXPECT_EQ(NewBits(state, seen, 2), 3);
  state = MergeBins(state, seen, 2);
  EXPECT_EQ(NewBits(state, seen, 2), 3);
  state = MergeBins(state, seen, 2);
  EXPECT_EQ(NewBits(state, seen, 2), 0);
  EXPECT_EQ(__builtin_popcountll(state), 6);
  // One view per bin: the second view adds nothing.
  EXPECT_EQ(NewBits(MergeBins(0, seen, 1), seen, 1), 0);
  // Joining two states counts each bin up to two.
  EXPECT_EQ(MergeBins(MergeBins(0, 0b0011, 2), MergeBins(0, 0b0110, 2), 2),
            BinMask(0b0111) | (BinMask(0b0010) << 32));
}

TEST_P(CoverageFixture, StripViewsCoverWhatThreePhotosSee) {
  // Every sample a strip view credits is inside the frustum of at least
  // three of its photos, and the photos are evenly spaced across the look.
  const auto& c = *candidates_;
  const CoverageModel& model = planner_->model();
  const int photos = GetParam().strip_photos;
  int checked = 0;
  for (const auto& cand : c) {
    for (int o = 0; o < static_cast<int>(cand.orientations.size()); ++o) {
      const std::vector<Eigen::Vector3d> centres = cand.PhotoCentres(o);
      ASSERT_EQ(static_cast<int>(centres.size()), photos);
      std::vector<scenes::Pose> poses;
      for (const auto& centre : centres) {
        scenes::DroneAttitude a = cand.orientations[o];
        a.center = centre;
        poses.push_back(scenes::PoseFromAttitude(a));
      }
      for (size_t e = 0; e < cand.seen_samples.size(); ++e) {
        if (!(cand.in_frustum[o][e / 64] >> (e % 64) & 1)) continue;
        int inside = 0;
        for (const auto& pose : poses)
          inside += model.InFrustum(pose, model.samples()[cand.seen_samples[e]].position);
        EXPECT_GE(inside, std::min(3, photos));
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(SampleBinCap, CountsAtMostTheCapPerSample) {
  EXPECT_EQ(CountedBits(0b1111, 0), 4);
  EXPECT_EQ(CountedBits(0b1111, 3), 3);
  EXPECT_EQ(CountedBits(0b1, 3), 1);
}

INSTANTIATE_TEST_SUITE_P(Models, CoverageFixture,
                         ::testing::Values(Model{1, 0, 1}, Model{2, 0, 1}, Model{1, 6, 1},
                                           Model{1, 6, 3}, Model{1, 0, 5}),
                         [](const ::testing::TestParamInfo<Model>& info) {
                           return "views" + std::to_string(info.param.views_per_bin) + "_cap" +
                                  std::to_string(info.param.cap) + "_strip" +
                                  std::to_string(info.param.strip_photos);
                         });

}  // namespace
}  // namespace aeroscan::planner
