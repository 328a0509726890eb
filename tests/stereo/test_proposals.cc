// Scanline proposals (SGM-Forest's features) against a direct computation:
// census costs and the textbook path recurrence over whole volumes, one per
// direction, then each path's winner and its cost of every other's.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "base/error.h"
#include "stereo/sgm.h"

namespace aeroscan::stereo {
namespace {

// A textured pair: smooth noise on the left, the right shifted by a
// disparity that varies across the image, so that paths disagree.
std::pair<Image, Image> TinyPair(int w, int h) {
  std::mt19937 rng(5);
  Image left = Image::Grey8(w, h), right = Image::Grey8(w, h);
  std::vector<int> tex(static_cast<std::size_t>(w + 40) * h);
  for (int& v : tex) v = static_cast<int>(rng() % 256);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      left.data8[static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint8_t>(tex[static_cast<std::size_t>(y) * (w + 40) + x + 20]);
      const int d = 3 + (x * 7 / w) + (y > h / 2 ? 2 : 0);
      const int xs = std::clamp(x + d + 20, 0, w + 39);
      right.data8[static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint8_t>(tex[static_cast<std::size_t>(y) * (w + 40) + xs]);
    }
  }
  return {left, right};
}

// Census over a 5x5 window, borders replicated, bit k set when the k-th
// neighbour (raster order, centre skipped) is darker than the centre.
std::vector<std::uint64_t> Census5x5(const Image& im) {
  const int w = im.width, h = im.height;
  std::vector<std::uint64_t> codes(static_cast<std::size_t>(w) * h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int bit = 0;
      std::uint64_t c = 0;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int v = im.At(std::clamp(x + dx, 0, w - 1), std::clamp(y + dy, 0, h - 1));
          if (v < im.At(x, y)) c |= std::uint64_t{1} << bit;
          ++bit;
        }
      }
      codes[static_cast<std::size_t>(y) * w + x] = c;
    }
  }
  return codes;
}

struct Volumes {
  int w, h, nd;
  std::vector<std::vector<int>> L;  // per path, (y * w + x) * nd + j
};

// L_r(p, d) = C(p, d) + min(L_r(p-r, d), L_r(p-r, d±1) + P1, min_k L_r(p-r, k) + P2)
//            - min_k L_r(p-r, k), and C where p - r is outside the image.
Volumes DirectPathCosts(const Image& left, const Image& right, const SgmOptions& o) {
  const int w = left.width, h = left.height, nd = o.num_disparities;
  const std::vector<std::uint64_t> cl = Census5x5(left), cr = Census5x5(right);
  const int border = 24 / 2;  // half the largest cost: 24 census bits, no pixel term
  std::vector<int> cost(static_cast<std::size_t>(w) * h * nd);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int j = 0; j < nd; ++j) {
        const int xr = x - (o.min_disparity + j);
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        cost[p * nd + j] =
            xr < 0 || xr >= w
                ? border
                : __builtin_popcountll(cl[p] ^ cr[static_cast<std::size_t>(y) * w + xr]);
      }
    }
  }
  Volumes v{w, h, nd, {}};
  for (const auto& [rx, ry] : ScanlinePathDirections(o.num_paths)) {
    std::vector<int> L(cost.size());
    // Visit every predecessor first: rows in the order of ry, and within a
    // row in the order of rx when ry is 0.
    for (int yi = 0; yi < h; ++yi) {
      const int y = ry < 0 ? h - 1 - yi : yi;
      for (int xi = 0; xi < w; ++xi) {
        const int x = rx < 0 ? w - 1 - xi : xi;
        const int xp = x - rx, yp = y - ry;
        const std::size_t p = (static_cast<std::size_t>(y) * w + x) * nd;
        if (xp < 0 || xp >= w || yp < 0 || yp >= h) {
          for (int j = 0; j < nd; ++j) L[p + j] = cost[p + j];
          continue;
        }
        const std::size_t q = (static_cast<std::size_t>(yp) * w + xp) * nd;
        const int m = *std::min_element(L.begin() + q, L.begin() + q + nd);
        for (int j = 0; j < nd; ++j) {
          int t = std::min(L[q + j], m + o.p2);
          if (j > 0) t = std::min(t, L[q + j - 1] + o.p1);
          if (j + 1 < nd) t = std::min(t, L[q + j + 1] + o.p1);
          L[p + j] = cost[p + j] + t - m;
        }
      }
    }
    v.L.push_back(std::move(L));
  }
  return v;
}

