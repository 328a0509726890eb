// Every SIMD kernel equals its scalar reference on random input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "stereo/internal/kernels.h"
#include "stereo/internal/postprocess.h"

namespace aeroscan::stereo::internal {
namespace {

std::vector<const KernelTable*> FastTables() {
  std::vector<const KernelTable*> tables;
  if (CpuHasAvx2() && Avx2Kernels() != nullptr) tables.push_back(Avx2Kernels());
  if (CpuHasAvx512() && Avx512Kernels() != nullptr) tables.push_back(Avx512Kernels());
  return tables;
}

#define SKIP_WITHOUT_SIMD() \
  if (FastTables().empty()) GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512"

TEST(Kernels, CensusEqualsReferenceForEveryWindow) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(1);
  const int w = 53, h = 17;
  std::vector<std::uint16_t> grey(w * h);
  for (auto& g : grey) g = static_cast<std::uint16_t>(rng() % 40);  // many ties
  const int windows[3][2] = {{5, 5}, {7, 7}, {9, 7}};
  for (const auto& win : windows) {
    CensusArgs a;
    a.grey = grey.data();
    a.width = w;
    a.height = h;
    a.window_width = win[0];
    a.window_height = win[1];
    a.row_begin = 0;
    a.row_end = h;
    std::vector<std::uint64_t> ref(w * h), fast(w * h);
    a.codes = ref.data();
    ScalarKernels().census(a);
    for (const KernelTable* t : FastTables()) {
      a.codes = fast.data();
      t->census(a);
      EXPECT_EQ(ref, fast) << t->name << " window " << win[0] << "x" << win[1];
    }
  }
}

// The sheared census: slant 0 is the plain census; an integer slant is the
// plain census of the image with row y moved by slant * y; a fractional
// one matches a direct evaluation of its definition (neighbour (dx, dy)
// interpolated at x + dx - slant * dy, borders replicated).
TEST(Kernels, ShearedCensusFollowsItsDefinition) {
  std::mt19937 rng(2);
  const int w = 61, h = 19;
  std::vector<std::uint16_t> grey(w * h);
  for (auto& g : grey) g = static_cast<std::uint16_t>(rng() % 300);
  CensusArgs a;
  a.width = w;
  a.height = h;
  a.row_begin = 0;
  a.row_end = h;
  std::vector<std::uint64_t> plain(w * h), sheared(w * h);
  for (const auto& win : {std::pair{5, 5}, std::pair{7, 7}, std::pair{9, 7}}) {
    a.window_width = win.first;
    a.window_height = win.second;
    a.grey = grey.data();
    a.codes = plain.data();
    ScalarKernels().census(a);
    a.codes = sheared.data();
    ShearedCensus(a, 0.0f);
    EXPECT_EQ(plain, sheared) << "slant 0, window " << win.first << "x" << win.second;

    for (const int slant : {1, -2}) {
      std::vector<std::uint16_t> moved(w * h);
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          moved[y * w + x] = grey[y * w + std::clamp(x - slant * y, 0, w - 1)];
        }
      }
      a.grey = moved.data();
      a.codes = plain.data();
      ScalarKernels().census(a);
      a.grey = grey.data();
      a.codes = sheared.data();
      ShearedCensus(a, static_cast<float>(slant));
      // Away from the columns where the moved image replicates its border.
      const int rw = win.first / 2, rh = win.second / 2;
      for (int y = rh; y < h - rh; ++y) {
        for (int x = 2 * h + rw; x < w - 2 * h - rw; ++x) {
          ASSERT_EQ(sheared[y * w + x], plain[y * w + x - slant * y])
              << "slant " << slant << " at (" << x << ", " << y << ")";
        }
      }
    }

    const float slant = 0.35f;
    ShearedCensus(a, slant);
    const int rw = win.first / 2, rh = win.second / 2;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const double c = grey[y * w + x];
        std::uint64_t code = 0;
        int bit = 0;
        for (int dy = -rh; dy <= rh; ++dy) {
          const int sy = std::clamp(y + dy, 0, h - 1);
          for (int dx = -rw; dx <= rw; ++dx) {
            if (dx == 0 && dy == 0) continue;
            const double at = x + dx - static_cast<double>(slant) * dy;
            const int x0 = static_cast<int>(std::floor(at));
            const double t = std::round((at - x0) * 256) / 256;  // the kernel's 1/256 steps
            const double v = (1 - t) * grey[sy * w + std::clamp(x0, 0, w - 1)] +
                             t * grey[sy * w + std::clamp(x0 + 1, 0, w - 1)];
            if (v < c) code |= std::uint64_t{1} << bit;
            ++bit;
          }
        }
        ASSERT_EQ(sheared[y * w + x], code) << "slant 0.35 at (" << x << ", " << y << ")";
      }
    }
  }
}

