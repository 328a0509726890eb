// Plain scalar references of every stage; the SIMD variants must equal them.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "stereo/internal/kernels.h"
#include "stereo/internal/kernels_common.h"

namespace aeroscan::stereo::internal {
namespace {

void CensusScalar(const CensusArgs& a) {
  const int rw = a.window_width / 2, rh = a.window_height / 2;
  for (int y = a.row_begin; y < a.row_end; ++y) {
    for (int x = 0; x < a.width; ++x) {
      const int c = a.grey[static_cast<std::size_t>(y) * a.width + x];
      std::uint64_t code = 0;
      int bit = 0;
      for (int dy = -rh; dy <= rh; ++dy) {
        for (int dx = -rw; dx <= rw; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int sx = std::min(a.width - 1, std::max(0, x + dx));
          const int sy = std::min(a.height - 1, std::max(0, y + dy));
          if (a.grey[static_cast<std::size_t>(sy) * a.width + sx] < c)
            code |= std::uint64_t{1} << bit;
          ++bit;
        }
      }
      a.codes[static_cast<std::size_t>(y) * a.width + x] = code;
    }
  }
}

void CostRowScalar(const CostRowArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    const std::size_t row = static_cast<std::size_t>(x) * a.stride;
    auto put = [&](int j, int v) {
      if (a.out8 != nullptr) {
        a.out8[row + j] = static_cast<std::uint8_t>(v);
      } else {
        a.out[row + j] = static_cast<std::uint16_t>(v);
      }
    };
    for (int j = 0; j < a.stride; ++j) {
      if (j >= a.num_disparities) {
        put(j, a.pad_cost);
        continue;
      }
      const int xr = x - a.min_disparity - j;
      if (xr < 0 || xr >= a.width) {
        put(j, a.border_cost);
        continue;
      }
      std::uint64_t v = a.census_left[x] ^ a.census_right[xr];
      int bits = 0;
      while (v) {
        v &= v - 1;
        ++bits;
      }
      if (a.pixel_lut != nullptr) {
        const int il = a.grey_left[x], ir = a.grey_right[xr];
        int diss = std::abs(il - ir);
        if (a.birchfield_tomasi) {
          const int d1 = std::max({0, il - a.right_max[xr], a.right_min[xr] - il});
          const int d2 = std::max({0, ir - a.left_max[x], a.left_min[x] - ir});
          diss = std::min(d1, d2);
        }
        bits += a.pixel_lut[diss];
      }
      put(j, bits);
    }
  }
}

struct ScalarStep {
  static std::uint16_t Standard(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                                std::uint16_t p1, std::uint16_t p2, std::uint16_t* o, int stride) {
    const std::uint16_t mp2 = SatAdd(pmin, p2);
    std::uint16_t m = kInf;
    for (int j = 0; j < stride; ++j) {
      std::uint16_t t = std::min(pv[j], std::min(SatAdd(pv[j - 1], p1), SatAdd(pv[j + 1], p1)));
      t = std::min(t, mp2);
      const std::uint16_t v = SatAdd(c[j], t - pmin);
      o[j] = v;
      m = std::min(m, v);
    }
    return m;
  }
  static std::uint16_t Prior(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                             const PriorShift& s, std::uint16_t /*p1*/, std::uint16_t p2,
                             std::uint16_t* o, int stride) {
    const std::uint16_t mp2 = SatAdd(pmin, p2);
    std::uint16_t m = kInf;
    const std::uint16_t* q = pv - s.f;  // q[j] = L(p-r, d - f)
    for (int j = 0; j < stride; ++j) {
      std::uint16_t t = std::min(SatAdd(q[j], s.pa), SatAdd(q[j - 1], s.pb));
      t = std::min(t, SatAdd(q[j + 1], s.pc));
      t = std::min(t, mp2);
      const std::uint16_t v = SatAdd(c[j], t - pmin);
      o[j] = v;
      m = std::min(m, v);
    }
    return m;
  }
  static void Accumulate(const std::uint16_t* in, const std::uint16_t* const* outs, int n,
                         std::uint16_t* sum_out, int stride, bool /*stream*/) {
    for (int j = 0; j < stride; ++j) {
      std::uint16_t v = in != nullptr ? in[j] : 0;
      for (int k = 0; k < n; ++k) v = SatAdd(v, outs[k][j]);
      sum_out[j] = v;
    }
  }
  static void Fence(bool /*stream*/) {}
};

void AggregateRowScalar(const AggregateRowArgs& a) { AggregateRowLoop<ScalarStep>(a); }

bool NoNarrowFast(int /*stride*/) { return false; }

void PathRowScalar(const PathRowArgs& a) { PathRowLoop<ScalarStep>(a); }

void AccumulateScalar(const AccumulateArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    for (int j = 0; j < a.stride; ++j) {
      std::uint16_t v = a.first ? 0 : s[j];
      for (int k = 0; k < a.num_paths; ++k) {
        v = SatAdd(v, a.paths[k][static_cast<std::size_t>(x) * a.block + kPathPad + j]);
      }
      s[j] = v;
    }
  }
}

