// AVX-512 kernels (32 lanes of 16 bits; AVX512BW, and VPOPCNTDQ for the
// census cost where the CPU has it); compiled with AVX-512 flags and only
// called when the CPU reports them. No std:: templates here (see
// kernels_common.h).
#include <immintrin.h>

#include "stereo/internal/kernels.h"
#include "stereo/internal/kernels_common.h"

namespace aeroscan::stereo::internal {
namespace {

inline std::uint16_t HorizontalMin(__m512i v) {
  const __m256i h = _mm256_min_epu16(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
}

inline __m512i Load(const std::uint16_t* p) { return _mm512_loadu_si512(p); }

struct Avx512Step {
  static std::uint16_t Standard(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                                std::uint16_t p1, std::uint16_t p2, std::uint16_t* o, int stride) {
    const __m512i vp1 = _mm512_set1_epi16(static_cast<short>(p1));
    const __m512i vmp2 = _mm512_set1_epi16(static_cast<short>(SatAdd(pmin, p2)));
    const __m512i vpmin = _mm512_set1_epi16(static_cast<short>(pmin));
    __m512i vmin = _mm512_set1_epi16(-1);
    for (int j = 0; j < stride; j += 32) {
      __m512i t = _mm512_min_epu16(
          Load(pv + j),
          _mm512_adds_epu16(_mm512_min_epu16(Load(pv + j - 1), Load(pv + j + 1)), vp1));
      t = _mm512_min_epu16(t, vmp2);
      const __m512i v = _mm512_adds_epu16(Load(c + j), _mm512_subs_epu16(t, vpmin));
      _mm512_storeu_si512(o + j, v);
      vmin = _mm512_min_epu16(vmin, v);
    }
    return HorizontalMin(vmin);
  }
  static std::uint16_t Prior(const std::uint16_t* c, const std::uint16_t* pv, std::uint16_t pmin,
                             const PriorShift& s, std::uint16_t /*p1*/, std::uint16_t p2,
                             std::uint16_t* o, int stride) {
    const __m512i vpa = _mm512_set1_epi16(static_cast<short>(s.pa));
    const __m512i vpb = _mm512_set1_epi16(static_cast<short>(s.pb));
    const __m512i vpc = _mm512_set1_epi16(static_cast<short>(s.pc));
    const __m512i vmp2 = _mm512_set1_epi16(static_cast<short>(SatAdd(pmin, p2)));
    const __m512i vpmin = _mm512_set1_epi16(static_cast<short>(pmin));
    __m512i vmin = _mm512_set1_epi16(-1);
    const std::uint16_t* q = pv - s.f;
    for (int j = 0; j < stride; j += 32) {
      __m512i t = _mm512_min_epu16(_mm512_adds_epu16(Load(q + j), vpa),
                                   _mm512_adds_epu16(Load(q + j - 1), vpb));
      t = _mm512_min_epu16(t, _mm512_adds_epu16(Load(q + j + 1), vpc));
      t = _mm512_min_epu16(t, vmp2);
      const __m512i v = _mm512_adds_epu16(Load(c + j), _mm512_subs_epu16(t, vpmin));
      _mm512_storeu_si512(o + j, v);
      vmin = _mm512_min_epu16(vmin, v);
    }
    return HorizontalMin(vmin);
  }
  static void Accumulate(const std::uint16_t* in, const std::uint16_t* const* outs, int n,
                         std::uint16_t* sum_out, int stride, bool stream) {
    for (int j = 0; j < stride; j += 32) {
      __m512i v = in != nullptr ? Load(in + j) : _mm512_setzero_si512();
      for (int k = 0; k < n; ++k) v = _mm512_adds_epu16(v, Load(outs[k] + j));
      if (stream) {
        _mm512_stream_si512(reinterpret_cast<__m512i*>(sum_out + j), v);
      } else {
        _mm512_storeu_si512(sum_out + j, v);
      }
    }
  }
  static void Fence(bool stream) {
    if (stream) _mm_sfence();
  }
};

// Census of 32 pixels at a time: one 16-bit compare per window neighbour
// gives a 32-bit mask, whose bytes set that neighbour's bit in the four
// vectors of eight 64-bit codes.
void CensusAvx512(const CensusArgs& a) {
  const int rw = a.window_width / 2, rh = a.window_height / 2;
  const int w = a.width, pw = w + 2 * rw + 32;  // 32 of slack for the last vector
  std::unique_ptr<std::uint16_t[]> rows(
      new std::uint16_t[static_cast<std::size_t>(pw) * a.window_height]);
  for (int y = a.row_begin; y < a.row_end; ++y) {
    for (int k = 0; k < a.window_height; ++k) {
      const int sy = Min(a.height - 1, Max(0, y + k - rh));
      const std::uint16_t* src = a.grey + static_cast<std::size_t>(sy) * w;
      std::uint16_t* dst = rows.get() + static_cast<std::size_t>(k) * pw;
      for (int i = 0; i < rw; ++i) {
        dst[i] = src[0];
        dst[rw + w + i] = src[w - 1];
      }
      std::memcpy(dst + rw, src, sizeof(std::uint16_t) * w);
      for (int i = rw + w + rw; i < pw; ++i) dst[i] = 0;
    }
    const std::uint16_t* centre = rows.get() + static_cast<std::size_t>(rh) * pw + rw;
    std::uint64_t* codes = a.codes + static_cast<std::size_t>(y) * w;
    for (int x0 = 0; x0 < w; x0 += 32) {
      const __m512i c = _mm512_loadu_si512(centre + x0);
      __m512i acc[4] = {_mm512_setzero_si512(), _mm512_setzero_si512(), _mm512_setzero_si512(),
                        _mm512_setzero_si512()};
      int bit = 0;
      for (int ky = 0; ky < a.window_height; ++ky) {
        const std::uint16_t* nb_row = rows.get() + static_cast<std::size_t>(ky) * pw + x0;
        for (int kx = 0; kx < a.window_width; ++kx) {
          if (ky == rh && kx == rw) continue;
          const __mmask32 m = _mm512_cmplt_epu16_mask(_mm512_loadu_si512(nb_row + kx), c);
          const __m512i b = _mm512_set1_epi64(static_cast<long long>(std::uint64_t{1} << bit));
          for (int q = 0; q < 4; ++q) {
            acc[q] = _mm512_mask_or_epi64(acc[q], static_cast<__mmask8>(m >> (8 * q)), acc[q], b);
          }
          ++bit;
        }
      }
      const int left = w - x0;
      for (int q = 0; q < 4; ++q) {
        const int n = Min(8, Max(0, left - 8 * q));
        if (n == 0) break;
        _mm512_mask_storeu_epi64(codes + x0 + 8 * q, static_cast<__mmask8>((1u << n) - 1u), acc[q]);
      }
    }
  }
}

bool HasVpopcnt() {
  static const bool has = __builtin_cpu_supports("avx512vpopcntdq");
  return has;
}

bool HasVbmi();

bool HasBitalg() {
  static const bool has = __builtin_cpu_supports("avx512bitalg");
  return has;
}

// Census cost with VPOPCNTQ: eight disparities per instruction; the right
// codes x-d, x-d-1, ... are loaded as one vector and reversed.
__attribute__((target("avx512vpopcntdq"))) void CostRowVpopcnt(const CostRowArgs& a) {
  const __m512i reverse = _mm512_setr_epi64(7, 6, 5, 4, 3, 2, 1, 0);
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    const std::uint64_t cl = a.census_left[x];
    const __m512i vcl = _mm512_set1_epi64(static_cast<long long>(cl));
    int j = 0;
    for (; j < Min(j_lo, a.num_disparities); ++j) o[j] = a.border_cost;
    const std::uint64_t* cr = a.census_right + (x - a.min_disparity);
    for (; j + 7 <= j_hi; j += 8) {
      const __m512i r = _mm512_permutexvar_epi64(reverse, _mm512_loadu_si512(cr - j - 7));
      const __m128i v = _mm512_cvtepi64_epi16(_mm512_popcnt_epi64(_mm512_xor_si512(vcl, r)));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(o + j), v);
    }
    for (; j <= j_hi; ++j) o[j] = static_cast<std::uint16_t>(__builtin_popcountll(cl ^ cr[-j]));
    for (; j < a.num_disparities; ++j) o[j] = a.border_cost;
    for (; j < a.stride; ++j) o[j] = a.pad_cost;
  }
}

// The pixel term 32 disparities at a time: right samples are loaded as one
// vector, widened and reversed; the table lookup is a permute over the
// table's first 32 entries, exact when the table is constant beyond them
// (truncation <= 31), else the scalar loop runs.
void AddPixelTermAvx512(const CostRowArgs& a) {
  if (a.pixel_lut == nullptr) return;
  for (int i = 32; i < 256; ++i) {
    if (a.pixel_lut[i] != a.pixel_lut[31]) {
      AddPixelTerm(a);
      return;
    }
  }
  const __m512i lut = _mm512_loadu_si512(a.pixel_lut);
  const __m512i rev = _mm512_set_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17,
                                       18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
  const __m512i cap = _mm512_set1_epi16(31);
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    const int base = x - a.min_disparity;
    const __m512i il = _mm512_set1_epi16(a.grey_left[x]);
    __m512i lmin = il, lmax = il;
    if (a.birchfield_tomasi) {
      lmin = _mm512_set1_epi16(a.left_min[x]);
      lmax = _mm512_set1_epi16(a.left_max[x]);
    }
    auto reversed = [&](const std::uint8_t* p, int j) {
      const __m256i bytes = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + base - j - 31));
      return _mm512_permutexvar_epi16(rev, _mm512_cvtepu8_epi16(bytes));
    };
    int j = j_lo;
    for (; j + 31 <= j_hi; j += 32) {
      const __m512i ir = reversed(a.grey_right, j);
      __m512i diss;
      if (a.birchfield_tomasi) {
        const __m512i d1 = _mm512_max_epu16(_mm512_subs_epu16(il, reversed(a.right_max, j)),
                                            _mm512_subs_epu16(reversed(a.right_min, j), il));
        const __m512i d2 =
            _mm512_max_epu16(_mm512_subs_epu16(ir, lmax), _mm512_subs_epu16(lmin, ir));
        diss = _mm512_min_epu16(d1, d2);
      } else {
        diss = _mm512_max_epu16(_mm512_subs_epu16(il, ir), _mm512_subs_epu16(ir, il));
      }
      const __m512i term = _mm512_permutexvar_epi16(_mm512_min_epu16(diss, cap), lut);
      _mm512_storeu_si512(o + j, _mm512_add_epi16(_mm512_loadu_si512(o + j), term));
    }
    const int il_s = a.grey_left[x];
    for (; j <= j_hi; ++j) {
      const int xr = base - j;
      const int ir = a.grey_right[xr];
      int diss = ir > il_s ? ir - il_s : il_s - ir;
      if (a.birchfield_tomasi) {
        const int d1 = Max(0, Max(il_s - a.right_max[xr], a.right_min[xr] - il_s));
        const int d2 = Max(0, Max(ir - a.left_max[x], a.left_min[x] - ir));
        diss = Min(d1, d2);
      }
      o[j] = static_cast<std::uint16_t>(o[j] + a.pixel_lut[diss]);
    }
  }
}

