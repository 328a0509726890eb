// Predicted recall: the share of the planning mesh's visible surface that
// multi-view stereo will reconstruct from a set of photos, before flying.
//
// The rule follows what our multi-view stereo needs (reconstruction/mvs.h):
// a pixel gets a depth where a reference photo and at least two source
// photos agree, and a source only helps at a triangulation angle inside a
// window. So a photo i that sees a sample s can reconstruct it when at least
// `min_partners` other photos see s at an angle to i inside [min_angle_deg,
// max_angle_deg] and with a baseline across i's look; it then succeeds with
// a probability q_i that falls with the incidence angle (stereo on grazing
// surfaces fails) and with the ground sampling distance against the
// tolerance tau. Fusion keeps a point only
// where `min_views` depth maps agree (reconstruction/fusion.h), so with
// photos succeeding independently
//   p(s) = P(at least min_views of the photos succeed)
// (a Poisson-binomial tail, exact by dynamic programming), and the predicted
// recall is the mean of p over the samples that some photo of the compared
// flights sees (the denominator the evaluation uses for the true surface).
// Visibility as in the coverage model (frustum, unoccluded), within twice
// the planner's range and the incidence limit below.
#pragma once

#include <vector>

#include "planner/coverage.h"
#include "scenes/pose.h"

namespace aeroscan::planner {

// The defaults are fitted to our own stereo on rendered photos:
// bench_stereo_success measures, for a reference photo and two sources at
// known triangulation angle, incidence, distance and baseline tilt, the
// share of surface points whose depth lands within tau; scripts/fit_reconstructability.py fits
// the constants below to that table (docs/calibration/, README "Predicted
// recall"; a test checks these defaults against the committed fit).
struct ReconstructabilityOptions {
  // The partner window: at 3 degrees and below view selection takes no
  // source (measured share 0), at 45 SGM matches a quarter of what it
  // matches at 10-15; the window keeps the angles with at least half the
  // plateau's share.
  double min_angle_deg = 4;
  double max_angle_deg = 40;
  // A partner also needs a baseline across the reference's look: the pair's
  // rectification degenerates, and stereo fails, when the baseline tilts
  // more than this from perpendicular to the reference's ray to the sample
  // toward it (forward motion, as photos along a grid line that look ahead,
  // and worst at the top of their view). Measured at the image centre, where
  // the ray is the optical axis.
  double max_baseline_tilt_deg = 50;
  // Matches MvsOptions::min_agreeing_pairs.
  int min_partners = 2;
  // Matches FusionOptions::min_views.
  int min_views = 3;
  // q at frontal incidence, and where it starts and ends falling (linear in
  // cos theta between them): on a plane, stereo holds to about 72 degrees.
  double success_frontal = 0.877;
  double incidence_full_deg = 75;
  double incidence_zero_deg = 87;
  // q falls with the photo's ground sampling distance g at the sample against
  // the tolerance tau: 1 while g <= ratio * tau / 3, linearly to 0 at twice
  // that (a fixed subpixel error grows in metres with g).
  double distance_full_gsd_ratio = 2.3;
  // tau, metres; 0 = three times the photos' mean ground sampling distance
  // (over every photo set compared), the demo's headline tolerance.
  double tolerance_m = 0;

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

// Per sample, each photo set's prediction at one tolerance for all sets.
std::vector<SamplePrediction> PredictSampleSets(
    const CoverageModel& model, const std::vector<std::vector<scenes::Pose>>& photo_sets,
    const ReconstructabilityOptions& options);

// Each prediction's mean probability over the samples that any of them
// sees (0 when none does).
std::vector<double> RecallOverAnySeen(const std::vector<SamplePrediction>& each);

// Predicted recall of each photo set over the samples that any of the sets
// sees (0 when none does).
std::vector<double> PredictRecall(const CoverageModel& model,
                                  const std::vector<std::vector<scenes::Pose>>& photo_sets,
                                  const ReconstructabilityOptions& options);

}  // namespace aeroscan::planner
