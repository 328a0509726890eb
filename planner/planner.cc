#include "planner/planner.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <queue>
#include <random>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "base/error.h"
#include "planner/flight_patterns.h"
#include "planner/reconstructability.h"
#include "scenes/pose.h"

namespace aeroscan::planner {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string Fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, a, b, c);
  return buf;
}

// Roadmap edges and candidate clearance are checked with samples every
// margin / 2, each keeping margin + step / 2: continuous clearance >= margin.
constexpr double kEdgeStepFraction = 0.5;

int ThreadCount(const PlannerOptions& options) {
  return options.threads > 0 ? options.threads : omp_get_max_threads();
}

struct Graph {
  std::vector<std::vector<std::pair<int, double>>> adj;
  int edges = 0;
};

void Dijkstra(const Graph& g, int source, std::vector<double>* dist, std::vector<int>* pred) {
  const int n = static_cast<int>(g.adj.size());
  dist->assign(n, std::numeric_limits<double>::infinity());
  pred->assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  (*dist)[source] = 0;
  queue.push({0, source});
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > (*dist)[u]) continue;
    for (const auto& [v, w] : g.adj[u]) {
      if (d + w < (*dist)[v]) {
        (*dist)[v] = d + w;
        (*pred)[v] = u;
        queue.push({d + w, v});
      }
    }
  }
}

// Coordinate ascent on the orientations of a fixed set of views: switch a
// position to another orientation whenever that raises f (exact, with cover
// counts per sample and bin). Returns the gain in bits.
long ReorientExactly(const std::vector<CandidatePosition>& cands, const std::vector<int>& positions,
                     int samples, int bins, int views_per_bin, std::vector<int>* orientation) {
  std::vector<std::uint16_t> count(static_cast<size_t>(samples) * bins, 0);
  auto visit = [&](const CandidatePosition& c, int o, auto&& f) {
    const auto& bits = c.in_frustum[o];
    for (size_t w = 0; w < bits.size(); ++w) {
      std::uint64_t word = bits[w];
      while (word) {
        const int e = static_cast<int>(w * 64 + __builtin_ctzll(word));
        word &= word - 1;
        f(c.seen_samples[e], c.seen_bins[e]);
      }
    }
  };
  auto add = [&](int p, int o, int delta) {
    visit(cands[p], o, [&](int s, BinMask m) {
      while (m) {
        const int b = __builtin_ctzll(m);
        m &= m - 1;
        count[static_cast<size_t>(s) * bins + b] += delta;
      }
    });
  };
  for (int p : positions)
    if ((*orientation)[p] >= 0) add(p, (*orientation)[p], 1);
  long total_gain = 0;
  for (int pass = 0; pass < 3; ++pass) {
    bool changed = false;
    for (int p : positions) {
      const int current = (*orientation)[p];
      if (current < 0) continue;
      add(p, current, -1);  // the others' coverage alone
      long best = -1;
      int best_o = current;
      for (int o = 0; o < static_cast<int>(cands[p].orientations.size()); ++o) {
        long gain = 0;
        visit(cands[p], o, [&](int s, BinMask m) {
          while (m) {
            const int b = __builtin_ctzll(m);
            m &= m - 1;
            gain += count[static_cast<size_t>(s) * bins + b] < views_per_bin;
          }
        });
        if (gain > best || (gain == best && o == current)) {
          if (gain > best) best_o = o;
          best = gain;
        }
      }
      long current_gain = 0;
      visit(cands[p], current, [&](int s, BinMask m) {
        while (m) {
          const int b = __builtin_ctzll(m);
          m &= m - 1;
          current_gain += count[static_cast<size_t>(s) * bins + b] < views_per_bin;
        }
      });
      if (best > current_gain) {
        (*orientation)[p] = best_o;
        total_gain += best - current_gain;
        changed = true;
      }
      add(p, (*orientation)[p], 1);
    }
    if (!changed) break;
  }
  return total_gain;
}

// The cheapest place to insert node v into the tour (after tour[*pos]) and
// what it adds: the detour plus v's own cost; +inf when nothing connects.
double CheapestInsertion(const OrienteeringProblem& problem, const std::vector<int>& tour, int v,
                         int* pos) {
  double d = std::numeric_limits<double>::infinity();
  *pos = -1;
  for (size_t j = 0; j + 1 < tour.size(); ++j) {
    const double dj = problem.Cost(tour[j], v) + problem.Cost(v, tour[j + 1]) -
                      problem.Cost(tour[j], tour[j + 1]);
    if (dj < d) {
      d = dj;
      *pos = static_cast<int>(j);
    }
  }
  return d + problem.node_cost[v];
}

// Local search on the ILP's tour with exact gains (the ILP optimised the
// additive approximation): insert the node with the best exact marginal gain
// per added second while the budget allows; then try removing the node that
// contributes least per second it costs and refilling, kept only when f grows.
// `orientation[i]` is the view of ILP node i (-1 = none).
void ImproveTourExactly(const OrienteeringProblem& problem, const std::vector<int>& ilp_node,
                        const std::vector<CandidatePosition>& cands, int samples, int views_per_bin,
                        int cap, std::vector<int>* tour, std::vector<int>* orientation) {
  const int n = problem.size();
  auto cover = [&](const std::vector<int>& t, int skip) {
    std::vector<BinMask> covered(samples, 0);
    long bits = 0;
    for (size_t i = 1; i + 1 < t.size(); ++i) {
      if (static_cast<int>(i) == skip || (*orientation)[t[i]] < 0) continue;
      bits += ApplyView(cands[ilp_node[t[i]]], (*orientation)[t[i]], views_per_bin, &covered, cap);
    }
    return std::make_pair(bits, covered);
  };
  // Cached gains are upper bounds (coverage only grows within one fill), so
  // a node is re-evaluated only when its bound could beat the best so far.
  auto fill = [&](std::vector<int>* t, std::vector<BinMask>* covered, long* bits, int excluded) {
    std::vector<char> in(n, 0);
    for (int v : *t) in[v] = 1;
    if (excluded >= 0) in[excluded] = 1;
    std::vector<long> bound(n, std::numeric_limits<long>::max());
    double cost = TourCostOf(problem, *t);
    while (true) {
      std::vector<std::tuple<double, int, int, double>>
          order;  // (bound score, node, position, delta)
      for (int v = 1; v < n; ++v) {
        if (in[v] || bound[v] <= 0 || cands[ilp_node[v]].orientations.empty()) continue;
        int pos = -1;
        const double d = CheapestInsertion(problem, *t, v, &pos);
        if (!std::isfinite(d) || cost + d > problem.budget) continue;
        order.emplace_back(double(bound[v]) / std::max(d, 1e-6), v, pos, d);
      }
      std::sort(order.begin(), order.end(), [](const auto& x, const auto& y) {
        return std::get<0>(x) > std::get<0>(y) ||
               (std::get<0>(x) == std::get<0>(y) && std::get<1>(x) < std::get<1>(y));
      });
      double best_score = 0;
      int best_v = -1, best_o = -1, best_pos = -1;
      long best_gain = 0;
      for (const auto& [ub, v, pos, d] : order) {
        if (ub <= best_score) break;
        const CandidatePosition& c = cands[ilp_node[v]];
        long g = 0;
        int go = -1;
        for (int o = 0; o < static_cast<int>(c.orientations.size()); ++o) {
          const long gain = ViewGain(c, o, views_per_bin, *covered, cap);
          if (gain > g) {
            g = gain;
            go = o;
          }
        }
        bound[v] = g;
        const double score = g / std::max(d, 1e-6);
        if (go >= 0 && score > best_score) {
          best_score = score;
          best_v = v;
          best_o = go;
          best_pos = pos;
          best_gain = g;
        }
      }
      if (best_v < 0) break;
      t->insert(t->begin() + best_pos + 1, best_v);
      in[best_v] = 1;
      (*orientation)[best_v] = best_o;
      *bits += best_gain;
      ApplyView(cands[ilp_node[best_v]], best_o, views_per_bin, covered, cap);
      ShortenTour(problem, t);
      cost = TourCostOf(problem, *t);
    }
  };
  auto [bits, covered] = cover(*tour, -1);
  fill(tour, &covered, &bits, -1);
  for (int round = 0, failures = 0; round < 60 && failures < 4 && tour->size() > 2; ++round) {
    // Least contribution per second saved; after a failed try, the next least.
    std::vector<std::pair<double, int>> ranked;
    const double cost = TourCostOf(problem, *tour);
    for (size_t i = 1; i + 1 < tour->size(); ++i) {
      const long loss = bits - cover(*tour, static_cast<int>(i)).first;
      std::vector<int> without = *tour;
      without.erase(without.begin() + i);
      const double saved = cost - TourCostOf(problem, without);
      ranked.push_back({loss / std::max(saved, 1e-6), static_cast<int>(i)});
    }
    std::sort(ranked.begin(), ranked.end());
    if (failures >= static_cast<int>(ranked.size())) break;
    const int worst_i = ranked[failures].second;
    std::vector<int> trial = *tour;
    std::vector<int> trial_orientation = *orientation;
    const int removed = trial[worst_i];
    trial.erase(trial.begin() + worst_i);
    auto [trial_bits, trial_covered] = cover(trial, -1);
    // The removed node may not come straight back.
    const auto saved_orientation = trial_orientation[removed];
    std::swap(*orientation, trial_orientation);
    (*orientation)[removed] = -1;
    std::vector<int> filled = trial;
    std::vector<BinMask> filled_covered = trial_covered;
    long filled_bits = trial_bits;
    fill(&filled, &filled_covered, &filled_bits, removed);
    if (filled_bits > bits) {
      *tour = filled;
      ShortenTour(problem, tour);
      bits = filled_bits;
      covered = filled_covered;
      failures = 0;
    } else {
      std::swap(*orientation, trial_orientation);
      (*orientation)[removed] = saved_orientation;
      ++failures;
    }
  }
}

}  // namespace

