// Every SIMD kernel equals its scalar reference on random input.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "stereo/internal/kernels.h"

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

TEST(Kernels, CostRowEqualsReferenceWithAndWithoutPixelTerm) {
  SKIP_WITHOUT_SIMD();
  std::mt19937_64 rng(2);
  const int w = 77;
  std::vector<std::uint64_t> cl(w), cr(w);
  std::vector<std::uint8_t> gl(w), gr(w), lmin(w), lmax(w), rmin(w), rmax(w);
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
  std::vector<std::uint16_t> lut(256);
  for (int i = 0; i < 256; ++i) lut[i] = static_cast<std::uint16_t>(std::min(i, 20) / 2);
  for (int mode = 0; mode < 3; ++mode) {
    for (int min_d : {-5, 0, 3}) {
      for (int nd : {1, 13, 40, 64}) {
        const int stride = RoundUpLanes(nd);
        CostRowArgs a;
        a.census_left = cl.data();
        a.census_right = cr.data();
        if (mode > 0) {
          a.pixel_lut = lut.data();
          a.grey_left = gl.data();
          a.grey_right = gr.data();
          a.birchfield_tomasi = mode == 2;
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
        a.border_cost = 31;
        a.pad_cost = 500;
        std::vector<std::uint16_t> ref(w * stride), fast(w * stride, 7);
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

}  // namespace
}  // namespace aeroscan::stereo::internal
