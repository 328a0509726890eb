// The report of `aeroscan demo`: the planned flight against the orbit and grid
// baselines at the same flight budget, as a folder a person opens offline.
//
// WriteDemoReport turns plain results (figures the demo measured and paths of
// the files its stages wrote) into REPORT_DIR/
//   index.html        the page (web/src/report.html): tables per strategy,
//                     pictures side by side, 3D viewer, drawn in the browser
//                     by report_page.js (web/src/report_page.js) from
//   report_data.js    summary.json as a script (file:// pages cannot fetch)
//   summary.json      every figure and file the page shows (schema_version 1)
//   <strategy>_top.png, <strategy>_oblique.png   the tour over the scene mesh,
//                     from one common viewpoint for every strategy
//   <strategy>_coverage.png   the planner's coverage.ply, rendered (when given)
//   <strategy>_error.png      the reconstruction coloured by error (evaluate's
//                     error PLY), from one common viewpoint
//   viewer_data.js    scene mesh (decimated), tours, frustums and each
//                     strategy's error-coloured points (thinned) for the viewer
//   viewer_model_<strategy>.js   the strategy's viewer_model_path GLB, base64
//   report_viewer.js  the viewer (three.js bundled into one classic script),
//                     copied from the build; when it is missing the report is
//                     still written and says the 3D viewer is unavailable
// Every file is written atomically. A strategy whose `failure` is set, or
// whose inputs are missing, is shown with the reason instead of the figures
// it lacks; it never stops the report.
#pragma once

#include <string>
#include <vector>

namespace aeroscan::apps {

struct StageTiming {
  std::string name;    // "simulate", "reconstruct", "evaluate", ...
  double seconds = 0;  // wall-clock seconds
};

struct StrategyResult {
  std::string name;              // "optimized", "orbit", "grid"
  double budget_s = 0;           // the flight-time budget, seconds
  double flight_time_s = 0;      // time of the flown plan (budget used), seconds
  double path_length_m = 0;      // home → waypoints → home, metres
  int photos = 0;                // photos taken
  double coverage_m2 = 0;        // planner coverage objective f on the coarse mesh, m²
  double coverage_fraction = 0;  // share of the reachable maximum, 0..1
  // Predicted recall on the coarse mesh before flying (planner/reconstructability.h), 0..1; < 0
  // unknown.
  double predicted_recall = -1;
  std::vector<double> taus;                       // tolerances τ, metres, ascending
  std::vector<double> precision, recall, fscore;  // one per τ, 0..1
  // This strategy's stages (simulate, reconstruct, evaluate, ...).
  std::vector<StageTiming> timings;
  std::string plan_path;  // plan.json of the flown plan
  // Planner report folder (its coverage.ply is rendered); may be empty or missing.
  std::string plan_report_dir;
  std::string model_path;  // reconstructed mesh or cloud; empty when reconstruction failed
  // Files for the user's own tools (LAS, DSM, orthophoto, textured OBJ and
  // glTF): label and path relative to the demo's folder (the report links
  // them from report/).
  std::vector<std::pair<std::string, std::string>> outputs;
  std::string error_ply;  // evaluate's error-coloured points; may be empty
  // A light textured model for the 3D viewer (reconstruct's
  // textured/preview.glb); may be empty.
  std::string viewer_model_path;
  std::string failure;  // non-empty: which stage failed and why
  // The flown plan against the true scene: its smallest clearance (capped
  // at the margin; < 0 not measured), the margin, and the verifier's
  // violations there (shown in red; the demo fails on them unless told not to).
  double true_clearance_m = -1;
  double margin_m = 0;
  std::vector<std::string> truth_violations;
  // What the plan was checked against when it was made ("mesh", "mesh and free-space map").
  std::string checked_against;
  // demo --colmap-poses: the same photos reconstructed without known poses
  // (COLMAP's mapper, georegistered to the photos' EXIF GPS, no RTK) and
  // scored over the same surface and τ. photos < 0: not run.
  struct FromPhotosAlone {
    int photos = -1;
    int registered = 0;
    double gps_rms_m = -1;  // registered camera centres against their GPS; < 0 unknown
    std::vector<double> precision, recall, fscore;  // one per τ of `taus`
    double seconds = 0;                             // reconstruction and evaluation
    std::string failure;                            // non-empty: why there is no score
  } colmap_poses;
};

struct DemoReportInput {
  std::string scene_name;                   // "block" / "tower"
  std::string command;                      // the command line that ran
  std::string machine;                      // e.g. "2 cores, Debian 12"
  std::string scene_mesh_path;              // true scene mesh (PLY)
  std::string coarse_mesh_path;             // coarse mesh (PLY)
  double headline_tau = 0;                  // the τ the report names its winner at, metres
  std::vector<StageTiming> shared_timings;  // first flight, coarse, planning, ...
  std::vector<StrategyResult> strategies;
  // The built viewer bundle to copy; "" or a missing file: no 3D viewer.
  std::string viewer_bundle_path = DefaultViewerBundlePath();
  // Largest scene mesh the viewer gets; bigger ones are decimated (> 0).
  int viewer_max_triangles = 60000;
  // Most error-coloured points the viewer gets per strategy (> 0).
  int viewer_max_points = 50000;
  int image_width = 800;  // width of each picture, pixels (>= 64); 4:3
  int threads = 0;        // rendering threads, <= 0: all cores

  // AEROSCAN_VIEWER_BUNDLE from the environment when set, else the bundle
  // built with this binary (web/ through esbuild, BUILD/web/report_viewer.js).
  static std::string DefaultViewerBundlePath();
};

// What was written, for the demo's closing lines.
struct DemoReportSummary {
  std::string index_html;          // REPORT_DIR/index.html
  std::string winner;              // best F-score at the headline τ; "" on a tie or none
  bool viewer_available = false;   // the viewer bundle was copied
  std::vector<std::string> notes;  // one line per thing missing from the report
};

// Writes the report folder (created). Throws BadInputError for nonsense in
// `input` (no strategies, metric vectors of different lengths, ...) and
// IoError when the folder cannot be written.
DemoReportSummary WriteDemoReport(const DemoReportInput& input, const std::string& report_dir);

// The strategies sharing the best F-score at the τ nearest to `tau` (a
// failed strategy does not count), in input order; empty when none has one.
std::vector<std::string> BestAt(const std::vector<StrategyResult>& strategies, double tau);
// The one strategy with the best F-score there; "" on a tie or when none has one.
std::string WinnerAt(const std::vector<StrategyResult>& strategies, double tau);

// "N cores, <the OS's pretty name>" for DemoReportInput::machine.
std::string DescribeMachine();

// summary.json's text (WriteDemoReport writes it; tests read it directly).
std::string DemoSummaryJson(const DemoReportInput& input, bool viewer_available);

// The comparison as a Markdown table (report/table.md), for the README: a
// row per strategy with budget used, photos, coverage and precision /
// recall / F-score at the headline tau, then the machine and the command.
std::string DemoMarkdownTable(const DemoReportInput& input);

}  // namespace aeroscan::apps