void DropCrowdedPassThroughs(
    std::vector<scenes::Waypoint>* waypoints, double min_spacing_m,
    const std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>& clear_leg) {
  std::vector<scenes::Waypoint>& w = *waypoints;
  for (size_t i = 1; i + 1 < w.size();) {
    const bool crowded = (w[i].position - w[i - 1].position).norm() < min_spacing_m ||
                         (w[i].position - w[i + 1].position).norm() < min_spacing_m;
    if (!w[i].capture && crowded && clear_leg(w[i - 1].position, w[i + 1].position)) {
      w.erase(w.begin() + static_cast<long>(i));
      i = std::max<size_t>(1, i - 1);  // the point before may be crowded now
    } else {
      ++i;
    }
  }
}

std::string CheckMeshUnits(const scenes::Mesh& mesh, bool allow) {
  const Eigen::Vector3d e = mesh.BoundsMax() - mesh.BoundsMin();
  const double largest = e.maxCoeff();
  const std::string size = Fmt("%.4g x %.4g x ", e.x(), e.y()) + Fmt("%.4g m", e.z());
  std::string problem;
  if (largest > 5000) problem = "larger than 5 km: is it in millimetres or centimetres?";
  if (largest < 1) problem = "smaller than 1 m: is it in kilometres?";
  if (problem.empty()) return "";
  const std::string message = "the mesh measures " + size + ", " + problem +
                              " The planner expects metres (rescale the mesh)";
  if (!allow) throw BadInputError(message + ", or pass --allow-units to plan anyway");
  return message;
}

std::unique_ptr<scenes::MeshDistance> MarginDistance(const scenes::Mesh& mesh,
                                                     const PlannerOptions& options,
                                                     double* mean_padding_m) {
  if (mean_padding_m) *mean_padding_m = 0;
  if (!mesh.HasErrors() || !options.pad_by_mesh_error)
    return std::make_unique<scenes::MeshDistance>(mesh);
  std::vector<double> padding(mesh.triangles.size());
  double sum = 0;
  for (size_t i = 0; i < padding.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    padding[i] =
        std::max({mesh.vertex_errors[t[0]], mesh.vertex_errors[t[1]], mesh.vertex_errors[t[2]]});
    sum += padding[i];
  }
  if (mean_padding_m && !padding.empty()) *mean_padding_m = sum / padding.size();
  return std::make_unique<scenes::MeshDistance>(mesh, std::move(padding));
}

Planner::Planner(const scenes::Mesh& mesh, const PlannerOptions& options, ProgressCallback progress,
                 const scenes::FreeSpaceMap* free_space)
    : mesh_(mesh), options_(options), progress_(std::move(progress)) {
  options_.Check();
  const auto t0 = Clock::now();
  scenes::ValidateMesh(mesh_, "planner mesh");
  CheckMeshUnits(mesh_, options_.allow_units);
  camera_ = options_.ResolvedCamera();
  caster_ = std::make_unique<scenes::RayCaster>(mesh_);
  distance_ = MarginDistance(mesh_, options_, &padding_mean_m_);
  bounds_lo_ = mesh_.BoundsMin();
  bounds_hi_ = mesh_.BoundsMax();
  const Eigen::Vector3d &lo = bounds_lo_, &hi = bounds_hi_;
  ground_z_ = std::isfinite(options_.ground_z_m) ? options_.ground_z_m : lo.z();
  if (free_space) {
    // Everywhere a candidate, a baseline or a transit leg may go: the capture
    // range and the margin around the mesh, from below the ground to the
    // altitude limit.
    const double reach = options_.ResolvedMaxDistance() + 2 * options_.margin_m;
    const double top = (options_.home.allFinite() ? options_.home.z() : ground_z_) +
                       options_.alt_max_m + options_.margin_m;
    free_space_ = std::make_unique<FreeSpaceClearance>(
        *free_space,
        Eigen::Vector3d(lo.x() - reach, lo.y() - reach,
                        std::min(lo.z(), ground_z_) - options_.margin_m),
        Eigen::Vector3d(hi.x() + reach, hi.y() + reach, std::max(top, hi.z() + options_.margin_m)),
        hi.z(), options_.margin_m, options_.ResolvedFreeSpaceAllowance(free_space->resolution()),
        options_.threads);
  }
  climb_m_ = std::max(options_.alt_min_m, TakeOffColumnHeight());
  if (climb_m_ > options_.alt_max_m) {
    throw BadInputError(
        "alt_max_m is below the take-off column (1.5 margins): no room to fly above the take-off "
        "point");
  }
  ChooseHome();
  CheckClimbAndBudget();
  setup_seconds_["mesh"] = Since(t0);
  const auto t1 = Clock::now();
  if (progress_) progress_("samples", 0, 1);
  double area = 0;
  std::vector<SurfaceSample> samples = SampleVisibleSurface(
      mesh_, *caster_, options_.sample_count, ground_z_, options_.seed, options_.threads, &area);
  model_ = std::make_unique<CoverageModel>(std::move(samples), area, options_, camera_, *caster_);
  setup_seconds_["samples"] = Since(t1);
}

double Planner::GroundBelow(const Eigen::Vector2d& xy) const {
  scenes::Ray ray;
  ray.origin = Eigen::Vector3f(xy.x(), xy.y(), bounds_hi_.z() + 10);
  ray.direction = -Eigen::Vector3f::UnitZ();
  const scenes::Hit hit = caster_->Intersect(ray);
  return hit.hit() ? bounds_hi_.z() + 10 - hit.t : ground_z_;
}

bool Planner::ColumnClear(const Eigen::Vector3d& h) const {
  scenes::Ray ray;
  ray.origin = (h + Eigen::Vector3d(0, 0, 0.05)).cast<float>();
  ray.direction = Eigen::Vector3f::UnitZ();
  ray.t_far = static_cast<float>(options_.alt_max_m);
  return !caster_->Occluded(ray);
}

double Planner::TakeOffColumnHeight() const {
  return TakeOffColumnHeightFor(options_.margin_m, free_space_.get());
}

bool Planner::FreeColumn(const Eigen::Vector3d& h) const {
  if (!free_space_) return true;
  const double step = free_space_->cell_m() / 2;
  for (double z = std::max(0.5, 2 * free_space_->cell_m()); z <= TakeOffColumnHeight(); z += step)
    if (free_space_->State(h + Eigen::Vector3d(0, 0, z)) != scenes::SpaceState::kFree) return false;
  return true;
}

bool Planner::TakeOffOk(const Eigen::Vector3d& h) const {
  const Eigen::Vector3d top = h + Eigen::Vector3d(0, 0, climb_m_);
  return ColumnClear(h) && FreeColumn(h) && InsideGeofence(options_.geofence, h.head<2>()) &&
         ClearLeg(h + Eigen::Vector3d(0, 0, TakeOffColumnHeight()), top, options_.margin_m,
                  0.5 * options_.margin_m) &&
         ClearAt(top, 1.25 * options_.margin_m);
}

