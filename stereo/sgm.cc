#include "stereo/sgm.h"

#include <omp.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "base/error.h"
#include "base/option_check.h"
#include "stereo/forest.h"
#include "stereo/internal/kernels.h"
#include "stereo/internal/postprocess.h"

namespace aeroscan::stereo {
namespace {

using internal::kInf;
using internal::kPathPad;

int CensusBits(CensusWindow w) {
  switch (w) {
    case CensusWindow::k5x5:
      return 24;
    case CensusWindow::k7x7:
      return 48;
    case CensusWindow::k9x7:
      return 62;
  }
  return 62;
}

void WindowSize(CensusWindow w, int* ww, int* wh) {
  switch (w) {
    case CensusWindow::k5x5:
      *ww = 5;
      *wh = 5;
      return;
    case CensusWindow::k7x7:
      *ww = 7;
      *wh = 7;
      return;
    case CensusWindow::k9x7:
      *ww = 9;
      *wh = 7;
      return;
  }
}

int PixelTermMax(const SgmOptions& o) {
  if (o.pixel_cost == PixelCost::kNone) return 0;
  return static_cast<int>(std::lround(o.pixel_cost_weight * o.pixel_cost_truncation));
}

int CostMax(const SgmOptions& o) { return CensusBits(o.census_window) + PixelTermMax(o); }

struct Direction {
  int rx, ry;
};

// Directions of the forward pass (predecessor p - r lies above or to the
// left); the backward pass takes their negatives.
std::vector<Direction> ForwardDirections(int num_paths) {
  if (num_paths == 4) return {{1, 0}, {0, 1}};
  std::vector<Direction> dirs = {{1, 0}, {1, 1}, {0, 1}, {-1, 1}};
  if (num_paths == 16) {
    dirs.push_back({2, 1});
    dirs.push_back({-2, 1});
    dirs.push_back({1, 2});
    dirs.push_back({-1, 2});
  }
  return dirs;
}

const internal::KernelTable& ChooseKernels(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::kScalar:
      return internal::ScalarKernels();
    case KernelIsa::kAvx2:
      if (!internal::CpuHasAvx2() || internal::Avx2Kernels() == nullptr) {
        throw BadInputError(
            "SgmOptions::isa = avx2: this CPU or build has no AVX2; use auto or scalar");
      }
      return *internal::Avx2Kernels();
    case KernelIsa::kAvx512:
      if (!internal::CpuHasAvx512() || internal::Avx512Kernels() == nullptr) {
        throw BadInputError(
            "SgmOptions::isa = avx512: this CPU or build has no AVX-512BW; use auto, avx2 or "
            "scalar");
      }
      return *internal::Avx512Kernels();
    case KernelIsa::kAuto:
      break;
  }
  if (internal::CpuHasAvx512() && internal::Avx512Kernels() != nullptr)
    return *internal::Avx512Kernels();
  if (internal::CpuHasAvx2() && internal::Avx2Kernels() != nullptr) return *internal::Avx2Kernels();
  return internal::ScalarKernels();
}

// Grey versions of an input: at its own depth for the census, and 8-bit for
// the pixel term and adaptive P2. Grey is the rounded mean of the first
// three channels.
void ToGrey(const Image& im, std::vector<std::uint16_t>* grey, std::vector<std::uint8_t>* grey8) {
  const std::size_t n = static_cast<std::size_t>(im.width) * im.height;
  grey->resize(n);
  grey8->resize(n);
  const int c = im.channels;
  const int nc = c == 1 ? 1 : 3;
  std::uint16_t* g = grey->data();
  std::uint8_t* g8 = grey8->data();
  const int w = im.width;
  for (int y = 0; y < im.height; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    if (im.bit_depth == 8) {
      const std::uint8_t* src = im.data8.data() + row * c;
      if (nc == 1) {
        for (int x = 0; x < w; ++x) {
          g[row + x] = src[x];
          g8[row + x] = src[x];
        }
      } else {
        for (int x = 0; x < w; ++x) {
          const std::uint8_t* p = src + static_cast<std::size_t>(x) * c;
          const int v = (p[0] + p[1] + p[2] + 1) / 3;
          g[row + x] = static_cast<std::uint16_t>(v);
          g8[row + x] = static_cast<std::uint8_t>(v);
        }
      }
    } else {
      const std::uint16_t* src = im.data16.data() + row * c;
      for (int x = 0; x < w; ++x) {
        const std::uint16_t* p = src + static_cast<std::size_t>(x) * c;
        int sum = 0;
        for (int k = 0; k < nc; ++k) sum += p[k];
        const int v = (sum + nc / 2) / nc;
        g[row + x] = static_cast<std::uint16_t>(v);
        g8[row + x] = static_cast<std::uint8_t>(v >> 8);
      }
    }
  }
}

// Min / max of the half-sample linear interpolants around each pixel
// (Birchfield & Tomasi 1998).
void HalfSampleRange(const std::vector<std::uint8_t>& g, int w, int h,
                     std::vector<std::uint8_t>* lo, std::vector<std::uint8_t>* hi) {
  lo->resize(g.size());
  hi->resize(g.size());
  std::uint8_t* lo_p = lo->data();
  std::uint8_t* hi_p = hi->data();
  for (int y = 0; y < h; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    const std::uint8_t* r = g.data() + row;
    auto one = [&](int x, int left, int right) {
      const int c = r[x];
      const int a = (c + left + 1) / 2;
      const int b = (c + right + 1) / 2;
      lo_p[row + x] = static_cast<std::uint8_t>(std::min(std::min(a, b), c));
      hi_p[row + x] = static_cast<std::uint8_t>(std::max(std::max(a, b), c));
    };
    one(0, r[0], r[std::min(w - 1, 1)]);
    for (int x = 1; x < w - 1; ++x) one(x, r[x - 1], r[x + 1]);
    if (w > 1) one(w - 1, r[w - 2], r[w - 1]);
  }
}

template <typename T>
struct AlignedBuffer {
  explicit AlignedBuffer(std::size_t n) : size(n) {
    // Large buffers on 2 MB pages where the kernel allows: first-touch page
    // faults on 4 kB pages cost as much as the aggregation itself.
    const std::size_t kHuge = std::size_t{2} << 20;
    const std::size_t align = n * sizeof(T) >= 2 * kHuge ? kHuge : 64;
    const std::size_t bytes = (n * sizeof(T) + align - 1) / align * align;
    ptr = static_cast<T*>(std::aligned_alloc(align, bytes == 0 ? align : bytes));
    if (ptr == nullptr)
      throw std::runtime_error("SGM: out of memory allocating " + std::to_string(bytes) + " bytes");
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (align == kHuge) madvise(ptr, bytes, MADV_HUGEPAGE);
#endif
  }
  ~AlignedBuffer() { std::free(ptr); }
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  T* get() const { return ptr; }
  T* ptr = nullptr;
  std::size_t size = 0;
};

// Runs task(0) ... task(n - 1) on `threads` threads (this one included),
// task i on thread i % threads. Plain threads rather than an OpenMP team:
// they end with their work, where idle OpenMP workers spin, which on a
// machine whose cores share execution units (or are shared with other jobs)
// slows the threads still working (measured: 8-13 % of the matching time).
template <typename Task>
void RunTasks(int n, int threads, const Task& task) {
  threads = std::max(1, std::min(threads, n));
  auto run = [&](int t) {
    for (int i = t; i < n; i += threads) task(i);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);
  for (std::thread& th : pool) th.join();
}

void CheckInputs(const Image& left, const Image& right, const SgmOptions& o) {
  left.Check("left image");
  right.Check("right image");
  if (left.width != right.width || left.height != right.height) {
    throw BadInputError("image sizes differ: left " + std::to_string(left.width) + "x" +
                        std::to_string(left.height) + ", right " + std::to_string(right.width) +
                        "x" + std::to_string(right.height));
  }
  if (left.channels != right.channels || left.bit_depth != right.bit_depth) {
    throw BadInputError("left and right images differ in channels or bit depth");
  }
  if (o.num_disparities > left.width) {
    throw BadInputError("disparity range (" + std::to_string(o.num_disparities) +
                        " disparities) is wider than the image (" + std::to_string(left.width) +
                        " px)");
  }
  if (std::abs(o.min_disparity) >= left.width) {
    throw BadInputError("min_disparity " + std::to_string(o.min_disparity) +
                        " is outside the image width " + std::to_string(left.width));
  }
}

}  // namespace

