// AVX2 kernels (16 lanes of 16 bits); compiled with -mavx2 -mpopcnt and only
// called when the CPU reports AVX2. No std:: templates here (see
// kernels_common.h).
#include <immintrin.h>

#include "stereo/internal/kernels.h"
#include "stereo/internal/kernels_common.h"

namespace aeroscan::stereo::internal {
namespace {

inline std::uint16_t HorizontalMin(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
}

inline __m256i Load(const std::uint16_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

struct Avx2Step {
  static std::uint16_t Standard(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                                std::uint16_t p1, std::uint16_t p2, std::uint16_t* o, int stride) {
    const __m256i vp1 = _mm256_set1_epi16(static_cast<short>(p1));
    const __m256i vmp2 = _mm256_set1_epi16(static_cast<short>(SatAdd(pmin, p2)));
    const __m256i vpmin = _mm256_set1_epi16(static_cast<short>(pmin));
    __m256i vmin = _mm256_set1_epi16(-1);
    for (int j = 0; j < stride; j += 16) {
      __m256i t = _mm256_min_epu16(
          Load(pv + j),
          _mm256_adds_epu16(_mm256_min_epu16(Load(pv + j - 1), Load(pv + j + 1)), vp1));
      t = _mm256_min_epu16(t, vmp2);
      const __m256i v = _mm256_adds_epu16(Load(c + j), _mm256_subs_epu16(t, vpmin));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + j), v);
      vmin = _mm256_min_epu16(vmin, v);
    }
    return HorizontalMin(vmin);
  }
  static std::uint16_t Prior(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                             const PriorShift& s, std::uint16_t /*p1*/, std::uint16_t p2,
                             std::uint16_t* o, int stride) {
    const __m256i vpa = _mm256_set1_epi16(static_cast<short>(s.pa));
    const __m256i vpb = _mm256_set1_epi16(static_cast<short>(s.pb));
    const __m256i vpc = _mm256_set1_epi16(static_cast<short>(s.pc));
    const __m256i vmp2 = _mm256_set1_epi16(static_cast<short>(SatAdd(pmin, p2)));
    const __m256i vpmin = _mm256_set1_epi16(static_cast<short>(pmin));
    __m256i vmin = _mm256_set1_epi16(-1);
    const std::uint16_t* q = pv - s.f;
    for (int j = 0; j < stride; j += 16) {
      __m256i t = _mm256_min_epu16(_mm256_adds_epu16(Load(q + j), vpa),
                                   _mm256_adds_epu16(Load(q + j - 1), vpb));
      t = _mm256_min_epu16(t, _mm256_adds_epu16(Load(q + j + 1), vpc));
      t = _mm256_min_epu16(t, vmp2);
      const __m256i v = _mm256_adds_epu16(Load(c + j), _mm256_subs_epu16(t, vpmin));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + j), v);
      vmin = _mm256_min_epu16(vmin, v);
    }
    return HorizontalMin(vmin);
  }
  static void Accumulate(const std::uint16_t* in, const std::uint16_t* const* outs, int n,
                         std::uint16_t* sum_out, int stride, bool stream) {
    for (int j = 0; j < stride; j += 16) {
      __m256i v = in != nullptr ? Load(in + j) : _mm256_setzero_si256();
      for (int k = 0; k < n; ++k) v = _mm256_adds_epu16(v, Load(outs[k] + j));
      if (stream) {
        _mm256_stream_si256(reinterpret_cast<__m256i*>(sum_out + j), v);
      } else {
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(sum_out + j), v);
      }
    }
  }
  static void Fence(bool stream) {
    if (stream) _mm_sfence();
  }
};

void CensusAvx2(const CensusArgs& a) { CensusPadded(a); }

void CostRowAvx2Wide(const CostRowArgs& a) {
  CostRowPopcount(a);
  AddPixelTerm(a);
}

void CostRowAvx2(const CostRowArgs& a) {
  if (a.out8 != nullptr) {
    CostRowToBytes(a, CostRowAvx2Wide);
  } else {
    CostRowAvx2Wide(a);
  }
}

void PathRowAvx2(const PathRowArgs& a) { PathRowLoop<Avx2Step>(a); }

void AccumulateAvx2(const AccumulateArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    const std::size_t off = static_cast<std::size_t>(x) * a.block + kPathPad;
    for (int j = 0; j < a.stride; j += 16) {
      __m256i v = a.first ? _mm256_setzero_si256() : Load(s + j);
      for (int k = 0; k < a.num_paths; ++k) v = _mm256_adds_epu16(v, Load(a.paths[k] + off + j));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(s + j), v);
    }
  }
}

void WtaRowAvx2(const WtaRowArgs& a);

}  // namespace