// One row of random census codes and grey values (with Birchfield-Tomasi's
// min / max) for the cost-row tests, and their arguments.
struct CostRowInputs {
  CostRowInputs(int width, std::uint64_t seed) : w(width) {
    std::mt19937_64 rng(seed);
    cl.resize(w), cr.resize(w), gl.resize(w), gr.resize(w);
    lmin.resize(w), lmax.resize(w), rmin.resize(w), rmax.resize(w);
    for (int x = 0; x < w; ++x) {
      cl[x] = rng() & ((std::uint64_t{1} << 62) - 1);
      cr[x] = rng() & ((std::uint64_t{1} << 62) - 1);
      gl[x] = rng() % 256;
      gr[x] = rng() % 256;
      lmin[x] = gl[x] / 2;
      lmax[x] = std::min(255, gl[x] + 7);
      rmin[x] = gr[x] / 2;
      rmax[x] = std::min(255, gr[x] + 3);
    }
  }
  // lut nullptr: census only; bt: Birchfield-Tomasi, else AD.
  CostRowArgs Args(const std::vector<std::uint16_t>* lut, bool bt, int min_d, int nd, int stride,
                   std::uint16_t border_cost, std::uint16_t pad_cost) const {
    CostRowArgs a;
    a.census_left = cl.data();
    a.census_right = cr.data();
    if (lut != nullptr) {
      a.pixel_lut = lut->data();
      a.grey_left = gl.data();
      a.grey_right = gr.data();
      a.birchfield_tomasi = bt;
      a.left_min = lmin.data();
      a.left_max = lmax.data();
      a.right_min = rmin.data();
      a.right_max = rmax.data();
    }
    a.width = w;
    a.x_begin = 0;
    a.x_end = w;
    a.min_disparity = min_d;
    a.num_disparities = nd;
    a.stride = stride;
    a.border_cost = border_cost;
    a.pad_cost = pad_cost;
    return a;
  }
  int w;
  std::vector<std::uint64_t> cl, cr;
  std::vector<std::uint8_t> gl, gr, lmin, lmax, rmin, rmax;
};

TEST(Kernels, CostRowEqualsReferenceWithAndWithoutPixelTerm) {
  SKIP_WITHOUT_SIMD();
  const CostRowInputs in(77, 2);
  std::vector<std::uint16_t> lut(256);
  for (int i = 0; i < 256; ++i) lut[i] = static_cast<std::uint16_t>(std::min(i, 20) / 2);
  for (int mode = 0; mode < 3; ++mode) {
    for (int min_d : {-60, -5, 0, 3, 50}) {
      for (int nd : {1, 13, 40, 64}) {
        const int stride = RoundUpLanes(nd);
        CostRowArgs a = in.Args(mode > 0 ? &lut : nullptr, mode == 2, min_d, nd, stride, 31, 500);
        std::vector<std::uint16_t> ref(in.w * stride), fast(in.w * stride, 7);
        a.out = ref.data();
        ScalarKernels().cost_row(a);
        for (const KernelTable* t : FastTables()) {
          a.out = fast.data();
          t->cost_row(a);
          EXPECT_EQ(ref, fast) << t->name << " mode " << mode << " min " << min_d << " nd " << nd;
        }
      }
    }
  }
}

// One path row in every direction kind, with and without adaptive P2 and
// prior, from random previous rows.
TEST(Kernels, PathRowEqualsReferenceInEveryDirection) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(3);
  const int w = 41;
  for (int nd : {5, 32, 70}) {
    const int stride = RoundUpLanes(nd), block = stride + 2 * kPathPad;
    std::vector<std::uint16_t> cost(w * stride), prev(w * block, kInf), prev_min(w);
    for (int x = 0; x < w; ++x) {
      std::uint16_t m = kInf;
      for (int j = 0; j < stride; ++j) {
        cost[x * stride + j] = j < nd ? rng() % 63 : 200;
        const std::uint16_t v = j < nd ? 10 + rng() % 150 : 300 + rng() % 10;
        prev[x * block + kPathPad + j] = v;
        m = std::min(m, v);
      }
      prev_min[x] = m;
    }
    std::vector<std::uint8_t> grey(w), grey_prev(w);
    for (int x = 0; x < w; ++x) {
      grey[x] = rng() % 256;
      grey_prev[x] = rng() % 256;
    }
    std::vector<std::uint16_t> lut(256);
    for (int i = 0; i < 256; ++i) lut[i] = static_cast<std::uint16_t>(std::max(7, 90 - i));
    std::vector<float> step(w);
    for (int x = 0; x < w; ++x) step[x] = std::uniform_real_distribution<float>(-8, 8)(rng);
    for (int rx : {-2, -1, 0, 1, 2}) {
      for (bool horizontal : {false, true}) {
        if (horizontal && (rx == 0 || std::abs(rx) == 2)) continue;
        for (int variant = 0; variant < 4; ++variant) {
          PathRowArgs a;
          a.width = w;
          a.stride = stride;
          a.block = block;
          a.rx = rx;
          a.horizontal = horizontal;
          a.cost = cost.data();
          a.prev = horizontal ? nullptr : prev.data();
          a.prev_min = horizontal ? nullptr : prev_min.data();
          a.p1 = 7;
          a.p2 = 90;
          if (variant & 1) {
            a.p2_lut = lut.data();
            a.grey = grey.data();
            a.grey_prev = horizontal ? grey.data() : grey_prev.data();
          }
          if (variant & 2) a.prior_step = step.data();
          std::vector<std::uint16_t> ref(w * block, kInf), fast(w * block, kInf), ref_min(w),
              fast_min(w);
          a.out = ref.data();
          a.out_min = ref_min.data();
          ScalarKernels().path_row(a);
          for (const KernelTable* t : FastTables()) {
            std::fill(fast.begin(), fast.end(), kInf);
            a.out = fast.data();
            a.out_min = fast_min.data();
            t->path_row(a);
            EXPECT_EQ(ref, fast) << t->name << " nd " << nd << " rx " << rx << " variant "
                                 << variant;
            EXPECT_EQ(ref_min, fast_min) << t->name;
          }
        }
      }
    }
  }
}

