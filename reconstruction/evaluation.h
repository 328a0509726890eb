// Measures a reconstruction against the ground-truth surface as ETH3D and
// Tanks and Temples do (Schöps et al., CVPR 2017; Knapitsch et al., SIGGRAPH
// 2017): precision = share of reconstructed points within τ of the true
// surface; recall = share of true-surface samples within τ of the
// reconstruction, counting only samples some photo could see; F-score =
// their harmonic mean.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {

struct EvaluationOptions {
  // Tolerances τ in metres, each > 0, ascending.
  std::vector<double> taus_m = {0.02, 0.05, 0.1, 0.2};
  // Spacing of the true-surface samples (recall) and of the samples taken on
  // a reconstructed mesh (precision), metres. 0 = a fifth of the smallest τ,
  // widened if needed to stay within max_samples.
  double sample_spacing_m = 0;
  long max_samples = 2'000'000;  // per surface, > 0
  std::uint64_t seed = 1;
  int threads = 0;  // <= 0: all cores

  void Check() const;
};

// A photo that could have seen the surface: recall only counts true-surface
// samples inside some view's image, in front of it and unoccluded.
struct EvaluationView {
  scenes::Camera camera;
  scenes::Pose pose;
};

// The photos of a COLMAP text model (e.g. a simulated flight's true/sparse).
std::vector<EvaluationView> EvaluationViewsFromModel(const std::string& colmap_text_dir);

struct ToleranceScore {
  double tau_m = 0;
  double precision = 0;  // [0, 1]
  double recall = 0;     // [0, 1]
  double f_score = 0;    // [0, 1]
};

struct EvaluationResult {
  std::vector<ToleranceScore> scores;  // one per τ, in order
  long model_points = 0;               // reconstructed points evaluated
  long truth_samples = 0;              // true-surface samples drawn
  long truth_samples_seen = 0;         // of those, seen by some view (all without views)
  double sample_spacing_m = 0;
  // Distance percentiles: accuracy = model → truth, completeness = truth → model.
  double accuracy_median_m = 0, accuracy_p90_m = 0;
  double completeness_median_m = 0, completeness_p90_m = 0;
  // Per evaluated model point: its position and distance to the truth (for
  // the error-coloured PLY).
  std::vector<Eigen::Vector3d> model_positions;
  std::vector<double> model_errors_m;
  // Per seen true-surface sample: its position and distance to the model
  // (where the model is missing: the completeness PLY).
  std::vector<Eigen::Vector3d> truth_positions;
  std::vector<double> truth_distances_m;
};

// `model` is a point cloud (no triangles) or a mesh (sampled on its surface).
// `views` may be empty: then every true-surface sample counts for recall.
EvaluationResult Evaluate(const scenes::Mesh& truth, const scenes::Mesh& model,
                          const std::vector<EvaluationView>& views,
                          const EvaluationOptions& options);

// Points coloured by distance: blue at 0 through green and yellow to red at
// `max_error_m` and beyond. ErrorColoredPoints: the model's points by their
// distance to the truth; CompletenessColoredPoints: the seen true-surface
// samples by their distance to the model (red where it is missing).
scenes::Mesh ErrorColoredPoints(const EvaluationResult& result, double max_error_m);
scenes::Mesh CompletenessColoredPoints(const EvaluationResult& result, double max_error_m);

}  // namespace aeroscan::reconstruction