namespace internal {
// Buffers kept between calls of one SgmMatcher: fresh pages cost a kernel
// page clear each, which at these sizes is a fifth of the run time.
// One thread's sweep: its directions and their O(W·D) row buffers.
struct SweepGroup {
  bool forward = true;
  std::vector<Direction> dirs;
  std::vector<int> path_index;  // each direction's index among ScanlinePathDirections
  std::vector<std::vector<std::unique_ptr<AlignedBuffer<std::uint16_t>>>> rows, mins;
  std::vector<std::vector<std::unique_ptr<AlignedBuffer<std::uint8_t>>>> rows8;
  std::vector<std::vector<float>> prior_step;
  std::unique_ptr<AlignedBuffer<std::uint16_t>> cost, final_sum;
  std::unique_ptr<AlignedBuffer<std::uint8_t>> cost8;  // narrow rows: the costs as bytes
  std::vector<std::int16_t> best, best_right;
  std::vector<std::uint16_t> best_sum, second, scratch;
  std::unique_ptr<AlignedBuffer<std::uint8_t>> cost_scratch;
  std::unique_ptr<MedianScratch> median_scratch;
};

struct SgmWorkspace {
  std::unique_ptr<AlignedBuffer<std::uint16_t>> sum;
  std::vector<std::uint64_t> census_l, census_r;
  std::vector<std::uint16_t> grey_l, grey_r;
  std::vector<std::uint8_t> g8_l, g8_r;
  std::vector<std::uint8_t> lmin, lmax, rmin, rmax;
  std::vector<SweepGroup> groups;
  std::vector<int> groups_key;       // what the groups were made for
  FloatImage raw;                    // finished rows before the median
  std::vector<int> right_disparity;  // right view's winners, for HoleFilling::kOcclusionAware
  // Scanline proposals: every path's winner per pixel, and the k² costs a
  // pixel where they do not fit into the sum's volume.
  std::vector<std::int16_t> winners;
  std::vector<std::uint16_t> proposal_costs;
  std::vector<std::int16_t>
      right_winners;  // kForest: the sum's right-view winners, for the LR check
  SpeckleScratch speckle;
};
}  // namespace internal

namespace {

void CheckPrior(const Image& left, const DisparityGradientPrior* prior) {
  if (prior != nullptr) {
    if (prior->width != left.width || prior->height != left.height ||
        prior->dx.size() != static_cast<std::size_t>(left.width) * left.height ||
        prior->dy.size() != prior->dx.size()) {
      throw BadInputError("disparity gradient prior must be " + std::to_string(left.width) + "x" +
                          std::to_string(left.height) + " with dx and dy per pixel");
    }
    for (std::size_t i = 0; i < prior->dx.size(); ++i) {
      if (!std::isfinite(prior->dx[i]) || !std::isfinite(prior->dy[i])) {
        throw BadInputError("disparity gradient prior is not finite at pixel (" +
                            std::to_string(i % left.width) + ", " + std::to_string(i / left.width) +
                            ")");
      }
    }
  }
}

// The guided weighted median of `disparity` (SgmOptions::guided_median_*).
// choice (nullptr: slant 0 everywhere) gives each pixel's index into
// slants: its window compares disparities along that slope, since on a
// slanted surface it would otherwise see a ramp of ±slant·radius px and,
// weighted by colour, take its value from another row.
void GuidedMedian(const Image& left, const std::vector<std::uint8_t>& grey8, const SgmOptions& o,
                  int threads, const std::vector<float>& slants,
                  const std::vector<std::uint8_t>* choice, FloatImage* disparity) {
  internal::GuidedMedianGuide guide;
  if (left.bit_depth == 8 && left.channels >= 3) {
    guide.pixels = left.data8.data();
    guide.channels = 3;
    guide.pixel_stride = left.channels;
  } else {
    guide.pixels = grey8.data();
  }
  const int w = disparity->width, h = disparity->height;
  const auto slope_at = [h](float slant, int y) { return slant * static_cast<float>(y - h / 2); };
  const FloatImage unfiltered = *disparity;
  std::vector<std::uint8_t> mask;
  for (std::size_t k = 0; k < slants.size(); ++k) {
    const float slant = slants[k];
    if (choice != nullptr) {
      mask.assign(choice->size(), 0);
      bool any = false;
      for (std::size_t i = 0; i < mask.size(); ++i) {
        mask[i] = (*choice)[i] == k ? 1 : 0;
        any = any || mask[i] != 0;
      }
      if (!any) continue;
    }
    // Along the slope: the map with the slope taken out (slant 0: as it is).
    FloatImage levelled;
    if (slant != 0.0f) {
      levelled = unfiltered;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) levelled.at(x, y) -= slope_at(slant, y);
      }
    }
    const FloatImage& src = slant != 0.0f ? levelled : unfiltered;
    const std::uint8_t* centres = choice != nullptr ? mask.data() : nullptr;
    const int blocks = std::min(h, 8 * threads);
    RunTasks(blocks, threads, [&](int b) {
      internal::GuidedMedianScratch scratch;
      internal::GuidedWeightedMedianRows(src, guide, o.guided_median_radius, o.guided_median_sigma,
                                         h * b / blocks, h * (b + 1) / blocks, disparity, &scratch,
                                         centres);
    });
    for (int y = 0; y < h && slant != 0.0f; ++y) {
      for (int x = 0; x < w; ++x) {
        if (centres == nullptr || centres[static_cast<std::size_t>(y) * w + x] != 0)
          disparity->at(x, y) += slope_at(slant, y);
      }
    }
  }
}

