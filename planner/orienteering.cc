#include "planner/orienteering.h"

#include <CbcModel.hpp>
#include <CoinError.hpp>
#include <CoinPackedMatrix.hpp>
#include <CoinPackedVector.hpp>
#include <OsiClpSolverInterface.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "base/error.h"

namespace aeroscan::planner {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double TourCost(const OrienteeringProblem& p, const std::vector<int>& tour) {
  double c = 0;
  for (size_t i = 0; i + 1 < tour.size(); ++i) c += p.Cost(tour[i], tour[i + 1]);
  for (size_t i = 1; i + 1 < tour.size(); ++i) c += p.node_cost[tour[i]];
  return c;
}

double TourReward(const OrienteeringProblem& p, const std::vector<int>& tour) {
  double r = 0;
  for (size_t i = 1; i + 1 < tour.size(); ++i) r += p.reward[tour[i]];
  return r;
}

void TwoOpt(const OrienteeringProblem& p, std::vector<int>* tour) {
  bool improved = true;
  const int n = static_cast<int>(tour->size());
  while (improved) {
    improved = false;
    for (int i = 0; i + 2 < n; ++i) {
      for (int j = i + 2; j + 1 < n; ++j) {
        const int a = (*tour)[i], b = (*tour)[i + 1], c = (*tour)[j], d = (*tour)[j + 1];
        const double delta = p.Cost(a, c) + p.Cost(b, d) - p.Cost(a, b) - p.Cost(c, d);
        if (delta < -1e-9) {
          std::reverse(tour->begin() + i + 1, tour->begin() + j + 1);
          improved = true;
        }
      }
    }
  }
}

// Or-opt: moves a run of 1-3 consecutive nodes elsewhere in the tour, in
// either direction, whenever that shortens it (first improvement, repeated).
// Returns whether any move was made.
bool OrOpt(const OrienteeringProblem& p, std::vector<int>* tour) {
  std::vector<int>& t = *tour;
  bool moved_any = false;
  bool improved = true;
  while (improved) {
    improved = false;
    const int n = static_cast<int>(t.size());
    for (int len = 1; len <= 3 && !improved; ++len) {
      for (int i = 1; i + len < n && !improved; ++i) {
        const int first = t[i], last = t[i + len - 1];
        const int before = t[i - 1], after = t[i + len];
        const double removal = p.Cost(before, first) + p.Cost(last, after) - p.Cost(before, after);
        // Insert between t[k] and t[k+1], outside the run.
        for (int k = 0; k + 1 < n && !improved; ++k) {
          if (k >= i - 1 && k <= i + len - 1) continue;
          const int a = t[k], b = t[k + 1];
          const double forward = p.Cost(a, first) + p.Cost(last, b) - p.Cost(a, b);
          const double backward = p.Cost(a, last) + p.Cost(first, b) - p.Cost(a, b);
          const bool reverse = backward < forward;
          if (std::min(forward, backward) - removal >= -1e-9) continue;
          std::vector<int> run(t.begin() + i, t.begin() + i + len);
          if (reverse) std::reverse(run.begin(), run.end());
          std::vector<int> next;
          next.reserve(n);
          for (int m = 0; m < n; ++m) {
            if (m >= i && m < i + len) continue;
            next.push_back(t[m]);
            if (m == k) next.insert(next.end(), run.begin(), run.end());
          }
          t.swap(next);
          improved = moved_any = true;
        }
      }
    }
  }
  return moved_any;
}

std::vector<int> InsertionTour(const OrienteeringProblem& p, double exponent) {
  const int n = p.size();
  std::vector<int> tour = {0, 0};
  std::vector<char> in(n, 0);
  in[0] = 1;
  double cost = 0;
  for (int pass = 0; pass < 3; ++pass) {
    bool inserted_any = false;
    while (true) {
      double best_score = 0;
      int best_node = -1, best_pos = -1;
      double best_delta = 0;
      for (int v = 1; v < n; ++v) {
        if (in[v] || p.reward[v] <= 0) continue;
        double node_best = std::numeric_limits<double>::infinity();
        int node_pos = -1;
        for (size_t j = 0; j + 1 < tour.size(); ++j) {
          const double d =
              p.Cost(tour[j], v) + p.Cost(v, tour[j + 1]) - p.Cost(tour[j], tour[j + 1]);
          if (d < node_best) {
            node_best = d;
            node_pos = static_cast<int>(j);
          }
        }
        const double delta = node_best + p.node_cost[v];
        if (!std::isfinite(delta) || cost + delta > p.budget) continue;
        const double score = p.reward[v] / std::pow(std::max(delta, 1e-6), exponent);
        if (score > best_score) {
          best_score = score;
          best_node = v;
          best_pos = node_pos;
          best_delta = delta;
        }
      }
      if (best_node < 0) break;
      tour.insert(tour.begin() + best_pos + 1, best_node);
      in[best_node] = 1;
      cost += best_delta;
      inserted_any = true;
    }
    TwoOpt(p, &tour);
    cost = TourCost(p, tour);
    if (!inserted_any) break;
  }
  return tour;
}

OrienteeringResult MakeResult(const OrienteeringProblem& p, std::vector<int> tour) {
  OrienteeringResult r;
  r.tour = std::move(tour);
  r.reward = TourReward(p, r.tour);
  r.cost = TourCost(p, r.tour);
  return r;
}

}  // namespace

