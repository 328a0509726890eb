#include "planner/plan_verifier.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "base/error.h"
#include "base/option_check.h"
#include "planner/planner_options.h"

namespace aeroscan::planner {
namespace {

std::string Fmt(const char* format, double a, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, a, b, c, d);
  return buf;
}

}  // namespace

const char* ViolationKindName(Violation::Kind kind) {
  switch (kind) {
    case Violation::Kind::kClearance:
      return "clearance";
    case Violation::Kind::kAltitude:
      return "altitude";
    case Violation::Kind::kGeofence:
      return "geofence";
    case Violation::Kind::kBudgetTime:
      return "budget_time";
    case Violation::Kind::kBudgetLength:
      return "budget_length";
    case Violation::Kind::kTakeOff:
      return "take_off";
  }
  return "?";
}

void VerifierOptions::Check() const {
  const OptionCheck check("VerifierOptions");
  check.Require(limit_tolerance_m >= 0 && limit_tolerance_m <= 0.01, "limit_tolerance_m",
                limit_tolerance_m, "must be in [0, 0.01]");
  check.Require(margin_m > 0 && margin_m <= 100, "margin_m", margin_m, "must be in (0, 100]");
  check.Require(alt_max_m > alt_min_m && std::isfinite(alt_min_m), "alt_max_m", alt_max_m,
                fmt::format("must be > alt_min_m ({})", FormatOptionValue(alt_min_m)));
  check.Require(step_m >= 0, "step_m", step_m, "must be >= 0");
}

namespace {

// The part [t0, t1] of a-b inside the take-off column (0.5 m around home,
// below `height` above it); t0 > t1 when it does not enter it.
std::pair<double, double> ColumnSpan(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& home, double height) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d A = a.head<2>() - home.head<2>(), D = (b - a).head<2>();
  const double r2 = 0.25;
  const double qa = D.squaredNorm(), qb = 2 * A.dot(D), qc = A.squaredNorm() - r2;
  if (qa < 1e-18) {
    if (qc >= 0) return {1, 0};
  } else {
    const double disc = qb * qb - 4 * qa * qc;
    if (disc <= 0) return {1, 0};
    const double root = std::sqrt(disc);
    t0 = std::max(t0, (-qb - root) / (2 * qa));
    t1 = std::min(t1, (-qb + root) / (2 * qa));
  }
  const double za = a.z() - home.z(), dz = b.z() - a.z();
  if (std::abs(dz) < 1e-12) {
    if (za >= height) return {1, 0};
  } else if (dz > 0) {
    t1 = std::min(t1, (height - za) / dz);
  } else {
    t0 = std::max(t0, (height - za) / dz);
  }
  return {t0, t1};
}

}  // namespace

namespace {

std::string LegName(int leg, int waypoints) {
  return leg < waypoints ? "leg into waypoint " + std::to_string(leg)
                         : std::string("leg back home");
}

// The leg's exact smallest distance to the mesh and, with a map, to its
// obstacle voxels, outside the take-off column (parameters e0..e1 of the
// leg; e0 > e1 when the leg misses the column). Updates the report's
// smallest clearance; a violation when it is below the margin.
void CheckLegClearance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double e0, double e1,
                       const std::string& leg_name, int leg, const scenes::MeshDistance& distance,
                       const FreeSpaceClearance* free_space, const VerifierOptions& options,
                       VerifyReport* report) {
  std::vector<std::pair<double, double>> checked;
  if (e0 > e1) {
    checked.push_back({0, 1});
  } else {
    if (e0 > 0) checked.push_back({0, e0});
    if (e1 < 1) checked.push_back({e1, 1});
  }
  double worst = options.margin_m;
  Eigen::Vector3d worst_at = a;
  std::string near = "mesh";
  for (const auto& [s0, s1] : checked) {
    const Eigen::Vector3d p = a + s0 * (b - a), q = a + s1 * (b - a);
    double t = 0;
    const double d = distance.SegmentDistanceUpTo(p, q, worst, &t);
    if (d < worst) {
      worst = d;
      worst_at = p + t * (q - p);
      near = "mesh";
    }
    if (free_space) {
      scenes::SpaceState state = scenes::SpaceState::kFree;
      const double f = free_space->SegmentDistanceUpTo(p, q, worst, &t, &state);
      if (f < worst) {
        worst = f;
        worst_at = p + t * (q - p);
        near = std::string(scenes::SpaceStateName(state)) + " space";
      }
    }
  }
  ++report->legs_checked;
  report->min_clearance_m = std::min(report->min_clearance_m, worst);
  if (worst < options.margin_m - options.limit_tolerance_m) {
    Violation v;
    v.kind = Violation::Kind::kClearance;
    v.waypoint = leg;  // the leg arrives at waypoint `leg` (n = home)
    v.value = worst;
    v.limit = options.margin_m;
    v.where = worst_at;
    v.near = near;
    v.message = leg_name + Fmt(" passes %.2f m from the ", worst) + near +
                Fmt(" (margin %.2f m) at (%.1f, ", options.margin_m, worst_at.x()) +
                Fmt("%.1f, %.1f)", worst_at.y(), worst_at.z());
    report->violations.push_back(v);
  }
}