TEST(Kernels, AccumulateEqualsReference) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(4);
  const int w = 19, stride = 64, block = stride + 2 * kPathPad;
  std::vector<std::vector<std::uint16_t>> paths(8, std::vector<std::uint16_t>(w * block));
  for (auto& p : paths) {
    for (auto& v : p) v = rng() % 9000;  // sums saturate sometimes
  }
  std::vector<std::uint16_t> start(w * stride);
  for (auto& v : start) v = rng() % 30000;
  for (bool first : {true, false}) {
    AccumulateArgs a;
    for (int k = 0; k < 8; ++k) a.paths[k] = paths[k].data();
    a.num_paths = 8;
    a.first = first;
    a.stride = stride;
    a.block = block;
    a.x_begin = 2;
    a.x_end = w;
    std::vector<std::uint16_t> ref = start, fast = start;
    a.sum = ref.data();
    ScalarKernels().accumulate(a);
    for (const KernelTable* t : FastTables()) {
      std::copy(start.begin(), start.end(), fast.begin());
      a.sum = fast.data();
      t->accumulate(a);
      EXPECT_EQ(ref, fast) << t->name;
    }
  }
}

TEST(Kernels, WinnerTakesAllEqualsReference) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(5);
  const int w = 50;
  for (int nd : {2, 4, 17, 32, 45, 96}) {
    const int stride = RoundUpLanes(nd);
    std::vector<std::uint16_t> sum(w * stride);
    for (int x = 0; x < w; ++x) {
      for (int j = 0; j < stride; ++j) sum[x * stride + j] = j < nd ? 100 + rng() % 40 : 60000;
    }
    WtaRowArgs a;
    a.sum = sum.data();
    a.width = w;
    a.stride = stride;
    a.num_disparities = nd;
    a.x_begin = 0;
    a.x_end = w;
    std::vector<std::int16_t> rb(w), fb(w);
    std::vector<std::uint16_t> rs(w), fs(w), r2(w), f2(w);
    a.best = rb.data();
    a.best_sum = rs.data();
    a.second_sum = r2.data();
    ScalarKernels().wta_row(a);
    for (const KernelTable* t : FastTables()) {
      a.best = fb.data();
      a.best_sum = fs.data();
      a.second_sum = f2.data();
      t->wta_row(a);
      EXPECT_EQ(rb, fb) << t->name << " nd " << nd;
      EXPECT_EQ(rs, fs) << t->name;
      EXPECT_EQ(r2, f2) << t->name;
    }
  }
}

// Random sums with many ties; every disparity offset.
TEST(Kernels, RightWinnerEqualsReference) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(6);
  const int w = 83;
  for (int nd : {1, 3, 16, 17, 40, 64, 83}) {
    for (int min_d : {-7, 0, 5}) {
      const int stride = RoundUpLanes(nd);
      std::vector<std::uint16_t> sum(w * stride);
      for (auto& v : sum) v = static_cast<std::uint16_t>(rng() % 6 == 0 ? 0xFFFF : rng() % 20);
      RightWtaArgs a;
      a.sum = sum.data();
      a.width = w;
      a.stride = stride;
      a.num_disparities = nd;
      a.min_disparity = min_d;
      std::vector<std::uint16_t> scratch(RightWtaScratch(w));
      a.scratch = scratch.data();
      std::vector<std::int16_t> ref(w), fast(w);
      a.best_right = ref.data();
      ScalarKernels().right_wta_row(a);
      for (const KernelTable* t : FastTables()) {
        std::fill(fast.begin(), fast.end(), 99);
        a.best_right = fast.data();
        t->right_wta_row(a);
        EXPECT_EQ(ref, fast) << t->name << " nd " << nd << " min " << min_d;
      }
    }
  }
}

// A 64-byte aligned row of n values (path rows of aggregate_row).
struct AlignedRow {
  explicit AlignedRow(std::size_t n, std::uint16_t fill = 0) : data(n + 32, fill), size(n) {
    ptr = data.data();
    while (reinterpret_cast<std::uintptr_t>(ptr) % 64 != 0) ++ptr;
  }
  AlignedRow(const AlignedRow& o) : AlignedRow(o.size) { std::copy(o.begin(), o.end(), ptr); }
  std::uint16_t* begin() const { return ptr; }
  std::uint16_t* end() const { return ptr + size; }
  std::vector<std::uint16_t> vec() const { return std::vector<std::uint16_t>(begin(), end()); }
  std::vector<std::uint16_t> data;
  std::size_t size;
  std::uint16_t* ptr;
};

