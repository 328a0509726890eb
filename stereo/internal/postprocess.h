// Post-processing of a disparity map (NaN = invalid). Internal to stereo/.
#pragma once

#include <cstdint>
#include <vector>

#include "stereo/image.h"

namespace aeroscan::stereo::internal {

// 3x3 median over the valid pixels of the neighbourhood, at valid pixels
// (an even count takes the mean of the two middle values). threads <= 0:
// OpenMP's default.
void MedianFilter3x3(FloatImage& disparity, int threads = 0);
// Row y of MedianFilter3x3 on its own: reads rows y - 1 .. y + 1 of src and
// writes the filtered row y to out (width values).
struct MedianScratch {
  explicit MedianScratch(int width);
  std::vector<float> lo, mid, hi;
  std::vector<std::uint32_t> bad;
};
void MedianFilterRow(const FloatImage& src, int y, float* out, MedianScratch& scratch);
// Invalidates 4-connected regions (neighbours within max_diff) smaller than
// max_size pixels, as OpenCV's filterSpeckles. scratch: working memory kept
// between calls (nullptr: its own).
struct SpeckleScratch {
  std::vector<std::uint8_t> link, seen;
  std::vector<std::int32_t> queue;
};
void FilterSpeckles(FloatImage& disparity, int max_size, double max_diff,
                    SpeckleScratch* scratch = nullptr);
// Fills invalid runs along each row with the smaller (background) of the
// valid values at the two ends; a run touching the border takes its one end.
void FillHolesScanline(FloatImage& disparity);

}  // namespace aeroscan::stereo::internal