// One run of SGM; `slant` (one of SgmOptions::slant_hypotheses, or 0)
// shears the right view's census windows and adds to the prior's dy. The
// workspace keeps the buffers the next run of the same size reuses; the
// run's own state (tables, row locks, the result) lives here.
class SgmRun {
 public:
  SgmRun(const Image& left, const Image& right, const SgmOptions& o,
         const DisparityGradientPrior* prior, float slant, internal::SgmWorkspace* ws,
         FloatImage* energy, const ScanlineProposalSink* sink = nullptr)
      : left_(left),
        right_(right),
        o_(o),
        prior_(prior),
        slant_(slant),
        ws_(ws),
        energy_(energy),
        sink_(sink),
        has_prior_(prior != nullptr || slant != 0.0f),
        k_(ChooseKernels(o.isa)),
        w_(left.width),
        h_(left.height),
        nd_(o.num_disparities),
        stride_(internal::RoundUpLanes(o.num_disparities)),
        threads_(o.threads > 0 ? o.threads : omp_get_max_threads()),
        bt_(o.pixel_cost == PixelCost::kBirchfieldTomasi),
        classify_holes_(o.fill_holes && o.hole_filling == HoleFilling::kOcclusionAware),
        need_right_(o.lr_tolerance >= 0 || classify_holes_) {
    if (o.fusion == Fusion::kForest) {
      forest_sink_ = [this](const ScanlineProposalRow& r) { ForestRow(r); };
      sink_ = &forest_sink_;
    }
  }

  SgmResult Run() {
    const auto t0 = std::chrono::steady_clock::now();
    PrepareViews();
    MakeCostTables();
    PrepareVolumeAndGroups();
    const auto t_prepared = std::chrono::steady_clock::now();
    StartResult();
    RunTasks(ngroups_, std::min(threads_, ngroups_), [&](int g) { Sweep(ws_->groups[g]); });
    if (sink_ != nullptr) {
      PrepareProposalCosts();
      RunTasks(ngroups_, std::min(threads_, ngroups_),
               [&](int g) { ProposalSweep(ws_->groups[g]); });
      // The forest's rows replace the sum's: their medians are taken again.
      if (o_.fusion == Fusion::kForest) {
        for (int y = 0; y < h_; ++y) median_claimed_[y].store(0);
      }
    }
    const auto t_aggregated = std::chrono::steady_clock::now();
    PostProcess();
    FillStats(t0, t_prepared, t_aggregated);
    return std::move(result_);
  }

 private:
  using Clock = std::chrono::steady_clock;

  // Per-view inputs: grey, Birchfield-Tomasi ranges and census codes. The
  // two views are independent, so each is one thread's task: one parallel
  // region and one join, which a busy machine delays least.
  void PrepareViews() {
    internal::SgmWorkspace& ws = *ws_;
    int ww = 9, wh = 7;
    WindowSize(o_.census_window, &ww, &wh);
    ws.census_l.resize(static_cast<std::size_t>(w_) * h_);
    ws.census_r.resize(ws.census_l.size());
    auto prepare_view = [&](int view) {
      const Image& im = view == 0 ? left_ : right_;
      std::vector<std::uint16_t>& grey = view == 0 ? ws.grey_l : ws.grey_r;
      std::vector<std::uint8_t>& g8 = view == 0 ? ws.g8_l : ws.g8_r;
      ToGrey(im, &grey, &g8);
      if (bt_) {
        HalfSampleRange(g8, w_, h_, view == 0 ? &ws.lmin : &ws.rmin,
                        view == 0 ? &ws.lmax : &ws.rmax);
      }
      internal::CensusArgs a;
      a.grey = grey.data();
      a.width = w_;
      a.height = h_;
      a.window_width = ww;
      a.window_height = wh;
      a.row_begin = 0;
      a.row_end = h_;
      a.codes = view == 0 ? ws.census_l.data() : ws.census_r.data();
      if (view == 1 && slant_ != 0.0f) {
        internal::ShearedCensus(a, slant_);
      } else {
        k_.census(a);
      }
    };
    RunTasks(2, std::min(threads_, 2), prepare_view);
  }

  // The pixel term's and the adaptive P2's lookup tables, and the costs of
  // pixels off the image (border) and of padding lanes (pad).
  void MakeCostTables() {
    if (o_.pixel_cost != PixelCost::kNone) {
      pixel_lut_.resize(256);
      for (int i = 0; i < 256; ++i) {
        pixel_lut_[i] = static_cast<std::uint16_t>(
            std::lround(o_.pixel_cost_weight * std::min(i, o_.pixel_cost_truncation)));
      }
    }
    if (o_.p2_alpha > 0) {
      p2_lut_.resize(256);
      for (int i = 0; i < 256; ++i) {
        p2_lut_[i] = static_cast<std::uint16_t>(
            std::max<double>(o_.p1, std::floor(o_.p2 / (1.0 + o_.p2_alpha * i))));
      }
    }
    const int cost_max = CostMax(o_);
    border_cost_ = static_cast<std::uint16_t>(cost_max / 2);
    pad_cost_ = static_cast<std::uint16_t>(cost_max + o_.p2 + 1);
  }

  // The one W×H×D volume, and the sweep groups. The directions are split
  // into groups, each one sweep over the image by one thread: per_pass
  // groups run top to bottom (forward directions) and as many bottom to top
  // (their opposites), all at the same time. Each group computes its own
  // cost rows and adds its paths into the row of S it has reached under
  // that row's lock: the first to arrive writes the row, the others add,
  // and the last sums into a row buffer of its own and finishes the row
  // (winner takes all, checks, subpixel) at once, so S is written once and
  // read once. No barriers: a descheduled thread on a busy machine delays
  // only the rows it holds.
  void PrepareVolumeAndGroups() {
    internal::SgmWorkspace& ws = *ws_;
    const std::size_t volume = static_cast<std::size_t>(w_) * h_ * stride_;
    if (!ws.sum || ws.sum->size < volume) {
      ws.sum.reset();
      ws.sum = std::make_unique<AlignedBuffer<std::uint16_t>>(volume);
    }
    const std::vector<Direction> fdirs = ForwardDirections(o_.num_paths);
    const int ndirs = static_cast<int>(fdirs.size());
    const int per_pass = std::max(1, std::min(ndirs, threads_ / 2));
    ngroups_ = 2 * per_pass;
    // 8-bit path rows where every L fits (see internal::AggregateRowArgs).
    narrow_ = pad_cost_ <= 255 && k_.narrow_fast(stride_);
    const std::vector<int> key = {w_,
                                  stride_,
                                  narrow_ ? 1 : 0,
                                  ngroups_,
                                  o_.num_paths,
                                  has_prior_ ? 1 : 0,
                                  o_.median_filter ? 1 : 0};
    std::vector<internal::SweepGroup>& groups = ws.groups;
    if (ws.groups_key != key) {
      groups.clear();
      groups.resize(ngroups_);
      ws.groups_key = key;
    }
    for (int g = 0; g < ngroups_ && groups[g].dirs.empty(); ++g) {
      internal::SweepGroup& G = groups[g];
      G.forward = g % 2 == 0;
      for (int d = g / 2; d < ndirs; d += per_pass) {
        G.dirs.push_back(G.forward ? fdirs[d] : Direction{-fdirs[d].rx, -fdirs[d].ry});
        G.path_index.push_back(G.forward ? d : ndirs + d);
      }
      AllocateGroup(G);
    }
  }

