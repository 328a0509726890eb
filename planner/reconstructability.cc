#include "planner/reconstructability.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::planner {

void ReconstructabilityOptions::Check() const {
  const OptionCheck check("ReconstructabilityOptions");
  if (!(min_angle_deg > 0 && min_angle_deg < max_angle_deg))
    check.Fail("min_angle_deg", min_angle_deg, "must be in (0, max_angle_deg)");
  if (!(max_angle_deg < 90)) check.Fail("max_angle_deg", max_angle_deg, "must be below 90");
  if (min_partners < 1) check.Fail("min_partners", min_partners, "must be >= 1");
  if (!(max_baseline_tilt_deg > 0 && max_baseline_tilt_deg <= 90))
    check.Fail("max_baseline_tilt_deg", max_baseline_tilt_deg, "must be in (0, 90]");
  if (min_views < 1 || min_views > 16) check.Fail("min_views", min_views, "must be in [1, 16]");
  if (!(distance_full_gsd_ratio > 0))
    check.Fail("distance_full_gsd_ratio", distance_full_gsd_ratio, "must be > 0");
  if (!(tolerance_m >= 0))
    check.Fail("tolerance_m", tolerance_m, "must be >= 0 (0 = three times the photos' mean GSD)");
  if (!(success_frontal > 0 && success_frontal <= 1))
    check.Fail("success_frontal", success_frontal, "must be in (0, 1]");
  if (!(incidence_full_deg >= 0 && incidence_full_deg < incidence_zero_deg &&
        incidence_zero_deg <= 90))
    check.Fail("incidence_full_deg", incidence_full_deg, "must satisfy 0 <= full < zero <= 90");
}

namespace {

int Threads(const CoverageModel& model) {
  return model.threads() > 0 ? model.threads() : omp_get_max_threads();
}

// The photos that see one sample: photo index, unit direction from the
// sample to each, cosine of incidence, range.
struct SampleViews {
  std::vector<int> photo;
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> cos_inc, range;
};

// Visibility of every sample from `photos` (frustum, unoccluded, within
// twice the planner's range and the incidence limit), in parallel.
std::vector<SampleViews> SeeSamples(const CoverageModel& model,
                                    const std::vector<scenes::Pose>& photos,
                                    const ReconstructabilityOptions& options) {
  const int n = model.sample_count();
  const auto& samples = model.samples();
  std::vector<Eigen::Vector3d> centres;
  for (const auto& p : photos) centres.push_back(p.Center());
  const double cos_zero = std::cos(options.incidence_zero_deg * M_PI / 180);
  const double range_m = 2 * model.max_distance();
  std::vector<SampleViews> out(n);
#pragma omp parallel for schedule(dynamic, 64) num_threads(Threads(model))
  for (int s = 0; s < n; ++s) {
    for (size_t i = 0; i < photos.size(); ++i) {
      if (!model.InFrustum(photos[i], samples[s].position) ||
          !model.Sees(s, centres[i], range_m, cos_zero))
        continue;
      const Eigen::Vector3d d = centres[i] - samples[s].position;
      out[s].photo.push_back(static_cast<int>(i));
      out[s].dir.push_back(d.normalized());
      out[s].cos_inc.push_back(out[s].dir.back().dot(samples[s].normal));
      out[s].range.push_back(d.norm());
    }
  }
  return out;
}

// A flight's mean ground sampling distance, metres: per photo, the mean range
// of the samples it sees over the focal length; then the mean over photos
// (0 when no photo sees any sample).
double MeanGsd(const std::vector<SampleViews>& views, size_t photos, double fx) {
  std::vector<double> range(photos, 0);
  std::vector<long> seen(photos, 0);
  for (const auto& v : views)
    for (size_t k = 0; k < v.photo.size(); ++k) {
      range[v.photo[k]] += v.range[k];
      ++seen[v.photo[k]];
    }
  double sum = 0;
  long count = 0;
  for (size_t i = 0; i < photos; ++i)
    if (seen[i]) {
      sum += range[i] / seen[i] / fx;
      ++count;
    }
  return count ? sum / count : 0;
}

SamplePrediction Probabilities(const std::vector<SampleViews>& views,
                               const std::vector<scenes::Pose>& photos,
                               const ReconstructabilityOptions& options, double tolerance_m,
                               double fx, int threads) {
  std::vector<Eigen::Vector3d> centres;
  for (const auto& p : photos) {
    centres.push_back(p.Center());
  }
  // |cos| of the angle between the baseline and the photo's ray to the sample
  // at the largest tilt allowed.
  const double max_along = std::sin(options.max_baseline_tilt_deg * M_PI / 180);
  const int n = static_cast<int>(views.size());
  SamplePrediction out;
  out.probability.assign(n, 0.f);
  out.seen.assign(n, 0);
  const double cos_lo = std::cos(options.min_angle_deg * M_PI / 180);
  const double cos_hi = std::cos(options.max_angle_deg * M_PI / 180);
  const double cos_full = std::cos(options.incidence_full_deg * M_PI / 180);
  const double cos_zero = std::cos(options.incidence_zero_deg * M_PI / 180);
  // Range at which a photo's GSD is ratio * tau / 3.
  const double full_m = options.distance_full_gsd_ratio * tolerance_m / 3 * fx;
#pragma omp parallel for schedule(dynamic, 64) num_threads(threads)
  for (int s = 0; s < n; ++s) {
    const SampleViews& v = views[s];
    if (v.photo.empty()) continue;
    out.seen[s] = 1;
    // at_least[k]: probability that k photos succeeded so far (the last
    // entry: min_views or more).
    std::vector<double> at_least(options.min_views + 1, 0.0);
    at_least[0] = 1;
    for (size_t i = 0; i < v.photo.size(); ++i) {
      int partners = 0;
      for (size_t j = 0; j < v.photo.size() && partners < options.min_partners; ++j) {
        if (j == i) continue;
        const double c = v.dir[i].dot(v.dir[j]);
        if (c > cos_lo || c < cos_hi) continue;
        const Eigen::Vector3d baseline = (centres[v.photo[j]] - centres[v.photo[i]]).normalized();
        if (std::abs(baseline.dot(v.dir[i])) <= max_along) ++partners;
      }
      if (partners < options.min_partners) continue;
      const double incidence =
          std::clamp((v.cos_inc[i] - cos_zero) / (cos_full - cos_zero), 0.0, 1.0);
      const double resolution = full_m > 0 ? std::clamp(2 - v.range[i] / full_m, 0.0, 1.0) : 1.0;
      const double q = options.success_frontal * incidence * resolution;
      for (int k = options.min_views; k >= 1; --k)
        at_least[k] =
            (k == options.min_views ? at_least[k] : at_least[k] * (1 - q)) + at_least[k - 1] * q;
      at_least[0] *= 1 - q;
    }
    out.probability[s] = static_cast<float>(at_least[options.min_views]);
  }
  return out;
}

}  // namespace