// Census and pixel term of 32 disparities at a time, on copies of the right
// row in reversed order (entry kRevPad + w - 1 - xr), so that the samples
// x - d of consecutive d are consecutive. The copies have kRevPad entries of
// slack at both ends; lanes outside the image take border_cost, lanes past
// num_disparities pad_cost, by mask. With BITALG the census codes are split
// into four 16-bit planes: 32 disparities take four XOR + VPOPCNTW + add.
constexpr int kRevPad = 64;
template <bool kPlanes>
__attribute__((target("avx512vpopcntdq,avx512bitalg"))) void CostRowReversed(
    const CostRowArgs& a, std::uint8_t* scratch) {
  const int w = a.width, pw = w + 2 * kRevPad;
  std::uint64_t* rcodes = reinterpret_cast<std::uint64_t*>(scratch);   // pw codes, or
  std::uint16_t* rplanes = reinterpret_cast<std::uint16_t*>(scratch);  // 4 planes of pw
  std::uint8_t* rgrey = scratch + static_cast<std::size_t>(pw) * sizeof(std::uint64_t);
  std::uint8_t* rmin = rgrey + pw;
  std::uint8_t* rmax = rmin + pw;
  std::memset(scratch, 0, static_cast<std::size_t>(pw) * (sizeof(std::uint64_t) + 3));
  const bool pixel = a.pixel_lut != nullptr;
  for (int k = 0; k < w; ++k) {
    const std::uint64_t code = a.census_right[w - 1 - k];
    if (kPlanes) {
      for (int q = 0; q < 4; ++q)
        rplanes[q * pw + kRevPad + k] = static_cast<std::uint16_t>(code >> (16 * q));
    } else {
      rcodes[kRevPad + k] = code;
    }
    if (pixel) {
      rgrey[kRevPad + k] = a.grey_right[w - 1 - k];
      if (a.birchfield_tomasi) {
        rmin[kRevPad + k] = a.right_min[w - 1 - k];
        rmax[kRevPad + k] = a.right_max[w - 1 - k];
      }
    }
  }
  const __m512i lut = pixel ? _mm512_loadu_si512(a.pixel_lut) : _mm512_setzero_si512();
  const __m512i cap = _mm512_set1_epi16(31);
  const __m512i border = _mm512_set1_epi16(static_cast<short>(a.border_cost));
  const __m512i pad = _mm512_set1_epi16(static_cast<short>(a.pad_cost));
  const __m512i lane = _mm512_set_epi16(31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17,
                                        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  auto widen = [](const std::uint8_t* p) {
    return _mm512_cvtepu8_epi16(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
  };
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    const int base = kRevPad + w - 1 - x + a.min_disparity;  // reversed entry of lane 0
    const std::uint64_t cl = a.census_left[x];
    const __m512i vcl = _mm512_set1_epi64(static_cast<long long>(cl));
    __m512i vclq[4];
    for (int q = 0; q < 4; ++q) vclq[q] = _mm512_set1_epi16(static_cast<short>(cl >> (16 * q)));
    const __m512i il = _mm512_set1_epi16(pixel ? a.grey_left[x] : 0);
    const __m512i lmin = _mm512_set1_epi16(a.birchfield_tomasi ? a.left_min[x] : 0);
    const __m512i lmax = _mm512_set1_epi16(a.birchfield_tomasi ? a.left_max[x] : 0);
    const __m512i vlo = _mm512_set1_epi16(static_cast<short>(j_lo));
    const __m512i vhi = _mm512_set1_epi16(static_cast<short>(j_hi));
    const __m512i vnd = _mm512_set1_epi16(static_cast<short>(a.num_disparities));
    for (int j = 0; j < a.stride; j += 32) {
      const __m512i idx = _mm512_add_epi16(lane, _mm512_set1_epi16(static_cast<short>(j)));
      if (j + 31 < j_lo || j > j_hi) {  // no lane in the image
        _mm512_storeu_si512(
            o + j, _mm512_mask_blend_epi16(_mm512_cmplt_epi16_mask(idx, vnd), pad, border));
        continue;
      }
      // Lanes outside [j_lo, j_hi] read slack entries whose results are masked.
      const int e = base + j;
      __m512i v;
      if (kPlanes) {
        v = _mm512_setzero_si512();
        for (int q = 0; q < 4; ++q) {
          const __m512i r = _mm512_loadu_si512(rplanes + q * pw + e);
          v = _mm512_add_epi16(v, _mm512_popcnt_epi16(_mm512_xor_si512(vclq[q], r)));
        }
      } else {
        __m128i q[4];
        for (int k = 0; k < 4; ++k) {
          q[k] = _mm512_cvtepi64_epi16(
              _mm512_popcnt_epi64(_mm512_xor_si512(vcl, _mm512_loadu_si512(rcodes + e + 8 * k))));
        }
        const __m256i lo = _mm256_inserti128_si256(_mm256_castsi128_si256(q[0]), q[1], 1);
        const __m256i hi = _mm256_inserti128_si256(_mm256_castsi128_si256(q[2]), q[3], 1);
        v = _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1);
      }
      if (pixel) {
        const __m512i ir = widen(rgrey + e);
        __m512i diss;
        if (a.birchfield_tomasi) {
          const __m512i d1 = _mm512_max_epu16(_mm512_subs_epu16(il, widen(rmax + e)),
                                              _mm512_subs_epu16(widen(rmin + e), il));
          const __m512i d2 =
              _mm512_max_epu16(_mm512_subs_epu16(ir, lmax), _mm512_subs_epu16(lmin, ir));
          diss = _mm512_min_epu16(d1, d2);
        } else {
          diss = _mm512_max_epu16(_mm512_subs_epu16(il, ir), _mm512_subs_epu16(ir, il));
        }
        v = _mm512_add_epi16(v, _mm512_permutexvar_epi16(_mm512_min_epu16(diss, cap), lut));
      }
      if (j < j_lo || j + 31 > j_hi) {
        const __mmask32 inside =
            _mm512_cmpge_epi16_mask(idx, vlo) & _mm512_cmple_epi16_mask(idx, vhi);
        const __m512i outside =
            _mm512_mask_blend_epi16(_mm512_cmplt_epi16_mask(idx, vnd), pad, border);
        v = _mm512_mask_blend_epi16(inside, outside, v);
      }
      _mm512_storeu_si512(o + j, v);
    }
  }
}