void Planner::ChooseHome() {
  const Eigen::Vector3d &lo = bounds_lo_, &hi = bounds_hi_;
  if (options_.home.allFinite()) {
    home_ = options_.home;
    if (!ColumnClear(home_)) {
      throw BadInputError(Fmt("home (%.1f, %.1f, ", home_.x(), home_.y()) +
                          Fmt("%.1f) is inside or under a structure: ", home_.z()) +
                          "the column above it is blocked; choose a take-off point in the open");
    }
    if (!FreeColumn(home_)) {
      // The nearest ground point whose column the first flight saw empty.
      std::string hint =
          "no free take-off point within 200 m: fly the first flight over the take-off area";
      bool found = false;
      for (double r = 2; r <= 200 && !found; r += 2) {
        const int n = std::max(8, static_cast<int>(2 * M_PI * r / 2));
        for (int k = 0; k < n && !found; ++k) {
          const Eigen::Vector2d xy =
              home_.head<2>() +
              r * Eigen::Vector2d(std::cos(2 * M_PI * k / n), std::sin(2 * M_PI * k / n));
          const Eigen::Vector3d h(xy.x(), xy.y(), GroundBelow(xy));
          if (h.z() > ground_z_ + 1 || !TakeOffOk(h)) continue;
          hint = Fmt("the nearest free take-off point is (%.1f, %.1f, ", h.x(), h.y()) +
                 Fmt("%.1f): pass --home ", h.z()) + Fmt("%.1f,%.1f,", h.x(), h.y()) +
                 Fmt("%.1f", h.z());
          found = true;
        }
      }
      throw BadInputError(
          Fmt("home (%.1f, %.1f, ", home_.x(), home_.y()) +
          Fmt("%.1f) lies in space the first flight did not see empty (unknown or occupied in the ",
              home_.z()) +
          "free-space map); " + hint);
    }
  } else {
    // Ground at the corners of the bounds (inset), else outside them: never
    // a roof, and never under or beside a structure.
    const double inset = 2 * options_.margin_m;
    bool found = false;
    for (int pass = 0; pass < 2 && !found; ++pass) {
      const double d = pass == 0 ? inset : -inset;
      for (int corner = 0; corner < 4 && !found; ++corner) {
        const Eigen::Vector2d xy((corner & 1) ? hi.x() - d : lo.x() + d,
                                 (corner & 2) ? hi.y() - d : lo.y() + d);
        home_ = Eigen::Vector3d(xy.x(), xy.y(), GroundBelow(xy));
        if (pass == 0 && home_.z() > ground_z_ + 1) continue;  // a roof, not the ground
        found = TakeOffOk(home_);
      }
    }
    // With a map the corners may lie beyond what the first flight saw: walk
    // from each corner towards the centre to the first ground point whose
    // column it saw empty.
    const Eigen::Vector2d centre = 0.5 * (lo + hi).head<2>();
    for (int corner = 0; corner < 4 && !found && free_space_; ++corner) {
      const Eigen::Vector2d from((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y());
      const double length = (centre - from).norm();
      for (double d = inset; d < length && !found; d += 2) {
        const Eigen::Vector2d xy = from + (centre - from) * (d / length);
        home_ = Eigen::Vector3d(xy.x(), xy.y(), GroundBelow(xy));
        if (home_.z() > ground_z_ + 1) continue;
        found = TakeOffOk(home_);
      }
    }
    // Else every ground point of a 2 m lattice over the bounds, nearest a
    // corner first: the diagonals can miss the few open columns the first
    // flight saw between the structures.
    if (!found && free_space_) {
      std::vector<std::pair<double, Eigen::Vector2d>> lattice;
      for (double x = lo.x(); x <= hi.x(); x += 2)
        for (double y = lo.y(); y <= hi.y(); y += 2) {
          const Eigen::Vector2d xy(x, y);
          const double corner_distance =
              std::min({(xy - lo.head<2>()).norm(), (xy - hi.head<2>()).norm(),
                        (xy - Eigen::Vector2d(lo.x(), hi.y())).norm(),
                        (xy - Eigen::Vector2d(hi.x(), lo.y())).norm()});
          lattice.emplace_back(corner_distance, xy);
        }
      std::stable_sort(lattice.begin(), lattice.end(),
                       [](const auto& a, const auto& b) { return a.first < b.first; });
      for (size_t i = 0; i < lattice.size() && !found; ++i) {
        home_ = Eigen::Vector3d(lattice[i].second.x(), lattice[i].second.y(),
                                GroundBelow(lattice[i].second));
        if (home_.z() > ground_z_ + 1) continue;
        found = TakeOffOk(home_);
      }
    }
    if (!found)
      throw BadInputError(
          free_space_ ? "no clear take-off point on the ground inside the mesh's bounds that the "
                        "first flight saw empty: pass --home X,Y,Z"
                      : "no clear take-off point at the corners of the mesh: pass --home X,Y,Z");
  }
  if (!InsideGeofence(options_.geofence, home_.head<2>())) {
    throw BadInputError("home lies outside the geofence");
  }
}

void Planner::CheckClimbAndBudget() const {
  const Eigen::Vector3d first = home_ + Eigen::Vector3d(0, 0, climb_m_);
  // The verifier exempts the column only up to its height: above that the
  // climb must keep the margin like any leg.
  const Eigen::Vector3d exempt_top = home_ + Eigen::Vector3d(0, 0, TakeOffColumnHeight());
  if (!ClearLeg(exempt_top, first, options_.margin_m, 0.5 * options_.margin_m)) {
    throw BadInputError(
        Fmt("home (%.1f, %.1f) is closer than the margin %.1f m to a structure beside ", home_.x(),
            home_.y(), options_.margin_m) +
        "its take-off column: move it into the open");
  }
  if (!ClearAt(first, options_.margin_m * 1.25)) {
    throw BadInputError(
        Fmt("home (%.1f, %.1f) is within the margin of a structure at the take-off height %.1f m: "
            "move it into the open",
            home_.x(), home_.y(), climb_m_));
  }
  // Budget sanity: one photo at the nearest reachable altitude and back.
  const double min_time = 2 * climb_m_ / options_.cruise_speed_mps + options_.hover_time_s;
  if (options_.budget_s > 0 && options_.budget_s < min_time) {
    throw BadInputError(
        Fmt("budget %.1f s is too small to take one photo and return (needs at least %.1f s: climb "
            "%.0f m, hover, descend)",
            options_.budget_s, min_time, climb_m_));
  }
  if (options_.budget_m > 0 && options_.budget_m < 2 * climb_m_) {
    throw BadInputError(
        Fmt("budget %.1f m is too short to climb %.1f m and return", options_.budget_m, climb_m_));
  }
}

Planner::~Planner() = default;

bool Planner::ClearAt(const Eigen::Vector3d& p, double radius) const {
  return distance_->Clear(p, radius) && (!free_space_ || free_space_->Clear(p, radius));
}

bool Planner::ClearLeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                       double step) const {
  return distance_->SegmentClear(a, b, radius, step) &&
         (!free_space_ || free_space_->SegmentClear(a, b, radius));
}

std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)> Planner::ClearLegAtMargin()
    const {
  const double m = options_.margin_m;
  return [this, m](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return ClearLeg(a, b, m, m * kEdgeStepFraction);
  };
}

scenes::FlightPlan Planner::BasePlan(const std::string& strategy) const {
  scenes::FlightPlan plan;
  plan.camera = camera_;
  plan.home = home_;
  plan.budget.max_time_s = options_.budget_s;
  plan.budget.max_length_m = options_.budget_m;
  plan.budget.cruise_speed_mps = options_.cruise_speed_mps;
  plan.budget.hover_time_s = options_.hover_time_s;
  plan.summary.strategy = strategy;
  return plan;
}

VerifyReport Planner::Verify(const scenes::FlightPlan& plan) const {
  VerifierOptions v;
  v.margin_m = options_.margin_m;
  v.alt_min_m = options_.alt_min_m;
  v.alt_max_m = options_.alt_max_m;
  v.geofence = options_.geofence;
  return VerifyPlan(plan, *distance_, v, free_space_.get());
}

std::vector<BinMask> Planner::CoverPlan(const scenes::FlightPlan& plan) const {
  std::vector<scenes::Pose> poses;
  for (const auto& w : plan.waypoints)
    if (w.capture) poses.push_back(w.CameraPose());
  if (plan.camera.width > 0 &&
      (plan.camera.width != camera_.width || plan.camera.fx != camera_.fx)) {
    PlannerOptions o = options_;
    o.camera = plan.camera;
    CoverageModel other(model_->samples(),
                        model_->bit_weight() * model_->sample_count() * model_->bin_count(), o,
                        plan.camera, *caster_);
    return other.Cover(poses);
  }
  return model_->Cover(poses);
}

double Planner::Coverage(const scenes::FlightPlan& plan) const {
  return model_->Value(CoverPlan(plan));
}

const std::vector<CandidatePosition>& Planner::Candidates() {
  if (!candidates_built_) BuildCandidates();
  return candidates_;
}

double Planner::ReachableMaximum() {
  if (reachable_max_ >= 0) return reachable_max_;
  const auto& cands = Candidates();
  std::vector<BinMask> all(model_->sample_count(), 0);
  for (const auto& c : cands) {
    for (size_t o = 0; o < c.orientations.size(); ++o) {
      for (size_t e = 0; e < c.seen_samples.size(); ++e) {
        if (c.in_frustum[o][e / 64] >> (e % 64) & 1) {
          BinMask& m = all[c.seen_samples[e]];
          m = MergeBins(m, c.seen_bins[e], model_->views_per_bin());
        }
      }
    }
  }
  reachable_max_ = model_->Value(all);
  return reachable_max_;
}

