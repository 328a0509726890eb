// The planner's report folder: per-vertex coverage as a coloured PLY
// (coverage.ply), a top view and an oblique view of the tour and camera
// frustums over the rendered mesh (top.png, oblique.png), and the summary
// (summary.json: coverage, share of the reachable maximum and of the greedy
// bound, tour length and time, photos, ILP status and gap, timings).
#pragma once

#include <string>

#include "planner/planner.h"
#include "scenes/flight_plan.h"

namespace aeroscan::planner {

// Writes the four files into `dir` (created), each atomically.
void WritePlanReport(const Planner& planner, const scenes::FlightPlan& plan,
                     const PlannerSummary& summary, const std::string& dir);

// Per-vertex colours of sample coverage: red (no bin covered) through yellow
// to green (half of the hemisphere's bins or more); grey where no sample lies.
scenes::Mesh CoverageMesh(const scenes::Mesh& mesh, const CoverageModel& model,
                          const std::vector<BinMask>& covered);

}  // namespace aeroscan::planner