SgmOptions PlainOptions(int num_paths, int nd, int p2, KernelIsa isa) {
  SgmOptions o;
  o.census_window = CensusWindow::k5x5;
  o.pixel_cost = PixelCost::kNone;
  o.p2_alpha = 0;
  o.p1 = 8;
  o.p2 = p2;
  o.num_paths = num_paths;
  o.num_disparities = nd;
  o.min_disparity = 1;
  o.isa = isa;
  o.threads = 2;
  return o;
}

std::vector<KernelIsa> Isas() {
  std::vector<KernelIsa> isas = {KernelIsa::kScalar};
  const std::string best = BestKernelIsa();
  if (best == "avx2" || best == "avx512") isas.push_back(KernelIsa::kAvx2);
  if (best == "avx512") isas.push_back(KernelIsa::kAvx512);
  return isas;
}

// Every path's winner and its cost of every proposal equal the direct
// computation, for 4, 8 and 16 paths, with narrow (8-bit) and wide path
// rows, with the costs in the sum's volume and in their own buffer, and the
// disparity is ComputeDisparity's.
TEST(ScanlineProposals, EqualTheDirectComputationFromThePathCosts) {
  const std::pair<Image, Image> pair = TinyPair(47, 23);
  const Image &left = pair.first, &right = pair.second;
  for (const KernelIsa isa : Isas()) {
    for (const int paths : {4, 8, 16}) {
      for (const int nd : {20, 40}) {
        for (const int p2 : {120, 300}) {  // 300: path costs no longer fit a byte
          const SgmOptions o = PlainOptions(paths, nd, p2, isa);
          const Volumes v = DirectPathCosts(left, right, o);
          std::mutex mutex;
          std::set<int> rows;
          int wrong_winners = 0, wrong_costs = 0;
          const SgmResult result =
              ComputeDisparityWithProposals(left, right, o, [&](const ScanlineProposalRow& r) {
                std::lock_guard<std::mutex> lock(mutex);
                rows.insert(r.y);
                ASSERT_EQ(r.num_paths, paths);
                ASSERT_EQ(r.width, left.width);
                for (int x = 0; x < r.width; ++x) {
                  const std::size_t p = (static_cast<std::size_t>(r.y) * v.w + x) * nd;
                  std::vector<int> win(paths);
                  for (int i = 0; i < paths; ++i) {
                    const auto begin = v.L[i].begin() + p;
                    win[i] = static_cast<int>(std::min_element(begin, begin + nd) - begin);
                    wrong_winners += r.winners[x * paths + i] != win[i] ? 1 : 0;
                  }
                  for (int i = 0; i < paths; ++i) {
                    for (int j = 0; j < paths; ++j) {
                      const int expected = v.L[i][p + win[j]];
                      wrong_costs += r.costs[x * r.cost_stride + i * paths + j] != expected ? 1 : 0;
                    }
                  }
                }
              });
          const std::string what =
              BestKernelIsa() + " isa " + std::to_string(static_cast<int>(isa)) + " paths " +
              std::to_string(paths) + " nd " + std::to_string(nd) + " p2 " + std::to_string(p2);
          EXPECT_EQ(rows.size(), static_cast<std::size_t>(left.height)) << what;
          EXPECT_EQ(wrong_winners, 0) << what;
          EXPECT_EQ(wrong_costs, 0) << what;
          const SgmResult plain = ComputeDisparity(left, right, o);
          EXPECT_EQ(std::memcmp(plain.disparity.data.data(), result.disparity.data.data(),
                                plain.disparity.data.size() * sizeof(float)),
                    0)
              << what;
        }
      }
    }
  }
}

TEST(ScanlineProposals, RefuseSlantHypotheses) {
  const std::pair<Image, Image> pair = TinyPair(30, 12);
  const Image &left = pair.first, &right = pair.second;
  SgmOptions o = PlainOptions(8, 16, 120, KernelIsa::kAuto);
  o.slant_hypotheses = {0.0f, 0.5f};
  EXPECT_THROW(ComputeDisparityWithProposals(left, right, o, [](const ScanlineProposalRow&) {}),
               BadInputError);
}

}  // namespace
}  // namespace aeroscan::stereo