void Planner::BuildCandidates() {
  const auto t0 = Clock::now();
  if (progress_) progress_("candidates", 0, 1);
  const auto& samples = model_->samples();
  const double d_max = options_.ResolvedMaxDistance();
  const double m = options_.margin_m;
  const double need = m * (1 + kEdgeStepFraction / 2) + 0.05;
  const double z_lo = home_.z() + options_.alt_min_m, z_hi = home_.z() + options_.alt_max_m;
  // Offsets: shells along the normal and layers straight above, as fractions
  // of the capture range (closer gives detail, further gives context).
  const std::vector<double> shells = {std::max(1.6 * m, 0.15 * d_max), 0.3 * d_max, 0.5 * d_max,
                                      0.7 * d_max};
  const std::vector<double> layers = {0.3 * d_max, 0.6 * d_max, 0.85 * d_max};
  const int target = options_.candidate_count;
  double spacing = std::max(0.5 * m, 0.7 * std::sqrt(model_->bit_weight() * model_->bin_count() *
                                                     model_->sample_count() / target));
  std::mt19937_64 rng(options_.seed * 7919ull + 17);
  std::uniform_int_distribution<int> pick(0, model_->sample_count() - 1);
  std::uniform_int_distribution<int> mode(0, int(shells.size() + layers.size()) - 1);
  std::vector<Eigen::Vector3d> positions;
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
    const long long x = static_cast<long long>(std::floor(p.x() / spacing)) + dx;
    const long long y = static_cast<long long>(std::floor(p.y() / spacing)) + dy;
    const long long z = static_cast<long long>(std::floor(p.z() / spacing)) + dz;
    return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
  };
  const int batch = 4096;
  for (int round = 0; round < 60 && static_cast<int>(positions.size()) < target; ++round) {
    if (round > 0 && round % 15 == 0) {  // relax the spacing when the space fills up
      spacing *= 0.7;
      grid.clear();
      for (int i = 0; i < static_cast<int>(positions.size()); ++i)
        grid[key(positions[i], 0, 0, 0)].push_back(i);
    }
    std::vector<Eigen::Vector3d> proposals(batch);
    std::vector<int> origin(batch);
    for (int i = 0; i < batch; ++i) {
      const int s = pick(rng);
      const int k = mode(rng);
      origin[i] = s;
      const Eigen::Vector3d offset = k < static_cast<int>(shells.size())
                                         ? Eigen::Vector3d(shells[k] * samples[s].normal)
                                         : Eigen::Vector3d(0, 0, layers[k - shells.size()]);
      Eigen::Vector3d p = samples[s].position + offset;
      p.z() = std::clamp(p.z(), z_lo, z_hi);
      proposals[i] = p;
    }
    std::vector<char> ok(batch, 0);
#pragma omp parallel for schedule(dynamic, 64) \
    num_threads(options_.threads > 0 ? options_.threads : omp_get_max_threads())
    for (int i = 0; i < batch; ++i) {
      const Eigen::Vector3d& p = proposals[i];
      if (!InsideGeofence(options_.geofence, p.head<2>())) continue;
      if (!ClearAt(p, need)) continue;
      const SurfaceSample& s = samples[origin[i]];
      // Reached from the visible side without crossing the mesh: outside.
      if (caster_->Occluded(s.position + 0.05 * s.normal, p, 1e-3)) continue;
      ok[i] = 1;
    }
    for (int i = 0; i < batch && static_cast<int>(positions.size()) < target; ++i) {
      if (!ok[i]) continue;
      const Eigen::Vector3d& p = proposals[i];
      bool close = false;
      for (int dx = -1; dx <= 1 && !close; ++dx)
        for (int dy = -1; dy <= 1 && !close; ++dy)
          for (int dz = -1; dz <= 1 && !close; ++dz) {
            auto it = grid.find(key(p, dx, dy, dz));
            if (it == grid.end()) continue;
            for (int j : it->second)
              if ((positions[j] - p).norm() < spacing) {
                close = true;
                break;
              }
          }
      if (close) continue;
      grid[key(p, 0, 0, 0)].push_back(static_cast<int>(positions.size()));
      positions.push_back(p);
    }
  }
  setup_seconds_["candidate_positions"] = Since(t0);
  const auto t1 = Clock::now();
  if (progress_) progress_("visibility", 0, 1);
  // A strip's end photos keep the same clearance as candidate positions,
  // and the flight between them keeps the margin.
  const SegmentFlyable flyable = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    for (const Eigen::Vector3d& p : {a, b}) {
      if (p.z() < z_lo || p.z() > z_hi || !InsideGeofence(options_.geofence, p.head<2>()) ||
          !ClearAt(p, need))
        return false;
    }
    return ClearLeg(a, b, m, m * kEdgeStepFraction);
  };
  candidates_ = BuildCandidateViews(positions, *model_, options_, flyable);
  setup_seconds_["visibility"] = Since(t1);
  candidates_built_ = true;
}

std::vector<scenes::Waypoint> Planner::SafeConnect(const Eigen::Vector3d& a,
                                                   const Eigen::Vector3d& b, bool* ok) const {
  const double m = options_.margin_m;
  const double step = m * kEdgeStepFraction;
  std::vector<scenes::Waypoint> out;
  auto point = [](const Eigen::Vector3d& p) {
    scenes::Waypoint w;
    w.position = p;
    return w;
  };
  if (ClearLeg(a, b, m, step)) {
    *ok = true;
    return out;
  }
  const double top = home_.z() + options_.alt_max_m;
  double over = mesh_.BoundsMax().z() + 1.5 * m;
  if (free_space_) over = std::max(over, free_space_->ceiling_z() + m);
  const double z = std::min(top, std::max({a.z(), b.z(), over}));
  const Eigen::Vector3d a_up(a.x(), a.y(), z), b_up(b.x(), b.y(), z);
  *ok = ClearLeg(a, a_up, m, step) && ClearLeg(a_up, b_up, m, step) && ClearLeg(b_up, b, m, step);
  if (!*ok && free_space_) return TransitThroughFreeSpace(a, b, ok);
  if ((a_up - a).norm() > 1e-6) out.push_back(point(a_up));
  if ((b_up - b).norm() > 1e-6) out.push_back(point(b_up));
  return out;
}

namespace {

// The lattice a transit searches: cells of edge `cell` from `origin`, each
// passable when its centre passes `clear_centre` (tested on first use).
class TransitLattice {
 public:
  TransitLattice(const Eigen::Vector3d& origin, double cell, const Eigen::Vector3i& dims,
                 std::function<bool(const Eigen::Vector3d&)> clear_centre)
      : origin_(origin),
        cell_(cell),
        dims_(dims),
        clear_centre_(std::move(clear_centre)),
        passable_(static_cast<long>(dims.x()) * dims.y() * dims.z(), -1) {}

  double cell() const { return cell_; }
  Eigen::Vector3d Centre(const Eigen::Vector3i& v) const {
    return Eigen::Vector3d(origin_ + v.cast<double>() * cell_);
  }
  // The cell nearest p (it may lie outside the lattice).
  Eigen::Vector3i Nearest(const Eigen::Vector3d& p) const {
    return ((p - origin_) / cell_).array().round().cast<int>();
  }
  long Index(const Eigen::Vector3i& v) const {
    return (static_cast<long>(v.z()) * dims_.y() + v.y()) * dims_.x() + v.x();
  }
  Eigen::Vector3i CellOf(long i) const {
    return Eigen::Vector3i(static_cast<int>(i % dims_.x()),
                           static_cast<int>((i / dims_.x()) % dims_.y()),
                           static_cast<int>(i / (static_cast<long>(dims_.x()) * dims_.y())));
  }
  bool Passable(const Eigen::Vector3i& v) {
    if ((v.array() < 0).any() || (v.array() >= dims_.array()).any()) return false;
    std::int8_t& p = passable_[Index(v)];
    if (p < 0) p = clear_centre_(Centre(v));
    return p == 1;
  }

 private:
  Eigen::Vector3d origin_;
  double cell_;
  Eigen::Vector3i dims_;
  std::function<bool(const Eigen::Vector3d&)> clear_centre_;
  std::vector<std::int8_t> passable_;  // -1 not yet known
};

// A* over the lattice's 26-neighbour moves, with the straight distance to
// the goal as heuristic: the cells from start to goal, or none when the goal
// is not reached within two million expansions.
std::vector<Eigen::Vector3i> AStarPath(TransitLattice& lattice, const Eigen::Vector3i& start,
                                       const Eigen::Vector3i& goal) {
  // Cost and parent of the cells reached so far (few, against the lattice).
  struct Reached {
    float g = std::numeric_limits<float>::infinity();
    long parent = -1;
  };
  std::unordered_map<long, Reached> reached_cells;
  using Item = std::pair<float, long>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  const Eigen::Vector3d goal_centre = lattice.Centre(goal);
  const double c = lattice.cell();
  reached_cells[lattice.Index(start)].g = 0;
  open.push(
      {static_cast<float>((lattice.Centre(start) - goal_centre).norm()), lattice.Index(start)});
  bool reached = false;
  for (long expanded = 0; !open.empty() && expanded < 2000000; ++expanded) {
    const auto [f, i] = open.top();
    open.pop();
    const Eigen::Vector3i v = lattice.CellOf(i);
    const float gi = reached_cells[i].g;
    if (f - static_cast<float>((lattice.Centre(v) - goal_centre).norm()) > gi + 1e-3f)
      continue;  // stale
    if (v == goal) {
      reached = true;
      break;
    }
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
          if (!lattice.Passable(w)) continue;
          const long j = lattice.Index(w);
          const float cost =
              gi + static_cast<float>(c * std::sqrt(double(dx * dx + dy * dy + dz * dz)));
          Reached& r = reached_cells[j];
          if (cost < r.g) {
            r.g = cost;
            r.parent = i;
            open.push({cost + static_cast<float>((lattice.Centre(w) - goal_centre).norm()), j});
          }
        }
  }
  if (!reached) return {};
  std::vector<Eigen::Vector3i> cells;
  for (long i = lattice.Index(goal); i >= 0; i = reached_cells[i].parent)
    cells.push_back(lattice.CellOf(i));
  std::reverse(cells.begin(), cells.end());
  return cells;
}

}  // namespace

