// Semi-Global Matching on a rectified pair.
//
// Hirschmüller, "Stereo Processing by Semiglobal Matching and Mutual
// Information", PAMI 30(2), 2008: a pixelwise matching cost is aggregated
// along 4, 8 or 16 straight paths with the recurrence
//   L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d±1) + P1,
//                             min_k L_r(p-r, k) + P2) - min_k L_r(p-r, k),
// the sum S = Σ_r L_r is minimised per pixel (winner takes all), and the
// result is checked (uniqueness, left-right consistency) and filtered.
//
// Matching cost: census transform (Zabih & Woodfill, ECCV 1994) Hamming
// distance, optionally blended with the absolute intensity difference or the
// sampling-insensitive dissimilarity of Birchfield & Tomasi (PAMI 20(4),
// 1998). Intensity-adaptive P2 as in Hirschmüller 2008, Sec. 3.3.
//
// Orientation priors (SGM-P): Scharstein, Taniai & Sinha, "Semi-Global Stereo
// Matching with Surface Orientation Priors", 3DV 2017. A per-pixel expected
// disparity gradient (dx, dy) moves the zero-penalty transition of path r to
// Δd = dx·rx + dy·ry, split linearly between floor and ceil for a fractional
// slope, so that following the prior slope costs nothing.
//
// Slant hypotheses (SgmOptions::slant_hypotheses): for surfaces whose
// disparity changes steeply down the image, one run per assumed vertical
// slope, with the right census window sheared to it and the SGM-P prior set
// to it; per pixel the run with the lowest energy over a neighbourhood wins,
// and the guided median then compares disparities along the winner's slope.
//
// Memory: the only W×H×D array is the 16-bit sum S; the matching cost is
// recomputed per row from the census codes and the path costs live in O(W·D)
// row buffers (8-bit where every path cost fits, as with the defaults). Paths
// run in two sweeps (forward: →, ↘, ↓, ↙ [+ knight moves], backward: the
// opposite directions), as in libSGM (Fixstars) and the "SGM with one cost
// volume" notes; the two sweeps run at the same time on two threads, each
// adding its paths into a row of S under that row's lock. The second to reach
// a row sums into a row buffer and finishes it at once (winner takes all,
// uniqueness, subpixel, and the left-right check with the right view's
// winner taken from the same sums), so S is written once and read once.
// More threads split each sweep's directions into groups.
//
// All functions throw BadInputError for bad input.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "stereo/image.h"

namespace aeroscan::stereo {

enum class CensusWindow { k5x5, k7x7, k9x7 };  // width x height

// Per-pixel term added to the census Hamming distance.
enum class PixelCost {
  kNone,                // census only
  kAbsoluteDifference,  // |I_L(x) - I_R(x - d)| on 8-bit grey
  kBirchfieldTomasi,    // Birchfield-Tomasi sampling-insensitive dissimilarity
};

// Which kernels run. kAuto takes the widest the CPU supports (AVX-512BW,
// AVX2, else portable scalar code); asking for an ISA the CPU lacks throws.
enum class KernelIsa { kAuto, kScalar, kAvx2, kAvx512 };

// How fill_holes chooses the disparity of an invalid pixel.
enum class HoleFilling {
  // The lower (background) of the nearest valid disparities left and right
  // on its row.
  kScanline,
  // Hirschmüller 2008, Sec. 4.3: an invalid pixel that no pixel of the right
  // view maps onto (by the right view's winners) is an occlusion and takes
  // the second lowest of the nearest valid disparities along 8 directions,
  // the background; any other (a mismatch) takes their median.
  kOcclusionAware,
};

enum class Fusion { kSum, kForest };
class SgmForest;

struct SgmOptions {
  // Disparities searched: min_disparity ... min_disparity + num_disparities - 1
  // (pixels; left x minus right x). num_disparities in [1, 512] and no wider
  // than the image.
  int min_disparity = 0;
  int num_disparities = 64;

  CensusWindow census_window = CensusWindow::k9x7;
  PixelCost pixel_cost = PixelCost::kBirchfieldTomasi;
  // Cost units per 8-bit grey level of the pixel term, [0, 8]; the term is
  // truncated at pixel_cost_truncation grey levels, [1, 255]. The defaults
  // here and below were chosen on the shared Middlebury pairs (bench_stereo).
  double pixel_cost_weight = 1.0;
  int pixel_cost_truncation = 20;

  // Smoothness penalties in cost units (one unit = one census bit):
  // 1 <= P1 <= P2. Along a path the cost of a disparity change of one is P1,
  // of more than one P2.
  int p1 = 8;
  int p2 = 120;
  // Intensity-adaptive P2: P2' = max(P1, P2 / (1 + alpha * |ΔI|)) with ΔI the
  // 8-bit grey difference between a pixel and its predecessor on the path.
  // 0 keeps P2 constant; range [0, 10].
  double p2_alpha = 0.1;

