// The orienteering problem of Roberts et al. (ICCV 2017, section 5): choose a
// closed tour from home through a subset of nodes that maximises the summed
// node rewards with travel plus hover time within a budget. Solved as an ILP
// on CBC: x_e binary per edge of a sparse graph (home edges may be used twice,
// for a tour to one node and back), y_i binary per node,
//   max  sum r_i y_i
//   s.t. sum_{e in delta(i)} x_e = 2 y_i          (degree, every node and home)
//        x_e <= y_i for both ends of e             (strengthening)
//        sum c_e x_e + sum t_i y_i <= B            (budget)
//        sum_{e in delta(S)} x_e >= 2 y_k, k in S  (subtour cuts, added lazily)
// Constraint generation: solve, find the components of the chosen edges that
// miss home, add their cuts, re-solve with the best tour so far as the warm
// start, until the solution is one tour or the time limit is spent. A greedy
// insertion + 2-opt heuristic gives the first incumbent. CBC stays in the .cc.
#pragma once

#include <string>
#include <vector>

namespace aeroscan::planner {

struct OrienteeringEdge {
  int a = 0, b = 0;  // node ids; node 0 is home
  double cost = 0;   // travel time, seconds (or any unit of the budget)
};

struct OrienteeringProblem {
  // Node 0 is home (reward and node cost ignored).
  std::vector<double> reward;
  std::vector<double> node_cost;  // hover time, same unit as edge costs
  // Full cost matrix of the metric closure (n x n, row-major); the ILP uses
  // the sparse `edges`, the heuristic and the tour expansion use this.
  std::vector<double> closure;
  std::vector<OrienteeringEdge> edges;
  double budget = 0;
  double time_limit_s = 20;
  double relative_gap = 0.05;

  int size() const { return static_cast<int>(reward.size()); }
  double Cost(int a, int b) const { return closure[static_cast<size_t>(a) * size() + b]; }
};

struct OrienteeringResult {
  std::vector<int> tour;  // node ids from home (0) back to home (0)
  double reward = 0;
  double cost = 0;     // edges (closure costs) + node costs
  double bound = 0;    // upper bound on the reward (ILP), >= reward
  double gap = 0;      // (bound - reward) / bound, 0 when bound is 0
  std::string status;  // "optimal", "feasible (time limit)", "heuristic", "empty"
  int rounds = 0;      // ILP solves
  int cuts = 0;        // subtour cuts added
  int ilp_nodes = 0, ilp_edges = 0;
  double seconds = 0;
};

// k-nearest edges in the closure for every node plus all edges to home.
std::vector<OrienteeringEdge> SparseEdges(const OrienteeringProblem& problem, int k);

// Greedy insertion by reward per added cost, then 2-opt, repeated.
OrienteeringResult SolveOrienteeringHeuristic(const OrienteeringProblem& problem);
// The ILP with lazy subtour cuts, warm-started from the heuristic.
OrienteeringResult SolveOrienteering(const OrienteeringProblem& problem);
// Shortens a tour (closure costs) by 2-opt and or-opt moves (a run of 1-3
// nodes moved elsewhere, either way round) until neither finds one; the
// node set and the home ends are unchanged, the cost never grows.
void ShortenTour(const OrienteeringProblem& problem, std::vector<int>* tour);
// Closure cost of a tour plus its node costs.
double TourCostOf(const OrienteeringProblem& problem, const std::vector<int>& tour);

// Enumerates every subset and its shortest tour (closure costs); <= 9 nodes.
OrienteeringResult SolveOrienteeringBruteForce(const OrienteeringProblem& problem);

}  // namespace aeroscan::planner