// Byte costs (CostRowArgs::out8) 64 disparities at a time, all in 8-bit
// lanes: the census codes as eight byte planes (XOR + VPOPCNTB), the pixel
// term on bytes with a 64-entry table lookup (VPERMB). As CostRowReversed
// otherwise. Needs a table of bytes, constant beyond entry 63, and a stride
// that is a multiple of 64.
__attribute__((target("avx512vbmi,avx512bitalg"))) void CostRowBytes(const CostRowArgs& a,
                                                                     std::uint8_t* scratch) {
  const int w = a.width, pw = w + 2 * kRevPad;
  std::uint8_t* planes = scratch;  // 8 planes of pw bytes, reversed order
  std::uint8_t* rgrey = scratch + static_cast<std::size_t>(pw) * 8;
  std::uint8_t* rmin = rgrey + pw;
  std::uint8_t* rmax = rmin + pw;
  std::memset(scratch, 0, static_cast<std::size_t>(pw) * 11);
  const bool pixel = a.pixel_lut != nullptr;
  for (int k = 0; k < w; ++k) {
    const std::uint64_t code = a.census_right[w - 1 - k];
    for (int q = 0; q < 8; ++q)
      planes[q * pw + kRevPad + k] = static_cast<std::uint8_t>(code >> (8 * q));
    if (pixel) {
      rgrey[kRevPad + k] = a.grey_right[w - 1 - k];
      if (a.birchfield_tomasi) {
        rmin[kRevPad + k] = a.right_min[w - 1 - k];
        rmax[kRevPad + k] = a.right_max[w - 1 - k];
      }
    }
  }
  alignas(64) std::uint8_t table[64] = {};
  if (pixel) {
    for (int i = 0; i < 64; ++i) table[i] = static_cast<std::uint8_t>(a.pixel_lut[i]);
  }
  const __m512i lut = _mm512_load_si512(table);
  const __m512i cap = _mm512_set1_epi8(63);
  const __m512i border = _mm512_set1_epi8(static_cast<char>(a.border_cost));
  const __m512i pad = _mm512_set1_epi8(static_cast<char>(a.pad_cost));
  auto lanes = [](int lo, int hi) -> __mmask64 {  // lanes lo .. hi of 0 .. 63
    lo = Max(lo, 0);
    hi = Min(hi, 63);
    if (hi < lo) return 0;
    const std::uint64_t upto = hi == 63 ? ~std::uint64_t{0} : (std::uint64_t{1} << (hi + 1)) - 1;
    return upto & ~((std::uint64_t{1} << lo) - 1);
  };
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint8_t* o = a.out8 + static_cast<std::size_t>(x) * a.stride;
    const int j_lo = Max(0, x - a.min_disparity - a.width + 1);
    const int j_hi = Min(a.num_disparities - 1, x - a.min_disparity);
    const int base = kRevPad + w - 1 - x + a.min_disparity;
    const std::uint64_t cl = a.census_left[x];
    __m512i vcl[8];
    for (int q = 0; q < 8; ++q) vcl[q] = _mm512_set1_epi8(static_cast<char>(cl >> (8 * q)));
    const __m512i il = _mm512_set1_epi8(static_cast<char>(pixel ? a.grey_left[x] : 0));
    const __m512i lmin =
        _mm512_set1_epi8(static_cast<char>(a.birchfield_tomasi ? a.left_min[x] : 0));
    const __m512i lmax =
        _mm512_set1_epi8(static_cast<char>(a.birchfield_tomasi ? a.left_max[x] : 0));
    for (int j = 0; j < a.stride; j += 64) {
      const __mmask64 real = lanes(0, a.num_disparities - 1 - j);
      const __mmask64 inside = lanes(j_lo - j, j_hi - j);
      const __m512i outside = _mm512_mask_blend_epi8(real, pad, border);
      if (inside == 0) {
        _mm512_store_si512(o + j, outside);
        continue;
      }
      const int e = base + j;
      __m512i v = _mm512_setzero_si512();
      for (int q = 0; q < 8; ++q) {
        const __m512i r = _mm512_loadu_si512(planes + q * pw + e);
        v = _mm512_add_epi8(v, _mm512_popcnt_epi8(_mm512_xor_si512(vcl[q], r)));
      }
      if (pixel) {
        const __m512i ir = _mm512_loadu_si512(rgrey + e);
        __m512i diss;
        if (a.birchfield_tomasi) {
          const __m512i d1 = _mm512_max_epu8(_mm512_subs_epu8(il, _mm512_loadu_si512(rmax + e)),
                                             _mm512_subs_epu8(_mm512_loadu_si512(rmin + e), il));
          const __m512i d2 =
              _mm512_max_epu8(_mm512_subs_epu8(ir, lmax), _mm512_subs_epu8(lmin, ir));
          diss = _mm512_min_epu8(d1, d2);
        } else {
          diss = _mm512_max_epu8(_mm512_subs_epu8(il, ir), _mm512_subs_epu8(ir, il));
        }
        v = _mm512_add_epi8(v, _mm512_permutexvar_epi8(_mm512_min_epu8(diss, cap), lut));
      }
      _mm512_store_si512(o + j, _mm512_mask_blend_epi8(inside, outside, v));
    }
  }
}