  void AllocateGroup(internal::SweepGroup& G) const {
    const std::size_t n = static_cast<std::size_t>(w_) * stride_;
    G.rows.resize(G.dirs.size());
    G.rows8.resize(G.dirs.size());
    G.mins.resize(G.dirs.size());
    for (std::size_t d = 0; d < G.dirs.size(); ++d) {
      const int nrows = std::abs(G.dirs[d].ry) + 1;
      for (int r = 0; r < nrows; ++r) {
        if (narrow_) {
          G.rows8[d].push_back(std::make_unique<AlignedBuffer<std::uint8_t>>(n));
        } else {
          G.rows[d].push_back(std::make_unique<AlignedBuffer<std::uint16_t>>(n));
        }
        G.mins[d].push_back(std::make_unique<AlignedBuffer<std::uint16_t>>(w_));
      }
    }
    if (has_prior_) G.prior_step.assign(G.dirs.size(), std::vector<float>(w_));
    G.cost = std::make_unique<AlignedBuffer<std::uint16_t>>(n);
    if (narrow_) G.cost8 = std::make_unique<AlignedBuffer<std::uint8_t>>(n);
    G.final_sum = std::make_unique<AlignedBuffer<std::uint16_t>>(n);
    G.best.resize(w_);
    G.best_right.resize(w_);
    G.best_sum.resize(w_);
    G.second.resize(w_);
    G.scratch.resize(internal::RightWtaScratch(w_));
    G.cost_scratch = std::make_unique<AlignedBuffer<std::uint8_t>>(internal::CostRowScratch(w_));
    if (o_.median_filter) G.median_scratch = std::make_unique<internal::MedianScratch>(w_);
  }

  // The result's images and the rows' flags. With the median filter, rows
  // are finished into `raw` and each row's median is taken by whichever
  // thread finishes the last of its three rows.
  void StartResult() {
    result_.disparity = FloatImage(w_, h_, NAN);
    result_.confidence = FloatImage(w_, h_, 0.0f);
    FloatImage& raw = ws_->raw;
    if (o_.median_filter && (raw.width != w_ || raw.height != h_)) raw = FloatImage(w_, h_, NAN);
    finished_ = o_.median_filter ? &raw : &result_.disparity;
    row_final_.reset(new std::atomic<int>[h_]);
    median_claimed_.reset(new std::atomic<int>[h_]);
    row_lock_.reset(new std::atomic<int>[h_]);
    row_count_.assign(h_, 0);
    for (int y = 0; y < h_; ++y) {
      row_final_[y].store(0, std::memory_order_relaxed);
      median_claimed_[y].store(0, std::memory_order_relaxed);
      row_lock_[y].store(0, std::memory_order_relaxed);
    }
    if (classify_holes_) ws_->right_disparity.resize(static_cast<std::size_t>(w_) * h_);
    if (sink_ != nullptr) {
      ws_->winners.resize(static_cast<std::size_t>(w_) * h_ * o_.num_paths);
    }
    if (o_.fusion == Fusion::kForest) ws_->right_winners.resize(static_cast<std::size_t>(w_) * h_);
  }

  // Sequentially consistent flags: of two threads finishing neighbouring
  // rows at once, at least one sees both final.
  void TryMedian(internal::SweepGroup& G, int r) {
    if (r < 0 || r >= h_) return;
    for (int q = std::max(0, r - 1); q <= std::min(h_ - 1, r + 1); ++q) {
      if (row_final_[q].load() == 0) return;
    }
    if (median_claimed_[r].exchange(1) != 0) return;
    internal::MedianFilterRow(ws_->raw, r, &result_.disparity.at(0, r), *G.median_scratch);
  }

  // Winner takes all, uniqueness, subpixel, left-right check on the final
  // sums s of row y.
  void FinishRow(internal::SweepGroup& G, int y, const std::uint16_t* s) {
    const SgmOptions& o = o_;
    internal::WtaRowArgs wa;
    wa.sum = s;
    wa.width = w_;
    wa.stride = stride_;
    wa.num_disparities = nd_;
    wa.x_begin = 0;
    wa.x_end = w_;
    wa.best = G.best.data();
    wa.best_sum = G.best_sum.data();
    wa.second_sum = G.second.data();
    k_.wta_row(wa);
    if (need_right_) {
      internal::RightWtaArgs ra;
      ra.sum = s;
      ra.width = w_;
      ra.stride = stride_;
      ra.num_disparities = nd_;
      ra.min_disparity = o.min_disparity;
      ra.best_right = G.best_right.data();
      ra.scratch = G.scratch.data();
      k_.right_wta_row(ra);
    }
    if (o.fusion == Fusion::kForest) {
      std::copy(G.best_right.begin(), G.best_right.end(),
                ws_->right_winners.begin() + static_cast<std::ptrdiff_t>(y) * w_);
    }
    if (classify_holes_) {
      int* right = ws_->right_disparity.data() + static_cast<std::size_t>(y) * w_;
      for (int x = 0; x < w_; ++x) {
        right[x] =
            G.best_right[x] < 0 ? internal::kNoRightDisparity : o.min_disparity + G.best_right[x];
      }
    }
    float* disp = &finished_->at(0, y);
    float* conf = &result_.confidence.at(0, y);
    if (energy_ != nullptr) {
      float* e = &energy_->at(0, y);
      for (int x = 0; x < w_; ++x) e[x] = static_cast<float>(G.best_sum[x]);
    }
    for (int x = 0; x < w_; ++x) {
      const int b = G.best[x];
      const std::int64_t bs = G.best_sum[x], ss = G.second[x];
      disp[x] = NAN;  // the buffer may hold an earlier image
      if (o.uniqueness_ratio > 0 && ss * (100 - o.uniqueness_ratio) < bs * 100) continue;
      if (o.lr_tolerance >= 0) {
        const int xr = x - o.min_disparity - b;
        if (xr < 0 || xr >= w_ || std::abs(G.best_right[xr] - b) > o.lr_tolerance) continue;
      }
      float d = static_cast<float>(o.min_disparity + b);
      if (o.subpixel && b > 0 && b < nd_ - 1) {
        const std::uint16_t* sp = s + static_cast<std::size_t>(x) * stride_;
        const int sm = sp[b - 1], s0 = sp[b], sq = sp[b + 1];
        const int denom = sm + sq - 2 * s0;
        if (denom > 0) d += static_cast<float>(sm - sq) / (2.0f * denom);
      }
      disp[x] = d;
      conf[x] = ss > 0 && ss < kInf
                    ? std::clamp(1.0f - static_cast<float>(bs) / static_cast<float>(ss), 0.0f, 1.0f)
                    : 1.0f;
    }
  }