// Random inputs of one fused aggregation row.
struct AggregateCase {
  int w = 0, nd = 0, stride = 0, block = 0;
  std::vector<std::uint16_t> cost, sum_in;
  std::vector<AlignedRow> prev;
  std::vector<std::vector<std::uint16_t>> prev_min;
  std::vector<std::uint8_t> grey, grey_prev;
  std::vector<std::uint16_t> lut;
  std::vector<float> step;
  AggregateCase(int width, int ndisp, std::mt19937& rng) : w(width), nd(ndisp) {
    stride = RoundUpLanes(nd);
    block = stride + 2 * kPathPad;
    cost.resize(w * stride);
    sum_in.resize(w * stride);
    for (int x = 0; x < w; ++x) {
      for (int j = 0; j < stride; ++j) {
        cost[x * stride + j] = static_cast<std::uint16_t>(j < nd ? rng() % 83 : 203);
        sum_in[x * stride + j] = static_cast<std::uint16_t>(rng() % 3000);
      }
    }
    for (int k = 0; k < kMaxGroupDirections; ++k) {
      prev.emplace_back(w * stride);
      prev_min.emplace_back(w);
      for (int x = 0; x < w; ++x) {
        std::uint16_t m = kInf;
        for (int j = 0; j < stride; ++j) {
          const std::uint16_t v = static_cast<std::uint16_t>(j < nd ? 10 + rng() % 190 : 300);
          prev.back().begin()[x * stride + j] = v;
          m = std::min(m, v);
        }
        prev_min.back()[x] = m;
      }
    }
    grey.resize(w);
    grey_prev.resize(w);
    for (int x = 0; x < w; ++x) {
      grey[x] = static_cast<std::uint8_t>(rng());
      grey_prev[x] = static_cast<std::uint8_t>(rng());
    }
    lut.resize(256);
    for (int i = 0; i < 256; ++i) lut[i] = static_cast<std::uint16_t>(std::max(8, 120 - i));
    step.resize(w);
    for (int x = 0; x < w; ++x) step[x] = std::uniform_real_distribution<float>(-3, 3)(rng);
  }
};

struct AggregateOutput {
  std::vector<std::uint16_t> sum;
  std::vector<std::vector<std::uint16_t>> out, out_min;  // out: width * stride
};

AggregateOutput RunAggregate(const KernelTable& t, const AggregateCase& c,
                             const std::vector<std::pair<int, int>>& dirs, bool first_row,
                             bool with_sum_in, bool adaptive, bool prior, bool stream,
                             bool narrow = false, bool cost_bytes = false) {
  AggregateOutput r;
  std::vector<AlignedRow> outs(dirs.size(), AlignedRow(c.w * c.stride, 5));
  // Narrow rows: bytes in the first half of an aligned row of the same size.
  std::vector<AlignedRow> prev8(dirs.size(), AlignedRow(c.w * c.stride, 0));
  auto bytes = [](const AlignedRow& row) { return reinterpret_cast<std::uint8_t*>(row.begin()); };
  r.out_min.assign(dirs.size(), std::vector<std::uint16_t>(c.w, 0));
  AggregateRowArgs a;
  a.width = c.w;
  a.stride = c.stride;
  a.cost = c.cost.data();
  a.num_directions = static_cast<int>(dirs.size());
  a.p1 = 8;
  a.p2 = 120;
  if (adaptive) {
    a.p2_lut = c.lut.data();
    a.grey = c.grey.data();
  }
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    PathDirection& d = a.directions[k];
    d.rx = dirs[k].first;
    d.ry = dirs[k].second;
    if (d.ry != 0 && !first_row) {
      d.prev = c.prev[k].begin();
      d.prev_min = c.prev_min[k].data();
    }
    d.out = outs[k].begin();
    if (narrow) {
      for (int i = 0; i < c.w * c.stride; ++i)
        bytes(prev8[k])[i] = static_cast<std::uint8_t>(std::min<int>(255, c.prev[k].begin()[i]));
      if (d.prev != nullptr) d.prev8 = bytes(prev8[k]);
      d.out8 = bytes(outs[k]);
      d.prev = nullptr;
      d.out = nullptr;
    }
    d.out_min = r.out_min[k].data();
    d.grey_prev = d.ry == 0 ? c.grey.data() : c.grey_prev.data();
    if (prior) d.prior_step = c.step.data();
  }
  a.sum_in = with_sum_in ? c.sum_in.data() : nullptr;
  // 64-byte aligned output for the non-temporal stores.
  AlignedRow sum(c.w * c.stride, 1);
  a.sum_out = sum.begin();
  a.stream = stream;
  a.narrow = narrow;
  AlignedRow cost8(c.w * c.stride / 2 + 32, 0);
  if (cost_bytes) {
    for (int i = 0; i < c.w * c.stride; ++i) bytes(cost8)[i] = static_cast<std::uint8_t>(c.cost[i]);
    a.cost8 = bytes(cost8);
    a.cost = nullptr;
  }
  t.aggregate_row(a);
  r.sum = sum.vec();
  for (const AlignedRow& o : outs) {
    if (narrow) {
      r.out.emplace_back(bytes(o), bytes(o) + c.w * c.stride);
    } else {
      r.out.push_back(o.vec());
    }
  }
  return r;
}