void CostRowAvx512Wide(const CostRowArgs& a);

void CostRowAvx512(const CostRowArgs& a) {
  if (a.out8 != nullptr) {
    bool bytes_fit = HasVbmi() && HasBitalg() && a.stride % 64 == 0;
    if (a.pixel_lut != nullptr) {
      for (int i = 0; i < 256; ++i) {
        bytes_fit =
            bytes_fit && a.pixel_lut[i] <= 255 && (i < 64 || a.pixel_lut[i] == a.pixel_lut[63]);
      }
    }
    if (!bytes_fit) {
      CostRowToBytes(a, CostRowAvx512Wide);
      return;
    }
    std::unique_ptr<std::uint8_t[]> own;
    std::uint8_t* scratch = a.scratch;
    if (scratch == nullptr) {
      own.reset(new std::uint8_t[CostRowScratch(a.width)]);
      scratch = own.get();
    }
    CostRowBytes(a, scratch);
    return;
  }
  CostRowAvx512Wide(a);
}

void CostRowAvx512Wide(const CostRowArgs& a) {
  bool lut_fits = true;  // the vector lookup covers the table's first 32 entries
  if (a.pixel_lut != nullptr) {
    for (int i = 32; i < 256; ++i) lut_fits = lut_fits && a.pixel_lut[i] == a.pixel_lut[31];
  }
  if (HasVpopcnt() && lut_fits) {
    std::unique_ptr<std::uint8_t[]> own;
    std::uint8_t* scratch = a.scratch;
    if (scratch == nullptr) {
      own.reset(new std::uint8_t[CostRowScratch(a.width)]);
      scratch = own.get();
    }
    if (HasBitalg()) {
      CostRowReversed<true>(a, scratch);
    } else {
      CostRowReversed<false>(a, scratch);
    }
    return;
  }
  if (HasVpopcnt()) {
    CostRowVpopcnt(a);
  } else {
    CostRowPopcount(a);
  }
  AddPixelTermAvx512(a);
}

void PathRowAvx512(const PathRowArgs& a) { PathRowLoop<Avx512Step>(a); }