  // Row y's matching costs into the group's cost row.
  void CostRow(internal::SweepGroup& G, std::size_t row) const {
    const internal::SgmWorkspace& ws = *ws_;
    internal::CostRowArgs ca;
    ca.census_left = ws.census_l.data() + row;
    ca.census_right = ws.census_r.data() + row;
    if (!pixel_lut_.empty()) {
      ca.pixel_lut = pixel_lut_.data();
      ca.grey_left = ws.g8_l.data() + row;
      ca.grey_right = ws.g8_r.data() + row;
      if (bt_) {
        ca.birchfield_tomasi = true;
        ca.left_min = ws.lmin.data() + row;
        ca.left_max = ws.lmax.data() + row;
        ca.right_min = ws.rmin.data() + row;
        ca.right_max = ws.rmax.data() + row;
      }
    }
    ca.width = w_;
    ca.x_begin = 0;
    ca.x_end = w_;
    ca.min_disparity = o_.min_disparity;
    ca.num_disparities = nd_;
    ca.stride = stride_;
    ca.border_cost = border_cost_;
    ca.pad_cost = pad_cost_;
    ca.out = G.cost->get();
    if (narrow_) ca.out8 = G.cost8->get();
    ca.scratch = G.cost_scratch->get();
    k_.cost_row(ca);
  }

  // The aggregation of the group's paths at its i-th row (image row y):
  // each direction's previous and current path rows in its ring, and the
  // prior's step along it.
  internal::AggregateRowArgs PathRows(internal::SweepGroup& G, int i, int y,
                                      std::size_t row) const {
    const std::vector<std::uint8_t>& g8_l = ws_->g8_l;
    internal::AggregateRowArgs aa;
    aa.width = w_;
    aa.stride = stride_;
    aa.cost = G.cost->get();
    aa.num_directions = static_cast<int>(G.dirs.size());
    aa.p1 = static_cast<std::uint16_t>(o_.p1);
    aa.p2 = static_cast<std::uint16_t>(o_.p2);
    if (!p2_lut_.empty()) {
      aa.p2_lut = p2_lut_.data();
      aa.grey = g8_l.data() + row;
    }
    aa.narrow = narrow_;
    if (narrow_) aa.cost8 = G.cost8->get();
    for (int d = 0; d < aa.num_directions; ++d) {
      const Direction r = G.dirs[d];
      const int ring = static_cast<int>(G.mins[d].size());
      const int ay = std::abs(r.ry);
      internal::PathDirection& pd = aa.directions[d];
      pd.rx = r.rx;
      pd.ry = r.ry;
      if (ay > 0 && i >= ay) {
        if (narrow_) {
          pd.prev8 = G.rows8[d][(i - ay) % ring]->get();
        } else {
          pd.prev = G.rows[d][(i - ay) % ring]->get();
        }
        pd.prev_min = G.mins[d][(i - ay) % ring]->get();
      }
      if (narrow_) {
        pd.out8 = G.rows8[d][i % ring]->get();
      } else {
        pd.out = G.rows[d][i % ring]->get();
      }
      pd.out_min = G.mins[d][i % ring]->get();
      if (!p2_lut_.empty()) {
        const int yp = std::min(h_ - 1, std::max(0, y - r.ry));
        pd.grey_prev = g8_l.data() + static_cast<std::size_t>(yp) * w_;
      }
      if (has_prior_) {
        float* step = G.prior_step[d].data();
        const float slant_step = slant_ * static_cast<float>(r.ry);
        if (prior_ != nullptr) {
          for (int x = 0; x < w_; ++x)
            step[x] = prior_->dx[row + x] * r.rx + prior_->dy[row + x] * r.ry + slant_step;
        } else {
          std::fill(step, step + w_, slant_step);
        }
        pd.prior_step = step;
      }
    }
    return aa;
  }

  // Row y's lock, which orders the groups' arrivals (and their writes) at it.
  void LockRow(int y) {
    int spins = 0;
    while (row_lock_[y].exchange(1, std::memory_order_acquire) != 0) {
      while (row_lock_[y].load(std::memory_order_relaxed) != 0) {
        if (++spins > 64) std::this_thread::yield();
      }
    }
  }
  void UnlockRow(int y) { row_lock_[y].store(0, std::memory_order_release); }

  // One group's sweep: per row its costs, its paths added into S under the
  // row's lock, and the row finished by the last group to arrive.
  void Sweep(internal::SweepGroup& G) {
    std::uint16_t* const sum = ws_->sum->get();
    for (int i = 0; i < h_; ++i) {
      const int y = G.forward ? i : h_ - 1 - i;
      const std::size_t row = static_cast<std::size_t>(y) * w_;
      CostRow(G, row);
      internal::AggregateRowArgs aa = PathRows(G, i, y, row);
      LockRow(y);
      const int arrived = row_count_[y];
      const bool last = arrived == ngroups_ - 1;
      std::uint16_t* s_row = sum + row * stride_;
      aa.sum_in = arrived == 0 ? nullptr : s_row;
      aa.sum_out = last ? G.final_sum->get() : s_row;
      // Plain stores: on the machines measured, non-temporal stores of the
      // first writer made the sweep slower, not faster.
      aa.stream = false;
      aa.keep_horizontal = sink_ != nullptr;
      k_.aggregate_row(aa);
      if (sink_ != nullptr) RecordWinners(G, i, y);
      row_count_[y] = arrived + 1;
      UnlockRow(y);
      if (last) {
        FinishRow(G, y, G.final_sum->get());
        if (o_.median_filter) {
          row_final_[y].store(1);
          for (int r = y - 1; r <= y + 1; ++r) TryMedian(G, r);
        }
      }
    }
  }

  // Direction d's path costs at the group's i-th row: bytes in narrow rows.
  template <typename T>
  const T* CurrentPathRow(const internal::SweepGroup& G, std::size_t d, int i) const {
    const int ring = static_cast<int>(G.mins[d].size());
    if constexpr (sizeof(T) == 1) {
      return G.rows8[d][i % ring]->get();
    } else {
      return G.rows[d][i % ring]->get();
    }
  }

  // The first lane holding m, the row's minimum (which the kernel gives:
  // pad lanes cost more than any lane of the range, so it lies below nd).
  static std::int16_t FirstLaneOf(const std::uint8_t* v, std::uint16_t m, int nd) {
    const void* at = std::memchr(v, m, static_cast<std::size_t>(nd));
    return static_cast<std::int16_t>(at != nullptr ? static_cast<const std::uint8_t*>(at) - v : 0);
  }
  static std::int16_t FirstLaneOf(const std::uint16_t* v, std::uint16_t m, int nd) {
    int j = 0;
    while (j + 1 < nd && v[j] != m) ++j;
    return static_cast<std::int16_t>(j);
  }