std::vector<OrienteeringEdge> SparseEdges(const OrienteeringProblem& p, int k) {
  const int n = p.size();
  std::map<std::pair<int, int>, double> edges;
  auto add = [&](int a, int b) {
    if (a == b || !std::isfinite(p.Cost(a, b))) return;
    edges[{std::min(a, b), std::max(a, b)}] = p.Cost(a, b);
  };
  for (int a = 1; a < n; ++a) {
    add(0, a);
    std::vector<int> order;
    for (int b = 1; b < n; ++b)
      if (b != a) order.push_back(b);
    const int kk = std::min<int>(k, order.size());
    std::partial_sort(order.begin(), order.begin() + kk, order.end(), [&](int x, int y) {
      return p.Cost(a, x) < p.Cost(a, y) || (p.Cost(a, x) == p.Cost(a, y) && x < y);
    });
    for (int i = 0; i < kk; ++i) add(a, order[i]);
  }
  std::vector<OrienteeringEdge> out;
  for (const auto& [ab, c] : edges) out.push_back({ab.first, ab.second, c});
  return out;
}

OrienteeringResult SolveOrienteeringHeuristic(const OrienteeringProblem& p) {
  const auto start = std::chrono::steady_clock::now();
  OrienteeringResult best = MakeResult(p, {0, 0});
  for (double exponent : {0.5, 1.0, 1.5, 2.0}) {
    OrienteeringResult r = MakeResult(p, InsertionTour(p, exponent));
    if (r.reward > best.reward + 1e-9 ||
        (std::abs(r.reward - best.reward) <= 1e-9 && r.cost < best.cost)) {
      best = r;
    }
  }
  best.status = best.tour.size() > 2 ? "heuristic" : "empty";
  best.bound = std::accumulate(p.reward.begin() + 1, p.reward.end(), 0.0);
  best.gap = best.bound > 0 ? (best.bound - best.reward) / best.bound : 0;
  best.seconds = Seconds(start);
  return best;
}

