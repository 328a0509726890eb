#include "planner/reconstructability.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "scenes/error.h"

namespace aeroscan::planner {

void ReconstructabilityOptions::Check() const {
  auto fail = [](const std::string& field, double v, const std::string& rule) {
    throw BadInputError("ReconstructabilityOptions::" + field + " = " + std::to_string(v) + ": " + rule);
  };
  if (!(min_angle_deg > 0 && min_angle_deg < max_angle_deg)) fail("min_angle_deg", min_angle_deg, "must be in (0, max_angle_deg)");
  if (!(max_angle_deg < 90)) fail("max_angle_deg", max_angle_deg, "must be below 90");
  if (min_partners < 1) fail("min_partners", min_partners, "must be >= 1");
  if (min_views < 1 || min_views > 16) fail("min_views", min_views, "must be in [1, 16]");
  if (!(distance_full_m >= 0)) fail("distance_full_m", distance_full_m, "must be >= 0 (0 = the planner's range)");
  if (!(success_frontal > 0 && success_frontal <= 1)) fail("success_frontal", success_frontal, "must be in (0, 1]");
  if (!(incidence_full_deg >= 0 && incidence_full_deg < incidence_zero_deg && incidence_zero_deg <= 90))
    fail("incidence_full_deg", incidence_full_deg, "must satisfy 0 <= full < zero <= 90");
}

SamplePrediction PredictSamples(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                                const ReconstructabilityOptions& options) {
  options.Check();
  const int n = model.sample_count();
  const auto& samples = model.samples();
  SamplePrediction out;
  out.probability.assign(n, 0.f);
  out.seen.assign(n, 0);
  std::vector<Eigen::Vector3d> centres;
  for (const auto& p : photos) centres.push_back(p.Center());
  const double cos_lo = std::cos(options.min_angle_deg * M_PI / 180);
  const double cos_hi = std::cos(options.max_angle_deg * M_PI / 180);
  const double cos_full = std::cos(options.incidence_full_deg * M_PI / 180);
  const double cos_zero = std::cos(options.incidence_zero_deg * M_PI / 180);
  const double full_m = options.distance_full_m > 0 ? options.distance_full_m : model.max_distance();
  const int threads = model.threads() > 0 ? model.threads() : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
  for (int s = 0; s < n; ++s) {
    std::vector<Eigen::Vector3d> dirs;
    std::vector<double> cos_inc, range;
    for (size_t i = 0; i < photos.size(); ++i) {
      if (!model.InFrustum(photos[i], samples[s].position) || !model.Sees(s, centres[i], 2 * full_m, cos_zero))
        continue;
      const Eigen::Vector3d d = centres[i] - samples[s].position;
      dirs.push_back(d.normalized());
      cos_inc.push_back(dirs.back().dot(samples[s].normal));
      range.push_back(d.norm());
    }
    if (dirs.empty()) continue;
    out.seen[s] = 1;
    // at_least[k]: probability that k photos succeeded so far (the last
    // entry: min_views or more).
    std::vector<double> at_least(options.min_views + 1, 0.0);
    at_least[0] = 1;
    for (size_t i = 0; i < dirs.size(); ++i) {
      int partners = 0;
      for (size_t j = 0; j < dirs.size() && partners < options.min_partners; ++j) {
        if (j == i) continue;
        const double c = dirs[i].dot(dirs[j]);
        if (c <= cos_lo && c >= cos_hi) ++partners;
      }
      if (partners < options.min_partners) continue;
      const double incidence = std::clamp((cos_inc[i] - cos_zero) / (cos_full - cos_zero), 0.0, 1.0);
      const double resolution = std::clamp(2 - range[i] / full_m, 0.0, 1.0);
      const double q = options.success_frontal * incidence * resolution;
      for (int k = options.min_views; k >= 1; --k)
        at_least[k] = (k == options.min_views ? at_least[k] : at_least[k] * (1 - q)) + at_least[k - 1] * q;
      at_least[0] *= 1 - q;
    }
    out.probability[s] = static_cast<float>(at_least[options.min_views]);
  }
  return out;
}

double PredictRecallOverMesh(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                             const ReconstructabilityOptions& options) {
  const SamplePrediction p = PredictSamples(model, photos, options);
  double sum = 0;
  for (float v : p.probability) sum += v;
  return p.probability.empty() ? 0 : sum / p.probability.size();
}

std::vector<double> PredictRecall(const CoverageModel& model,
                                  const std::vector<std::vector<scenes::Pose>>& photo_sets,
                                  const ReconstructabilityOptions& options) {
  std::vector<SamplePrediction> each;
  std::vector<char> seen(model.sample_count(), 0);
  for (const auto& set : photo_sets) {
    each.push_back(PredictSamples(model, set, options));
    for (int s = 0; s < model.sample_count(); ++s) seen[s] |= each.back().seen[s];
  }
  const long denominator = std::count(seen.begin(), seen.end(), 1);
  std::vector<double> recall;
  for (const auto& p : each) {
    double sum = 0;
    for (int s = 0; s < model.sample_count(); ++s)
      if (seen[s]) sum += p.probability[s];
    recall.push_back(denominator > 0 ? sum / denominator : 0);
  }
  return recall;
}

}  // namespace aeroscan::planner