  template <typename T>
  void RecordWinnersOf(const internal::SweepGroup& G, int i, int y) {
    const int k = o_.num_paths;
    std::int16_t* win = ws_->winners.data() + static_cast<std::size_t>(y) * w_ * k;
    for (std::size_t d = 0; d < G.dirs.size(); ++d) {
      const T* L = CurrentPathRow<T>(G, d, i);
      const std::uint16_t* mins = G.mins[d][i % G.mins[d].size()]->get();
      const int p = G.path_index[d];
      for (int x = 0; x < w_; ++x) {
        win[static_cast<std::size_t>(x) * k + p] =
            FirstLaneOf(L + static_cast<std::size_t>(x) * stride_, mins[x], nd_);
      }
    }
  }
  void RecordWinners(const internal::SweepGroup& G, int i, int y) {
    if (narrow_) {
      RecordWinnersOf<std::uint8_t>(G, i, y);
    } else {
      RecordWinnersOf<std::uint16_t>(G, i, y);
    }
  }

  // Where row y's k² costs a pixel go: the sum's row, which the first run
  // has finished with, when they fit into its stride.
  void PrepareProposalCosts() {
    const int k = o_.num_paths;
    if (k * k <= stride_) {
      cost_stride_ = stride_;
      ws_->proposal_costs.clear();
    } else {
      cost_stride_ = k * k;
      ws_->proposal_costs.resize(static_cast<std::size_t>(w_) * h_ * k * k);
    }
  }
  std::uint16_t* ProposalCostRow(int y) const {
    const std::size_t at = static_cast<std::size_t>(y) * w_ * cost_stride_;
    return ws_->proposal_costs.empty() ? ws_->sum->get() + at : ws_->proposal_costs.data() + at;
  }

  template <typename T>
  void RecordCostsOf(const internal::SweepGroup& G, int i, int y) {
    const int k = o_.num_paths;
    const std::int16_t* win = ws_->winners.data() + static_cast<std::size_t>(y) * w_ * k;
    std::uint16_t* costs = ProposalCostRow(y);
    for (std::size_t d = 0; d < G.dirs.size(); ++d) {
      const T* L = CurrentPathRow<T>(G, d, i);
      const int p = G.path_index[d];
      for (int x = 0; x < w_; ++x) {
        const T* l = L + static_cast<std::size_t>(x) * stride_;
        const std::int16_t* wx = win + static_cast<std::size_t>(x) * k;
        std::uint16_t* c = costs + static_cast<std::size_t>(x) * cost_stride_ + p * k;
        for (int j = 0; j < k; ++j) c[j] = l[wx[j]];
      }
    }
  }

  // The second run over the paths: each direction's costs at every path's
  // winner of the first, and the row to the sink once every group has
  // written its part (the last to arrive hands it on).
  void ProposalSweep(internal::SweepGroup& G) {
    for (int i = 0; i < h_; ++i) {
      const int y = G.forward ? i : h_ - 1 - i;
      const std::size_t row = static_cast<std::size_t>(y) * w_;
      CostRow(G, row);
      internal::AggregateRowArgs aa = PathRows(G, i, y, row);
      aa.sum_in = nullptr;
      aa.sum_out = G.final_sum->get();  // the sums are not needed again
      aa.keep_horizontal = true;
      k_.aggregate_row(aa);
      if (narrow_) {
        RecordCostsOf<std::uint8_t>(G, i, y);
      } else {
        RecordCostsOf<std::uint16_t>(G, i, y);
      }
      LockRow(y);
      const int arrived = row_count_[y];
      row_count_[y] = arrived + 1;
      UnlockRow(y);
      if (arrived == 2 * ngroups_ - 1) {
        ScanlineProposalRow r;
        r.y = y;
        r.width = w_;
        r.height = h_;
        r.num_paths = o_.num_paths;
        r.min_disparity = o_.min_disparity;
        r.winners = ws_->winners.data() + row * o_.num_paths;
        r.costs = ProposalCostRow(y);
        r.cost_stride = cost_stride_;
        (*sink_)(r);
      }
    }
  }

  // kForest: the forest's choice per pixel of row r, checked left-right
  // against the sum's right-view winners, into the row the sum's result
  // went to.
  void ForestRow(const ScanlineProposalRow& r) {
    const SgmForest& forest = *o_.forest;
    const int k = r.num_paths;
    std::vector<float> features(ForestFeatureCount(k));
    std::vector<float> probability(k);
    float* disp = &finished_->at(0, r.y);
    float* conf = &result_.confidence.at(0, r.y);
    const std::int16_t* right = ws_->right_winners.data() + static_cast<std::size_t>(r.y) * w_;
    const float min_confidence = static_cast<float>(o_.forest_min_confidence);
    for (int x = 0; x < w_; ++x) {
      // Where every path proposes the same disparity there is nothing to
      // choose: it is taken with confidence 1, and the forest is not asked.
      const std::int16_t* win = r.winners + static_cast<std::size_t>(x) * k;
      const bool unanimous =
          std::all_of(win + 1, win + k, [&](std::int16_t v) { return v == win[0]; });
      float confidence = 1;
      int lane = win[0];
      float d = static_cast<float>(o_.min_disparity + lane);
      if (!unanimous) {
        // Each distinct proposal once; equal ones share its probability.
        const PixelProposals pixel(r, x);
        for (int i = 0; i < k; ++i) {
          const int first = static_cast<int>(std::find(win, win + i, win[i]) - win);
          if (first < i) {
            probability[i] = probability[first];
            continue;
          }
          pixel.Features(win[i], features.data());
          probability[i] = forest.Probability(features.data());
        }
        d = FuseProposals(r, x, probability.data(), &confidence, &lane);
      }
      disp[x] = NAN;
      conf[x] = 0;
      if (o_.lr_tolerance >= 0) {
        const int xr = x - o_.min_disparity - lane;
        if (xr < 0 || xr >= w_ || std::abs(right[xr] - lane) > o_.lr_tolerance) continue;
      }
      if (confidence < min_confidence) continue;
      disp[x] = d;
      conf[x] = confidence;
    }
  }

  // Medians of rows no thread claimed, speckles, hole filling, and the
  // guided median.
  void PostProcess() {
    SgmResult& result = result_;
    if (o_.median_filter) {
      for (int y = 0; y < h_; ++y) {  // none is left, unless a row never finished
        if (median_claimed_[y].load() == 0) {
          internal::MedianFilterRow(ws_->raw, y, &result.disparity.at(0, y),
                                    *ws_->groups[0].median_scratch);
        }
      }
    }
    internal::FilterSpeckles(result.disparity, o_.speckle_size, o_.speckle_range, &ws_->speckle);
    for (std::size_t i = 0; i < result.disparity.data.size(); ++i) {
      if (std::isnan(result.disparity.data[i])) result.confidence.data[i] = 0.0f;
    }
    if (classify_holes_) {
      internal::FillHolesByClass(result.disparity, internal::OccludedInvalidPixels(
                                                       result.disparity, ws_->right_disparity));
    }
    // Also what the classes leave: pixels that no direction reaches.
    if (o_.fill_holes) internal::FillHolesScanline(result.disparity);
    // Under slant hypotheses the median follows the fusion (Run).
    if (o_.guided_median_radius > 0 && o_.slant_hypotheses.empty()) {
      GuidedMedian(left_, ws_->g8_l, o_, threads_, {0.0f}, nullptr, &result.disparity);
    }
  }