  int num_paths = 8;  // 4, 8 or 16

  // Parabola through S(d-1), S(d), S(d+1) for a subpixel disparity.
  bool subpixel = true;
  // Uniqueness (percent, [0, 100)): the best sum must beat every sum outside
  // d±1 by this margin, else the pixel is invalid. 0 disables.
  int uniqueness_ratio = 5;
  // Left-right consistency: invalid where the right view's winner differs by
  // more than this (integer pixels, >= 0). -1 disables.
  int lr_tolerance = 1;
  // Speckle filter: 4-connected regions whose disparities differ by at most
  // speckle_range px between neighbours and that hold fewer than speckle_size
  // pixels are invalidated. speckle_size 0 disables.
  int speckle_size = 100;
  double speckle_range = 2.0;
  // 3x3 median over the valid neighbours of every valid pixel.
  bool median_filter = true;
  // Dense output: fill invalid pixels as hole_filling says (pixels that
  // kOcclusionAware cannot reach then as kScanline). Filled pixels keep
  // confidence 0.
  bool fill_holes = false;
  // On the shared Middlebury pairs kOcclusionAware did worse than kScanline
  // (followed by the guided median or not), so kScanline stays the default.
  HoleFilling hole_filling = HoleFilling::kScanline;
  // Guided weighted median, the last step (after fill_holes): every valid
  // pixel takes the weighted median of the valid disparities in the square
  // window of radius guided_median_radius around it (every second row and
  // column of it: even offsets from the centre), each weighted by
  // exp(-ΔI / guided_median_sigma), ΔI the largest 8-bit colour channel
  // difference to the centre pixel of the left image (grey for grey or
  // 16-bit input). Disparity steps then follow colour edges, which undoes the
  // foreground fattening of the census window at depth edges and corrects
  // fills that crossed an edge. Radius in [0, 15], 0 disables; sigma in
  // (0, 255] grey levels.
  int guided_median_radius = 0;
  double guided_median_sigma = 10.0;

  // Slant hypotheses for surfaces seen at a grazing angle (a floor, a road,
  // the ground in an oblique view), whose disparity changes steeply down the
  // image: a window cost blurs across such a slope, and periodic texture on
  // it then matches at the wrong period. Each hypothesis b (disparity px per
  // row) is one full run with the right view's census window sheared to
  // follow b (internal::ShearedCensus) and b added to the SGM-P prior's dy,
  // so that following the slope costs nothing. Per pixel the run with the
  // lowest energy (its winners' summed path costs) averaged over the square
  // of radius slant_selection_radius gives the disparity and confidence; a
  // run with b != 0 must beat that mean by the fraction
  // slant_selection_margin, so near-ties stay fronto-parallel. The guided
  // median then runs once, on the fused map, comparing each pixel's window
  // along its run's slope. Empty: one plain run. At most 8 values, each in
  // [-2, 2]; radius in [0, 50]; margin in [0, 1]. Each hypothesis costs one
  // run.
  std::vector<float> slant_hypotheses;
  int slant_selection_radius = 15;
  double slant_selection_margin = 0.04;

  // How the paths' costs become one disparity: kSum minimises their sum
  // (SGM); kForest lets `forest` choose among each path's own winner
  // (SGM-Forest, stereo/forest.h), refined by the mean of the proposals that
  // agree with the choice and checked left-right against the sum's right
  // view; its confidence is the forest's probability behind the choice.
  // kForest runs the paths twice, needs a forest trained for num_paths, and
  // takes no slant hypotheses. The uniqueness test applies to kSum only.
  Fusion fusion = Fusion::kSum;
  std::shared_ptr<const SgmForest> forest;
  // kForest: a pixel whose confidence is below this is invalid, [0, 1].
  double forest_min_confidence = 0.0;

  int threads = 0;  // <= 0: all cores
  KernelIsa isa = KernelIsa::kAuto;

  // Throws BadInputError naming the field and the rule it broke.
  void Check() const;

