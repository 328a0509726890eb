// Loops shared by the kernel variants: each translation unit instantiates
// them with its own per-pixel step and compile flags. Everything here has
// internal linkage and uses no std:: templates, so that code compiled with
// AVX-512 flags can never be merged into the portable path by the linker.
// Internal to stereo/.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "stereo/internal/kernels.h"

namespace aeroscan::stereo::internal {
namespace {

inline int Min(int a, int b) { return a < b ? a : b; }
inline int Max(int a, int b) { return a > b ? a : b; }
inline std::uint16_t MinU(std::uint16_t a, std::uint16_t b) { return a < b ? a : b; }

inline std::uint16_t SatAdd(int a, int b) {
  const int v = a + b;
  return static_cast<std::uint16_t>(v > 0xFFFF ? 0xFFFF : v);
}

// Prior transition parameters for an expected step g: with n = round(g),
// the transitions Δ = n - 1, n, n + 1 cost P1 * min(1, |Δ - g|); every other
// one costs P2. For an integer g this is SGM's own penalty moved to Δ = g.
struct PriorShift {
  int f = 0;                             // n
  std::uint16_t pa = 0, pb = 0, pc = 0;  // Δ = n, n + 1, n - 1
};
inline std::uint16_t PriorPenalty(float dist, int p1) {
  // Rounded by adding one half (dist >= 0): lround per pixel and direction
  // showed in profiles.
  return static_cast<std::uint16_t>((dist < 1.0f ? dist : 1.0f) * static_cast<float>(p1) + 0.5f);
}
inline PriorShift MakePriorShift(float g, int p1) {
  const float lim = static_cast<float>(kMaxPriorShift);
  g = g > lim ? lim : (g < -lim ? -lim : g);
  PriorShift s;
  const float n = std::nearbyint(g);
  s.f = static_cast<int>(n);
  s.pa = PriorPenalty(std::fabs(g - n), p1);
  s.pb = PriorPenalty(std::fabs(n + 1 - g), p1);
  s.pc = PriorPenalty(std::fabs(g - (n - 1)), p1);
  return s;
}

// Row loop of one path direction. Step provides
//   uint16_t Standard(cost, prev, prev_min, p1, p2, out, stride)
//   uint16_t Prior(cost, prev, prev_min, shift, p1, p2, out, stride)
// returning the minimum of out[0 .. stride).
template <typename Step>
void PathRowLoop(const PathRowArgs& a) {
  const int w = a.width;
  int x = 0, x_end = w, step = 1;
  if (a.horizontal && a.rx < 0) {
    x = w - 1;
    x_end = -1;
    step = -1;
  }
  for (; x != x_end; x += step) {
    const std::uint16_t* c = a.cost + static_cast<std::size_t>(x) * a.stride;
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.block + kPathPad;
    const int xp = x - a.rx;
    const std::uint16_t* pv = nullptr;
    std::uint16_t pmin = 0;
    if (xp >= 0 && xp < w) {
      if (a.horizontal) {
        pv = a.out + static_cast<std::size_t>(xp) * a.block + kPathPad;
        pmin = a.out_min[xp];
      } else if (a.prev != nullptr) {
        pv = a.prev + static_cast<std::size_t>(xp) * a.block + kPathPad;
        pmin = a.prev_min[xp];
      }
    }
    if (pv == nullptr) {  // the path starts here
      std::uint16_t m = kInf;
      for (int j = 0; j < a.stride; ++j) {
        o[j] = c[j];
        m = MinU(m, c[j]);
      }
      a.out_min[x] = m;
      continue;
    }
    std::uint16_t p2 = a.p2;
    if (a.p2_lut != nullptr) p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(a.grey_prev[xp]))];
    if (a.prior_step != nullptr) {
      const PriorShift s = MakePriorShift(a.prior_step[x], a.p1);
      a.out_min[x] = Step::Prior(c, pv, pmin, s, a.p1, p2, o, a.stride);
    } else {
      a.out_min[x] = Step::Standard(c, pv, pmin, a.p1, p2, o, a.stride);
    }
  }
}