const std::vector<std::vector<std::pair<int, int>>>& DirectionGroups() {
  static const std::vector<std::vector<std::pair<int, int>>> groups = {
      {{1, 0}, {1, 1}, {0, 1}, {-1, 1}},  // forward pass of 8 paths
      {{-1, 0}, {-1, -1}, {0, -1}, {1, -1}},
      {{1, 0}, {0, 1}},
      {{-1, 1}},
      {{-1, 0}},
      {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {2, 1}, {-2, 1}, {1, 2}, {-1, 2}},  // 16 paths
  };
  return groups;
}

// The fused row equals path_row per direction plus accumulate (scalar).
TEST(Kernels, AggregateRowEqualsPathRowsPlusAccumulate) {
  std::mt19937 rng(7);
  const AggregateCase c(37, 45, rng);
  const KernelTable& s = ScalarKernels();
  for (const auto& dirs : DirectionGroups()) {
    for (int variant = 0; variant < 8; ++variant) {
      const bool first_row = variant & 1, adaptive = variant & 2, prior = variant & 4;
      const AggregateOutput fused =
          RunAggregate(s, c, dirs, first_row, true, adaptive, prior, false);
      std::vector<std::vector<std::uint16_t>> outs(dirs.size(),
                                                   std::vector<std::uint16_t>(c.w * c.block, kInf));
      AccumulateArgs acc;
      for (std::size_t k = 0; k < dirs.size(); ++k) {
        PathRowArgs p;
        p.width = c.w;
        p.stride = c.stride;
        p.block = c.block;
        p.rx = dirs[k].first;
        p.horizontal = dirs[k].second == 0;
        p.cost = c.cost.data();
        std::vector<std::uint16_t> padded_prev(c.w * c.block, kInf);
        for (int x = 0; x < c.w; ++x) {
          std::copy(c.prev[k].begin() + x * c.stride, c.prev[k].begin() + (x + 1) * c.stride,
                    padded_prev.begin() + x * c.block + kPathPad);
        }
        if (!p.horizontal && !first_row) {
          p.prev = padded_prev.data();
          p.prev_min = c.prev_min[k].data();
        }
        std::vector<std::uint16_t> mins(c.w);
        p.out = outs[k].data();
        p.out_min = mins.data();
        p.p1 = 8;
        p.p2 = 120;
        if (adaptive) {
          p.p2_lut = c.lut.data();
          p.grey = c.grey.data();
          p.grey_prev = p.horizontal ? c.grey.data() : c.grey_prev.data();
        }
        if (prior) p.prior_step = c.step.data();
        s.path_row(p);
        std::vector<std::uint16_t> unpadded(c.w * c.stride);
        for (int x = 0; x < c.w; ++x) {
          std::copy(outs[k].begin() + x * c.block + kPathPad,
                    outs[k].begin() + x * c.block + kPathPad + c.stride,
                    unpadded.begin() + x * c.stride);
        }
        EXPECT_EQ(unpadded, fused.out[k]) << "direction " << k << " variant " << variant;
        EXPECT_EQ(mins, fused.out_min[k]) << "direction " << k << " variant " << variant;
        acc.paths[acc.num_paths++] = outs[k].data();
      }
      std::vector<std::uint16_t> sum = c.sum_in;
      acc.sum = sum.data();
      acc.first = false;
      acc.stride = c.stride;
      acc.block = c.block;
      acc.x_begin = 0;
      acc.x_end = c.w;
      s.accumulate(acc);
      EXPECT_EQ(sum, fused.sum) << "variant " << variant;
    }
  }
}

// SIMD fused rows equal the scalar one: sums, and the rows and minima of
// the directions that have a predecessor row (a horizontal direction's row
// is scratch).
TEST(Kernels, AggregateRowEqualsReference) {
  SKIP_WITHOUT_SIMD();
  std::mt19937 rng(8);
  for (int nd : {7, 32, 45, 128, 300}) {
    const AggregateCase c(29, nd, rng);
    for (const auto& dirs : DirectionGroups()) {
      for (int variant = 0; variant < 32; ++variant) {
        const bool first_row = variant & 1, with_sum = variant & 2, adaptive = variant & 4,
                   prior = variant & 8, stream = variant & 16;
        const AggregateOutput ref =
            RunAggregate(ScalarKernels(), c, dirs, first_row, with_sum, adaptive, prior, stream);
        for (const KernelTable* t : FastTables()) {
          const AggregateOutput fast =
              RunAggregate(*t, c, dirs, first_row, with_sum, adaptive, prior, stream);
          EXPECT_EQ(ref.sum, fast.sum) << t->name << " nd " << nd << " variant " << variant;
          for (std::size_t k = 0; k < dirs.size(); ++k) {
            if (dirs[k].second == 0) continue;
            EXPECT_EQ(ref.out[k], fast.out[k]) << t->name << " direction " << k;
            EXPECT_EQ(ref.out_min[k], fast.out_min[k]) << t->name << " direction " << k;
          }
        }
      }
    }
  }
}