// In the take-off column (parameters e0..e1 of the leg) the map must still
// say free, above the ground voxels at home.
void CheckTakeOffColumn(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double e0, double e1,
                        const std::string& leg_name, int leg, const Eigen::Vector3d& home,
                        const FreeSpaceClearance& free_space, VerifyReport* report) {
  const double floor = home.z() + std::max(0.5, 2 * free_space.cell_m());
  const double length = (b - a).norm();
  const int samples =
      std::max(1, static_cast<int>(std::ceil((e1 - e0) * length / (free_space.cell_m() / 2))));
  for (int i = 0; i <= samples; ++i) {
    const Eigen::Vector3d p = a + (e0 + (e1 - e0) * i / samples) * (b - a);
    if (p.z() < floor) continue;
    const scenes::SpaceState state = free_space.State(p);
    if (state == scenes::SpaceState::kFree) continue;
    Violation v;
    v.kind = Violation::Kind::kTakeOff;
    v.waypoint = leg;
    v.where = p;
    v.near = std::string(scenes::SpaceStateName(state)) + " space";
    v.message =
        leg_name + " climbs through " + v.near + Fmt(" above home at %.1f m", p.z() - home.z());
    report->violations.push_back(v);
    return;
  }
}

// The geofence on points of the leg every `step` metres.
void CheckGeofence(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double step,
                   const std::string& leg_name, int leg, const VerifierOptions& options,
                   VerifyReport* report) {
  const int samples = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 0; i <= samples; ++i) {
    const Eigen::Vector3d p = a + (b - a) * (double(i) / samples);
    if (!InsideGeofence(options.geofence, p.head<2>())) {
      Violation v;
      v.kind = Violation::Kind::kGeofence;
      v.waypoint = leg;
      v.where = p;
      v.message = leg_name + Fmt(" leaves the geofence at (%.1f, %.1f)", p.x(), p.y());
      report->violations.push_back(v);
      return;
    }
  }
}

// Every waypoint outside the take-off column within the altitude limits.
void CheckAltitudes(const scenes::FlightPlan& plan, double column_height,
                    const VerifierOptions& options, VerifyReport* report) {
  const Eigen::Vector3d& home = plan.home;
  for (int i = 0; i < static_cast<int>(plan.waypoints.size()); ++i) {
    const Eigen::Vector3d& p = plan.waypoints[i].position;
    const double alt = p.z() - home.z();
    const bool in_column =
        (p.head<2>() - home.head<2>()).norm() < 0.5 && p.z() - home.z() < column_height;
    if (in_column) continue;
    if (alt < options.alt_min_m - options.limit_tolerance_m ||
        alt > options.alt_max_m + options.limit_tolerance_m) {
      Violation v;
      v.kind = Violation::Kind::kAltitude;
      v.waypoint = i;
      v.value = alt;
      v.limit = alt < options.alt_min_m ? options.alt_min_m : options.alt_max_m;
      v.where = p;
      v.message = "waypoint " + std::to_string(i) +
                  Fmt(" at %.2f m above take-off, limit %.2f m", alt, v.limit) +
                  (alt < options.alt_min_m ? " (below the floor)" : " (above the ceiling)");
      report->violations.push_back(v);
    }
  }
}

void CheckBudget(const scenes::FlightPlan& plan, const VerifierOptions& options,
                 VerifyReport* report) {
  const double duration = plan.Duration();
  const double length = plan.PathLength();
  if (plan.budget.max_time_s > 0 && duration > plan.budget.max_time_s + options.budget_tolerance) {
    Violation v;
    v.kind = Violation::Kind::kBudgetTime;
    v.value = duration;
    v.limit = plan.budget.max_time_s;
    v.message = Fmt("the flight takes %.1f s, over the budget of %.1f s", duration, v.limit);
    report->violations.push_back(v);
  }
  if (plan.budget.max_length_m > 0 &&
      length > plan.budget.max_length_m + options.budget_tolerance) {
    Violation v;
    v.kind = Violation::Kind::kBudgetLength;
    v.value = length;
    v.limit = plan.budget.max_length_m;
    v.message = Fmt("the path is %.1f m long, over the budget of %.1f m", length, v.limit);
    report->violations.push_back(v);
  }
}

}  // namespace

VerifyReport VerifyPlan(const scenes::FlightPlan& plan, const scenes::MeshDistance& distance,
                        const VerifierOptions& options, const FreeSpaceClearance* free_space) {
  options.Check();
  VerifyReport report;
  report.min_clearance_m = options.margin_m;
  const double step = options.step_m > 0 ? options.step_m : options.margin_m / 8;
  const Eigen::Vector3d home = plan.home;
  const double column_height = TakeOffColumnHeightFor(options.margin_m, free_space);
  std::vector<Eigen::Vector3d> points = {home};
  for (const auto& w : plan.waypoints) points.push_back(w.position);
  points.push_back(home);
  const int n = static_cast<int>(plan.waypoints.size());
  for (int leg = 0; leg + 1 < static_cast<int>(points.size()); ++leg) {
    const Eigen::Vector3d a = points[leg], b = points[leg + 1];
    const std::string leg_name = LegName(leg, n);
    const auto [e0, e1] = ColumnSpan(a, b, home, column_height);
    CheckLegClearance(a, b, e0, e1, leg_name, leg, distance, free_space, options, &report);
    if (free_space && e0 <= e1)
      CheckTakeOffColumn(a, b, e0, e1, leg_name, leg, home, *free_space, &report);
    if (!options.geofence.empty()) CheckGeofence(a, b, step, leg_name, leg, options, &report);
  }
  CheckAltitudes(plan, column_height, options, &report);
  CheckBudget(plan, options, &report);
  return report;
}

std::string VerifyReport::BriefReport() const {
  std::ostringstream out;
  out << (safe() ? "SAFE" : "UNSAFE") << ": " << legs_checked << " legs checked, "
      << violations.size() << " violation(s), smallest clearance found "
      << Fmt("%.2f m", min_clearance_m) << "\n";
  for (const Violation& v : violations)
    out << "  [" << ViolationKindName(v.kind) << "] " << v.message << "\n";
  return out.str();
}

}  // namespace aeroscan::planner