namespace {

// A row of the ILP, kept across rounds: coefficients and bounds.
struct IlpRow {
  CoinPackedVector v;
  double lo, hi;
};

// The ILP's edges, sorted by (a, b): the sparse graph plus the incumbent's,
// so that the warm start is feasible.
std::vector<OrienteeringEdge> IlpEdges(const OrienteeringProblem& p,
                                       const std::vector<int>& incumbent) {
  std::map<std::pair<int, int>, double> edge_map;
  for (const auto& e : p.edges) edge_map[{std::min(e.a, e.b), std::max(e.a, e.b)}] = e.cost;
  for (size_t i = 0; i + 1 < incumbent.size(); ++i) {
    const int a = incumbent[i], b = incumbent[i + 1];
    if (a == b) continue;
    edge_map[{std::min(a, b), std::max(a, b)}] = p.Cost(a, b);
  }
  std::vector<OrienteeringEdge> edges;
  for (const auto& [ab, c] : edge_map) edges.push_back({ab.first, ab.second, c});
  return edges;
}

// Columns x_e (edge e used 0-1 times, 0-2 from home) then y_i (node i
// visited). Rows: degree 2 y_i at every node; an edge only between visited
// nodes; nothing visited unless home is; the budget.
std::vector<IlpRow> InitialRows(const OrienteeringProblem& p,
                                const std::vector<OrienteeringEdge>& edges) {
  const int n = p.size(), ne = static_cast<int>(edges.size());
  std::vector<std::vector<int>> incident(n);
  for (int e = 0; e < ne; ++e) {
    incident[edges[e].a].push_back(e);
    incident[edges[e].b].push_back(e);
  }
  std::vector<IlpRow> rows;
  for (int i = 0; i < n; ++i) {
    IlpRow r;
    for (int e : incident[i]) r.v.insert(e, 1.0);
    r.v.insert(ne + i, -2.0);
    r.lo = r.hi = 0;
    rows.push_back(r);
  }
  for (int e = 0; e < ne; ++e) {
    for (int end : {edges[e].a, edges[e].b}) {
      IlpRow r;
      const bool home_edge = edges[e].a == 0;
      r.v.insert(e, 1.0);
      r.v.insert(ne + end, home_edge ? -2.0 : -1.0);
      r.lo = -COIN_DBL_MAX;
      r.hi = 0;
      rows.push_back(r);
    }
  }
  for (int i = 1; i < n; ++i) {  // y_i <= y_home
    IlpRow r;
    r.v.insert(ne + i, 1.0);
    r.v.insert(ne, -1.0);
    r.lo = -COIN_DBL_MAX;
    r.hi = 0;
    rows.push_back(r);
  }
  IlpRow budget;
  for (int e = 0; e < ne; ++e) budget.v.insert(e, edges[e].cost);
  for (int i = 1; i < n; ++i)
    if (p.node_cost[i] != 0) budget.v.insert(ne + i, p.node_cost[i]);
  budget.lo = -COIN_DBL_MAX;
  budget.hi = p.budget;
  rows.push_back(budget);
  return rows;
}

// The ILP's solution vector of a tour (the warm start).
std::vector<double> SolutionOf(const std::vector<OrienteeringEdge>& edges, int n,
                               const std::vector<int>& tour) {
  const int ne = static_cast<int>(edges.size());
  std::vector<double> x(ne + n, 0);
  if (tour.size() <= 2) return x;
  x[ne] = 1;
  for (size_t i = 0; i + 1 < tour.size(); ++i) {
    const int a = std::min(tour[i], tour[i + 1]), b = std::max(tour[i], tour[i + 1]);
    const auto it = std::lower_bound(edges.begin(), edges.end(), std::make_pair(a, b),
                                     [](const OrienteeringEdge& e, const std::pair<int, int>& k) {
                                       return std::make_pair(e.a, e.b) < k;
                                     });
    x[it - edges.begin()] += 1;
    if (i > 0) x[ne + tour[i]] = 1;
  }
  return x;
}

// The chosen edges of a solution as a multigraph, and its connected
// components: `comp` per node (-1 without edges) and each one's nodes.
struct ChosenEdges {
  std::vector<std::vector<int>> adj;
  std::vector<int> comp;
  std::vector<std::vector<int>> comps;
};

ChosenEdges ComponentsOf(const std::vector<OrienteeringEdge>& edges, int n, const double* x) {
  ChosenEdges g;
  g.adj.resize(n);
  for (size_t e = 0; e < edges.size(); ++e) {
    const int times = static_cast<int>(std::lround(x[e]));
    for (int t = 0; t < times; ++t) {
      g.adj[edges[e].a].push_back(edges[e].b);
      g.adj[edges[e].b].push_back(edges[e].a);
    }
  }
  g.comp.assign(n, -1);
  for (int s = 0; s < n; ++s) {
    if (g.comp[s] >= 0 || g.adj[s].empty()) continue;
    g.comps.emplace_back();
    std::vector<int> stack = {s};
    g.comp[s] = static_cast<int>(g.comps.size()) - 1;
    while (!stack.empty()) {
      const int u = stack.back();
      stack.pop_back();
      g.comps.back().push_back(u);
      for (int w : g.adj[u])
        if (g.comp[w] < 0) {
          g.comp[w] = g.comp[s];
          stack.push_back(w);
        }
    }
  }
  return g;
}

// The home component walked as a tour from home; empty when it is not one
// closed walk.
std::vector<int> HomeTour(const ChosenEdges& g, int n) {
  if (g.adj[0].empty()) return {};
  std::vector<int> tour = {0};
  int prev = -1, at = 0;
  do {
    int next = -1;
    for (int w : g.adj[at]) {
      if (w != prev || (g.adj[at].size() == 2 && g.adj[at][0] == g.adj[at][1])) {
        next = w;
        break;
      }
    }
    if (next < 0) break;
    prev = at;
    at = next;
    tour.push_back(at);
  } while (at != 0 && tour.size() <= static_cast<size_t>(n + 1));
  if (tour.back() != 0) return {};
  return tour;
}

// Subtour elimination: for every component without home and each node k in
// it, the edges leaving the component carry at least 2 y_k. Returns the
// rows added.
int AddSubtourCuts(const ChosenEdges& g, const std::vector<OrienteeringEdge>& edges, int n,
                   std::vector<IlpRow>* rows) {
  const int ne = static_cast<int>(edges.size());
  int added = 0;
  for (const auto& c : g.comps) {
    if (g.comp[0] >= 0 && g.comp[c[0]] == g.comp[0]) continue;
    std::vector<char> inside(n, 0);
    for (int u : c) inside[u] = 1;
    CoinPackedVector cut_edges;
    for (int e = 0; e < ne; ++e) {
      if (inside[edges[e].a] != inside[edges[e].b]) cut_edges.insert(e, 1.0);
    }
    for (int k : c) {
      IlpRow r;
      r.v = cut_edges;
      r.v.insert(ne + k, -2.0);
      r.lo = 0;
      r.hi = COIN_DBL_MAX;
      rows->push_back(r);
      ++added;
    }
  }
  return added;
}

}  // namespace