// Narrow (8-bit) path rows, with and without SGM-P priors: the SIMD rows
// equal the reference, and the reference's sums of the valid lanes equal
// those of 16-bit rows.
TEST(Kernels, NarrowAggregateRowEqualsReferenceAndWideSums) {
  std::mt19937 rng(10);
  for (int nd : {7, 64, 100, 128, 256}) {
    const AggregateCase c(31, nd, rng);
    for (const auto& dirs : DirectionGroups()) {
      for (int variant = 0; variant < 16; ++variant) {
        const bool first_row = variant & 1, with_sum = variant & 2, adaptive = variant & 4,
                   prior = variant & 8;
        const AggregateOutput wide = RunAggregate(ScalarKernels(), c, dirs, first_row, with_sum,
                                                  adaptive, prior, false, false);
        const AggregateOutput ref = RunAggregate(ScalarKernels(), c, dirs, first_row, with_sum,
                                                 adaptive, prior, false, true);
        for (int x = 0; x < c.w; ++x) {
          for (int j = 0; j < nd; ++j) {
            ASSERT_EQ(wide.sum[x * c.stride + j], ref.sum[x * c.stride + j])
                << "nd " << nd << " variant " << variant << " x " << x << " j " << j;
          }
        }
        std::vector<const KernelTable*> tables = FastTables();
        tables.push_back(&ScalarKernels());
        for (const KernelTable* t : tables) {
          const AggregateOutput fast =
              RunAggregate(*t, c, dirs, first_row, with_sum, adaptive, prior, false, true,
                           /*cost_bytes=*/t != &ScalarKernels() || variant % 2 == 0);
          EXPECT_EQ(ref.sum, fast.sum) << t->name << " nd " << nd << " variant " << variant;
          for (std::size_t k = 0; k < dirs.size(); ++k) {
            if (dirs[k].second == 0) continue;
            EXPECT_EQ(ref.out[k], fast.out[k]) << t->name << " direction " << k;
            EXPECT_EQ(ref.out_min[k], fast.out_min[k]) << t->name << " direction " << k;
          }
        }
      }
    }
  }
}

// Byte costs equal the 16-bit reference wherever every cost fits a byte.
TEST(Kernels, CostRowBytesEqualReference) {
  const CostRowInputs in(150, 12);
  const int w = in.w;
  // The plain truncated difference (weight one) and a weighted one.
  std::vector<std::uint16_t> plain(256), weighted(256);
  for (int i = 0; i < 256; ++i) {
    plain[i] = static_cast<std::uint16_t>(std::min(i, 20));
    weighted[i] = static_cast<std::uint16_t>(std::lround(2.5 * std::min(i, 20)));
  }
  std::vector<const KernelTable*> tables = FastTables();
  tables.push_back(&ScalarKernels());
  // Mode 0: census only; 1, 2: AD, BT with the plain table; 3, 4: weighted.
  for (int mode = 0; mode < 5; ++mode) {
    const std::vector<std::uint16_t>* lut = mode == 0 ? nullptr : mode > 2 ? &weighted : &plain;
    for (int min_d : {-120, -5, 0, 3, 100}) {
      for (int nd : {1, 32, 40, 64, 100, 128}) {
        // Strides of 32 lanes (the AVX2 byte path) and of 64 (AVX-512's).
        for (int stride : {RoundUpLanes(nd), (RoundUpLanes(nd) + 63) / 64 * 64}) {
          CostRowArgs a = in.Args(lut, mode % 2 == 0, min_d, nd, stride, 41, 203);
          std::vector<std::uint16_t> ref(w * stride);
          a.out = ref.data();
          ScalarKernels().cost_row(a);
          for (const KernelTable* t : tables) {
            AlignedRow bytes(w * stride / 2 + 32, 7);
            a.out = nullptr;
            a.out8 = reinterpret_cast<std::uint8_t*>(bytes.begin());
            t->cost_row(a);
            a.out8 = nullptr;
            for (int i = 0; i < w * stride; ++i) {
              ASSERT_EQ(ref[i], reinterpret_cast<std::uint8_t*>(bytes.begin())[i])
                  << t->name << " mode " << mode << " min " << min_d << " nd " << nd << " stride "
                  << stride << " at " << i;
            }
          }
        }
      }
    }
  }
}

// Median of the valid values of a 3x3 window, plainly: sort, middle or the
// mean of the two middle values.
float PlainMedian(const FloatImage& d, int x, int y) {
  std::vector<float> v;
  for (int yy = std::max(0, y - 1); yy <= std::min(d.height - 1, y + 1); ++yy) {
    for (int xx = std::max(0, x - 1); xx <= std::min(d.width - 1, x + 1); ++xx) {
      if (!std::isnan(d.at(xx, yy))) v.push_back(d.at(xx, yy));
    }
  }
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5f * (v[n / 2] + v[n / 2 - 1]);
}

