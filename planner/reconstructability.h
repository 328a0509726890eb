// Predicted recall: the share of the planning mesh's visible surface that
// multi-view stereo will reconstruct from a set of photos, before flying.
//
// The rule follows what our multi-view stereo needs (reconstruction/mvs.h):
// a pixel gets a depth where a reference photo and at least two source
// photos agree, and a source is only taken at a triangulation angle inside
// view selection's window (3-45 degrees). So a photo i that sees a sample s
// can reconstruct it when at least `min_partners` other photos see s at an
// angle to i inside [min_angle_deg, max_angle_deg]; it then succeeds with a
// probability q(theta_i) that falls with the incidence angle theta_i (stereo
// on grazing surfaces fails). Photos succeed independently:
//   p(s) = 1 - prod_i (1 - q_i),
// and the predicted recall is the mean of p over the samples that some photo
// of the compared flights sees (the denominator the evaluation uses for the
// true surface). Same visibility test as the coverage model: range,
// incidence limit, frustum, unoccluded.
#pragma once

#include <vector>

#include "planner/coverage.h"
#include "scenes/pose.h"

namespace aeroscan::planner {

struct ReconstructabilityOptions {
  // Matches ViewSelectionOptions' window in reconstruction/view_selection.h.
  double min_angle_deg = 3;
  double max_angle_deg = 45;
  // Matches MvsOptions::min_agreeing_pairs.
  int min_partners = 2;
  // q at frontal incidence, and where it starts and ends falling (linear in
  // cos theta between them). See README "Predicted recall" for how these
  // were set.
  double success_frontal = 0.9;
  double incidence_full_deg = 45;
  double incidence_zero_deg = 80;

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

// Predicted recall of each photo set over the samples that any of the sets
// sees (0 when none does).
std::vector<double> PredictRecall(const CoverageModel& model,
                                  const std::vector<std::vector<scenes::Pose>>& photo_sets,
                                  const ReconstructabilityOptions& options);

}  // namespace aeroscan::planner