std::vector<scenes::Waypoint> Planner::TransitThroughFreeSpace(const Eigen::Vector3d& a,
                                                               const Eigen::Vector3d& b,
                                                               bool* ok) const {
  // A* over a lattice of 2 m cells (or the map's cells, when larger). A
  // cell is passable when its centre keeps the margin plus half a cell
  // diagonal from the mesh and the map's obstacles, so the straight move
  // between two neighbouring passable centres keeps the margin (every point
  // of it lies within half a diagonal of one of them). The path is then
  // shortened by line of sight, each shortcut checked as any leg.
  *ok = false;
  const double m = options_.margin_m;
  const double step = m * kEdgeStepFraction;
  const double c = std::max(2.0, free_space_->cell_m());
  const double need = m + 0.5 * std::sqrt(3.0) * c;  // a 26-neighbour move spans up to c·√3
  const Eigen::Vector3d lo = mesh_.BoundsMin() - Eigen::Vector3d(options_.ResolvedMaxDistance(),
                                                                 options_.ResolvedMaxDistance(), 0);
  const Eigen::Vector3d hi = mesh_.BoundsMax() + Eigen::Vector3d(options_.ResolvedMaxDistance(),
                                                                 options_.ResolvedMaxDistance(), 0);
  const double z0 = home_.z() + options_.alt_min_m;  // every waypoint keeps the altitude floor
  // Up to the ceiling's margin, and to both ends (a photo may hang above it).
  const double z1 = std::min(home_.z() + options_.alt_max_m,
                             std::max(free_space_->ceiling_z() + need, std::max(a.z(), b.z())) + c);
  const Eigen::Vector3i dims(static_cast<int>(std::ceil((hi.x() - lo.x()) / c)) + 1,
                             static_cast<int>(std::ceil((hi.y() - lo.y()) / c)) + 1,
                             std::max(1, static_cast<int>(std::ceil((z1 - z0) / c)) + 1));
  TransitLattice lattice(Eigen::Vector3d(lo.x(), lo.y(), z0), c, dims,
                         [&](const Eigen::Vector3d& q) {
                           return InsideGeofence(options_.geofence, q.head<2>()) &&
                                  free_space_->Clear(q, need) && distance_->Clear(q, need);
                         });
  // The passable cells nearest a and b that a straight leg reaches.
  auto attach = [&](const Eigen::Vector3d& p, Eigen::Vector3i* cell) {
    const Eigen::Vector3i v0 = lattice.Nearest(p);
    for (int r = 0; r <= 3; ++r)
      for (int dz = -r; dz <= r; ++dz)
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            if (std::max({std::abs(dx), std::abs(dy), std::abs(dz)}) != r) continue;
            const Eigen::Vector3i v = v0 + Eigen::Vector3i(dx, dy, dz);
            if (lattice.Passable(v) && ClearLeg(p, lattice.Centre(v), m, step)) {
              *cell = v;
              return true;
            }
          }
    return false;
  };
  Eigen::Vector3i start, goal;
  if (!attach(a, &start) || !attach(b, &goal)) return {};
  const std::vector<Eigen::Vector3i> cells = AStarPath(lattice, start, goal);
  if (cells.empty()) return {};
  std::vector<Eigen::Vector3d> path = {a};
  for (const Eigen::Vector3i& v : cells) path.push_back(lattice.Centre(v));
  path.push_back(b);
  // Line of sight: from each kept point, the furthest later point a clear
  // leg reaches.
  std::vector<scenes::Waypoint> out;
  size_t at = 0;
  while (at + 1 < path.size()) {
    size_t next = at + 1;
    for (size_t k = path.size() - 1; k > at + 1; --k)
      if (ClearLeg(path[at], path[k], m, step)) {
        next = k;
        break;
      }
    if (next + 1 < path.size()) {
      scenes::Waypoint w;
      w.position = path[next];
      out.push_back(w);
    }
    at = next;
  }
  *ok = true;
  return out;
}

scenes::FlightPlan Planner::WithTransit(const scenes::FlightPlan& pattern, bool* ok) const {
  scenes::FlightPlan plan = pattern;
  plan.home = home_;
  plan.waypoints.clear();
  *ok = true;
  if (pattern.waypoints.empty()) return plan;
  scenes::Waypoint column;
  column.position = home_ + Eigen::Vector3d(0, 0, climb_m_);
  plan.waypoints.push_back(column);
  Eigen::Vector3d at = column.position;
  for (const auto& w : pattern.waypoints) {
    bool leg_ok = true;
    for (auto& t : SafeConnect(at, w.position, &leg_ok)) plan.waypoints.push_back(t);
    *ok = *ok && leg_ok;
    plan.waypoints.push_back(w);
    at = w.position;
  }
  bool leg_ok = true;
  for (auto& t : SafeConnect(at, column.position, &leg_ok)) plan.waypoints.push_back(t);
  *ok = *ok && leg_ok;
  plan.waypoints.push_back(column);
  for (auto& w : plan.waypoints) {
    if (w.speed_mps == 0) w.speed_mps = 0;  // cruise
  }
  DropCrowdedPassThroughs(&plan.waypoints, kMinWaypointSpacingM, ClearLegAtMargin());
  plan.UpdateSummary();
  return plan;
}

std::vector<scenes::Waypoint> Planner::ClearPhotos(
    const std::vector<scenes::Waypoint>& waypoints) const {
  std::vector<scenes::Waypoint> kept;
  for (const auto& w : waypoints)
    if (!w.capture || ClearAt(w.position, options_.margin_m)) kept.push_back(w);
  return kept;
}

scenes::FlightPlan Planner::OrbitAroundGaps(const scenes::FlightPlan& pattern,
                                            int photos_per_ring) const {
  const double m = options_.margin_m;
  scenes::FlightPlan out = pattern;
  out.waypoints.clear();
  const auto& all = pattern.waypoints;
  for (size_t first = 0; first < all.size(); first += photos_per_ring) {
    // Ring positions (0 .. photos_per_ring - 1) of the photos that keep the margin.
    std::vector<int> kept;
    for (int i = 0; i < photos_per_ring && first + i < all.size(); ++i)
      if (ClearAt(all[first + i].position, m)) kept.push_back(i);
    const int n = static_cast<int>(kept.size());
    if (n == 0) continue;
    // The widest broken leg between neighbouring kept photos (the closing
    // one included): the ring starts after it, so that leg is never flown.
    int cut = -1, widest = 0;
    for (int j = 0; j < n; ++j) {
      const int k = (j + 1) % n;
      const int span = ((kept[k] - kept[j]) % photos_per_ring + photos_per_ring) % photos_per_ring;
      if (n > 1 && span > widest &&
          !ClearLeg(all[first + kept[j]].position, all[first + kept[k]].position, m,
                    m * kEdgeStepFraction)) {
        widest = span;
        cut = j;
      }
    }
    std::vector<scenes::Waypoint> ring;
    for (int j = 0; j < n; ++j) ring.push_back(all[first + kept[(cut + 1 + j) % n]]);
    // Each ring starts at whichever of its ends is nearer where the last ended.
    if (!out.waypoints.empty()) {
      const Eigen::Vector3d& end = out.waypoints.back().position;
      if ((ring.back().position - end).norm() < (ring.front().position - end).norm())
        std::reverse(ring.begin(), ring.end());
    }
    out.waypoints.insert(out.waypoints.end(), ring.begin(), ring.end());
  }
  out.UpdateSummary();
  return out;
}

namespace {
bool WithinBudget(const scenes::FlightPlan& plan) {
  if (plan.budget.max_time_s > 0 && plan.Duration() > plan.budget.max_time_s) return false;
  if (plan.budget.max_length_m > 0 && plan.PathLength() > plan.budget.max_length_m) return false;
  return true;
}
}  // namespace

void Planner::FinishSummary(const scenes::FlightPlan& plan, PlannerSummary* s) {
  const auto t0 = Clock::now();
  s->coverage_m2 = Coverage(plan);
  s->seconds["coverage"] += Since(t0);
  s->checked_against = free_space_ ? "mesh and free-space map" : "mesh";
  s->mesh_error_padding_mean_m = padding_mean_m_;
  s->mesh_error_padding_max_m = distance_->max_padding_m();
  s->free_space_allowance_m = free_space_ ? free_space_->allowance_m() : 0;
  s->reachable_max_m2 = ReachableMaximum();
  s->coverage_share = s->reachable_max_m2 > 0 ? s->coverage_m2 / s->reachable_max_m2 : 0;
  {
    std::vector<scenes::Pose> photos;
    for (const auto& w : plan.waypoints)
      if (w.capture) photos.push_back(w.CameraPose());
    s->predicted_recall = PredictRecallOverMesh(*model_, photos, ReconstructabilityOptions());
  }
  s->length_m = plan.PathLength();
  s->duration_s = plan.Duration();
  s->photo_count = plan.CaptureCount();
  s->sample_count = model_->sample_count();
  s->candidate_count = static_cast<int>(candidates_.size());
  const auto t1 = Clock::now();
  s->verify = Verify(plan);
  s->seconds["verify"] = Since(t1);
  for (const auto& [k, v] : setup_seconds_) s->seconds[k] = v;
}

scenes::FlightPlan Planner::Plan(const std::string& strategy, PlannerSummary* summary) {
  if (strategy == "optimized") return PlanOptimized(summary);
  if (strategy == "orbit") return PlanOrbit(summary);
  if (strategy == "grid") return PlanGrid(summary);
  throw BadInputError("strategy '" + strategy + "': expected optimized, orbit or grid");
}