void AccumulateAvx512(const AccumulateArgs& a) {
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    const std::size_t off = static_cast<std::size_t>(x) * a.block + kPathPad;
    for (int j = 0; j < a.stride; j += 32) {
      __m512i v = a.first ? _mm512_setzero_si512() : Load(s + j);
      for (int k = 0; k < a.num_paths; ++k) v = _mm512_adds_epu16(v, Load(a.paths[k] + off + j));
      _mm512_storeu_si512(s + j, v);
    }
  }
}

// As the AVX2 version, with mask registers.
void WtaRowAvx512(const WtaRowArgs& a) {
  if (a.num_disparities < 4) {
    ScalarKernels().wta_row(a);
    return;
  }
  const __m512i lane = _mm512_set_epi16(31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17,
                                        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i inf = _mm512_set1_epi16(-1);
  const int nd = a.num_disparities;
  for (int x = a.x_begin; x < a.x_end; ++x) {
    const std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    __m512i vmin = inf;
    for (int k = 0; k < nd; k += 32) {
      const int left = nd - k;
      const __mmask32 valid = left >= 32 ? 0xFFFFFFFFu : ((1u << left) - 1u);
      vmin = _mm512_mask_min_epu16(vmin, valid, vmin, Load(s + k));
    }
    const std::uint16_t m = HorizontalMin(vmin);
    const __m512i vm = _mm512_set1_epi16(static_cast<short>(m));
    int best = 0;
    for (int k = 0; k < nd; k += 32) {
      const __mmask32 eq = _mm512_cmpeq_epu16_mask(Load(s + k), vm);
      if (eq != 0) {
        best = k + __builtin_ctz(eq);
        break;
      }
    }
    __m512i vsec = inf;
    for (int k = 0; k < nd; k += 32) {
      const int left = nd - k;
      __mmask32 keep = left >= 32 ? 0xFFFFFFFFu : ((1u << left) - 1u);
      const __m512i idx = _mm512_add_epi16(lane, _mm512_set1_epi16(static_cast<short>(k)));
      const __m512i diff =
          _mm512_abs_epi16(_mm512_sub_epi16(idx, _mm512_set1_epi16(static_cast<short>(best))));
      keep &= _mm512_cmpgt_epi16_mask(diff, _mm512_set1_epi16(1));
      vsec = _mm512_mask_min_epu16(vsec, keep, vsec, Load(s + k));
    }
    a.best[x] = static_cast<std::int16_t>(best);
    a.best_sum[x] = m;
    a.second_sum[x] = HorizontalMin(vsec);
  }
}

// The fused row with the pixel's NV vectors held in registers: the
// horizontal direction's previous L never leaves them (its d±1 neighbours
// are lane shifts across the vectors), the other directions read their
// predecessor row, and the sum is accumulated on the way. Without priors.
template <int NV>
void AggregateRowFixed(const AggregateRowArgs& a) {
  constexpr int kS = NV * 32;
  const int w = a.width;
  int hd = -1;
  int other[kMaxGroupDirections];
  int n_other = 0;
  for (int k = 0; k < a.num_directions; ++k) {
    if (a.directions[k].ry == 0) {
      hd = k;
    } else {
      other[n_other++] = k;
    }
  }
  const bool reverse = hd >= 0 && a.directions[hd].rx < 0;
  const int x_first = reverse ? w - 1 : 0, x_end = reverse ? -1 : w, step = reverse ? -1 : 1;
  const __m512i inf = _mm512_set1_epi16(-1);
  const __m512i vp1 = _mm512_set1_epi16(static_cast<short>(a.p1));
  // lane i of "down" is L(j - 1): a[i - 1], lane 0 from the vector before;
  // lane i of "up" is L(j + 1): a[i + 1], lane 31 from the vector after.
  const __m512i idx_down =
      _mm512_set_epi16(30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13, 12,
                       11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0, 63);
  const __m512i idx_up =
      _mm512_set_epi16(32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14,
                       13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1);
  __m512i hprev[NV];
  std::uint16_t hmin = 0;
  for (int x = x_first; x != x_end; x += step) {
    const std::uint16_t* cp = a.cost + static_cast<std::size_t>(x) * kS;
    __m512i c[NV], acc[NV];
    for (int v = 0; v < NV; ++v) c[v] = Load(cp + 32 * v);
    if (a.sum_in != nullptr) {
      const std::uint16_t* sp = a.sum_in + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < NV; ++v) acc[v] = Load(sp + 32 * v);
    } else {
      for (int v = 0; v < NV; ++v) acc[v] = _mm512_setzero_si512();
    }
    if (hd >= 0) {
      __m512i m = inf;
      if (x == x_first) {
        for (int v = 0; v < NV; ++v) {
          hprev[v] = c[v];
          m = _mm512_min_epu16(m, c[v]);
        }
      } else {
        const PathDirection& d = a.directions[hd];
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr)
          p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[x - d.rx]))];
        const __m512i vmp2 = _mm512_set1_epi16(static_cast<short>(SatAdd(hmin, p2)));
        const __m512i vpmin = _mm512_set1_epi16(static_cast<short>(hmin));
        __m512i next[NV];
        for (int v = 0; v < NV; ++v) {
          const __m512i down =
              _mm512_permutex2var_epi16(hprev[v], idx_down, v > 0 ? hprev[v - 1] : inf);
          const __m512i up =
              _mm512_permutex2var_epi16(hprev[v], idx_up, v + 1 < NV ? hprev[v + 1] : inf);
          __m512i t =
              _mm512_min_epu16(hprev[v], _mm512_adds_epu16(_mm512_min_epu16(down, up), vp1));
          t = _mm512_min_epu16(t, vmp2);
          next[v] = _mm512_adds_epu16(c[v], _mm512_subs_epu16(t, vpmin));
          m = _mm512_min_epu16(m, next[v]);
        }
        for (int v = 0; v < NV; ++v) hprev[v] = next[v];
      }
      hmin = HorizontalMin(m);
      for (int v = 0; v < NV; ++v) acc[v] = _mm512_adds_epu16(acc[v], hprev[v]);
      if (a.keep_horizontal) {
        a.directions[hd].out_min[x] = hmin;
        std::uint16_t* o = a.directions[hd].out + static_cast<std::size_t>(x) * kS;
        for (int v = 0; v < NV; ++v) _mm512_store_si512(o + 32 * v, hprev[v]);
      }
    }
    for (int q = 0; q < n_other; ++q) {
      const PathDirection& d = a.directions[other[q]];
      std::uint16_t* o = d.out + static_cast<std::size_t>(x) * kS;
      const int xp = x - d.rx;
      __m512i m = inf;
      if (d.prev == nullptr || xp < 0 || xp >= w) {
        for (int v = 0; v < NV; ++v) {
          _mm512_store_si512(o + 32 * v, c[v]);
          m = _mm512_min_epu16(m, c[v]);
          acc[v] = _mm512_adds_epu16(acc[v], c[v]);
        }
      } else {
        const std::uint16_t* pv = d.prev + static_cast<std::size_t>(xp) * kS;
        const std::uint16_t pmin = d.prev_min[xp];
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr) p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[xp]))];
        const __m512i vmp2 = _mm512_set1_epi16(static_cast<short>(SatAdd(pmin, p2)));
        const __m512i vpmin = _mm512_set1_epi16(static_cast<short>(pmin));
        __m512i pr[NV];
        for (int v = 0; v < NV; ++v) pr[v] = _mm512_load_si512(pv + 32 * v);
        for (int v = 0; v < NV; ++v) {
          const __m512i down = _mm512_permutex2var_epi16(pr[v], idx_down, v > 0 ? pr[v - 1] : inf);
          const __m512i up = _mm512_permutex2var_epi16(pr[v], idx_up, v + 1 < NV ? pr[v + 1] : inf);
          __m512i t = _mm512_min_epu16(pr[v], _mm512_adds_epu16(_mm512_min_epu16(down, up), vp1));
          t = _mm512_min_epu16(t, vmp2);
          const __m512i l = _mm512_adds_epu16(c[v], _mm512_subs_epu16(t, vpmin));
          _mm512_store_si512(o + 32 * v, l);
          m = _mm512_min_epu16(m, l);
          acc[v] = _mm512_adds_epu16(acc[v], l);
        }
      }
      d.out_min[x] = HorizontalMin(m);
    }
    std::uint16_t* so = a.sum_out + static_cast<std::size_t>(x) * kS;
    if (a.stream) {
      for (int v = 0; v < NV; ++v)
        _mm512_stream_si512(reinterpret_cast<__m512i*>(so + 32 * v), acc[v]);
    } else {
      for (int v = 0; v < NV; ++v) _mm512_storeu_si512(so + 32 * v, acc[v]);
    }
  }
  if (a.stream) _mm_sfence();
}

