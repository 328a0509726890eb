#include "stereo/metrics.h"

#include <algorithm>
#include <cmath>

#include "base/error.h"

namespace aeroscan::stereo {
namespace {

// Nearest-rank quantile of sorted values.
double Quantile(const std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0;
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * sorted.size()));
  return sorted[std::min(sorted.size() - 1, rank == 0 ? 0 : rank - 1)];
}

DisparityMetrics Evaluate(const FloatImage& est, const FloatImage& gt,
                          const std::vector<std::uint8_t>* mask) {
  DisparityMetrics m;
  std::vector<float> errors;
  std::int64_t n = 0, bad[5] = {0, 0, 0, 0, 0}, d1 = 0;
  const double thresholds[5] = {0.5, 1, 2, 3, 4};
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < gt.data.size(); ++i) {
    const float g = gt.data[i];
    if (!(g > 0) || !std::isfinite(g)) continue;
    if (mask != nullptr && (*mask)[i] == 0) continue;
    ++n;
    const float e = est.data[i];
    if (!std::isfinite(e)) {
      for (auto& b : bad) ++b;
      ++d1;
      continue;
    }
    const double err = std::abs(static_cast<double>(e) - g);
    errors.push_back(static_cast<float>(err));
    for (int k = 0; k < 5; ++k) bad[k] += err > thresholds[k] ? 1 : 0;
    d1 += (err > 3 && err > 0.05 * g) ? 1 : 0;
    sum += err;
    sum2 += err * err;
  }
  m.pixels = n;
  if (n == 0) return m;
  const double pct = 100.0 / n;
  m.bad_0_5 = bad[0] * pct;
  m.bad_1 = bad[1] * pct;
  m.bad_2 = bad[2] * pct;
  m.bad_3 = bad[3] * pct;
  m.bad_4 = bad[4] * pct;
  m.d1 = d1 * pct;
  m.density = errors.size() * pct;
  if (!errors.empty()) {
    m.avgerr = sum / errors.size();
    m.rms = std::sqrt(sum2 / errors.size());
    std::sort(errors.begin(), errors.end());
    m.a50 = Quantile(errors, 0.50);
    m.a90 = Quantile(errors, 0.90);
    m.a95 = Quantile(errors, 0.95);
    m.a99 = Quantile(errors, 0.99);
  }
  return m;
}

}  // namespace

DisparityEvaluation EvaluateDisparity(const FloatImage& disparity, const FloatImage& ground_truth,
                                      const std::vector<std::uint8_t>& nonocc_mask) {
  if (disparity.width != ground_truth.width || disparity.height != ground_truth.height ||
      disparity.data.size() != ground_truth.data.size()) {
    throw BadInputError("disparity map is " + std::to_string(disparity.width) + "x" +
                        std::to_string(disparity.height) + " but ground truth is " +
                        std::to_string(ground_truth.width) + "x" +
                        std::to_string(ground_truth.height));
  }
  if (!nonocc_mask.empty() && nonocc_mask.size() != ground_truth.data.size()) {
    throw BadInputError("non-occlusion mask size differs from the ground truth");
  }
  DisparityEvaluation ev;
  ev.all = Evaluate(disparity, ground_truth, nullptr);
  ev.nonocc = nonocc_mask.empty() ? ev.all : Evaluate(disparity, ground_truth, &nonocc_mask);
  return ev;
}

}  // namespace aeroscan::stereo