// Winner takes all: vector minimum, first lane holding it, then the minimum
// with lanes best-1 .. best+1 masked out. Lanes >= num_disparities hold
// sums larger than any real one (pad costs), so they never win.
namespace {
void WtaRowAvx2(const WtaRowArgs& a) {
  if (a.num_disparities < 4) {
    ScalarKernels().wta_row(a);
    return;
  }
  const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i inf = _mm256_set1_epi16(-1);
  const int nd = a.num_disparities;
  for (int x = a.x_begin; x < a.x_end; ++x) {
    const std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    __m256i vmin = inf;
    int j = 0;
    for (; j + 16 <= nd; j += 16) vmin = _mm256_min_epu16(vmin, Load(s + j));
    if (j < nd) {  // mask lanes >= nd
      const __m256i idx = _mm256_add_epi16(lane, _mm256_set1_epi16(static_cast<short>(j)));
      const __m256i keep = _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<short>(nd)), idx);
      vmin = _mm256_min_epu16(vmin, _mm256_or_si256(Load(s + j), _mm256_andnot_si256(keep, inf)));
    }
    const std::uint16_t m = HorizontalMin(vmin);
    int best = 0;
    const __m256i vm = _mm256_set1_epi16(static_cast<short>(m));
    for (int k = 0; k < nd; k += 16) {
      const unsigned mask =
          static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi16(Load(s + k), vm)));
      if (mask != 0) {
        best = k + __builtin_ctz(mask) / 2;
        break;
      }
    }
    __m256i vsec = inf;
    const __m256i lo = _mm256_set1_epi16(static_cast<short>(best - 2));
    const __m256i hi = _mm256_set1_epi16(static_cast<short>(best + 2));
    const __m256i vnd = _mm256_set1_epi16(static_cast<short>(nd));
    for (int k = 0; k < nd; k += 16) {
      const __m256i idx = _mm256_add_epi16(lane, _mm256_set1_epi16(static_cast<short>(k)));
      const __m256i near =
          _mm256_and_si256(_mm256_cmpgt_epi16(idx, lo), _mm256_cmpgt_epi16(hi, idx));
      const __m256i drop = _mm256_or_si256(
          near, _mm256_cmpgt_epi16(idx, _mm256_sub_epi16(vnd, _mm256_set1_epi16(1))));
      vsec = _mm256_min_epu16(vsec, _mm256_or_si256(Load(s + k), drop));
    }
    a.best[x] = static_cast<std::int16_t>(best);
    a.best_sum[x] = m;
    a.second_sum[x] = HorizontalMin(vsec);
  }
}
void AggregateRowAvx2(const AggregateRowArgs& a) { AggregateRowLoop<Avx2Step>(a); }

bool NoNarrowFast(int /*stride*/) { return false; }

// Right-view winner as RightWtaSweep, 16 lanes at a time, on reversed
// best-value and best-lane rows (see the AVX-512 version).
void RightWtaAvx2(const RightWtaArgs& a) {
  const int w = a.width, nd = a.num_disparities, min_d = a.min_disparity;
  std::uint16_t* value = a.scratch;
  std::int16_t* index = reinterpret_cast<std::int16_t*>(a.scratch + w + 2 * kLanes);
  for (int i = 0; i < w + 2 * kLanes; ++i) {
    value[i] = kInf;
    index[i] = -1;
  }
  const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i none = _mm256_set1_epi16(-1);
  for (int x = 0; x < w; ++x) {
    const int j_lo = Max(0, x - min_d - w + 1);
    const int j_hi = Min(nd - 1, x - min_d);
    if (j_lo > j_hi) continue;
    const std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    const int u0 = kLanes + w - 1 - x + min_d;
    const __m256i lo = _mm256_set1_epi16(static_cast<short>(j_lo - 1));
    const __m256i hi = _mm256_set1_epi16(static_cast<short>(j_hi + 1));
    for (int k = j_lo & ~15; k <= j_hi; k += 16) {
      const __m256i idx = _mm256_add_epi16(lane, _mm256_set1_epi16(static_cast<short>(k)));
      const __m256i valid =
          _mm256_and_si256(_mm256_cmpgt_epi16(idx, lo), _mm256_cmpgt_epi16(hi, idx));
      const __m256i vs = Load(s + k);
      std::uint16_t* pv = value + u0 + k;
      std::int16_t* pb = index + u0 + k;
      const __m256i vv = Load(pv);
      const __m256i vb = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pb));
      const __m256i less = _mm256_andnot_si256(_mm256_cmpeq_epi16(vs, vv),
                                               _mm256_cmpeq_epi16(_mm256_min_epu16(vs, vv), vs));
      const __m256i better =
          _mm256_and_si256(valid, _mm256_or_si256(less, _mm256_cmpeq_epi16(vb, none)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(pv), _mm256_blendv_epi8(vv, vs, better));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(pb), _mm256_blendv_epi8(vb, idx, better));
    }
  }
  for (int xr = 0; xr < w; ++xr) a.best_right[xr] = index[kLanes + w - 1 - xr];
}

}  // namespace

const KernelTable* Avx2Kernels() {
  static const KernelTable table{"avx2",       CensusAvx2,       CostRowAvx2,
                                 PathRowAvx2,  AccumulateAvx2,   WtaRowAvx2,
                                 RightWtaAvx2, AggregateRowAvx2, NoNarrowFast};
  return &table;
}

}  // namespace aeroscan::stereo::internal