bool HasVbmi() {
  static const bool has = __builtin_cpu_supports("avx512vbmi");
  return has;
}

// min over the 64 bytes of v, as a 16-bit value.
__attribute__((target("avx512vbmi"))) inline std::uint16_t HorizontalMin8(__m512i v) {
  const __m256i h = _mm256_min_epu8(_mm512_castsi512_si256(v), _mm512_extracti64x4_epi64(v, 1));
  const __m128i q = _mm_min_epu8(_mm256_castsi256_si128(h), _mm256_extracti128_si256(h, 1));
  const __m256i w = _mm256_cvtepu8_epi16(q);
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(w), _mm256_extracti128_si256(w, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
}

// One 8-bit path step of NB vectors (see AggregateRowNarrow).
template <int NB>
__attribute__((target("avx512vbmi"), always_inline)) inline void Step8(
    const __m512i* pr, const __m512i* c, std::uint16_t pmin, std::uint16_t p2, __m512i vp1,
    __m512i idx_down, __m512i idx_up, __m512i* out) {
  const __m512i inf = _mm512_set1_epi8(-1);
  const __m512i vmp2 = _mm512_set1_epi8(static_cast<char>(SatAdd(pmin, p2)));
  const __m512i vpmin = _mm512_set1_epi8(static_cast<char>(pmin));
  for (int v = 0; v < NB; ++v) {
    const __m512i down = _mm512_permutex2var_epi8(pr[v], idx_down, v > 0 ? pr[v - 1] : inf);
    const __m512i up = _mm512_permutex2var_epi8(pr[v], idx_up, v + 1 < NB ? pr[v + 1] : inf);
    __m512i t = _mm512_min_epu8(pr[v], _mm512_adds_epu8(_mm512_min_epu8(down, up), vp1));
    t = _mm512_min_epu8(t, vmp2);
    out[v] = _mm512_adds_epu8(c[v], _mm512_subs_epu8(t, vpmin));
  }
}

// Lane j: pr[v][j + k] across the vectors, INF beyond the ends, by a
// two-source byte permute; idx is ShiftIndex(lane, k), |k| <= kMaxPriorShift + 1.
__attribute__((target("avx512vbmi"), always_inline)) inline __m512i ShiftIndex(__m512i lane,
                                                                               int k) {
  return _mm512_add_epi8(lane, _mm512_set1_epi8(static_cast<char>(k < 0 ? 64 + k : k)));
}
template <int NB>
__attribute__((target("avx512vbmi"), always_inline)) inline __m512i Shifted(const __m512i* pr,
                                                                            int v, int k,
                                                                            __m512i idx) {
  const __m512i inf = _mm512_set1_epi8(-1);
  if (k == 0) return pr[v];
  if (k < 0) return _mm512_permutex2var_epi8(v > 0 ? pr[v - 1] : inf, idx, pr[v]);
  return _mm512_permutex2var_epi8(pr[v], idx, v + 1 < NB ? pr[v + 1] : inf);
}

// The SGM-P step on 8-bit rows: lane j reads the predecessor at j - f and
// j - f ± 1, from this vector and the one before or after it (Shifted).
template <int NB>
__attribute__((target("avx512vbmi"), always_inline)) inline void Step8Prior(
    const __m512i* pr, const __m512i* c, std::uint16_t pmin, const PriorShift& s, std::uint16_t p2,
    __m512i lane, __m512i* out) {
  const __m512i vpa = _mm512_set1_epi8(static_cast<char>(s.pa));
  const __m512i vpb = _mm512_set1_epi8(static_cast<char>(s.pb));
  const __m512i vpc = _mm512_set1_epi8(static_cast<char>(s.pc));
  const __m512i vmp2 = _mm512_set1_epi8(static_cast<char>(SatAdd(pmin, p2)));
  const __m512i vpmin = _mm512_set1_epi8(static_cast<char>(pmin));
  // Shifts -f (Δ = f), -f - 1 (Δ = f + 1) and -f + 1 (Δ = f - 1), their
  // permute indices once for all vectors.
  const int ka = -s.f, kb = -s.f - 1, kc = -s.f + 1;
  const __m512i ia = ShiftIndex(lane, ka), ib = ShiftIndex(lane, kb), ic = ShiftIndex(lane, kc);
  for (int v = 0; v < NB; ++v) {
    __m512i t = _mm512_min_epu8(_mm512_adds_epu8(Shifted<NB>(pr, v, ka, ia), vpa),
                                _mm512_adds_epu8(Shifted<NB>(pr, v, kb, ib), vpb));
    t = _mm512_min_epu8(t, _mm512_adds_epu8(Shifted<NB>(pr, v, kc, ic), vpc));
    t = _mm512_min_epu8(t, vmp2);
    out[v] = _mm512_adds_epu8(c[v], _mm512_subs_epu8(t, vpmin));
  }
}

// acc (2 * NB vectors of 16 bits) += the NB byte vectors l, widened.
template <int NB>
__attribute__((target("avx512vbmi"), always_inline)) inline void AddWide(__m512i* acc,
                                                                         const __m512i* l) {
  for (int v = 0; v < NB; ++v) {
    acc[2 * v] = _mm512_adds_epu16(acc[2 * v], _mm512_cvtepu8_epi16(_mm512_castsi512_si256(l[v])));
    acc[2 * v + 1] =
        _mm512_adds_epu16(acc[2 * v + 1], _mm512_cvtepu8_epi16(_mm512_extracti64x4_epi64(l[v], 1)));
  }
}

// The fused row on narrow path rows: as AggregateRowFixed with 64 lanes of
// 8 bits per vector (saturating arithmetic is exact under the narrow
// condition, see AggregateRowArgs), widened to 16 bits only for the sum.
template <int NB>
__attribute__((target("avx512vbmi"))) void AggregateRowNarrow(const AggregateRowArgs& a) {
  constexpr int kS = NB * 64;
  const int w = a.width;
  int hd = -1;
  int other[kMaxGroupDirections];
  int n_other = 0;
  for (int k = 0; k < a.num_directions; ++k) {
    if (a.directions[k].ry == 0) {
      hd = k;
    } else {
      other[n_other++] = k;
    }
  }
  const bool reverse = hd >= 0 && a.directions[hd].rx < 0;
  const int x_first = reverse ? w - 1 : 0, x_end = reverse ? -1 : w, step = reverse ? -1 : 1;
  const __m512i vp1 = _mm512_set1_epi8(static_cast<char>(a.p1));
  alignas(64) std::uint8_t down_idx[64], up_idx[64];
  for (int i = 0; i < 64; ++i) {
    down_idx[i] = static_cast<std::uint8_t>(i == 0 ? 127 : i - 1);
    up_idx[i] = static_cast<std::uint8_t>(i == 63 ? 64 : i + 1);
  }
  const __m512i idx_down = _mm512_load_si512(down_idx);
  const __m512i idx_up = _mm512_load_si512(up_idx);
  alignas(64) std::uint8_t lanes[64];
  for (int i = 0; i < 64; ++i) lanes[i] = static_cast<std::uint8_t>(i);
  const __m512i lane = _mm512_load_si512(lanes);
  __m512i hprev[NB];
  std::uint16_t hmin = 0;
  for (int x = x_first; x != x_end; x += step) {
    __m512i c[NB], acc[2 * NB];
    if (a.cost8 != nullptr) {
      const std::uint8_t* cp = a.cost8 + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < NB; ++v) c[v] = _mm512_load_si512(cp + 64 * v);
    } else {
      const std::uint16_t* cp = a.cost + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < NB; ++v) {
        const __m256i lo = _mm512_cvtepi16_epi8(Load(cp + 64 * v));
        const __m256i hi = _mm512_cvtepi16_epi8(Load(cp + 64 * v + 32));
        c[v] = _mm512_inserti64x4(_mm512_castsi256_si512(lo), hi, 1);
      }
    }
    if (a.sum_in != nullptr) {
      const std::uint16_t* sp = a.sum_in + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < 2 * NB; ++v) acc[v] = Load(sp + 32 * v);
    } else {
      for (int v = 0; v < 2 * NB; ++v) acc[v] = _mm512_setzero_si512();
    }
    if (hd >= 0) {
      __m512i next[NB];
      if (x == x_first) {
        for (int v = 0; v < NB; ++v) next[v] = c[v];
      } else {
        const PathDirection& d = a.directions[hd];
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr)
          p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[x - d.rx]))];
        if (d.prior_step != nullptr) {
          Step8Prior<NB>(hprev, c, hmin, MakePriorShift(d.prior_step[x], a.p1), p2, lane, next);
        } else {
          Step8<NB>(hprev, c, hmin, p2, vp1, idx_down, idx_up, next);
        }
      }
      __m512i m = next[0];
      for (int v = 0; v < NB; ++v) {
        hprev[v] = next[v];
        m = _mm512_min_epu8(m, next[v]);
      }
      hmin = HorizontalMin8(m);
      AddWide<NB>(acc, hprev);
      if (a.keep_horizontal) {
        a.directions[hd].out_min[x] = hmin;
        std::uint8_t* o = a.directions[hd].out8 + static_cast<std::size_t>(x) * kS;
        for (int v = 0; v < NB; ++v) _mm512_store_si512(o + 64 * v, hprev[v]);
      }
    }
    for (int q = 0; q < n_other; ++q) {
      const PathDirection& d = a.directions[other[q]];
      std::uint8_t* o = d.out8 + static_cast<std::size_t>(x) * kS;
      const int xp = x - d.rx;
      __m512i l[NB];
      if (d.prev8 == nullptr || xp < 0 || xp >= w) {
        for (int v = 0; v < NB; ++v) l[v] = c[v];
      } else {
        const std::uint8_t* pv = d.prev8 + static_cast<std::size_t>(xp) * kS;
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr) p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[xp]))];
        __m512i pr[NB];
        for (int v = 0; v < NB; ++v) pr[v] = _mm512_load_si512(pv + 64 * v);
        if (d.prior_step != nullptr) {
          Step8Prior<NB>(pr, c, d.prev_min[xp], MakePriorShift(d.prior_step[x], a.p1), p2, lane, l);
        } else {
          Step8<NB>(pr, c, d.prev_min[xp], p2, vp1, idx_down, idx_up, l);
        }
      }
      __m512i m = l[0];
      for (int v = 0; v < NB; ++v) {
        _mm512_store_si512(o + 64 * v, l[v]);
        m = _mm512_min_epu8(m, l[v]);
      }
      d.out_min[x] = HorizontalMin8(m);
      AddWide<NB>(acc, l);
    }
    std::uint16_t* so = a.sum_out + static_cast<std::size_t>(x) * kS;
    if (a.stream) {
      for (int v = 0; v < 2 * NB; ++v)
        _mm512_stream_si512(reinterpret_cast<__m512i*>(so + 32 * v), acc[v]);
    } else {
      for (int v = 0; v < 2 * NB; ++v) _mm512_storeu_si512(so + 32 * v, acc[v]);
    }
  }
  if (a.stream) _mm_sfence();
}