TEST(Postprocess, MedianEqualsPlainMedianOfValidNeighbours) {
  std::mt19937 rng(9);
  for (int size : {1, 2, 3, 7, 40}) {
    for (double invalid : {0.0, 0.1, 0.5, 0.9}) {
      FloatImage d(size + 3, size, 0.0f);
      for (float& v : d.data) {
        v = std::uniform_real_distribution<double>(0, 1)(rng) < invalid
                ? NAN
                : static_cast<float>(rng() % 20) * 0.25f;  // ties
      }
      FloatImage out = d;
      MedianFilter3x3(out);
      for (int y = 0; y < d.height; ++y) {
        for (int x = 0; x < d.width; ++x) {
          if (std::isnan(d.at(x, y))) {
            EXPECT_TRUE(std::isnan(out.at(x, y)));
          } else {
            EXPECT_EQ(out.at(x, y), PlainMedian(d, x, y)) << size << " " << x << "," << y;
          }
        }
      }
    }
  }
}

// Speckle filter against a plain flood fill of the same rule.
TEST(Postprocess, SpeckleFilterEqualsPlainFloodFill) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 40), h = 1 + static_cast<int>(rng() % 30);
    FloatImage d(w, h, 0.0f);
    for (float& v : d.data) {
      v = rng() % 7 == 0 ? NAN : static_cast<float>(rng() % 8) * 0.75f;
    }
    const int max_size = 1 + static_cast<int>(rng() % 12);
    const double max_diff = (rng() % 4) * 0.75;
    FloatImage ref = d;
    std::vector<int> label(w * h, 0);
    int next = 0;
    for (int start = 0; start < w * h; ++start) {
      if (label[start] != 0 || std::isnan(d.data[start])) continue;
      std::vector<int> stack = {start}, region;
      label[start] = ++next;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        region.push_back(p);
        const int x = p % w, y = p / w;
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || nx[k] >= w || ny[k] < 0 || ny[k] >= h) continue;
          const int q = ny[k] * w + nx[k];
          if (label[q] != 0 || std::isnan(d.data[q])) continue;
          if (std::abs(d.data[q] - d.data[p]) > max_diff) continue;
          label[q] = next;
          stack.push_back(q);
        }
      }
      if (static_cast<int>(region.size()) < max_size) {
        for (int p : region) ref.data[p] = NAN;
      }
    }
    FilterSpeckles(d, max_size, max_diff);
    for (int i = 0; i < w * h; ++i) {
      ASSERT_TRUE((std::isnan(ref.data[i]) && std::isnan(d.data[i])) || ref.data[i] == d.data[i])
          << "trial " << trial << " pixel " << i;
    }
  }
}

// Guided weighted median, plainly: every valid sample at even offsets within
// the radius, sorted by value, the first whose running weight reaches half.
// The guide values below keep every weight above 2^-12, so that sums of them
// are exact in double and the order of summation cannot matter.
float PlainGuidedMedian(const FloatImage& d, const GuidedMedianGuide& g, int r, double sigma, int x,
                        int y) {
  if (std::isnan(d.at(x, y))) return NAN;
  const std::uint8_t* centre =
      g.pixels + (static_cast<std::size_t>(y) * d.width + x) * g.pixel_stride;
  std::vector<std::pair<float, float>> v;
  const int even = r / 2 * 2;
  for (int dy = -even; dy <= even; dy += 2) {
    for (int dx = -even; dx <= even; dx += 2) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= d.width || yy >= d.height || std::isnan(d.at(xx, yy))) continue;
      const std::uint8_t* p =
          g.pixels + (static_cast<std::size_t>(yy) * d.width + xx) * g.pixel_stride;
      int diff = 0;
      for (int k = 0; k < g.channels; ++k) diff = std::max(diff, std::abs(p[k] - centre[k]));
      v.emplace_back(d.at(xx, yy), static_cast<float>(std::exp(-diff / sigma)));
    }
  }
  std::sort(v.begin(), v.end());
  double total = 0;
  for (const auto& s : v) total += s.second;
  double acc = 0;
  for (const auto& s : v) {
    acc += s.second;
    if (acc >= 0.5 * total) return s.first;
  }
  return v.back().first;
}

TEST(Postprocess, GuidedMedianEqualsPlainWeightedMedian) {
  std::mt19937 rng(21);
  for (int trial = 0; trial < 24; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 37), h = 1 + static_cast<int>(rng() % 23);
    const int channels = trial % 3 == 0 ? 1 : 3, stride = trial % 3 == 2 ? 4 : channels;
    const int radius = 1 + static_cast<int>(rng() % 7);
    const double sigma = 10;
    FloatImage d(w, h, 0.0f);
    for (float& v : d.data) {
      const unsigned k = rng() % 10;
      v = k == 0  ? NAN
          : k < 6 ? static_cast<float>(rng() % 12) * 0.5f  // ties
                  : std::uniform_real_distribution<float>(0, 6)(rng);
    }
    std::vector<std::uint8_t> guide(static_cast<std::size_t>(w) * h * stride);
    for (auto& g : guide) g = static_cast<std::uint8_t>(100 + rng() % 80);
    GuidedMedianGuide g;
    g.pixels = guide.data();
    g.channels = channels;
    g.pixel_stride = stride;
    FloatImage out(w, h, -1.0f);
    GuidedMedianScratch scratch;
    // In two bands of rows, as the matcher's threads do.
    const int split = h / 2;
    GuidedWeightedMedianRows(d, g, radius, sigma, 0, split, &out, &scratch);
    GuidedWeightedMedianRows(d, g, radius, sigma, split, h, &out, &scratch);
    // With a centre mask: the masked pixels as before, the others untouched.
    std::vector<std::uint8_t> centres(static_cast<std::size_t>(w) * h);
    for (auto& c : centres) c = static_cast<std::uint8_t>(rng() % 2);
    FloatImage masked(w, h, -1.0f);
    GuidedWeightedMedianRows(d, g, radius, sigma, 0, h, &masked, &scratch, centres.data());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const float ref = PlainGuidedMedian(d, g, radius, sigma, x, y);
        ASSERT_TRUE((std::isnan(ref) && std::isnan(out.at(x, y))) || ref == out.at(x, y))
            << "trial " << trial << " at " << x << "," << y << ": " << out.at(x, y) << " vs "
            << ref;
        const float m = masked.at(x, y);
        if (centres[static_cast<std::size_t>(y) * w + x] != 0) {
          ASSERT_TRUE((std::isnan(ref) && std::isnan(m)) || ref == m) << x << "," << y;
        } else {
          ASSERT_EQ(m, -1.0f) << x << "," << y;
        }
      }
    }
  }
}