// Fused row of a group of directions (AggregateRowArgs). Step provides, in
// addition to Standard and Prior,
//   void Accumulate(sum_in, const uint16_t* const* outs, n, sum_out, stride, stream)
//   void Fence(stream)   (orders non-temporal stores before the caller's release)
template <typename Step>
void AggregateRowLoop(const AggregateRowArgs& a) {
  const int w = a.width, nd = a.num_directions;
  bool reverse = false;
  for (int k = 0; k < nd; ++k) {
    if (a.directions[k].ry == 0 && a.directions[k].rx < 0) reverse = true;
  }
  const int x_first = reverse ? w - 1 : 0, x_end = reverse ? -1 : w, step = reverse ? -1 : 1;
  const std::uint16_t* outs[kMaxGroupDirections];
  // The predecessor's values between INF pads, for the shifted reads.
  std::uint16_t padded[kPathPad + 16 * kLanes + kPathPad];
  for (std::uint16_t& v : padded) v = kInf;
  std::uint16_t* pv = padded + kPathPad;
  // Narrow rows: L in 16 bits here, min(L, 255) to the row and the sum.
  std::uint16_t wide[kMaxGroupDirections][16 * kLanes];
  const std::size_t s8 = static_cast<std::size_t>(a.stride);
  std::uint16_t cost_wide[16 * kLanes];
  for (int x = x_first; x != x_end; x += step) {
    const std::uint16_t* c = cost_wide;
    if (a.narrow && a.cost8 != nullptr) {
      for (int j = 0; j < a.stride; ++j) cost_wide[j] = a.cost8[x * s8 + j];
    } else {
      c = a.cost + static_cast<std::size_t>(x) * a.stride;
    }
    for (int k = 0; k < nd; ++k) {
      const PathDirection& d = a.directions[k];
      std::uint16_t* o = a.narrow ? wide[k] : d.out + static_cast<std::size_t>(x) * a.stride;
      outs[k] = o;
      const int xp = x - d.rx;
      const std::uint16_t* src = nullptr;
      const std::uint8_t* src8 = nullptr;
      std::uint16_t pmin = 0;
      if (xp >= 0 && xp < w) {
        if (d.ry == 0) {
          if (a.narrow) {
            src8 = d.out8 + xp * s8;
          } else {
            src = d.out + static_cast<std::size_t>(xp) * a.stride;
          }
          pmin = d.out_min[xp];
        } else if (a.narrow ? d.prev8 != nullptr : d.prev != nullptr) {
          if (a.narrow) {
            src8 = d.prev8 + xp * s8;
          } else {
            src = d.prev + static_cast<std::size_t>(xp) * a.stride;
          }
          pmin = d.prev_min[xp];
        }
      }
      if (src == nullptr && src8 == nullptr) {  // the path starts here
        std::uint16_t m = kInf;
        for (int j = 0; j < a.stride; ++j) {
          o[j] = c[j];
          m = MinU(m, c[j]);
        }
        d.out_min[x] = m;
      } else {
        if (a.narrow) {
          for (int j = 0; j < a.stride; ++j) pv[j] = src8[j];
        } else {
          std::memcpy(pv, src, sizeof(std::uint16_t) * a.stride);
        }
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr) p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[xp]))];
        if (d.prior_step != nullptr) {
          const PriorShift s = MakePriorShift(d.prior_step[x], a.p1);
          d.out_min[x] = Step::Prior(c, pv, pmin, s, a.p1, p2, o, a.stride);
        } else {
          d.out_min[x] = Step::Standard(c, pv, pmin, a.p1, p2, o, a.stride);
        }
      }
      if (a.narrow) {
        std::uint8_t* o8 = d.out8 + x * s8;
        for (int j = 0; j < a.stride; ++j) {
          o[j] = MinU(o[j], 255);
          o8[j] = static_cast<std::uint8_t>(o[j]);
        }
      }
    }
    const std::size_t off = static_cast<std::size_t>(x) * a.stride;
    Step::Accumulate(a.sum_in != nullptr ? a.sum_in + off : nullptr, outs, nd, a.sum_out + off,
                     a.stride, a.stream);
  }
  Step::Fence(a.stream);
}

// A cost row kernel's byte output (CostRowArgs::out8) through a 16-bit row.
inline void CostRowToBytes(const CostRowArgs& a, void (*wide)(const CostRowArgs&)) {
  const std::size_t n = static_cast<std::size_t>(a.width) * a.stride;
  std::unique_ptr<std::uint16_t[]> tmp(new std::uint16_t[n]);
  CostRowArgs b = a;
  b.out = tmp.get();
  b.out8 = nullptr;
  wide(b);
  for (int x = a.x_begin; x < a.x_end; ++x) {
    const std::size_t o = static_cast<std::size_t>(x) * a.stride;
    for (int j = 0; j < a.stride; ++j) a.out8[o + j] = static_cast<std::uint8_t>(tmp[o + j]);
  }
}

// Whether byte costs can take the pixel term from a 64-entry byte table:
// every entry fits a byte and those from 63 on are equal.
inline bool CostRowBytesFit(const CostRowArgs& a) {
  if (a.pixel_lut == nullptr) return true;
  for (int i = 0; i < 256; ++i) {
    if (a.pixel_lut[i] > 255 || (i >= 64 && a.pixel_lut[i] != a.pixel_lut[63])) return false;
  }
  return true;
}

