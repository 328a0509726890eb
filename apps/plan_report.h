// The planner's report folder, written by `plan --report DIR` and for each of
// the demo's plans: per-vertex coverage as a coloured PLY (coverage.ply), a
// top view and an oblique view of the tour and camera frustums over the
// rendered mesh (top.png, oblique.png), and the summary (summary.json:
// coverage, share of the reachable maximum and of the greedy bound, tour
// length and time, photos, ILP status and gap, timings).
#pragma once

#include <string>

#include "planner/planner.h"
#include "scenes/flight_plan.h"

namespace aeroscan::apps {

// Writes the four files into `dir` (created), each atomically.
void WritePlanReport(const planner::Planner& planner, const scenes::FlightPlan& plan,
                     const planner::PlannerSummary& summary, const std::string& dir);

}  // namespace aeroscan::apps