  // The accuracy-oriented setting, one for all pairs (the defaults above are
  // the fast one): P1 32, P2 80, p2_alpha 0.05, no uniqueness test, dense
  // output (fill_holes, scanline), the guided weighted median of radius
  // 8, sigma 10, and five slant hypotheses (-0.9, -0.45, 0, 0.45, 0.9 px per
  // row), so five runs; the rest as the defaults. Chosen on the shared Middlebury
  // pairs (bench_stereo, "ours-acc"). num_disparities and threads are the
  // defaults' and are for the caller to set.
  static SgmOptions Accurate();
};

// SGM-P prior: expected disparity gradient of the left view, pixels of
// disparity per pixel along x and y. Same size as the left image; finite.
struct DisparityGradientPrior {
  int width = 0, height = 0;
  std::vector<float> dx, dy;
};

struct SgmStats {
  double seconds = 0;             // wall time of ComputeDisparity
  double mde_per_second = 0;      // W·H·D / seconds / 1e6
  double valid_fraction = 0;      // finite output pixels / all pixels
  std::int64_t volume_bytes = 0;  // the one W×H×D 16-bit volume
  std::string isa;                // kernels used: "avx512", "avx2", "scalar"
  int threads = 1;
  // Where the time went: grey, census and the other per-image inputs;
  // aggregation of all paths with winner takes all and the checks; the
  // filters (median, speckles, holes) and the rest.
  double prepare_seconds = 0;
  double aggregate_seconds = 0;
  double postprocess_seconds = 0;
};

struct SgmResult {
  FloatImage disparity;   // left view, pixels; NaN = invalid
  FloatImage confidence;  // [0, 1]: 1 - best / second-best sum; 0 where invalid
  SgmStats stats;
};

// Left and right must have the same size, channels and bit depth. Colour is
// matched on luminance; 16-bit census runs on 16-bit grey.
SgmResult ComputeDisparity(const Image& left, const Image& right, const SgmOptions& options);
SgmResult ComputeDisparity(const Image& left, const Image& right, const SgmOptions& options,
                           const DisparityGradientPrior& prior);

// Scanline proposals (Schönberger, Sinha & Pollefeys, "Learning to Fuse
// Proposals from Multiple Scanline Optimizations in Semi-Global Matching",
// ECCV 2018): each path direction's 1-D optimisation proposes its own
// winner, and the path costs of every proposal on every path tell a learned
// fusion which to trust. Path i < k/2 is forward direction i (→, ↘, ↓, ↙,
// then for 16 paths the knight moves (2,1), (-2,1), (1,2), (-1,2); a pixel's
// predecessor on path (rx, ry) is (x - rx, y - ry)); path i + k/2 is its
// opposite. ScanlinePathDirections lists them.
struct ScanlineProposalRow {
  int y = 0, width = 0, height = 0;  // the row, and the image's size
  int num_paths = 0;                 // k
  int min_disparity = 0;             // a lane j is disparity min_disparity + j
  // width * k: winners[x * k + i] = argmin_j L_i(x, j) (the first on ties).
  const std::int16_t* winners = nullptr;
  // costs[x * cost_stride + i * k + j] = L_i(x, winners[x * k + j]): path
  // i's cost of path j's proposal (k² per pixel). Path costs are SGM's
  // aggregated costs, in cost units, saturated at 65535.
  const std::uint16_t* costs = nullptr;
  int cost_stride = 0;
};
std::vector<std::pair<int, int>> ScanlinePathDirections(int num_paths);

// ComputeDisparity's result (the summed paths, as today) and, for every
// row, its scanline proposals handed to `sink`. The paths run twice: once
// for the sum and every path's winners, once more for each path's costs at
// every winner, which the second run writes into the sum's volume once the
// first run has finished with it (and into a buffer of k² values a pixel
// when they do not fit there, num_disparities <= 32 with 8 paths). So the
// one W×H×D volume stays the only large array, beside k winners a pixel.
// `sink` is called once per row, from the sweep threads: rows in no fixed
// order, different rows at the same time. Slant hypotheses are refused
// (one run only). The result is the sum's whatever options.fusion says.
using ScanlineProposalSink = std::function<void(const ScanlineProposalRow&)>;
SgmResult ComputeDisparityWithProposals(const Image& left, const Image& right,
                                        const SgmOptions& options,
                                        const ScanlineProposalSink& sink);

namespace internal {
struct SgmWorkspace;
}

// A matcher that keeps its W×H×D volume between calls of the same or smaller
// size (as OpenCV's StereoSGBM keeps its buffer), for repeated matching:
// a fresh volume costs its page faults on every call.
class SgmMatcher {
 public:
  explicit SgmMatcher(const SgmOptions& options);  // throws on invalid options
  ~SgmMatcher();
  SgmResult Compute(const Image& left, const Image& right);
  SgmResult Compute(const Image& left, const Image& right, const DisparityGradientPrior& prior);
  const SgmOptions& options() const { return options_; }
  // New options for the next calls (another disparity range, say); the
  // volume is kept where it is large enough. Throws on invalid options.
  void set_options(const SgmOptions& options);

 private:
  SgmOptions options_;
  std::unique_ptr<internal::SgmWorkspace> workspace_;
};

// "avx512", "avx2" or "scalar": what kAuto picks on this CPU.
std::string BestKernelIsa();

}  // namespace aeroscan::stereo