  void FillStats(Clock::time_point t0, Clock::time_point t_prepared,
                 Clock::time_point t_aggregated) {
    std::size_t valid = 0;
    for (float v : result_.disparity.data) valid += std::isfinite(v) ? 1 : 0;
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    SgmStats& stats = result_.stats;
    stats.seconds = seconds;
    stats.mde_per_second = static_cast<double>(w_) * h_ * nd_ / std::max(seconds, 1e-9) / 1e6;
    stats.valid_fraction = static_cast<double>(valid) / (static_cast<double>(w_) * h_);
    stats.volume_bytes = static_cast<std::int64_t>(w_) * h_ * stride_ * 2;
    stats.isa = k_.name;
    stats.prepare_seconds = std::chrono::duration<double>(t_prepared - t0).count();
    stats.aggregate_seconds = std::chrono::duration<double>(t_aggregated - t_prepared).count();
    stats.postprocess_seconds = seconds - stats.prepare_seconds - stats.aggregate_seconds;
    stats.threads = threads_;
  }

  const Image& left_;
  const Image& right_;
  const SgmOptions& o_;
  const DisparityGradientPrior* prior_;
  const float slant_;
  internal::SgmWorkspace* ws_;
  FloatImage* energy_;
  const ScanlineProposalSink* sink_;
  ScanlineProposalSink forest_sink_;
  int cost_stride_ = 0;
  const bool has_prior_;
  const internal::KernelTable& k_;
  const int w_, h_, nd_, stride_, threads_;
  const bool bt_, classify_holes_, need_right_;
  std::vector<std::uint16_t> pixel_lut_, p2_lut_;
  std::uint16_t border_cost_ = 0, pad_cost_ = 0;
  int ngroups_ = 0;
  bool narrow_ = false;
  SgmResult result_;
  FloatImage* finished_ = nullptr;  // where rows are finished: result_ or the median's input
  std::unique_ptr<std::atomic<int>[]> row_final_, median_claimed_, row_lock_;
  std::vector<int> row_count_;
};

SgmResult RunOnce(const Image& left, const Image& right, const SgmOptions& o,
                  const DisparityGradientPrior* prior, float slant, internal::SgmWorkspace* ws,
                  FloatImage* energy = nullptr) {
  return SgmRun(left, right, o, prior, slant, ws, energy).Run();
}

// Mean of v over the (2r+1)² square around every pixel (clipped at the
// borders), from a summed-area table.
std::vector<float> BoxMean(const FloatImage& v, int r) {
  const int w = v.width, h = v.height;
  std::vector<double> sat(static_cast<std::size_t>(w + 1) * (h + 1), 0.0);
  for (int y = 0; y < h; ++y) {
    double run = 0;
    for (int x = 0; x < w; ++x) {
      run += v.at(x, y);
      sat[static_cast<std::size_t>(y + 1) * (w + 1) + x + 1] =
          sat[static_cast<std::size_t>(y) * (w + 1) + x + 1] + run;
    }
  }
  std::vector<float> mean(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
    for (int x = 0; x < w; ++x) {
      const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
      const auto at = [&](int xx, int yy) {
        return sat[static_cast<std::size_t>(yy) * (w + 1) + xx];
      };
      const double s = at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
      mean[static_cast<std::size_t>(y) * w + x] =
          static_cast<float>(s / ((x1 - x0) * static_cast<double>(y1 - y0)));
    }
  }
  return mean;
}

SgmResult Run(const Image& left, const Image& right, const SgmOptions& o,
              const DisparityGradientPrior* prior, internal::SgmWorkspace* ws) {
  const auto t0 = std::chrono::steady_clock::now();
  o.Check();
  CheckInputs(left, right, o);
  CheckPrior(left, prior);
  if (o.slant_hypotheses.empty()) return RunOnce(left, right, o, prior, 0.0f, ws);

  // One run per hypothesis; per pixel the run whose winners have the lowest
  // energy (the sum of the path costs, matching cost and smoothness
  // penalties under that run's slope) over a neighbourhood wins. A single
  // pixel's is too noisy to choose by; a neighbourhood's tells which slope
  // explains the surface there.
  SgmResult fused;
  std::vector<float> best_score;
  std::vector<std::uint8_t> choice;
  FloatImage energy(left.width, left.height, 0.0f);  // every pixel written by each run
  for (std::size_t k = 0; k < o.slant_hypotheses.size(); ++k) {
    const float slant = o.slant_hypotheses[k];
    SgmResult run = RunOnce(left, right, o, prior, slant, ws, &energy);
    // Lower is better: the neighbourhood's mean energy, a slanted run's
    // raised by the margin.
    std::vector<float> score = BoxMean(energy, o.slant_selection_radius);
    if (slant != 0.0f) {
      const float raise = 1.0f + static_cast<float>(o.slant_selection_margin);
      for (float& v : score) v *= raise;
    }
    if (best_score.empty()) {
      fused = std::move(run);
      best_score = score;
      choice.assign(score.size(), 0);
      continue;
    }
    for (std::size_t i = 0; i < score.size(); ++i) {
      const bool valid = std::isfinite(run.disparity.data[i]);
      const bool fused_valid = std::isfinite(fused.disparity.data[i]);
      if (valid && (!fused_valid || score[i] < best_score[i])) {
        fused.disparity.data[i] = run.disparity.data[i];
        fused.confidence.data[i] = run.confidence.data[i];
        best_score[i] = score[i];
        choice[i] = static_cast<std::uint8_t>(k);
      }
    }
    fused.stats.prepare_seconds += run.stats.prepare_seconds;
    fused.stats.aggregate_seconds += run.stats.aggregate_seconds;
  }
  if (o.guided_median_radius > 0) {
    const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
    GuidedMedian(left, ws->g8_l, o, threads, o.slant_hypotheses, &choice, &fused.disparity);
  }
  std::size_t valid = 0;
  for (float v : fused.disparity.data) valid += std::isfinite(v) ? 1 : 0;
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double w = left.width, h = left.height;
  fused.stats.seconds = seconds;
  fused.stats.mde_per_second = w * h * o.num_disparities / std::max(seconds, 1e-9) / 1e6;
  fused.stats.valid_fraction = static_cast<double>(valid) / (w * h);
  fused.stats.postprocess_seconds =
      seconds - fused.stats.prepare_seconds - fused.stats.aggregate_seconds;
  return fused;
}

}  // namespace