// A foreground (20) that spills 4 px over its colour edge at x = 30 onto the
// background (8), as a window cost leaves it: the guided median puts the
// step back on the colour edge.
TEST(Postprocess, GuidedMedianMovesDepthStepOntoColourEdge) {
  const int w = 64, h = 24, edge = 30, spill = 4;
  FloatImage d(w, h, 0.0f);
  std::vector<std::uint8_t> guide(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      d.at(x, y) = x < edge + spill ? 20.0f : 8.0f;
      guide[static_cast<std::size_t>(y) * w + x] = x < edge ? 200 : 40;
    }
  }
  GuidedMedianGuide g;
  g.pixels = guide.data();
  FloatImage out(w, h, 0.0f);
  GuidedMedianScratch scratch;
  GuidedWeightedMedianRows(d, g, 8, 10.0, 0, h, &out, &scratch);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      ASSERT_EQ(out.at(x, y), x < edge ? 20.0f : 8.0f) << x << "," << y;
    }
  }
}

TEST(Postprocess, OccludedPixelsAreThoseNoRightPixelSees) {
  const int w = 20;
  // Right view: background at 2, a foreground at 6 on right x 8 .. 11. Left
  // pixels seen: 2 .. 9 (background), 14 .. 19 (both); unseen: 0, 1, 10 .. 13.
  std::vector<int> right(w, 2);
  for (int x = 8; x < 12; ++x) right[x] = 6;
  FloatImage d(w, 1, 1.0f);
  for (int x : {0, 5, 11, 16}) d.at(x, 0) = NAN;
  std::vector<std::uint8_t> occluded = OccludedInvalidPixels(d, right);
  for (int x = 0; x < w; ++x) {
    EXPECT_EQ(occluded[x], x == 0 || x == 11 ? 1 : 0) << x;
  }
  // A slanted right view (disparity 2 + x) maps to every second left pixel;
  // the ones between lie on the same surface and count as seen.
  for (int x = 0; x < w; ++x) right[x] = 2 + x;
  FloatImage slant(w, 1, NAN);
  occluded = OccludedInvalidPixels(slant, right);
  for (int x = 2; x < w; ++x) EXPECT_EQ(occluded[x], 0) << x;
  EXPECT_EQ(occluded[0], 1);
  // No right disparity at all: every invalid pixel is occluded.
  std::fill(right.begin(), right.end(), kNoRightDisparity);
  occluded = OccludedInvalidPixels(slant, right);
  for (int x = 0; x < w; ++x) EXPECT_EQ(occluded[x], 1) << x;
}

TEST(Postprocess, FillByClassTakesBackgroundForOcclusionsAndMedianForMismatches) {
  // Background 5 left of x = 10, foreground 15 from x = 13, a hole between
  // in every row: left and the left diagonals see 5, right and the right
  // diagonals 15, up and down nothing.
  const int w = 20, h = 11;
  FloatImage d(w, h, 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) d.at(x, y) = x < 10 ? 5.0f : x < 13 ? NAN : 15.0f;
  }
  FloatImage occ = d, mis = d;
  FillHolesByClass(occ, std::vector<std::uint8_t>(w * h, 1));
  FillHolesByClass(mis, std::vector<std::uint8_t>(w * h, 0));
  for (int x = 10; x < 13; ++x) {
    EXPECT_EQ(occ.at(x, 5), 5.0f) << x;
    EXPECT_EQ(mis.at(x, 5), 10.0f) << x;
  }
  for (int x : {0, 9, 13, 19}) EXPECT_EQ(occ.at(x, 5), d.at(x, 5));
  // Nothing valid anywhere: nothing to fill from.
  FloatImage empty(4, 3, NAN);
  FillHolesByClass(empty, std::vector<std::uint8_t>(12, 1));
  for (float v : empty.data) EXPECT_TRUE(std::isnan(v));
}

}  // namespace
}  // namespace aeroscan::stereo::internal