OrienteeringResult SolveOrienteering(const OrienteeringProblem& p) {
  const auto start = std::chrono::steady_clock::now();
  const int n = p.size();
  if (n <= 1) {
    OrienteeringResult r = MakeResult(p, {0, 0});
    r.status = "empty";
    return r;
  }
  const OrienteeringResult incumbent = SolveOrienteeringHeuristic(p);
  const std::vector<OrienteeringEdge> edges = IlpEdges(p, incumbent.tour);
  const int ne = static_cast<int>(edges.size());
  const int ncols = ne + n;  // x_e then y_i
  std::vector<IlpRow> rows = InitialRows(p, edges);
  std::vector<double> collb(ncols, 0), colub(ncols, 1), obj(ncols, 0);
  for (int e = 0; e < ne; ++e)
    if (edges[e].a == 0) colub[e] = 2;
  for (int i = 1; i < n; ++i) obj[ne + i] = -p.reward[i];  // CBC minimises

  // Rounds of branch and bound, each adding the cuts its solution's
  // subtours violate, until the solution is one tour or time runs out.
  OrienteeringResult result = incumbent;
  result.ilp_nodes = n;
  result.ilp_edges = ne;
  double bound = std::numeric_limits<double>::infinity();
  bool single_tour = false;
  bool proven = false;
  while (true) {
    const double remaining = p.time_limit_s - Seconds(start);
    if (remaining <= 0.05) break;
    CoinPackedMatrix matrix(false, 0, 0);
    matrix.setDimensions(0, ncols);
    std::vector<double> rowlb, rowub;
    for (const IlpRow& r : rows) {
      matrix.appendRow(r.v);
      rowlb.push_back(r.lo);
      rowub.push_back(r.hi);
    }
    OsiClpSolverInterface solver;
    solver.messageHandler()->setLogLevel(0);
    solver.loadProblem(matrix, collb.data(), colub.data(), obj.data(), rowlb.data(), rowub.data());
    for (int c = 0; c < ncols; ++c) solver.setInteger(c);
    CbcModel model(solver);
    model.setLogLevel(0);
    model.messageHandler()->setLogLevel(0);
    model.setUseElapsedTime(true);
    model.setMaximumSeconds(remaining);
    model.setAllowableFractionGap(p.relative_gap);
    if (result.tour.size() > 2) {
      std::vector<double> warm = SolutionOf(edges, n, result.tour);
      model.setBestSolution(warm.data(), ncols, -result.reward, true);
    }
    try {
      model.branchAndBound();
    } catch (const CoinError& e) {
      result.status = "solver error: " + e.message();
      break;
    }
    ++result.rounds;
    if (model.isProvenInfeasible()) {
      result.status = "infeasible";
      break;
    }
    const double round_bound = -model.getBestPossibleObjValue();
    const double* x = model.bestSolution();
    const bool finished = model.isProvenOptimal();
    if (std::isfinite(round_bound)) bound = std::min(bound, round_bound);
    if (!x) break;
    const ChosenEdges chosen = ComponentsOf(edges, n, x);
    // The home component is a tour of its own: a candidate incumbent.
    const std::vector<int> tour = HomeTour(chosen, n);
    if (!tour.empty()) {
      OrienteeringResult cand = MakeResult(p, tour);
      if (cand.reward > result.reward + 1e-9 && cand.cost <= p.budget + 1e-6) {
        cand.rounds = result.rounds;
        cand.cuts = result.cuts;
        cand.ilp_nodes = n;
        cand.ilp_edges = ne;
        result = cand;
      }
    }
    const int added = AddSubtourCuts(chosen, edges, n, &rows);
    result.cuts += added;
    if (added == 0) {
      single_tour = true;
      proven = finished;
      break;
    }
  }
  const bool solver_error = result.status.rfind("solver error", 0) == 0;
  if (solver_error) {
    result.status += " (kept the heuristic tour)";
    result.bound = std::accumulate(p.reward.begin() + 1, p.reward.end(), 0.0);
    result.gap = result.bound > 0 ? (result.bound - result.reward) / result.bound : 0;
  } else if (result.status != "infeasible") {
    result.bound = std::isfinite(bound) ? std::max(bound, result.reward) : result.reward;
    result.gap = result.bound > 0 ? (result.bound - result.reward) / result.bound : 0;
    if (result.tour.size() <= 2)
      result.status = "empty";
    else if (single_tour && proven && result.gap <= p.relative_gap + 1e-9)
      result.status = result.gap <= 1e-6 ? "optimal" : "optimal within gap";
    else
      result.status = "feasible (time limit)";
  }
  result.seconds = Seconds(start);
  return result;
}

