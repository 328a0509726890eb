#include "planner/plan_verifier.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "planner/planner_options.h"
#include "scenes/error.h"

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
  if (!(limit_tolerance_m >= 0 && limit_tolerance_m <= 0.01)) {
    throw BadInputError("Invalid configuration. VerifierOptions::limit_tolerance_m = " +
                        std::to_string(limit_tolerance_m) + ". Violated constraint: 0 <= limit_tolerance_m <= 0.01");
  }
  if (!(margin_m > 0 && margin_m <= 100)) {
    throw BadInputError("Invalid configuration. VerifierOptions::margin_m = " +
                        std::to_string(margin_m) + ". Violated constraint: 0 < margin_m <= 100");
  }
  if (!(alt_max_m > alt_min_m && std::isfinite(alt_min_m))) {
    throw BadInputError(
        "Invalid configuration. VerifierOptions::alt_max_m = " + std::to_string(alt_max_m) +
        ". Violated constraint: alt_max_m > alt_min_m = " + std::to_string(alt_min_m));
  }
  if (!(step_m >= 0))
    throw BadInputError("Invalid configuration. VerifierOptions::step_m must be >= 0");
}

VerifyReport VerifyPlan(const scenes::FlightPlan& plan, const MeshDistance& distance,
                        const VerifierOptions& options) {
  options.Check();
  VerifyReport report;
  report.min_clearance_m = options.margin_m;
  const double step = options.step_m > 0 ? options.step_m : options.margin_m / 8;
  const Eigen::Vector3d home = plan.home;
  auto in_column = [&](const Eigen::Vector3d& p) {
    return (p.head<2>() - home.head<2>()).norm() < 0.5 && p.z() - home.z() < 1.5 * options.margin_m;
  };
  std::vector<Eigen::Vector3d> points = {home};
  for (const auto& w : plan.waypoints) points.push_back(w.position);
  points.push_back(home);
  const int n = static_cast<int>(plan.waypoints.size());
  for (int leg = 0; leg + 1 < static_cast<int>(points.size()); ++leg) {
    const Eigen::Vector3d a = points[leg], b = points[leg + 1];
    const int samples = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
    double worst = options.margin_m;
    Eigen::Vector3d worst_at = a;
    for (int i = 0; i <= samples; ++i) {
      const Eigen::Vector3d p = a + (b - a) * (double(i) / samples);
      if (in_column(p)) continue;
      const double d = distance.DistanceUpTo(p, options.margin_m);
      if (d < worst) {
        worst = d;
        worst_at = p;
      }
    }
    ++report.legs_checked;
    report.min_clearance_m = std::min(report.min_clearance_m, worst);
    if (worst < options.margin_m - options.limit_tolerance_m) {
      Violation v;
      v.kind = Violation::Kind::kClearance;
      v.waypoint = leg;  // the leg arrives at waypoint `leg` (n = home)
      v.value = worst;
      v.limit = options.margin_m;
      v.where = worst_at;
      v.message =
          (leg < n ? "leg into waypoint " + std::to_string(leg) : std::string("leg back home")) +
          Fmt(" passes %.2f m from the mesh (margin %.2f m) at (%.1f, %.1f, ", worst,
              options.margin_m, worst_at.x(), worst_at.y()) +
          Fmt("%.1f)", worst_at.z());
      report.violations.push_back(v);
    }
    // Geofence on sampled points of every leg.
    if (!options.geofence.empty()) {
      for (int i = 0; i <= samples; ++i) {
        const Eigen::Vector3d p = a + (b - a) * (double(i) / samples);
        if (!InsideGeofence(options.geofence, p.head<2>())) {
          Violation v;
          v.kind = Violation::Kind::kGeofence;
          v.waypoint = leg;
          v.where = p;
          v.message = (leg < n ? "leg into waypoint " + std::to_string(leg)
                               : std::string("leg back home")) +
                      Fmt(" leaves the geofence at (%.1f, %.1f)", p.x(), p.y());
          report.violations.push_back(v);
          break;
        }
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = plan.waypoints[i].position;
    const double alt = p.z() - home.z();
    if (in_column(p)) continue;
    if (alt < options.alt_min_m - options.limit_tolerance_m ||
        alt > options.alt_max_m + options.limit_tolerance_m) {
      Violation v;
      v.kind = Violation::Kind::kAltitude;
      v.waypoint = i;
      v.value = alt;
      v.limit = alt < options.alt_min_m ? options.alt_min_m : options.alt_max_m;
      v.where = p;
      v.message = "waypoint " + std::to_string(i) +
                  Fmt(" at %.2f m above take-off is %s the limit %.2f m", alt) +
                  (alt < options.alt_min_m ? "" : "");
      v.message = "waypoint " + std::to_string(i) +
                  Fmt(" at %.2f m above take-off, limit %.2f m", alt, v.limit) +
                  (alt < options.alt_min_m ? " (below the floor)" : " (above the ceiling)");
      report.violations.push_back(v);
    }
  }
  const double duration = plan.Duration();
  const double length = plan.PathLength();
  if (plan.budget.max_time_s > 0 && duration > plan.budget.max_time_s + options.budget_tolerance) {
    Violation v;
    v.kind = Violation::Kind::kBudgetTime;
    v.value = duration;
    v.limit = plan.budget.max_time_s;
    v.message = Fmt("the flight takes %.1f s, over the budget of %.1f s", duration, v.limit);
    report.violations.push_back(v);
  }
  if (plan.budget.max_length_m > 0 &&
      length > plan.budget.max_length_m + options.budget_tolerance) {
    Violation v;
    v.kind = Violation::Kind::kBudgetLength;
    v.value = length;
    v.limit = plan.budget.max_length_m;
    v.message = Fmt("the path is %.1f m long, over the budget of %.1f m", length, v.limit);
    report.violations.push_back(v);
  }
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