bool NarrowFastAvx512(int stride) { return HasVbmi() && stride % 64 == 0 && stride <= 512; }

void AggregateRowAvx512(const AggregateRowArgs& a) {
  if (a.narrow) {
    int horizontal = 0;
    for (int k = 0; k < a.num_directions; ++k) {
      if (a.directions[k].ry == 0) ++horizontal;
    }
    if (horizontal > 1 || !NarrowFastAvx512(a.stride)) {
      AggregateRowLoop<Avx512Step>(a);
      return;
    }
    switch (a.stride / 64) {
      case 1:
        return AggregateRowNarrow<1>(a);
      case 2:
        return AggregateRowNarrow<2>(a);
      case 3:
        return AggregateRowNarrow<3>(a);
      case 4:
        return AggregateRowNarrow<4>(a);
      case 5:
        return AggregateRowNarrow<5>(a);
      case 6:
        return AggregateRowNarrow<6>(a);
      case 7:
        return AggregateRowNarrow<7>(a);
      default:
        return AggregateRowNarrow<8>(a);
    }
  }
  bool fixed = a.stride <= 16 * 32;
  int horizontal = 0;
  for (int k = 0; k < a.num_directions; ++k) {
    if (a.directions[k].prior_step != nullptr) fixed = false;
    if (a.directions[k].ry == 0) ++horizontal;
  }
  if (!fixed || horizontal > 1) {
    AggregateRowLoop<Avx512Step>(a);
    return;
  }
  switch (a.stride / 32) {
    case 1:
      return AggregateRowFixed<1>(a);
    case 2:
      return AggregateRowFixed<2>(a);
    case 3:
      return AggregateRowFixed<3>(a);
    case 4:
      return AggregateRowFixed<4>(a);
    case 5:
      return AggregateRowFixed<5>(a);
    case 6:
      return AggregateRowFixed<6>(a);
    case 7:
      return AggregateRowFixed<7>(a);
    case 8:
      return AggregateRowFixed<8>(a);
    case 9:
      return AggregateRowFixed<9>(a);
    case 10:
      return AggregateRowFixed<10>(a);
    case 11:
      return AggregateRowFixed<11>(a);
    case 12:
      return AggregateRowFixed<12>(a);
    case 13:
      return AggregateRowFixed<13>(a);
    case 14:
      return AggregateRowFixed<14>(a);
    case 15:
      return AggregateRowFixed<15>(a);
    default:
      return AggregateRowFixed<16>(a);
  }
}