SamplePrediction PredictSamples(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                                const ReconstructabilityOptions& options) {
  return PredictSampleSets(model, {photos}, options).front();
}

double PredictRecallOverMesh(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                             const ReconstructabilityOptions& options) {
  const SamplePrediction p = PredictSamples(model, photos, options);
  double sum = 0;
  for (float v : p.probability) sum += v;
  return p.probability.empty() ? 0 : sum / p.probability.size();
}

std::vector<SamplePrediction> PredictSampleSets(
    const CoverageModel& model, const std::vector<std::vector<scenes::Pose>>& photo_sets,
    const ReconstructabilityOptions& options) {
  options.Check();
  // One tolerance for all sets, as the evaluation scores them all at one
  // tau: three times the mean over the sets of each one's mean GSD.
  std::vector<std::vector<SampleViews>> views;
  double gsd_sum = 0;
  int flights = 0;
  for (const auto& set : photo_sets) {
    views.push_back(SeeSamples(model, set, options));
    const double gsd = MeanGsd(views.back(), set.size(), model.camera().fx);
    if (gsd > 0) {
      gsd_sum += gsd;
      ++flights;
    }
  }
  const double tau =
      options.tolerance_m > 0 ? options.tolerance_m : (flights ? 3 * gsd_sum / flights : 0);
  std::vector<SamplePrediction> each;
  for (size_t k = 0; k < views.size(); ++k)
    each.push_back(
        Probabilities(views[k], photo_sets[k], options, tau, model.camera().fx, Threads(model)));
  return each;
}

std::vector<double> RecallOverAnySeen(const std::vector<SamplePrediction>& each) {
  const size_t n = each.empty() ? 0 : each.front().seen.size();
  std::vector<char> seen(n, 0);
  for (const auto& p : each)
    for (size_t s = 0; s < n; ++s) seen[s] |= p.seen[s];
  const long denominator = std::count(seen.begin(), seen.end(), 1);
  std::vector<double> recall;
  for (const auto& p : each) {
    double sum_p = 0;
    for (size_t s = 0; s < n; ++s)
      if (seen[s]) sum_p += p.probability[s];
    recall.push_back(denominator > 0 ? sum_p / denominator : 0);
  }
  return recall;
}

std::vector<double> PredictRecall(const CoverageModel& model,
                                  const std::vector<std::vector<scenes::Pose>>& photo_sets,
                                  const ReconstructabilityOptions& options) {
  return RecallOverAnySeen(PredictSampleSets(model, photo_sets, options));
}

}  // namespace aeroscan::planner