scenes::FlightPlan Planner::PlanOrbit(PlannerSummary* summary) {
  PlannerSummary local;
  PlannerSummary& s = summary ? *summary : local;
  s = PlannerSummary();
  s.strategy = "orbit";
  const auto t0 = Clock::now();
  const Eigen::Vector3d lo = mesh_.BoundsMin(), hi = mesh_.BoundsMax();
  // The orbit targets the structures (samples 2 m above ground), as an
  // operator would: their area-weighted centre, and a radius holding 90 % of
  // them; the whole mesh when nothing stands above ground.
  std::vector<Eigen::Vector3d> raised;
  for (const auto& sample : model_->samples()) {
    if (sample.position.z() > ground_z_ + 2) raised.push_back(sample.position);
  }
  if (raised.empty())
    for (const auto& sample : model_->samples()) raised.push_back(sample.position);
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  for (const auto& q : raised) center += q.head<2>();
  center /= double(raised.size());
  std::vector<double> radial;
  for (const auto& q : raised) radial.push_back((q.head<2>() - center).norm());
  std::nth_element(radial.begin(), radial.begin() + radial.size() * 9 / 10, radial.end());
  const double structure_radius = std::max(2.0, radial[radial.size() * 9 / 10]);
  const double height = std::max(1.0, hi.z() - ground_z_);
  const double target_z = ground_z_ + height / 3;
  (void)lo;
  scenes::FlightPlan best;
  double best_f = -1;
  const scenes::FlightPlan base = BasePlan("orbit");
  for (double frac : {0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0}) {
    for (int rings = 1; rings <= 3; ++rings) {
      OrbitOptions o;
      o.center = center;
      o.speed_mps = 0;
      o.speed_mps = options_.cruise_speed_mps;
      o.rings.clear();
      double alt = target_z + frac * structure_radius +
                   options_.margin_m;  // pitch -45 toward the target axis
      bool valid = true;
      for (int r = 0; r < rings; ++r) {
        const double radius = alt - target_z;
        if (alt - home_.z() < options_.alt_min_m || alt - home_.z() > options_.alt_max_m ||
            radius <= 1)
          valid = false;
        o.rings.push_back(OrbitRing{radius, alt, -45});
        // Pix4D: step the next ring up, at most doubling the height above ground.
        alt = ground_z_ + 1.5 * (alt - ground_z_);
      }
      if (!valid) continue;
      // Largest photo count per ring (5 to 10 degrees when the budget allows) that fits.
      auto build = [&](int count, bool* ok) {
        o.photo_every_deg = 360.0 / count;
        return WithTransit(OrbitAroundGaps(MakeOrbitPlan(o, base), count), ok);
      };
      int lo_c = 4, hi_c = 72, fit = -1;
      while (lo_c <= hi_c) {
        const int mid = (lo_c + hi_c) / 2;
        bool ok = true;
        const scenes::FlightPlan p = build(mid, &ok);
        if (ok && WithinBudget(p)) {
          fit = mid;
          lo_c = mid + 1;
        } else {
          hi_c = mid - 1;
        }
      }
      if (fit < 0) continue;
      bool ok = true;
      scenes::FlightPlan p = build(fit, &ok);
      if (!ok || !Verify(p).safe()) continue;
      const double f = Coverage(p);
      if (f > best_f) {
        best_f = f;
        best = p;
        s.fit =
            std::to_string(rings) + " ring(s), first at " +
            Fmt("%.1f m altitude, radius %.1f m, ", o.rings[0].altitude_m, o.rings[0].radius_m) +
            Fmt("photo every %.1f deg, pitch -45", 360.0 / fit) +
            (p.CaptureCount() < rings * fit
                 ? Fmt(", %.0f photos left out within the margin of the mesh or unseen air",
                       rings * fit - p.CaptureCount())
                 : std::string());
      }
    }
  }
  s.seconds["fit"] = Since(t0);
  return FinishBaseline(std::move(best), best_f >= 0, "orbit", &s);
}

scenes::FlightPlan Planner::FinishBaseline(scenes::FlightPlan best, bool fitted,
                                           const std::string& kind, PlannerSummary* s) {
  if (!fitted) {
    throw BadInputError("no " + kind +
                        " fits the budget and the limits: raise the budget or alt_max_m");
  }
  best.summary.strategy = kind;
  best.UpdateSummary();
  FinishSummary(best, s);
  best.summary.coverage = s->coverage_m2;
  return best;
}

scenes::FlightPlan Planner::PlanGrid(PlannerSummary* summary) {
  PlannerSummary local;
  PlannerSummary& s = summary ? *summary : local;
  s = PlannerSummary();
  s.strategy = "grid";
  const auto t0 = Clock::now();
  const Eigen::Vector3d lo = mesh_.BoundsMin(), hi = mesh_.BoundsMax();
  const Eigen::Vector2d center = 0.5 * (lo + hi).head<2>();
  const Eigen::Vector2d half = 0.5 * (hi - lo).head<2>();
  const double z_low = std::max(home_.z() + options_.alt_min_m, hi.z() + 1.5 * options_.margin_m);
  const double z_high = home_.z() + options_.alt_max_m;
  scenes::FlightPlan best;
  double best_f = -1;
  const scenes::FlightPlan base = BasePlan("grid");
  for (double scale : {1.0, 0.8, 0.6, 0.4}) {
    GridOptions g;
    g.min_corner = center - scale * half;
    g.max_corner = center + scale * half;
    g.ground_height_m = ground_z_;
    g.front_overlap = 0.75;
    g.side_overlap = 0.60;
    g.gimbal_pitch_deg = std::clamp(-60.0, options_.gimbal_pitch_min_deg,
                                    std::min(-1.0, options_.gimbal_pitch_max_deg));
    g.crosshatch = true;
    g.speed_mps = options_.cruise_speed_mps;
    auto build = [&](double z, bool* ok) {
      g.altitude_m = z;
      scenes::FlightPlan pattern = MakeGridPlan(g, base);
      pattern.waypoints = ClearPhotos(pattern.waypoints);
      return WithTransit(pattern, ok);
    };
    if (z_low >= z_high) break;
    // The highest altitude has the fewest photos but the longest climb: when
    // it does not fit, a lower one may.
    bool ok = true;
    double fits = -1;
    for (int level = 0; level <= 8 && fits < 0; ++level) {
      const double z = z_high - (z_high - z_low) * level / 8;
      ok = true;
      if (WithinBudget(build(z, &ok)) && ok) fits = z;
    }
    if (fits < 0) continue;
    double a = z_low, b = fits;  // lowest altitude that fits: most photos
    {
      bool ok_low = true;
      if (WithinBudget(build(z_low, &ok_low)) && ok_low) b = z_low;
    }
    for (int it = 0; it < 24 && b - a > 0.25; ++it) {
      const double mid = 0.5 * (a + b);
      bool ok_mid = true;
      if (WithinBudget(build(mid, &ok_mid)) && ok_mid)
        b = mid;
      else
        a = mid;
    }
    scenes::FlightPlan p = build(b, &ok);
    if (!ok || !WithinBudget(p) || !Verify(p).safe()) continue;
    const double f = Coverage(p);
    if (f > best_f) {
      best_f = f;
      best = p;
      s.fit = Fmt(
          "double grid over %.0f %% of the extent at %.1f m altitude, pitch %.0f, 75/60 overlap",
          100 * scale, b, g.gimbal_pitch_deg);
    }
  }
  s.seconds["fit"] = Since(t0);
  return FinishBaseline(std::move(best), best_f >= 0, "grid", &s);
}

// The optimized tour's working state from stage to stage.
struct Planner::Roadmap {
  std::vector<Eigen::Vector3d> nodes;  // candidate positions, then the take-off column
  int column0 = 0;                     // the column's first node (index nc)
  Graph graph;                         // clear legs between near nodes
  std::vector<double> from_home;       // roadmap distance from column0
};

struct Planner::TourProblem {
  std::vector<int> ilp_node;           // ILP node -> roadmap node (0: the column)
  std::vector<std::vector<int>> pred;  // shortest-path tree of each ILP node
  OrienteeringProblem problem;
};

std::vector<double> Planner::GreedyRewards(PlannerSummary* s) const {
  const GreedyResult all = LazyGreedy(candidates_, *model_);
  s->greedy_bound_m2 = all.total_bits * model_->bit_weight();
  std::vector<double> reward(candidates_.size(), 0);
  for (size_t i = 0; i < all.chosen.size(); ++i)
    reward[all.chosen[i].position] = all.gains_bits[i] * model_->bit_weight();
  return reward;
}

Planner::Roadmap Planner::BuildRoadmap() const {
  const double m = options_.margin_m, step = m * kEdgeStepFraction;
  Roadmap r;
  for (const auto& c : candidates_) r.nodes.push_back(c.position);
  r.column0 = static_cast<int>(candidates_.size());
  for (double h = climb_m_; h <= options_.alt_max_m + 1e-9; h += 10)
    r.nodes.push_back(home_ + Eigen::Vector3d(0, 0, h));
  // Each node proposes clear legs to its k nearest (the column's 3k).
  const int nn = static_cast<int>(r.nodes.size());
  const int k = options_.roadmap_neighbors;
  std::vector<std::vector<std::pair<int, double>>> proposals(nn);
#pragma omp parallel for schedule(dynamic, 8) num_threads(ThreadCount(options_))
  for (int i = 0; i < nn; ++i) {
    std::vector<std::pair<double, int>> near;
    near.reserve(nn);
    for (int j = 0; j < nn; ++j)
      if (j != i) near.push_back({(r.nodes[i] - r.nodes[j]).squaredNorm(), j});
    const int kk = std::min<int>(i >= r.column0 ? 3 * k : k, near.size());
    std::partial_sort(near.begin(), near.begin() + kk, near.end());
    for (int q = 0; q < kk; ++q) {
      const int j = near[q].second;
      if (ClearLeg(r.nodes[i], r.nodes[j], m, step))
        proposals[i].push_back({j, std::sqrt(near[q].first)});
    }
  }
  r.graph.adj.resize(nn);
  std::map<std::pair<int, int>, double> edges;
  for (int i = 0; i < nn; ++i)
    for (const auto& [j, d] : proposals[i]) edges[{std::min(i, j), std::max(i, j)}] = d;
  for (const auto& [ij, d] : edges) {
    r.graph.adj[ij.first].push_back({ij.second, d});
    r.graph.adj[ij.second].push_back({ij.first, d});
  }
  r.graph.edges = static_cast<int>(edges.size());
  std::vector<int> pred_home;
  Dijkstra(r.graph, r.column0, &r.from_home, &pred_home);
  return r;
}

