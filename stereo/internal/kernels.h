// Stages of the SGM core, each with a plain scalar reference and, where it
// pays, AVX2 / AVX-512 versions that must give bit-identical results
// (tests/stereo/test_kernels.cc). Internal to stereo/.
#pragma once

#include <cstddef>
#include <cstdint>

namespace aeroscan::stereo::internal {

constexpr std::uint16_t kInf = 0xFFFF;
// Path buffers hold, per pixel, kPathPad INF lanes, `stride` values and
// kPathPad INF lanes again, so that shifted loads (d±1, SGM-P shifts of up to
// kMaxPriorShift) never leave the pixel's block.
constexpr int kPathPad = 8;
constexpr int kMaxPriorShift = 6;
constexpr int kLanes = 32;  // per-pixel stride of every row and of S is a multiple

inline int RoundUpLanes(int d) { return (d + kLanes - 1) / kLanes * kLanes; }

// Census codes of a grey image; bit k is set when the k-th window neighbour
// (raster order, centre skipped) is darker than the centre. Borders replicate.
struct CensusArgs {
  const std::uint16_t* grey = nullptr;
  int width = 0, height = 0;
  int window_width = 9, window_height = 7;
  int row_begin = 0, row_end = 0;  // rows to compute
  std::uint64_t* codes = nullptr;  // width * height
};

// Census codes of the right view for a surface whose disparity grows by
// `slant` px per row (SgmOptions::slant_hypotheses): the neighbour at window
// offset (dx, dy) is read at x + dx - slant * dy, linearly interpolated along
// its row, which is where row dy of a left window lands on such a surface.
// Matched against the left view's plain codes, the window then follows the
// slant instead of blurring across it. slant 0 gives the plain codes. Only
// this scalar version exists: it runs once per hypothesis, not per path.
void ShearedCensus(const CensusArgs& a, float slant);

// One row of matching cost, `stride` lanes per pixel:
// lane j < num_disparities: popcount(census_l[x] ^ census_r[x - d]) + pixel
// term, d = min_disparity + j; border_cost where x - d is outside the image;
// lanes j >= num_disparities: pad_cost.
struct CostRowArgs {
  const std::uint64_t* census_left = nullptr;
  const std::uint64_t* census_right = nullptr;
  // Pixel term: nullptr for none. Else term(x, d) = pixel_lut[dissimilarity]
  // where the dissimilarity is |l[x] - r[x-d]| (AD) or Birchfield-Tomasi's
  // from the per-pixel min / max of the half-sample interpolants.
  const std::uint16_t* pixel_lut = nullptr;  // 256 entries
  bool birchfield_tomasi = false;
  const std::uint8_t* grey_left = nullptr;
  const std::uint8_t* grey_right = nullptr;
  const std::uint8_t *left_min = nullptr, *left_max = nullptr;    // BT only
  const std::uint8_t *right_min = nullptr, *right_max = nullptr;  // BT only
  int width = 0;
  int x_begin = 0, x_end = 0;
  int min_disparity = 0;
  int num_disparities = 0;
  int stride = 0;
  std::uint16_t border_cost = 0;
  std::uint16_t pad_cost = 0;
  std::uint16_t* out = nullptr;  // width * stride
  // Instead of out: the same costs as bytes (width * stride, 64-byte aligned
  // rows), when every one fits (pad_cost <= 255).
  std::uint8_t* out8 = nullptr;
  // Optional working memory of CostRowScratch(width) bytes, 64-byte aligned;
  // nullptr: the kernel allocates its own.
  std::uint8_t* scratch = nullptr;
};
inline std::size_t CostRowScratch(int width) {
  return static_cast<std::size_t>(width + 128) * (sizeof(std::uint64_t) + 3) + 256;
}

// One path direction over one row.
struct PathRowArgs {
  int width = 0;
  int stride = 0;                           // values per pixel
  int block = 0;                            // stride + 2 * kPathPad
  int rx = 0;                               // x step of the direction; predecessor is x - rx
  bool horizontal = false;                  // predecessor in this row (ry == 0)
  const std::uint16_t* cost = nullptr;      // width * stride
  const std::uint16_t* prev = nullptr;      // width * block; nullptr: first row of the pass
  const std::uint16_t* prev_min = nullptr;  // width
  std::uint16_t* out = nullptr;             // width * block (pads already INF)
  std::uint16_t* out_min = nullptr;         // width
  std::uint16_t p1 = 0, p2 = 0;
  // Adaptive P2: p2(x) = p2_lut[|grey[x] - grey_prev[x - rx]|] where grey_prev
  // is this row (horizontal) or the predecessor row. nullptr: constant p2.
  const std::uint16_t* p2_lut = nullptr;
  const std::uint8_t* grey = nullptr;
  const std::uint8_t* grey_prev = nullptr;
  // SGM-P: expected disparity step along this direction at each pixel
  // (already dx*rx + dy*ry); nullptr: no prior.
  const float* prior_step = nullptr;
};

// S[x * stride + j] (=, or += when !first) Σ_k L_k[x * block + kPathPad + j],
// saturating, for x in [x_begin, x_end).
struct AccumulateArgs {
  std::uint16_t* sum = nullptr;
  const std::uint16_t* paths[8] = {};
  int num_paths = 0;
  bool first = true;
  int stride = 0, block = 0;
  int x_begin = 0, x_end = 0;
};

// One row of a group of path directions fused with their sum: for each
// pixel x, every direction's L_r(x, ·) is computed from its predecessor (as
// path_row does), and
//   sum_out[x * stride + j] = (sum_in ? sum_in[x * stride + j] : 0) + Σ_r L_r(x, j),
// saturating. Pixels are visited right to left when a direction is the
// horizontal ← (rx < 0, ry == 0), else left to right; so a group must not hold
// both horizontal directions. sum_in may equal sum_out. The rows and minima
// of directions with ry != 0 are outputs for the next row; a horizontal
// direction's out row is scratch (its contents afterwards are unspecified)
// unless AggregateRowArgs::keep_horizontal asks for its values.
constexpr int kMaxGroupDirections = 8;
struct PathDirection {
  int rx = 0, ry = 0;                       // predecessor is (x - rx, y - ry)
  const std::uint16_t* prev = nullptr;      // row y - ry, width * stride; nullptr: none (ry != 0)
  const std::uint16_t* prev_min = nullptr;  // width
  std::uint16_t* out = nullptr;             // this row, width * stride
  std::uint16_t* out_min = nullptr;         // width
  const std::uint8_t* grey_prev = nullptr;  // adaptive P2: grey of row y - ry
  const float* prior_step = nullptr;        // SGM-P step along this direction; nullptr: none
  // Narrow rows (AggregateRowArgs::narrow): used instead of prev / out.
  const std::uint8_t* prev8 = nullptr;
  std::uint8_t* out8 = nullptr;
};
// Path rows here have no pads: pixel x's values start at x * stride, and
// the rows (prev, out) must be 64-byte aligned.
struct AggregateRowArgs {
  int width = 0, stride = 0;
  const std::uint16_t* cost = nullptr;  // width * stride
  const std::uint8_t* cost8 = nullptr;  // narrow only: the costs as bytes, instead of cost
  int num_directions = 0;
  PathDirection directions[kMaxGroupDirections];
  std::uint16_t p1 = 0, p2 = 0;
  const std::uint16_t* p2_lut = nullptr;  // as PathRowArgs; nullptr: constant p2
  const std::uint8_t* grey = nullptr;     // this row, with p2_lut
  const std::uint16_t* sum_in = nullptr;  // nullptr: start from zero
  std::uint16_t* sum_out = nullptr;       // width * stride
  // Non-temporal stores to sum_out (64-byte aligned rows), for a row that
  // is read again only much later.
  bool stream = false;
  // Path rows of 8 bits (prev8 / out8) holding min(L, 255). Exact when
  // every cost lane (pad_cost included) plus p2 stays below 256: since
  // min_k L(p, k) <= max cost, L <= cost + p2, so a valid lane never clips
  // and a clipped pad lane never wins a transition; the sums of the valid
  // lanes equal the 16-bit ones. The same holds with priors, whose
  // transitions cost at most P2 above the minimum too.
  bool narrow = false;
  // The horizontal direction's out row and minima hold its L values
  // afterwards too (scanline proposals read every direction's row);
  // otherwise they are scratch.
  bool keep_horizontal = false;
};

// Right-view winner on one row of S: best_right[xr] = argmin_j
// S(xr + min + j, j) over the lanes that stay in the image (first on ties;
// -1 where there is none). scratch holds RightWtaScratch(width) values.
struct RightWtaArgs {
  const std::uint16_t* sum = nullptr;  // width * stride
  int width = 0, stride = 0, num_disparities = 0, min_disparity = 0;
  std::int16_t* best_right = nullptr;  // width
  std::uint16_t* scratch = nullptr;
};
inline int RightWtaScratch(int width) { return 2 * (width + 2 * kLanes); }

// Winner takes all on one row of S.
struct WtaRowArgs {
  const std::uint16_t* sum = nullptr;  // width * stride
  int width = 0, stride = 0, num_disparities = 0;
  int x_begin = 0, x_end = 0;
  // Outputs per pixel: best lane, best sum, smallest sum outside best±1
  // (kInf when there is none).
  std::int16_t* best = nullptr;
  std::uint16_t* best_sum = nullptr;
  std::uint16_t* second_sum = nullptr;
};

struct KernelTable {
  const char* name;
  void (*census)(const CensusArgs&);
  void (*cost_row)(const CostRowArgs&);
  void (*path_row)(const PathRowArgs&);
  void (*accumulate)(const AccumulateArgs&);
  void (*wta_row)(const WtaRowArgs&);
  void (*right_wta_row)(const RightWtaArgs&);
  void (*aggregate_row)(const AggregateRowArgs&);
  // Whether aggregate_row has a fast narrow path for this stride (the
  // reference does narrow rows too, slowly).
  bool (*narrow_fast)(int stride);
};

const KernelTable& ScalarKernels();
// nullptr when this build has no such kernels.
const KernelTable* Avx2Kernels();
const KernelTable* Avx512Kernels();
bool CpuHasAvx2();
bool CpuHasAvx512();

}  // namespace aeroscan::stereo::internal
