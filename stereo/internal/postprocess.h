// Post-processing of a disparity map (NaN = invalid). Internal to stereo/.
#pragma once

#include <cstdint>
#include <utility>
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

// Invalid pixels of the left view that no right-view pixel maps onto:
// right_disparity holds the right view's integer disparity per pixel
// (left x = right x + disparity), kNoRightDisparity where it has none. Two
// right neighbours whose disparities differ by at most one are one surface:
// the left pixels between their images count as seen too, so that a slanted
// surface sampled at integer disparities leaves no false occlusions.
constexpr int kNoRightDisparity = -0x7FFFFFFF;
std::vector<std::uint8_t> OccludedInvalidPixels(const FloatImage& disparity,
                                                const std::vector<int>& right_disparity);
// Hirschmüller 2008, Sec. 4.3: each invalid pixel takes the nearest valid
// disparities along 8 directions (left, right, up, down, diagonals); an
// occluded one (occluded[i] != 0) takes the second lowest of them, the
// background without trusting a single outlier, a mismatched one their
// median. Pixels no direction reaches stay invalid.
void FillHolesByClass(FloatImage& disparity, const std::vector<std::uint8_t>& occluded);

// Guided weighted median (as in Ma, Li, Wang & Tang, "Constant Time Weighted
// Median Filtering for Stereo Matching and Beyond", ICCV 2013): a pixel takes
// the median of the valid disparities at even offsets (dx, dy) within
// radius of it (every second row and column of the window), each
// weighted by exp(-ΔI / sigma), ΔI the guide's largest channel difference
// to the centre (8-bit). Disparity steps then follow intensity
// edges, which undoes the foreground fattening of window costs and fills
// that crossed an edge. Rows row_begin .. row_end - 1 of src are written to
// dst (same size); src is only read. Invalid pixels of src stay invalid.
struct GuidedMedianGuide {
  const std::uint8_t* pixels = nullptr;  // width * height pixels, interleaved
  int channels = 1;                      // compared channels per pixel
  int pixel_stride = 1;                  // bytes from one pixel to the next (>= channels)
};
struct GuidedMedianScratch {
  std::vector<std::int32_t> bin_of;             // disparity bin per pixel
  std::vector<double> bin_weight;               // summed weight per bin, one window
  std::vector<std::pair<float, float>> in_bin;  // (disparity, weight) in the median's bin
  std::vector<std::int32_t> sample_bin;         // one window's samples
  std::vector<float> sample_weight, sample_value;
};
// centres (width * height, nullptr: all): only pixels where it is nonzero
// are written, the others of dst are left as they are.
void GuidedWeightedMedianRows(const FloatImage& src, const GuidedMedianGuide& guide, int radius,
                              double sigma, int row_begin, int row_end, FloatImage* dst,
                              GuidedMedianScratch* scratch, const std::uint8_t* centres = nullptr);

}  // namespace aeroscan::stereo::internal
