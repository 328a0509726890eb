#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "planner/orienteering.h"

namespace aeroscan::planner {
namespace {

// Random points in the plane: Euclidean closure, random rewards.
OrienteeringProblem RandomProblem(int n, unsigned seed, double budget_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 100), r(1, 10);
  std::vector<std::pair<double, double>> pts(n);
  for (auto& p : pts) p = {u(rng), u(rng)};
  OrienteeringProblem p;
  p.reward.resize(n);
  p.node_cost.resize(n);
  for (int i = 1; i < n; ++i) {
    p.reward[i] = std::round(r(rng) * 10) / 10;
    p.node_cost[i] = 2;
  }
  p.closure.resize(n * n);
  double total = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      p.closure[i * n + j] = std::hypot(pts[i].first - pts[j].first, pts[i].second - pts[j].second);
      total += p.closure[i * n + j];
    }
  p.budget = budget_fraction * total / n * 2;
  p.edges = SparseEdges(p, n);  // complete graph
  p.time_limit_s = 20;
  p.relative_gap = 0;
  return p;
}

void ExpectValidTour(const OrienteeringProblem& p, const OrienteeringResult& r) {
  ASSERT_GE(r.tour.size(), 2u);
  EXPECT_EQ(r.tour.front(), 0);
  EXPECT_EQ(r.tour.back(), 0);
  std::vector<int> seen(p.size(), 0);
  double cost = 0;
  for (size_t i = 0; i + 1 < r.tour.size(); ++i) cost += p.Cost(r.tour[i], r.tour[i + 1]);
  for (size_t i = 1; i + 1 < r.tour.size(); ++i) {
    EXPECT_EQ(seen[r.tour[i]]++, 0) << "node visited twice";
    cost += p.node_cost[r.tour[i]];
  }
  EXPECT_LE(cost, p.budget + 1e-6);
  EXPECT_NEAR(cost, r.cost, 1e-6);
}

TEST(Orienteering, IlpEqualsBruteForceOnTinyInstances) {
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const int n = 5 + seed % 4;  // 5..8 nodes with home
    const OrienteeringProblem p = RandomProblem(n, seed, 0.6 + 0.1 * (seed % 5));
    const OrienteeringResult brute = SolveOrienteeringBruteForce(p);
    const OrienteeringResult ilp = SolveOrienteering(p);
    ExpectValidTour(p, ilp);
    EXPECT_NEAR(ilp.reward, brute.reward, 1e-6) << "seed " << seed;
    EXPECT_EQ(ilp.status, brute.reward > 0 ? "optimal" : "empty") << "seed " << seed;
    EXPECT_GE(ilp.bound + 1e-6, ilp.reward);
  }
}

TEST(Orienteering, HeuristicToursAreFeasibleAndNoBetterThanOptimal) {
  for (unsigned seed = 20; seed < 26; ++seed) {
    const OrienteeringProblem p = RandomProblem(8, seed, 0.7);
    const OrienteeringResult h = SolveOrienteeringHeuristic(p);
    ExpectValidTour(p, h);
    EXPECT_LE(h.reward, SolveOrienteeringBruteForce(p).reward + 1e-9);
  }
}

TEST(Orienteering, SubtourCutsAreGeneratedOnLargerInstances) {
  OrienteeringProblem p = RandomProblem(40, 7, 0.8);
  p.edges = SparseEdges(p, 6);
  p.time_limit_s = 10;
  p.relative_gap = 0.0;
  const OrienteeringResult r = SolveOrienteering(p);
  ExpectValidTour(p, r);
  EXPECT_GE(r.reward, SolveOrienteeringHeuristic(p).reward - 1e-9);
  EXPECT_GE(r.bound + 1e-6, r.reward);
  EXPECT_FALSE(r.status.empty());
}

TEST(Orienteering, BudgetBelowAnyTourGivesEmptyTour) {
  OrienteeringProblem p = RandomProblem(6, 3, 0.5);
  p.budget = 1e-3;
  const OrienteeringResult r = SolveOrienteering(p);
  EXPECT_EQ(r.tour, (std::vector<int>{0, 0}));
  EXPECT_EQ(r.reward, 0);
  EXPECT_EQ(r.status, "empty");
}

// A tour from home through a random 8-19 of the nodes, in random order.
std::vector<int> RandomTour(const OrienteeringProblem& p, unsigned seed) {
  std::vector<int> inner(p.size() - 1);
  std::iota(inner.begin(), inner.end(), 1);
  std::mt19937 rng(seed);
  std::shuffle(inner.begin(), inner.end(), rng);
  inner.resize(8 + seed % 12);
  std::vector<int> tour = {0};
  tour.insert(tour.end(), inner.begin(), inner.end());
  tour.push_back(0);
  return tour;
}

// 2-opt alone: segment reversals until none shortens the tour.
void TwoOptOnly(const OrienteeringProblem& p, std::vector<int>* tour) {
  std::vector<int>& t = *tour;
  for (bool improved = true; improved;) {
    improved = false;
    for (size_t i = 0; i + 2 < t.size(); ++i)
      for (size_t j = i + 2; j + 1 < t.size(); ++j) {
        const double d = p.Cost(t[i], t[j]) + p.Cost(t[i + 1], t[j + 1]) - p.Cost(t[i], t[i + 1]) -
                         p.Cost(t[j], t[j + 1]);
        if (d < -1e-9) {
          std::reverse(t.begin() + i + 1, t.begin() + j + 1);
          improved = true;
        }
      }
  }
}

// Tour improvement after the ILP: from random orders of random instances it
// never lengthens a tour, keeps the node set and the home ends, stops at a
// local optimum, and ends shorter in total than 2-opt alone (or-opt moves
// runs that 2-opt cannot).
TEST(Orienteering, ShortenTourNeverLengthensAndKeepsTheNodes) {
  double two_opt_sum = 0, shortened_sum = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    const OrienteeringProblem p = RandomProblem(25, seed, 1.0);
    const std::vector<int> tour = RandomTour(p, seed);
    std::vector<int> shortened = tour;
    ShortenTour(p, &shortened);
    EXPECT_LE(TourCostOf(p, shortened), TourCostOf(p, tour) + 1e-9) << seed;
    EXPECT_EQ(shortened.front(), 0);
    EXPECT_EQ(shortened.back(), 0);
    std::vector<int> a(tour.begin() + 1, tour.end() - 1),
        b(shortened.begin() + 1, shortened.end() - 1);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b) << seed;
    std::vector<int> again = shortened;
    ShortenTour(p, &again);
    EXPECT_EQ(again, shortened) << seed;
    shortened_sum += TourCostOf(p, shortened);
    std::vector<int> two_opt = tour;
    TwoOptOnly(p, &two_opt);
    two_opt_sum += TourCostOf(p, two_opt);
  }
  EXPECT_LT(shortened_sum, two_opt_sum);
}

}  // namespace
}  // namespace aeroscan::planner