Planner::TourProblem Planner::MakeTourProblem(const Roadmap& roadmap,
                                              const std::vector<double>& reward) const {
  // ILP nodes: the best-rewarded reachable positions, in index order.
  const int nc = static_cast<int>(candidates_.size());
  std::vector<int> order;
  for (int i = 0; i < nc; ++i)
    if (reward[i] > 0 && std::isfinite(roadmap.from_home[i])) order.push_back(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return reward[a] > reward[b]; });
  if (static_cast<int>(order.size()) > options_.ilp_max_nodes) order.resize(options_.ilp_max_nodes);
  std::sort(order.begin(), order.end());
  TourProblem tp;
  tp.ilp_node = {roadmap.column0};
  tp.ilp_node.insert(tp.ilp_node.end(), order.begin(), order.end());
  const int n = static_cast<int>(tp.ilp_node.size());
  std::vector<std::vector<double>> dist(n);
  tp.pred.resize(n);
#pragma omp parallel for schedule(dynamic, 1) num_threads(ThreadCount(options_))
  for (int i = 0; i < n; ++i) Dijkstra(roadmap.graph, tp.ilp_node[i], &dist[i], &tp.pred[i]);
  OrienteeringProblem& problem = tp.problem;
  problem.reward.assign(n, 0);
  problem.node_cost.assign(n, 0);
  problem.closure.assign(static_cast<size_t>(n) * n, 0);
  const bool time_budget = options_.budget_s > 0;
  const double speed = options_.cruise_speed_mps;
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      problem.reward[i] = reward[tp.ilp_node[i]];
      // A strip costs its hovers and at most four half spans of flight:
      // in to one end, across, and out from the other (see ExpandTour).
      const double strip_m = 4 * candidates_[tp.ilp_node[i]].strip_half_span_m;
      problem.node_cost[i] =
          time_budget ? options_.strip_photos * options_.hover_time_s + strip_m / speed : strip_m;
    }
    for (int j = 0; j < n; ++j) {
      const double d = dist[i][tp.ilp_node[j]];
      problem.closure[static_cast<size_t>(i) * n + j] = time_budget ? d / speed : d;
    }
  }
  // Climb to and descent from the column node are outside the ILP.
  if (time_budget) {
    problem.budget = options_.budget_s - 2 * climb_m_ / speed;
    if (options_.budget_m > 0)
      problem.budget = std::min(problem.budget, (options_.budget_m - 2 * climb_m_) / speed);
  } else {
    problem.budget = options_.budget_m - 2 * climb_m_;
  }
  problem.time_limit_s = options_.ilp_time_limit_s;
  problem.relative_gap = options_.ilp_relative_gap;
  problem.edges = SparseEdges(problem, options_.ilp_neighbors);
  return tp;
}

std::vector<int> Planner::ReselectOrientations(const TourProblem& tp,
                                               const std::vector<int>& tour) const {
  std::vector<int> chosen;
  for (size_t i = 1; i + 1 < tour.size(); ++i) chosen.push_back(tp.ilp_node[tour[i]]);
  std::vector<int> orientation(candidates_.size(), -1);
  if (!chosen.empty()) {
    const GreedyResult again = LazyGreedy(candidates_, *model_, chosen);
    for (const auto& v : again.chosen) orientation[v.position] = v.orientation;
  }
  return orientation;
}

void Planner::ImproveTour(const TourProblem& tp, const OrienteeringProblem& problem,
                          std::vector<int>* tour, std::vector<int>* orientation,
                          PlannerSummary* s) const {
  const std::vector<int>& ilp_node = tp.ilp_node;
  const int n = static_cast<int>(ilp_node.size());
  // Exact-gain local search on the tour, kept when it raises f.
  std::vector<int> node_orientation(n, -1);
  for (size_t i = 1; i + 1 < tour->size(); ++i)
    node_orientation[(*tour)[i]] = (*orientation)[ilp_node[(*tour)[i]]];
  std::vector<int> improved = *tour;
  std::vector<int> improved_orientation = node_orientation;
  if (improved.size() >= 2) {
    ImproveTourExactly(problem, ilp_node, candidates_, model_->sample_count(),
                       model_->views_per_bin(), model_->bin_cap(), &improved,
                       &improved_orientation);
  }
  auto bits_of = [&](const std::vector<int>& tr, const std::vector<int>& ori) {
    std::vector<BinMask> covered(model_->sample_count(), 0);
    long bits = 0;
    for (size_t i = 1; i + 1 < tr.size(); ++i) {
      if (ori[tr[i]] >= 0)
        bits += ApplyView(candidates_[ilp_node[tr[i]]], ori[tr[i]], model_->views_per_bin(),
                          &covered, model_->bin_cap());
    }
    return bits;
  };
  const long before = bits_of(*tour, node_orientation);
  const long after = bits_of(improved, improved_orientation);
  if (after > before && TourCostOf(problem, improved) <= problem.budget + 1e-9) {
    *tour = improved;
    std::fill(orientation->begin(), orientation->end(), -1);
    for (size_t i = 1; i + 1 < tour->size(); ++i)
      (*orientation)[ilp_node[(*tour)[i]]] = improved_orientation[(*tour)[i]];
  }
  s->local_search_gain += (std::max(after, before) - before) * model_->bit_weight();
  // Per-bin counts cannot see a per-sample cap: reorientation runs without one.
  if (model_->bin_cap() == 0) {
    std::vector<int> positions;
    for (size_t i = 1; i + 1 < tour->size(); ++i) positions.push_back(ilp_node[(*tour)[i]]);
    s->local_search_gain +=
        ReorientExactly(candidates_, positions, model_->sample_count(), model_->bin_count(),
                        model_->views_per_bin(), orientation) *
        model_->bit_weight();
  }
}

scenes::FlightPlan Planner::ExpandTour(const Roadmap& roadmap, const TourProblem& tp,
                                       const std::vector<int>& tour,
                                       const std::vector<int>& orientation) const {
  const double m = options_.margin_m, step = m * kEdgeStepFraction;
  const int nc = static_cast<int>(candidates_.size());
  // Waypoints along the roadmap's shortest paths between the tour's nodes.
  scenes::FlightPlan plan = BasePlan("optimized");
  auto add_point = [&](int node) {
    scenes::Waypoint w;
    w.position = roadmap.nodes[node];
    if (!plan.waypoints.empty() && (plan.waypoints.back().position - w.position).norm() < 1e-9)
      return;
    plan.waypoints.push_back(w);
  };
  // After a strip the drone is at its far end; the next roadmap point is
  // flown to straight when that leg is clear, else through the strip's
  // centre (a roadmap node). The same rule enters a strip at its near end.
  Eigen::Vector3d strip_centre = Eigen::Vector3d::Constant(NAN);
  auto leave_strip = [&](const Eigen::Vector3d& next) {
    if (strip_centre.allFinite() && !ClearLeg(plan.waypoints.back().position, next, m, step)) {
      scenes::Waypoint w;
      w.position = strip_centre;
      plan.waypoints.push_back(w);
    }
    strip_centre = Eigen::Vector3d::Constant(NAN);
  };
  auto add_capture = [&](int v, int o) {
    const CandidatePosition& c = candidates_[v];
    std::vector<Eigen::Vector3d> centres = c.PhotoCentres(o);
    const Eigen::Vector3d from = plan.waypoints.back().position;
    if ((centres.back() - from).squaredNorm() < (centres.front() - from).squaredNorm())
      std::reverse(centres.begin(), centres.end());
    if (centres.size() > 1 && !ClearLeg(from, centres.front(), m, step)) {
      scenes::Waypoint w;
      w.position = c.position;
      plan.waypoints.push_back(w);
    }
    for (const Eigen::Vector3d& centre : centres) {
      scenes::Waypoint w;
      w.position = centre;
      w.capture = true;
      w.heading_rad = c.orientations[o].heading_rad;
      w.gimbal_pitch_rad = c.orientations[o].pitch_rad;
      plan.waypoints.push_back(w);
    }
    if (centres.size() > 1) strip_centre = c.position;
  };
  add_point(roadmap.column0);
  for (size_t i = 0; i + 1 < tour.size(); ++i) {
    const int a = tour[i], b = tour[i + 1];
    std::vector<int> path;
    for (int v = tp.ilp_node[b]; v != tp.ilp_node[a] && v >= 0; v = tp.pred[a][v])
      path.push_back(v);
    std::reverse(path.begin(), path.end());
    for (int v : path) {
      const bool target = v == tp.ilp_node[b] && v < nc && orientation[v] >= 0;
      leave_strip(roadmap.nodes[v]);
      if (target && candidates_[v].strip_half_span_m > 0) {
        add_capture(v, orientation[v]);
        continue;
      }
      add_point(v);
      if (target) {
        scenes::Waypoint& w = plan.waypoints.back();
        const int o = orientation[v];
        w.capture = true;
        w.heading_rad = candidates_[v].orientations[o].heading_rad;
        w.gimbal_pitch_rad = candidates_[v].orientations[o].pitch_rad;
      }
    }
  }
  if (plan.waypoints.size() == 1) plan.waypoints.clear();
  DropCrowdedPassThroughs(&plan.waypoints, kMinWaypointSpacingM, ClearLegAtMargin());
  // Pass-through waypoints look along the flight.
  for (size_t i = 0; i < plan.waypoints.size(); ++i) {
    scenes::Waypoint& w = plan.waypoints[i];
    if (w.capture) continue;
    if (i + 1 < plan.waypoints.size()) {
      const Eigen::Vector3d d = plan.waypoints[i + 1].position - w.position;
      if (d.head<2>().norm() > 1e-6) w.heading_rad = scenes::WrapTwoPi(std::atan2(d.x(), d.y()));
    }
    w.gimbal_pitch_rad =
        std::clamp(scenes::DegToRad(-45.0), scenes::DegToRad(options_.gimbal_pitch_min_deg),
                   scenes::DegToRad(options_.gimbal_pitch_max_deg));
  }
  plan.UpdateSummary();
  return plan;
}