// Right-view winner as RightWtaSweep, 32 lanes at a time: the best value and
// lane per right pixel are kept in reversed order (u = width - 1 - xr), so
// that the lanes j of left pixel x map onto consecutive entries.
void RightWtaAvx512(const RightWtaArgs& a) {
  const int w = a.width, nd = a.num_disparities, min_d = a.min_disparity;
  std::uint16_t* value = a.scratch;
  std::int16_t* index = reinterpret_cast<std::int16_t*>(a.scratch + w + 2 * kLanes);
  for (int i = 0; i < w + 2 * kLanes; ++i) {
    value[i] = kInf;
    index[i] = -1;
  }
  const __m512i lane = _mm512_set_epi16(31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17,
                                        16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i none = _mm512_set1_epi16(-1);
  for (int x = 0; x < w; ++x) {
    const int j_lo = Max(0, x - min_d - w + 1);
    const int j_hi = Min(nd - 1, x - min_d);
    if (j_lo > j_hi) continue;
    const std::uint16_t* s = a.sum + static_cast<std::size_t>(x) * a.stride;
    const int u0 = kLanes + w - 1 - x + min_d;  // entry of lane j is u0 + j
    for (int k = j_lo & ~31; k <= j_hi; k += 32) {
      const __m512i idx = _mm512_add_epi16(lane, _mm512_set1_epi16(static_cast<short>(k)));
      const __mmask32 valid =
          _mm512_cmpge_epi16_mask(idx, _mm512_set1_epi16(static_cast<short>(j_lo))) &
          _mm512_cmple_epi16_mask(idx, _mm512_set1_epi16(static_cast<short>(j_hi)));
      const __m512i vs = Load(s + k);
      const __m512i vv = Load(value + u0 + k);
      const __m512i vb = _mm512_loadu_si512(index + u0 + k);
      const __mmask32 better =
          valid & (_mm512_cmplt_epu16_mask(vs, vv) | _mm512_cmpeq_epi16_mask(vb, none));
      _mm512_mask_storeu_epi16(value + u0 + k, better, vs);
      _mm512_mask_storeu_epi16(index + u0 + k, better, idx);
    }
  }
  for (int xr = 0; xr < w; ++xr) a.best_right[xr] = index[kLanes + w - 1 - xr];
}

}  // namespace

const KernelTable* Avx512Kernels() {
  static const KernelTable table{"avx512",       CensusAvx512,       CostRowAvx512,
                                 PathRowAvx512,  AccumulateAvx512,   WtaRowAvx512,
                                 RightWtaAvx512, AggregateRowAvx512, NarrowFastAvx512};
  return &table;
}

}  // namespace aeroscan::stereo::internal
