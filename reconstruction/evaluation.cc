#include "reconstruction/evaluation.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/internal/distance_queries.h"
#include "scenes/colmap_model.h"
#include "scenes/mesh_distance.h"
#include "scenes/ray_caster.h"
#include "scenes/surface_samples.h"

namespace aeroscan::reconstruction {
namespace {

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const size_t k = std::min(values.size() - 1, static_cast<size_t>(q * (values.size() - 1) + 0.5));
  std::nth_element(values.begin(), values.begin() + static_cast<long>(k), values.end());
  return values[k];
}

double FractionWithin(const std::vector<double>& distances, double tau) {
  if (distances.empty()) return 0;
  long n = 0;
  for (double d : distances) n += d <= tau;
  return static_cast<double>(n) / distances.size();
}

// True-surface samples some view sees: inside its image, in front, and the
// segment to the camera centre unoccluded (it starts a millimetre off the
// surface so the sample's own face does not count).
std::vector<char> SeenByViews(const scenes::Mesh& truth, const scenes::SurfaceSamples& samples,
                              const std::vector<EvaluationView>& views, int threads) {
  std::vector<char> seen(samples.points.size(), views.empty() ? 1 : 0);
  if (views.empty()) return seen;
  const scenes::RayCaster caster(truth);
  const long n = static_cast<long>(samples.points.size());
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (long i = 0; i < n; ++i) {
    const Eigen::Vector3d& p = samples.points[i];
    for (const EvaluationView& v : views) {
      const Eigen::Vector3d c = v.pose.ToCamera(p);
      if (c.z() <= 0) continue;
      const Eigen::Vector2d px = v.camera.Project(c);
      if (px.x() < 0 || px.y() < 0 || px.x() >= v.camera.width || px.y() >= v.camera.height)
        continue;
      const Eigen::Vector3d centre = v.pose.Center();
      Eigen::Vector3d n_side = samples.normals[i].cast<double>();
      if (n_side.dot(centre - p) < 0) n_side = -n_side;
      if (!caster.Occluded(p + 1e-3 * n_side, centre, 1e-4)) {
        seen[i] = 1;
        break;
      }
    }
  }
  return seen;
}

scenes::Mesh ColoredByDistance(const std::vector<Eigen::Vector3d>& points,
                               const std::vector<double>& distances_m, double max_error_m) {
  scenes::Mesh cloud;
  cloud.vertices = points;
  cloud.vertex_colors.reserve(cloud.vertices.size());
  for (double e : distances_m) {
    const float t = static_cast<float>(std::clamp(e / max_error_m, 0.0, 1.0));
    // The "jet" ramp: blue, cyan, green, yellow, red.
    auto ramp = [t](float centre) {
      return std::clamp(1.5f - std::abs(4 * t - centre), 0.0f, 1.0f);
    };
    cloud.vertex_colors.emplace_back(ramp(3), ramp(2), ramp(1));
  }
  return cloud;
}

}  // namespace

void EvaluationOptions::Check() const {
  const OptionCheck check("EvaluationOptions");
  if (taus_m.empty()) check.Fail("taus_m", "[]", "give at least one tolerance");
  for (size_t i = 0; i < taus_m.size(); ++i) {
    if (!(taus_m[i] > 0) || !std::isfinite(taus_m[i]))
      check.Fail(fmt::format("taus_m[{}]", i), taus_m[i], "must be > 0 metres");
    if (i > 0 && taus_m[i] <= taus_m[i - 1])
      check.Fail("taus_m", "...", "tolerances must be ascending");
  }
  if (!(sample_spacing_m >= 0) || !std::isfinite(sample_spacing_m))
    check.Fail("sample_spacing_m", sample_spacing_m, "must be >= 0 (0 = automatic)");
  if (max_samples <= 0) check.Fail("max_samples", max_samples, "must be > 0");
}

std::vector<EvaluationView> EvaluationViewsFromModel(const std::string& colmap_text_dir) {
  std::vector<EvaluationView> views;
  const scenes::ColmapTextModel model = scenes::ReadColmapTextModel(colmap_text_dir);
  for (const auto& image : model.images) {
    for (const auto& [id, camera] : model.cameras) {
      if (id == image.camera_id) views.push_back({camera, image.pose});
    }
  }
  return views;
}

EvaluationResult Evaluate(const scenes::Mesh& truth, const scenes::Mesh& model,
                          const std::vector<EvaluationView>& views,
                          const EvaluationOptions& options) {
  options.Check();
  if (truth.triangles.empty())
    throw BadInputError("the ground truth must be a mesh with triangles");
  if (model.vertices.empty()) throw BadInputError("the model to evaluate has no points");
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  EvaluationResult result;
  double spacing =
      options.sample_spacing_m > 0 ? options.sample_spacing_m : options.taus_m.front() / 5;
  spacing = std::max(spacing, scenes::SpacingForCount(truth, options.max_samples));
  if (!model.triangles.empty())
    spacing = std::max(spacing, scenes::SpacingForCount(model, options.max_samples));
  result.sample_spacing_m = spacing;

  // Precision: reconstructed points (or samples of the reconstructed surface)
  // to the true surface.
  if (model.triangles.empty()) {
    result.model_positions = model.vertices;
  } else {
    result.model_positions = scenes::SampleSurface(model, spacing, options.seed + 1).points;
  }
  const scenes::MeshDistance to_truth(truth);
  result.model_errors_m = to_truth.Distances(result.model_positions, threads);
  result.model_points = static_cast<long>(result.model_positions.size());

  // Recall: seen true-surface samples to the reconstruction.
  const scenes::SurfaceSamples samples = scenes::SampleSurface(truth, spacing, options.seed);
  result.truth_samples = static_cast<long>(samples.points.size());
  const std::vector<char> seen = SeenByViews(truth, samples, views, threads);
  std::vector<Eigen::Vector3d> seen_points;
  for (size_t i = 0; i < samples.points.size(); ++i) {
    if (seen[i]) seen_points.push_back(samples.points[i]);
  }
  result.truth_samples_seen = static_cast<long>(seen_points.size());
  std::vector<double> completeness;
  if (!seen_points.empty()) {
    if (model.triangles.empty()) {
      completeness = PointSetDistance(model.vertices).Distances(seen_points, threads);
    } else {
      completeness = scenes::MeshDistance(model).Distances(seen_points, threads);
    }
  }
  for (double tau : options.taus_m) {
    ToleranceScore s;
    s.tau_m = tau;
    s.precision = FractionWithin(result.model_errors_m, tau);
    s.recall = FractionWithin(completeness, tau);
    s.f_score =
        s.precision + s.recall > 0 ? 2 * s.precision * s.recall / (s.precision + s.recall) : 0;
    result.scores.push_back(s);
  }
  result.accuracy_median_m = Percentile(result.model_errors_m, 0.5);
  result.accuracy_p90_m = Percentile(result.model_errors_m, 0.9);
  result.completeness_median_m = Percentile(completeness, 0.5);
  result.completeness_p90_m = Percentile(completeness, 0.9);
  result.truth_positions = std::move(seen_points);
  result.truth_distances_m = std::move(completeness);
  return result;
}

scenes::Mesh ErrorColoredPoints(const EvaluationResult& result, double max_error_m) {
  return ColoredByDistance(result.model_positions, result.model_errors_m, max_error_m);
}

scenes::Mesh CompletenessColoredPoints(const EvaluationResult& result, double max_error_m) {
  return ColoredByDistance(result.truth_positions, result.truth_distances_m, max_error_m);
}

}  // namespace aeroscan::reconstruction