scenes::FlightPlan Planner::SpendLeftoverBudget(const Roadmap& roadmap, const TourProblem& tp,
                                                scenes::FlightPlan plan, std::vector<int>* tour,
                                                std::vector<int>* orientation,
                                                PlannerSummary* s) const {
  // The ILP charged every strip its worst case (four half spans); the real
  // flight is shorter. Offer what it left over to the exact-gain fill, and
  // keep the longer tour only when the real flight still fits.
  const bool time_budget = options_.budget_s > 0;
  for (int round = 0; round < 4 && options_.strip_photos > 1; ++round) {
    const double slack =
        time_budget ? options_.budget_s - plan.Duration() : options_.budget_m - plan.PathLength();
    const double one_strip = time_budget ? options_.strip_photos * options_.hover_time_s : 0;
    if (slack <= one_strip + 1e-6) break;
    bool grown = false;
    for (double share : {1.0, 0.5, 0.25}) {
      OrienteeringProblem wider = tp.problem;
      wider.budget = TourCostOf(tp.problem, *tour) +
                     share * slack;  // seconds, or metres without a time budget
      const std::vector<int> saved_tour = *tour;
      const std::vector<int> saved_orientation = *orientation;
      const double saved_gain = s->local_search_gain;
      ImproveTour(tp, wider, tour, orientation, s);
      const scenes::FlightPlan longer = ExpandTour(roadmap, tp, *tour, *orientation);
      if (*tour != saved_tour && WithinBudget(longer)) {
        plan = longer;
        grown = true;
        break;
      }
      *tour = saved_tour;
      *orientation = saved_orientation;
      s->local_search_gain = saved_gain;
    }
    if (!grown) break;
  }
  return plan;
}

scenes::FlightPlan Planner::PlanOptimized(PlannerSummary* summary) {
  PlannerSummary local;
  PlannerSummary& s = summary ? *summary : local;
  s = PlannerSummary();
  s.strategy = "optimized";
  if (Candidates().empty())
    throw BadInputError(
        "no candidate position keeps the margin within the altitude limits and geofence");
  // Greedy over every position: each one's reward.
  auto t = Clock::now();
  if (progress_) progress_("greedy", 0, 1);
  const std::vector<double> reward = GreedyRewards(&s);
  s.seconds["greedy"] = Since(t);
  t = Clock::now();
  if (progress_) progress_("roadmap", 0, 1);
  const Roadmap roadmap = BuildRoadmap();
  s.roadmap_edges = roadmap.graph.edges;
  s.seconds["roadmap"] = Since(t);
  t = Clock::now();
  const TourProblem tp = MakeTourProblem(roadmap, reward);
  s.seconds["closure"] = Since(t);
  t = Clock::now();
  if (progress_) progress_("ilp", 0, 1);
  const OrienteeringResult ilp = SolveOrienteering(tp.problem);
  s.seconds["ilp"] = Since(t);
  s.ilp_status = ilp.status;
  s.ilp_gap = ilp.gap;
  s.ilp_bound = ilp.bound;
  s.ilp_reward = ilp.reward;
  s.ilp_nodes = ilp.ilp_nodes;
  s.ilp_edges = ilp.ilp_edges;
  s.ilp_rounds = ilp.rounds;
  s.ilp_cuts = ilp.cuts;
  if (ilp.status == "infeasible") s.warnings.push_back("the ILP is infeasible: the plan is empty");
  // Orientations again, greedily over the chosen positions.
  t = Clock::now();
  std::vector<int> orientation = ReselectOrientations(tp, ilp.tour);
  s.seconds["reselect"] = Since(t);
  t = Clock::now();
  std::vector<int> tour = ilp.tour;
  ImproveTour(tp, tp.problem, &tour, &orientation, &s);
  s.seconds["local_search"] = Since(t);
  t = Clock::now();
  scenes::FlightPlan plan = SpendLeftoverBudget(
      roadmap, tp, ExpandTour(roadmap, tp, tour, orientation), &tour, &orientation, &s);
  s.seconds["tour"] = Since(t);
  FinishSummary(plan, &s);
  plan.summary.coverage = s.coverage_m2;
  if (!s.verify.safe())
    s.warnings.push_back("the verifier found violations (a planner bug): " +
                         s.verify.BriefReport());
  return plan;
}

std::string PlannerSummary::BriefReport() const {
  std::ostringstream out;
  out << strategy << ": coverage " << Fmt("%.1f m2", coverage_m2)
      << Fmt(" (%.1f %% of the reachable %.1f m2)", 100 * coverage_share, reachable_max_m2) << ", "
      << photo_count << " photos, " << Fmt("%.0f m, %.0f s", length_m, duration_s)
      << Fmt(", predicted recall %.3f", predicted_recall) << "\n";
  if (!ilp_status.empty()) {
    out << "  ILP: " << ilp_status << Fmt(", gap %.2f %%, reward %.1f", 100 * ilp_gap, ilp_reward)
        << Fmt(" (bound %.1f), ", ilp_bound) << ilp_nodes << " nodes, " << ilp_edges << " edges, "
        << ilp_rounds << " rounds, " << ilp_cuts << " cuts; greedy bound without budget "
        << Fmt("%.1f m2", greedy_bound_m2)
        << Fmt("; exact local search after the ILP +%.1f m2", local_search_gain) << "\n";
  }
  if (!fit.empty()) out << "  fitted: " << fit << "\n";
  out << "  " << sample_count << " samples, " << candidate_count << " candidates";
  if (roadmap_edges > 0) out << ", " << roadmap_edges << " roadmap edges";
  out << "\n  seconds:";
  for (const auto& [k, v] : seconds) out << " " << k << Fmt(" %.2f", v);
  out << "\n  verifier (against the " << checked_against
      << (checked_against == "mesh" ? " only; no free-space map" : "")
      << (mesh_error_padding_max_m > 0
              ? Fmt(", the margin padded per triangle by the mesh's own error (mean %.2f m, ",
                    mesh_error_padding_mean_m) +
                    Fmt("largest %.2f m)", mesh_error_padding_max_m)
              : std::string())
      << (free_space_allowance_m > 0
              ? Fmt(", %.2f m more from the map's occupied and unknown voxels",
                    free_space_allowance_m)
              : std::string())
      << "): " << verify.BriefReport();
  for (const auto& w : warnings) out << "  warning: " << w << "\n";
  return out.str();
}

std::string PlannerSummary::ToJson() const {
  nlohmann::json j;
  j["strategy"] = strategy;
  j["coverage"] = coverage_m2;
  j["coverage_unit"] = "m2 (area x covered share of each sample's direction hemisphere)";
  j["reachable_max"] = reachable_max_m2;
  j["coverage_share_of_reachable"] = coverage_share;
  j["predicted_recall"] = predicted_recall;
  j["predicted_recall_over"] = "the mesh's visible surface (planner samples)";
  j["greedy_upper_bound"] = greedy_bound_m2;
  if (greedy_bound_m2 > 0) j["coverage_share_of_greedy_bound"] = coverage_m2 / greedy_bound_m2;
  j["length_m"] = length_m;
  j["duration_s"] = duration_s;
  j["photo_count"] = photo_count;
  j["sample_count"] = sample_count;
  j["candidate_count"] = candidate_count;
  j["roadmap_edges"] = roadmap_edges;
  j["local_search_gain"] = local_search_gain;
  if (!ilp_status.empty()) {
    j["ilp"] = {{"status", ilp_status}, {"gap", ilp_gap},     {"bound", ilp_bound},
                {"reward", ilp_reward}, {"nodes", ilp_nodes}, {"edges", ilp_edges},
                {"rounds", ilp_rounds}, {"cuts", ilp_cuts}};
  }
  if (!fit.empty()) j["fit"] = fit;
  j["seconds"] = seconds;
  j["warnings"] = warnings;
  j["verify"] = {{"safe", verify.safe()},
                 {"checked_against", checked_against},
                 {"mesh_error_padding_mean_m", mesh_error_padding_mean_m},
                 {"mesh_error_padding_max_m", mesh_error_padding_max_m},
                 {"free_space_allowance_m", free_space_allowance_m},
                 {"violations", verify.violations.size()},
                 {"min_clearance_m", verify.min_clearance_m}};
  return j.dump(2);
}

}  // namespace aeroscan::planner