// Census with replicated borders: the image is copied into a padded buffer
// so that the inner loop over x has no branches and vectorises.
inline void CensusPadded(const CensusArgs& a) {
  const int rw = a.window_width / 2, rh = a.window_height / 2;
  const int pw = a.width + 2 * rw;
  std::unique_ptr<std::uint16_t[]> rows(
      new std::uint16_t[static_cast<std::size_t>(pw) * a.window_height]);
  std::unique_ptr<std::uint64_t[]> acc(new std::uint64_t[a.width]);
  for (int y = a.row_begin; y < a.row_end; ++y) {
    for (int k = 0; k < a.window_height; ++k) {
      const int sy = Min(a.height - 1, Max(0, y + k - rh));
      const std::uint16_t* src = a.grey + static_cast<std::size_t>(sy) * a.width;
      std::uint16_t* dst = rows.get() + static_cast<std::size_t>(k) * pw;
      for (int i = 0; i < rw; ++i) {
        dst[i] = src[0];
        dst[rw + a.width + i] = src[a.width - 1];
      }
      std::memcpy(dst + rw, src, sizeof(std::uint16_t) * a.width);
    }
    std::memset(acc.get(), 0, sizeof(std::uint64_t) * a.width);
    const std::uint16_t* centre = rows.get() + static_cast<std::size_t>(rh) * pw + rw;
    int bit = 0;
    for (int ky = 0; ky < a.window_height; ++ky) {
      for (int kx = 0; kx < a.window_width; ++kx) {
        if (ky == rh && kx == rw) continue;
        const std::uint16_t* nb = rows.get() + static_cast<std::size_t>(ky) * pw + kx;
        std::uint64_t* acc_p = acc.get();
        const int b = bit;
        for (int x = 0; x < a.width; ++x) {
          acc_p[x] |= static_cast<std::uint64_t>(nb[x] < centre[x]) << b;
        }
        ++bit;
      }
    }
    std::memcpy(a.codes + static_cast<std::size_t>(y) * a.width, acc.get(),
                sizeof(std::uint64_t) * a.width);
  }
}

// Adds the pixel term of the cost; shared by all variants (a table lookup).
inline void AddPixelTerm(const CostRowArgs& a) {
  if (a.pixel_lut == nullptr) return;
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    if (a.birchfield_tomasi) {
      const int il = a.grey_left[x], lmin = a.left_min[x], lmax = a.left_max[x];
      for (int j = j_lo; j <= j_hi; ++j) {
        const int xr = x - a.min_disparity - j;
        const int ir = a.grey_right[xr];
        const int d1 = Max(0, Max(il - a.right_max[xr], a.right_min[xr] - il));
        const int d2 = Max(0, Max(ir - lmax, lmin - ir));
        o[j] = static_cast<std::uint16_t>(o[j] + a.pixel_lut[Min(d1, d2)]);
      }
    } else {
      const int il = a.grey_left[x];
      for (int j = j_lo; j <= j_hi; ++j) {
        const int xr = x - a.min_disparity - j;
        o[j] = static_cast<std::uint16_t>(o[j] + a.pixel_lut[std::abs(il - a.grey_right[xr])]);
      }
    }
  }
}

// Census part of the cost row with scalar popcount (the compiler's, which is
// one instruction where the flags allow it).
inline void CostRowPopcount(const CostRowArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    const std::uint64_t cl = a.census_left[x];
    int j = 0;
    for (; j < Min(j_lo, a.num_disparities); ++j) o[j] = a.border_cost;
    const std::uint64_t* cr = a.census_right + (x - a.min_disparity);
    for (; j <= j_hi; ++j) o[j] = static_cast<std::uint16_t>(__builtin_popcountll(cl ^ cr[-j]));
    for (; j < a.num_disparities; ++j) o[j] = a.border_cost;
    for (; j < a.stride; ++j) o[j] = a.pad_cost;
  }
}

// Right-view winner by one contiguous sweep over the row of S: pixel x, lane
// j votes for right pixel xr = x - min - j. Visiting x in increasing order
// visits each xr's lanes in increasing j, so a strict < keeps the first
// minimum, as the reference does.
inline void RightWtaSweep(const RightWtaArgs& a) {
  const std::uint16_t* sum = a.sum;
  const int width = a.width, stride = a.stride, nd = a.num_disparities, min_d = a.min_disparity;
  std::int16_t* best_right = a.best_right;
  std::uint16_t* value = a.scratch;
  for (int xr = 0; xr < width; ++xr) {
    value[xr] = kInf;
    best_right[xr] = -1;
  }
  for (int x = 0; x < width; ++x) {
    const std::uint16_t* s = sum + static_cast<std::size_t>(x) * stride;
    const int j_lo = Max(0, x - min_d - width + 1);
    const int j_hi = Min(nd - 1, x - min_d);
    std::uint16_t* v = value + (x - min_d);
    std::int16_t* b = best_right + (x - min_d);
    for (int j = j_lo; j <= j_hi; ++j) {
      const bool better = s[j] < v[-j] || b[-j] < 0;
      v[-j] = better ? s[j] : v[-j];
      b[-j] = better ? static_cast<std::int16_t>(j) : b[-j];
    }
  }
}

}  // namespace
}  // namespace aeroscan::stereo::internal