void SgmOptions::Check() const {
  const OptionCheck check("SgmOptions");
  if (num_disparities < 1 || num_disparities > 512) {
    check.Fail("num_disparities", num_disparities, "1 <= num_disparities <= 512");
  }
  if (std::abs(min_disparity) > 100000)
    check.Fail("min_disparity", min_disparity, "|min_disparity| <= 100000");
  if (!(pixel_cost_weight >= 0 && pixel_cost_weight <= 8)) {
    check.Fail("pixel_cost_weight", pixel_cost_weight, "0 <= pixel_cost_weight <= 8");
  }
  if (pixel_cost_truncation < 1 || pixel_cost_truncation > 255) {
    check.Fail("pixel_cost_truncation", pixel_cost_truncation, "1 <= pixel_cost_truncation <= 255");
  }
  if (p1 < 1) check.Fail("p1", p1, "p1 >= 1");
  if (p2 < p1) check.Fail("p2", p2, fmt::format("must be >= p1 ({})", p1));
  if (!(p2_alpha >= 0 && p2_alpha <= 10)) check.Fail("p2_alpha", p2_alpha, "0 <= p2_alpha <= 10");
  if (num_paths != 4 && num_paths != 8 && num_paths != 16) {
    check.Fail("num_paths", num_paths, "num_paths is 4, 8 or 16");
  }
  const long long worst = static_cast<long long>(num_paths) * (CostMax(*this) + p2 + 1);
  if (worst >= 0xFFFF) {
    check.Fail("p2", p2,
               fmt::format("num_paths * (max matching cost {} + p2 + 1) < 65535 (16-bit sums)",
                           CostMax(*this)));
  }
  if (uniqueness_ratio < 0 || uniqueness_ratio >= 100) {
    check.Fail("uniqueness_ratio", uniqueness_ratio, "0 <= uniqueness_ratio < 100");
  }
  if (lr_tolerance < -1) check.Fail("lr_tolerance", lr_tolerance, "lr_tolerance >= -1");
  if (speckle_size < 0) check.Fail("speckle_size", speckle_size, "speckle_size >= 0");
  if (!(speckle_range >= 0)) check.Fail("speckle_range", speckle_range, "speckle_range >= 0");
  if (threads > 1024) check.Fail("threads", threads, "threads <= 1024");
  if (guided_median_radius < 0 || guided_median_radius > 15) {
    check.Fail("guided_median_radius", guided_median_radius, "0 <= guided_median_radius <= 15");
  }
  if (!(guided_median_sigma > 0 && guided_median_sigma <= 255)) {
    check.Fail("guided_median_sigma", guided_median_sigma, "0 < guided_median_sigma <= 255");
  }
  if (slant_hypotheses.size() > 8) {
    check.Fail("slant_hypotheses", fmt::format("{} values", slant_hypotheses.size()),
               "at most 8 slant hypotheses");
  }
  for (const float b : slant_hypotheses) {
    if (!(b >= -2.0f && b <= 2.0f)) {
      check.Fail("slant_hypotheses", b, "every slant in [-2, 2] px per row");
    }
  }
  if (slant_selection_radius < 0 || slant_selection_radius > 50) {
    check.Fail("slant_selection_radius", slant_selection_radius,
               "0 <= slant_selection_radius <= 50");
  }
  if (!(slant_selection_margin >= 0 && slant_selection_margin <= 1)) {
    check.Fail("slant_selection_margin", slant_selection_margin,
               "0 <= slant_selection_margin <= 1");
  }
  if (!(forest_min_confidence >= 0 && forest_min_confidence <= 1)) {
    check.Fail("forest_min_confidence", forest_min_confidence, "0 <= forest_min_confidence <= 1");
  }
  if (fusion == Fusion::kForest) {
    if (forest == nullptr) check.Fail("forest", "none", "kForest fusion needs a trained forest");
    if (forest->num_paths() != num_paths) {
      check.Fail("forest", std::to_string(forest->num_paths()) + " paths",
                 "must be trained for num_paths (" + std::to_string(num_paths) + ")");
    }
    if (!slant_hypotheses.empty()) {
      check.Fail("slant_hypotheses", slant_hypotheses.size(),
                 "must be empty with kForest fusion (one run)");
    }
  }
}

SgmOptions SgmOptions::Accurate() {
  SgmOptions o;
  // Large P1: with the guided median repairing depth edges afterwards,
  // stronger smoothing of small steps wins on every shared pair.
  o.p1 = 32;
  o.p2 = 80;
  o.p2_alpha = 0.05;
  // The fill and the guided median do better than the test's holes.
  o.uniqueness_ratio = 0;
  o.fill_holes = true;
  o.guided_median_radius = 8;
  o.guided_median_sigma = 10;
  o.slant_hypotheses = {-0.9f, -0.45f, 0.0f, 0.45f, 0.9f};
  o.slant_selection_radius = 15;
  o.slant_selection_margin = 0.04;
  return o;
}

SgmMatcher::SgmMatcher(const SgmOptions& options)
    : options_(options), workspace_(std::make_unique<internal::SgmWorkspace>()) {
  options_.Check();
}

SgmMatcher::~SgmMatcher() = default;

void SgmMatcher::set_options(const SgmOptions& options) {
  options.Check();
  options_ = options;
}

SgmResult SgmMatcher::Compute(const Image& left, const Image& right) {
  return Run(left, right, options_, nullptr, workspace_.get());
}

SgmResult SgmMatcher::Compute(const Image& left, const Image& right,
                              const DisparityGradientPrior& prior) {
  return Run(left, right, options_, &prior, workspace_.get());
}

SgmResult ComputeDisparity(const Image& left, const Image& right, const SgmOptions& options) {
  internal::SgmWorkspace ws;
  return Run(left, right, options, nullptr, &ws);
}

SgmResult ComputeDisparity(const Image& left, const Image& right, const SgmOptions& options,
                           const DisparityGradientPrior& prior) {
  internal::SgmWorkspace ws;
  return Run(left, right, options, &prior, &ws);
}

std::vector<std::pair<int, int>> ScanlinePathDirections(int num_paths) {
  const std::vector<Direction> forward = ForwardDirections(num_paths);
  std::vector<std::pair<int, int>> paths;
  for (const Direction& d : forward) paths.emplace_back(d.rx, d.ry);
  for (const Direction& d : forward) paths.emplace_back(-d.rx, -d.ry);
  return paths;
}

SgmResult ComputeDisparityWithProposals(const Image& left, const Image& right,
                                        const SgmOptions& options,
                                        const ScanlineProposalSink& sink) {
  options.Check();
  CheckInputs(left, right, options);
  if (!options.slant_hypotheses.empty()) {
    throw BadInputError(
        "scanline proposals come from one SGM run: SgmOptions::slant_hypotheses must be empty");
  }
  SgmOptions sum = options;  // the proposals of the sum's run, whatever the fusion
  sum.fusion = Fusion::kSum;
  internal::SgmWorkspace ws;
  return SgmRun(left, right, sum, nullptr, 0.0f, &ws, nullptr, &sink).Run();
}

std::string BestKernelIsa() { return ChooseKernels(KernelIsa::kAuto).name; }

}  // namespace aeroscan::stereo