void ShortenTour(const OrienteeringProblem& problem, std::vector<int>* tour) {
  do {
    TwoOpt(problem, tour);
  } while (OrOpt(problem, tour));
}
double TourCostOf(const OrienteeringProblem& problem, const std::vector<int>& tour) {
  return TourCost(problem, tour);
}

OrienteeringResult SolveOrienteeringBruteForce(const OrienteeringProblem& p) {
  const int n = p.size();
  if (n > 10) throw BadInputError("SolveOrienteeringBruteForce: at most 10 nodes");
  const int m = n - 1;
  const int full = 1 << m;
  const double inf = std::numeric_limits<double>::infinity();
  // dp[mask][j]: shortest path home -> ... -> node j+1 over mask.
  std::vector<std::vector<double>> dp(full, std::vector<double>(m, inf));
  std::vector<std::vector<int>> from(full, std::vector<int>(m, -1));
  for (int j = 0; j < m; ++j) dp[1 << j][j] = p.Cost(0, j + 1);
  for (int mask = 1; mask < full; ++mask) {
    for (int j = 0; j < m; ++j) {
      if (!(mask & (1 << j)) || !std::isfinite(dp[mask][j])) continue;
      for (int k = 0; k < m; ++k) {
        if (mask & (1 << k)) continue;
        const double c = dp[mask][j] + p.Cost(j + 1, k + 1);
        if (c < dp[mask | (1 << k)][k]) {
          dp[mask | (1 << k)][k] = c;
          from[mask | (1 << k)][k] = j;
        }
      }
    }
  }
  OrienteeringResult best = MakeResult(p, {0, 0});
  for (int mask = 1; mask < full; ++mask) {
    double reward = 0, hover = 0;
    for (int j = 0; j < m; ++j)
      if (mask & (1 << j)) {
        reward += p.reward[j + 1];
        hover += p.node_cost[j + 1];
      }
    int best_j = -1;
    double best_c = inf;
    for (int j = 0; j < m; ++j) {
      if (!(mask & (1 << j))) continue;
      const double c = dp[mask][j] + p.Cost(j + 1, 0) + hover;
      if (c < best_c) {
        best_c = c;
        best_j = j;
      }
    }
    if (best_j < 0 || best_c > p.budget + 1e-9) continue;
    if (reward > best.reward + 1e-9 ||
        (std::abs(reward - best.reward) <= 1e-9 && best_c < best.cost)) {
      std::vector<int> rev;
      int mm = mask, j = best_j;
      while (j >= 0) {
        rev.push_back(j + 1);
        const int pj = from[mm][j];
        mm &= ~(1 << j);
        j = pj;
      }
      std::vector<int> tour = {0};
      tour.insert(tour.end(), rev.rbegin(), rev.rend());
      tour.push_back(0);
      best = MakeResult(p, tour);
    }
  }
  best.bound = best.reward;
  best.status = best.tour.size() > 2 ? "optimal" : "empty";
  return best;
}

}  // namespace aeroscan::planner