void WtaRowScalar(const WtaRowArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    const std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    int best = 0;
    for (int j = 1; j < a.num_disparities; ++j) {
      if (s[j] < s[best]) best = j;
    }
    std::uint16_t second = kInf;
    for (int j = 0; j < a.num_disparities; ++j) {
      if (std::abs(j - best) > 1) second = std::min(second, s[j]);
    }
    a.best[x] = static_cast<std::int16_t>(best);
    a.best_sum[x] = s[best];
    a.second_sum[x] = second;
  }
}

void RightWtaRowScalar(const RightWtaArgs& a) {
  const std::uint16_t* sum = a.sum;
  const int width = a.width, stride = a.stride, num_disparities = a.num_disparities,
            min_disparity = a.min_disparity;
  std::int16_t* best_right = a.best_right;
  for (int xr = 0; xr < width; ++xr) {
    int best = -1;
    std::uint16_t best_value = kInf;
    for (int j = 0; j < num_disparities; ++j) {
      const int x = xr + min_disparity + j;
      if (x < 0) continue;
      if (x >= width) break;
      const std::uint16_t v = sum[static_cast<std::size_t>(x) * stride + j];
      if (best < 0 || v < best_value) {
        best = j;
        best_value = v;
      }
    }
    best_right[xr] = static_cast<std::int16_t>(best);
  }
}

}  // namespace

void ShearedCensus(const CensusArgs& a, float slant) {
  const int rw = a.window_width / 2, rh = a.window_height / 2;
  const int w = a.width;
  // Window row dy of every pixel is the image row y + dy moved by
  // -slant * dy: one interpolated copy per window row (in 1/256 grey
  // levels), indexed from -rw so that x + dx needs no clamping.
  const int span = w + 2 * rw;
  std::vector<std::int32_t> rows(static_cast<std::size_t>(a.window_height) * span);
  std::vector<std::int32_t> centre256(w);
  for (int y = a.row_begin; y < a.row_end; ++y) {
    for (int dy = -rh; dy <= rh; ++dy) {
      const double offset = -static_cast<double>(slant) * dy;
      int whole = static_cast<int>(std::floor(offset));
      int frac = static_cast<int>(std::lround((offset - whole) * 256.0));
      if (frac == 256) {
        ++whole;
        frac = 0;
      }
      const int sy = std::min(a.height - 1, std::max(0, y + dy));
      const std::uint16_t* g = a.grey + static_cast<std::size_t>(sy) * w;
      std::int32_t* out = rows.data() + static_cast<std::size_t>(dy + rh) * span;
      for (int i = 0; i < span; ++i) {
        const int x0 = i - rw + whole;
        const int v0 = g[std::min(w - 1, std::max(0, x0))];
        const int v1 = g[std::min(w - 1, std::max(0, x0 + 1))];
        out[i] = v0 * (256 - frac) + v1 * frac;
      }
    }
    // Bit by bit over the whole row, which the compiler vectorises; pixel
    // by pixel with 63 bits each it cannot.
    const std::uint16_t* centre = a.grey + static_cast<std::size_t>(y) * w;
    for (int x = 0; x < w; ++x) centre256[x] = static_cast<std::int32_t>(centre[x]) * 256;
    std::uint64_t* codes = a.codes + static_cast<std::size_t>(y) * w;
    std::fill(codes, codes + w, std::uint64_t{0});
    int bit = 0;
    for (int dy = -rh; dy <= rh; ++dy) {
      for (int dx = -rw; dx <= rw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const std::int32_t* r = rows.data() + static_cast<std::size_t>(dy + rh) * span + rw + dx;
        for (int x = 0; x < w; ++x) {
          codes[x] |= static_cast<std::uint64_t>(r[x] < centre256[x]) << bit;
        }
        ++bit;
      }
    }
  }
}

const KernelTable& ScalarKernels() {
  static const KernelTable table{"scalar",          CensusScalar,       CostRowScalar,
                                 PathRowScalar,     AccumulateScalar,   WtaRowScalar,
                                 RightWtaRowScalar, AggregateRowScalar, NoNarrowFast};
  return table;
}

}  // namespace aeroscan::stereo::internal
