// Predicted recall: the share of the planning mesh's visible surface that
// multi-view stereo will reconstruct from a set of photos, before flying.
//
// The rule follows what our multi-view stereo needs (reconstruction/mvs.h):
// a pixel gets a depth where a reference photo and at least two source
// photos agree, and a source only helps at a triangulation angle inside a
// window (view selection allows 3-45 degrees; SGM seldom matches past about
// 30, the default here). So a photo i that sees a sample s
// can reconstruct it when at least `min_partners` other photos see s at an
// angle to i inside [min_angle_deg, max_angle_deg]; it then succeeds with a
// probability q_i that falls with the incidence angle (stereo on grazing
// surfaces fails) and with distance. Fusion keeps a point only where
// `min_views` depth maps agree (reconstruction/fusion.h), so with photos
// succeeding independently
//   p(s) = P(at least min_views of the photos succeed)
// (a Poisson-binomial tail, exact by dynamic programming), and the predicted recall is the mean of p over the samples that some photo
// of the compared flights sees (the denominator the evaluation uses for the
// true surface). Visibility as in the coverage model (frustum, unoccluded),
// with the range and incidence limits below.
#pragma once

#include <vector>

#include "planner/coverage.h"
#include "scenes/pose.h"

namespace aeroscan::planner {

// The defaults are scripts/calibrate_prediction.py's best fit to 21 flown
// and reconstructed plans (README, "Predicted recall").
struct ReconstructabilityOptions {
  double min_angle_deg = 3;
  double max_angle_deg = 30;
  // Matches MvsOptions::min_agreeing_pairs.
  int min_partners = 2;
  // Matches FusionOptions::min_views.
  int min_views = 3;
  // q at frontal incidence, and where it starts and ends falling (linear in
  // cos theta between them).
  double success_frontal = 0.7;
  double incidence_full_deg = 45;
  double incidence_zero_deg = 80;
  // q also falls linearly with distance, from 1 at `distance_full_m` to 0 at
  // twice that (coarser ground sampling, larger depth error against a fixed
  // tolerance); 0 = the planner's capture range (PlannerOptions::max_distance_m).
  double distance_full_m = 0;

  void Check() const;
};

// Per sample of `model`: the probability that `photos` reconstruct it, and
// whether any photo of `photos` sees it.
struct SamplePrediction {
  std::vector<float> probability;
  std::vector<char> seen;
};

SamplePrediction PredictSamples(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                                const ReconstructabilityOptions& options);

// Predicted recall over every sample of the mesh's visible surface.
double PredictRecallOverMesh(const CoverageModel& model, const std::vector<scenes::Pose>& photos,
                             const ReconstructabilityOptions& options);

// Predicted recall of each photo set over the samples that any of the sets
// sees (0 when none does).
std::vector<double> PredictRecall(const CoverageModel& model,
                                  const std::vector<std::vector<scenes::Pose>>& photo_sets,
                                  const ReconstructabilityOptions& options);

}  // namespace aeroscan::planner
