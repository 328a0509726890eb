// Standard stereo error figures (Scharstein & Szeliski, IJCV 2002;
// Middlebury v3 SDK; KITTI 2015, Menze & Geiger, CVPR 2015).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "stereo/image.h"

namespace aeroscan::stereo {

// Figures over one set of pixels (those with known ground truth, optionally
// restricted to a mask). bad-t: percentage of pixels whose absolute error
// exceeds t px, an invalid estimate counting as bad ("dense" figure).
// avgerr, rms and the error quantiles A50..A99 are over the pixels that have
// an estimate. density: percentage of the pixels that have an estimate.
// d1: KITTI's D1, percentage with error > 3 px and > 5 % of the true value
// (invalid counts as bad); bad_3 is KITTI's Out-Noc / Out-All.
struct DisparityMetrics {
  std::int64_t pixels = 0;  // pixels evaluated
  double bad_0_5 = 0, bad_1 = 0, bad_2 = 0, bad_3 = 0, bad_4 = 0;
  double avgerr = 0, rms = 0;
  double a50 = 0, a90 = 0, a95 = 0, a99 = 0;
  double density = 0;
  double d1 = 0;
};

struct DisparityEvaluation {
  DisparityMetrics nonocc;  // pixels of the non-occlusion mask (all known when no mask)
  DisparityMetrics all;     // all pixels with known ground truth
};

// ground_truth: NaN or <= 0 marks unknown. nonocc_mask: empty, or one byte per
// pixel, non-zero = non-occluded. Throws BadInputError on size mismatch.
DisparityEvaluation EvaluateDisparity(const FloatImage& disparity, const FloatImage& ground_truth,
                                      const std::vector<std::uint8_t>& nonocc_mask = {});

}  // namespace aeroscan::stereo
