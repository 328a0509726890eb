// AVX2 kernels: 16 lanes of 16 bits, or 32 of 8 bits for the byte costs and
// the narrow path rows; compiled with -mavx2 -mpopcnt -mbmi2 and only called
// when the CPU reports AVX2 (the stereo tests also run under an emulated
// AVX2-only CPU). No std:: templates here (see kernels_common.h).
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

// Census of 16 pixels at a time: one 16-bit compare per window neighbour,
// its result kept as one bit of four 16-bit code quarters, which are
// interleaved into the 64-bit codes at the end.
void CensusAvx2(const CensusArgs& a) {
  const int rw = a.window_width / 2, rh = a.window_height / 2;
  const int w = a.width, pw = w + 2 * rw + 16;  // 16 of slack for the last vector
  std::unique_ptr<std::uint16_t[]> rows(
      new std::uint16_t[static_cast<std::size_t>(pw) * a.window_height]);
  // Unsigned order by signed compare: flip the sign bit of both sides.
  const __m256i flip = _mm256_set1_epi16(static_cast<short>(0x8000));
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
    for (int x0 = 0; x0 < w; x0 += 16) {
      const __m256i c = _mm256_xor_si256(Load(centre + x0), flip);
      __m256i q[4] = {_mm256_setzero_si256(), _mm256_setzero_si256(), _mm256_setzero_si256(),
                      _mm256_setzero_si256()};
      int bit = 0;
      for (int ky = 0; ky < a.window_height; ++ky) {
        const std::uint16_t* nb_row = rows.get() + static_cast<std::size_t>(ky) * pw + x0;
        for (int kx = 0; kx < a.window_width; ++kx) {
          if (ky == rh && kx == rw) continue;
          const __m256i darker = _mm256_cmpgt_epi16(c, _mm256_xor_si256(Load(nb_row + kx), flip));
          const __m256i b = _mm256_set1_epi16(static_cast<short>(1u << (bit & 15)));
          q[bit >> 4] = _mm256_or_si256(q[bit >> 4], _mm256_and_si256(darker, b));
          ++bit;
        }
      }
      // 32-bit halves, then 64-bit codes; the unpacks work within 128-bit
      // halves, so pixels come out as 0-1 | 8-9, 2-3 | 10-11 and so on.
      const __m256i l01 = _mm256_unpacklo_epi16(q[0], q[1]),
                    h01 = _mm256_unpackhi_epi16(q[0], q[1]);
      const __m256i l23 = _mm256_unpacklo_epi16(q[2], q[3]),
                    h23 = _mm256_unpackhi_epi16(q[2], q[3]);
      const __m256i p0 = _mm256_unpacklo_epi32(l01, l23), p1 = _mm256_unpackhi_epi32(l01, l23);
      const __m256i p2 = _mm256_unpacklo_epi32(h01, h23), p3 = _mm256_unpackhi_epi32(h01, h23);
      alignas(32) std::uint64_t out[16];
      _mm256_store_si256(reinterpret_cast<__m256i*>(out), _mm256_permute2x128_si256(p0, p1, 0x20));
      _mm256_store_si256(reinterpret_cast<__m256i*>(out + 4),
                         _mm256_permute2x128_si256(p2, p3, 0x20));
      _mm256_store_si256(reinterpret_cast<__m256i*>(out + 8),
                         _mm256_permute2x128_si256(p0, p1, 0x31));
      _mm256_store_si256(reinterpret_cast<__m256i*>(out + 12),
                         _mm256_permute2x128_si256(p2, p3, 0x31));
      std::memcpy(codes + x0, out, sizeof(std::uint64_t) * Min(16, w - x0));
    }
  }
}

// Lanes lo .. hi of a 32-byte vector as a byte mask (lo, hi relative to the
// vector's first lane; any range).
inline __m256i ByteLanes(int lo, int hi) {
  const __m256i lane = _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16,
                                        17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
  lo = Min(Max(lo, -1), 32);
  hi = Min(Max(hi, -1), 32);
  return _mm256_and_si256(_mm256_cmpgt_epi8(lane, _mm256_set1_epi8(static_cast<char>(lo - 1))),
                          _mm256_cmpgt_epi8(_mm256_set1_epi8(static_cast<char>(hi + 1)), lane));
}

// Per-byte population count by two nibble lookups.
inline __m256i PopcountBytes(__m256i v) {
  const __m256i table = _mm256_setr_epi8(0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4, 0, 1, 1, 2,
                                         1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4);
  const __m256i low = _mm256_set1_epi8(0x0F);
  const __m256i lo = _mm256_and_si256(v, low);
  const __m256i hi = _mm256_and_si256(_mm256_srli_epi16(v, 4), low);
  return _mm256_add_epi8(_mm256_shuffle_epi8(table, lo), _mm256_shuffle_epi8(table, hi));
}

// The right row's census codes as eight byte planes in reversed order
// (entry kRevPad + w - 1 - xr), so that the samples x - d of consecutive d
// are consecutive; kRevPad entries of slack at both ends. With a pixel
// term, the right grey (and Birchfield-Tomasi's min / max) likewise.
// Layout in scratch: 8 planes, grey, min, max, each w + 2 * kRevPad bytes.
constexpr int kRevPad = 64;
void ReverseRightRow(const CostRowArgs& a, std::uint8_t* scratch) {
  const int w = a.width, pw = w + 2 * kRevPad;
  std::memset(scratch, 0, static_cast<std::size_t>(pw) * 11);
  std::uint8_t* rgrey = scratch + static_cast<std::size_t>(pw) * 8;
  std::uint8_t* rmin = rgrey + pw;
  std::uint8_t* rmax = rmin + pw;
  for (int k = 0; k < w; ++k) {
    const std::uint64_t code = a.census_right[w - 1 - k];
    for (int q = 0; q < 8; ++q)
      scratch[q * pw + kRevPad + k] = static_cast<std::uint8_t>(code >> (8 * q));
    if (a.pixel_lut != nullptr) {
      rgrey[kRevPad + k] = a.grey_right[w - 1 - k];
      if (a.birchfield_tomasi) {
        rmin[kRevPad + k] = a.right_min[w - 1 - k];
        rmax[kRevPad + k] = a.right_max[w - 1 - k];
      }
    }
  }
}

// Census Hamming distances of pixel x, lanes j .. j + 31, as bytes (lanes
// outside the image hold garbage for the caller to mask).
inline __m256i CensusBytes(const std::uint8_t* planes, int pw, int e, const __m256i* vcl) {
  __m256i v = _mm256_setzero_si256();
  for (int q = 0; q < 8; ++q) {
    const __m256i r = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(planes + q * pw + e));
    v = _mm256_add_epi8(v, PopcountBytes(_mm256_xor_si256(vcl[q], r)));
  }
  return v;
}

// Pixel x of a cost row: its lanes inside the image, j_lo .. j_hi; the
// reversed-row entry of its lane 0; its census code, one byte plane per
// vector.
struct CostPixel {
  CostPixel(const CostRowArgs& a, int x)
      : j_lo(Max(0, x - a.min_disparity - a.width + 1)),
        j_hi(Min(a.num_disparities - 1, x - a.min_disparity)),
        base(kRevPad + a.width - 1 - x + a.min_disparity) {
    const std::uint64_t cl = a.census_left[x];
    for (int q = 0; q < 8; ++q) census[q] = _mm256_set1_epi8(static_cast<char>(cl >> (8 * q)));
  }
  int j_lo, j_hi, base;
  __m256i census[8];
};

std::unique_ptr<std::uint8_t[]> OwnScratch(const CostRowArgs& a, std::uint8_t** scratch) {
  std::unique_ptr<std::uint8_t[]> own;
  *scratch = a.scratch;
  if (*scratch == nullptr) {
    own.reset(new std::uint8_t[CostRowScratch(a.width)]);
    *scratch = own.get();
  }
  return own;
}

// Byte costs (CostRowArgs::out8), 32 disparities per vector: census by byte
// planes and nibble popcounts, the pixel term by a 64-entry byte table read
// as four 16-entry shuffles. Needs the table to fit bytes and be constant
// beyond entry 63 (the caller checks).
void CostRowBytes(const CostRowArgs& a) {
  std::uint8_t* scratch = nullptr;
  const std::unique_ptr<std::uint8_t[]> own = OwnScratch(a, &scratch);
  ReverseRightRow(a, scratch);
  const int w = a.width, pw = w + 2 * kRevPad;
  const std::uint8_t* rgrey = scratch + static_cast<std::size_t>(pw) * 8;
  const std::uint8_t* rmin = rgrey + pw;
  const std::uint8_t* rmax = rmin + pw;
  const bool pixel = a.pixel_lut != nullptr;
  __m256i quarter[4];
  for (int q = 0; q < 4; ++q) {
    alignas(32) std::uint8_t t[32];
    for (int i = 0; i < 16; ++i) {
      t[i] = t[i + 16] = pixel ? static_cast<std::uint8_t>(a.pixel_lut[16 * q + i]) : 0;
    }
    quarter[q] = _mm256_load_si256(reinterpret_cast<const __m256i*>(t));
  }
  // The usual table, weight one: min(dissimilarity, truncation), no lookup.
  bool plain_min = pixel;
  for (int i = 0; pixel && i < 256; ++i) {
    plain_min = plain_min && a.pixel_lut[i] == Min(i, a.pixel_lut[255]);
  }
  const __m256i truncation = _mm256_set1_epi8(static_cast<char>(pixel ? a.pixel_lut[255] : 0));
  const __m256i cap = _mm256_set1_epi8(63);
  const __m256i low = _mm256_set1_epi8(0x0F);
  const __m256i border = _mm256_set1_epi8(static_cast<char>(a.border_cost));
  const __m256i pad = _mm256_set1_epi8(static_cast<char>(a.pad_cost));
  auto load = [](const std::uint8_t* p) {
    return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
  };
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint8_t* o = a.out8 + static_cast<std::size_t>(x) * a.stride;
    const CostPixel px(a, x);
    const int j_lo = px.j_lo, j_hi = px.j_hi, base = px.base;
    const __m256i* vcl = px.census;
    const __m256i il = _mm256_set1_epi8(static_cast<char>(pixel ? a.grey_left[x] : 0));
    const __m256i lmin =
        _mm256_set1_epi8(static_cast<char>(a.birchfield_tomasi ? a.left_min[x] : 0));
    const __m256i lmax =
        _mm256_set1_epi8(static_cast<char>(a.birchfield_tomasi ? a.left_max[x] : 0));
    for (int j = 0; j < a.stride; j += 32) {
      const __m256i outside =
          _mm256_blendv_epi8(pad, border, ByteLanes(0, a.num_disparities - 1 - j));
      __m256i* out = reinterpret_cast<__m256i*>(o + j);
      if (j + 31 < j_lo || j > j_hi) {
        _mm256_storeu_si256(out, outside);
        continue;
      }
      const int e = base + j;
      __m256i v = CensusBytes(scratch, pw, e, vcl);
      if (pixel) {
        const __m256i ir = load(rgrey + e);
        __m256i diss;
        if (a.birchfield_tomasi) {
          const __m256i d1 = _mm256_max_epu8(_mm256_subs_epu8(il, load(rmax + e)),
                                             _mm256_subs_epu8(load(rmin + e), il));
          const __m256i d2 =
              _mm256_max_epu8(_mm256_subs_epu8(ir, lmax), _mm256_subs_epu8(lmin, ir));
          diss = _mm256_min_epu8(d1, d2);
        } else {
          diss = _mm256_max_epu8(_mm256_subs_epu8(il, ir), _mm256_subs_epu8(ir, il));
        }
        __m256i term;
        if (plain_min) {
          term = _mm256_min_epu8(diss, truncation);
        } else {
          diss = _mm256_min_epu8(diss, cap);
          const __m256i lo = _mm256_and_si256(diss, low);
          const __m256i hi = _mm256_and_si256(_mm256_srli_epi16(diss, 4), low);
          term = _mm256_setzero_si256();
          for (int q = 0; q < 4; ++q) {
            const __m256i here = _mm256_cmpeq_epi8(hi, _mm256_set1_epi8(static_cast<char>(q)));
            term =
                _mm256_or_si256(term, _mm256_and_si256(here, _mm256_shuffle_epi8(quarter[q], lo)));
          }
        }
        v = _mm256_add_epi8(v, term);
      }
      _mm256_storeu_si256(out, _mm256_blendv_epi8(outside, v, ByteLanes(j_lo - j, j_hi - j)));
    }
  }
}

// 16-bit costs: the census distances by byte planes, widened; the pixel
// term (any table) added per lane afterwards.
void CostRowAvx2Wide(const CostRowArgs& a) {
  std::uint8_t* scratch = nullptr;
  const std::unique_ptr<std::uint8_t[]> own = OwnScratch(a, &scratch);
  ReverseRightRow(a, scratch);
  const int w = a.width, pw = w + 2 * kRevPad;
  const __m256i border = _mm256_set1_epi16(static_cast<short>(a.border_cost));
  const __m256i pad = _mm256_set1_epi16(static_cast<short>(a.pad_cost));
  for (int x = a.x_begin; x < a.x_end; ++x) {
    std::uint16_t* o = a.out + static_cast<std::size_t>(x) * a.stride;
    const CostPixel px(a, x);
    const int j_lo = px.j_lo, j_hi = px.j_hi, base = px.base;
    const __m256i* vcl = px.census;
    for (int j = 0; j < a.stride; j += 32) {
      const __m256i real = ByteLanes(0, a.num_disparities - 1 - j);
      const __m256i inside = ByteLanes(j_lo - j, j_hi - j);
      __m256i v = _mm256_setzero_si256();
      if (j + 31 >= j_lo && j <= j_hi) v = CensusBytes(scratch, pw, base + j, vcl);
      for (int half = 0; half < 2; ++half) {
        auto widen = [half](__m256i b) {
          return _mm256_cvtepi8_epi16(half == 0 ? _mm256_castsi256_si128(b)
                                                : _mm256_extracti128_si256(b, 1));
        };
        const __m256i outside = _mm256_blendv_epi8(pad, border, widen(real));
        const __m256i cost = _mm256_blendv_epi8(outside, widen(v), widen(inside));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(o + j + 16 * half), cost);
      }
    }
  }
  AddPixelTerm(a);
}

void CostRowAvx2(const CostRowArgs& a) {
  if (a.out8 != nullptr) {
    if (CostRowBytesFit(a)) {
      CostRowBytes(a);
    } else {
      CostRowToBytes(a, CostRowAvx2Wide);
    }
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
// min over the 32 bytes of v.
inline std::uint16_t HorizontalMin8(__m256i v) {
  __m128i m = _mm_min_epu8(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  m = _mm_and_si128(_mm_min_epu8(m, _mm_srli_si128(m, 1)), _mm_set1_epi16(0x00FF));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)));
}

// One 8-bit path step of NB vectors. The d - 1 and d + 1 neighbours come
// from byte shifts across the 128-bit halves; vector v's "down" and vector
// v - 1's "up" share one cross-half permute.
template <int NB>
inline void Step8(const __m256i* pr, const __m256i* c, std::uint16_t pmin, std::uint16_t p2,
                  __m256i vp1, __m256i* out) {
  const __m256i inf = _mm256_set1_epi8(-1);
  const __m256i vmp2 = _mm256_set1_epi8(static_cast<char>(SatAdd(pmin, p2)));
  const __m256i vpmin = _mm256_set1_epi8(static_cast<char>(pmin));
  // cross[v] = [high half of pr[v - 1], low half of pr[v]], INF beyond the ends.
  __m256i cross[NB + 1];
  for (int v = 0; v <= NB; ++v) {
    cross[v] = _mm256_permute2x128_si256(v > 0 ? pr[v - 1] : inf, v < NB ? pr[v] : inf, 0x21);
  }
  for (int v = 0; v < NB; ++v) {
    const __m256i down = _mm256_alignr_epi8(pr[v], cross[v], 15);   // lane i: pr[v][i - 1]
    const __m256i up = _mm256_alignr_epi8(cross[v + 1], pr[v], 1);  // lane i: pr[v][i + 1]
    __m256i t = _mm256_min_epu8(pr[v], _mm256_adds_epu8(_mm256_min_epu8(down, up), vp1));
    t = _mm256_min_epu8(t, vmp2);
    out[v] = _mm256_adds_epu8(c[v], _mm256_subs_epu8(t, vpmin));
  }
}

// The SGM-P step on 8-bit rows (AggregateRowArgs::narrow holds with priors
// too: every transition still costs at most P2 above the minimum). The
// predecessor goes to a buffer between INF pads, and the shifted lanes
// j - f and j - f ± 1 are read back from it unaligned.
template <int NB>
inline void Step8Prior(const __m256i* pr, const __m256i* c, std::uint16_t pmin, const PriorShift& s,
                       std::uint16_t p2, __m256i* out) {
  alignas(32) std::uint8_t buffer[32 * (NB + 2)];
  const __m256i inf = _mm256_set1_epi8(-1);
  _mm256_store_si256(reinterpret_cast<__m256i*>(buffer), inf);
  for (int v = 0; v < NB; ++v)
    _mm256_store_si256(reinterpret_cast<__m256i*>(buffer + 32 * (v + 1)), pr[v]);
  _mm256_store_si256(reinterpret_cast<__m256i*>(buffer + 32 * (NB + 1)), inf);
  const __m256i vpa = _mm256_set1_epi8(static_cast<char>(s.pa));
  const __m256i vpb = _mm256_set1_epi8(static_cast<char>(s.pb));
  const __m256i vpc = _mm256_set1_epi8(static_cast<char>(s.pc));
  const __m256i vmp2 = _mm256_set1_epi8(static_cast<char>(SatAdd(pmin, p2)));
  const __m256i vpmin = _mm256_set1_epi8(static_cast<char>(pmin));
  const std::uint8_t* q = buffer + 32 - s.f;
  auto load = [q](int at) { return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(q + at)); };
  for (int v = 0; v < NB; ++v) {
    __m256i t = _mm256_min_epu8(_mm256_adds_epu8(load(32 * v), vpa),
                                _mm256_adds_epu8(load(32 * v - 1), vpb));
    t = _mm256_min_epu8(t, _mm256_adds_epu8(load(32 * v + 1), vpc));
    t = _mm256_min_epu8(t, vmp2);
    out[v] = _mm256_adds_epu8(c[v], _mm256_subs_epu8(t, vpmin));
  }
}

// acc += the NB byte vectors l, widened without shuffles: acc[2v] holds
// the even lanes of vector v as 16 bits, acc[2v + 1] the odd ones (see
// StoreSums).
template <int NB>
inline void AddWide(__m256i* acc, const __m256i* l) {
  const __m256i even = _mm256_set1_epi16(0x00FF);
  for (int v = 0; v < NB; ++v) {
    acc[2 * v] = _mm256_adds_epu16(acc[2 * v], _mm256_and_si256(l[v], even));
    acc[2 * v + 1] = _mm256_adds_epu16(acc[2 * v + 1], _mm256_srli_epi16(l[v], 8));
  }
}

// sum_out = sum_in (when given) + acc in lane order: interleaving the even
// and odd lanes gives disparities 0-7 | 16-23 and 8-15 | 24-31 of each
// vector, and a swap of halves puts them in order. (Saturating addition of
// non-negative values is associative, so adding sum_in last changes nothing.)
template <int NB>
inline void StoreSums(const __m256i* acc, const std::uint16_t* sum_in, std::uint16_t* sum_out,
                      bool stream) {
  for (int v = 0; v < NB; ++v) {
    const __m256i lo = _mm256_unpacklo_epi16(acc[2 * v], acc[2 * v + 1]);
    const __m256i hi = _mm256_unpackhi_epi16(acc[2 * v], acc[2 * v + 1]);
    __m256i first = _mm256_permute2x128_si256(lo, hi, 0x20);
    __m256i second = _mm256_permute2x128_si256(lo, hi, 0x31);
    if (sum_in != nullptr) {
      first = _mm256_adds_epu16(first, Load(sum_in + 32 * v));
      second = _mm256_adds_epu16(second, Load(sum_in + 32 * v + 16));
    }
    __m256i* o = reinterpret_cast<__m256i*>(sum_out + 32 * v);
    if (stream) {
      _mm256_stream_si256(o, first);
      _mm256_stream_si256(o + 1, second);
    } else {
      _mm256_storeu_si256(o, first);
      _mm256_storeu_si256(o + 1, second);
    }
  }
}

// The fused row on narrow path rows, 32 lanes of 8 bits per vector
// (saturating arithmetic is exact under the narrow condition, see
// AggregateRowArgs), widened to 16 bits only for the sum.
template <int NB>
void AggregateRowNarrow(const AggregateRowArgs& a) {
  constexpr int kS = NB * 32;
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
  const __m256i vp1 = _mm256_set1_epi8(static_cast<char>(a.p1));
  __m256i hprev[NB];
  for (int v = 0; v < NB; ++v) hprev[v] = _mm256_setzero_si256();  // set at x_first
  std::uint16_t hmin = 0;
  for (int x = x_first; x != x_end; x += step) {
    __m256i c[NB], acc[2 * NB];
    if (a.cost8 != nullptr) {
      const std::uint8_t* cp = a.cost8 + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < NB; ++v)
        c[v] = _mm256_load_si256(reinterpret_cast<const __m256i*>(cp + 32 * v));
    } else {
      const std::uint16_t* cp = a.cost + static_cast<std::size_t>(x) * kS;
      for (int v = 0; v < NB; ++v) {
        // Every cost is below 256: pack to bytes, then undo packus' lane
        // interleave.
        const __m256i packed = _mm256_packus_epi16(Load(cp + 32 * v), Load(cp + 32 * v + 16));
        c[v] = _mm256_permute4x64_epi64(packed, 0xD8);
      }
    }
    for (int v = 0; v < 2 * NB; ++v) acc[v] = _mm256_setzero_si256();
    if (hd >= 0) {
      __m256i next[NB];
      if (x == x_first) {
        for (int v = 0; v < NB; ++v) next[v] = c[v];
      } else {
        const PathDirection& d = a.directions[hd];
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr)
          p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[x - d.rx]))];
        if (d.prior_step != nullptr) {
          Step8Prior<NB>(hprev, c, hmin, MakePriorShift(d.prior_step[x], a.p1), p2, next);
        } else {
          Step8<NB>(hprev, c, hmin, p2, vp1, next);
        }
      }
      __m256i m = next[0];
      for (int v = 0; v < NB; ++v) {
        hprev[v] = next[v];
        m = _mm256_min_epu8(m, next[v]);
      }
      hmin = HorizontalMin8(m);
      AddWide<NB>(acc, hprev);
      if (a.keep_horizontal) {
        a.directions[hd].out_min[x] = hmin;
        std::uint8_t* o = a.directions[hd].out8 + static_cast<std::size_t>(x) * kS;
        for (int v = 0; v < NB; ++v)
          _mm256_store_si256(reinterpret_cast<__m256i*>(o + 32 * v), hprev[v]);
      }
    }
    for (int q = 0; q < n_other; ++q) {
      const PathDirection& d = a.directions[other[q]];
      std::uint8_t* o = d.out8 + static_cast<std::size_t>(x) * kS;
      const int xp = x - d.rx;
      __m256i l[NB];
      if (d.prev8 == nullptr || xp < 0 || xp >= w) {
        for (int v = 0; v < NB; ++v) l[v] = c[v];
      } else {
        const std::uint8_t* pv = d.prev8 + static_cast<std::size_t>(xp) * kS;
        std::uint16_t p2 = a.p2;
        if (a.p2_lut != nullptr) p2 = a.p2_lut[std::abs(int(a.grey[x]) - int(d.grey_prev[xp]))];
        __m256i pr[NB];
        for (int v = 0; v < NB; ++v)
          pr[v] = _mm256_load_si256(reinterpret_cast<const __m256i*>(pv + 32 * v));
        if (d.prior_step != nullptr) {
          Step8Prior<NB>(pr, c, d.prev_min[xp], MakePriorShift(d.prior_step[x], a.p1), p2, l);
        } else {
          Step8<NB>(pr, c, d.prev_min[xp], p2, vp1, l);
        }
      }
      __m256i m = l[0];
      for (int v = 0; v < NB; ++v) {
        _mm256_store_si256(reinterpret_cast<__m256i*>(o + 32 * v), l[v]);
        m = _mm256_min_epu8(m, l[v]);
      }
      d.out_min[x] = HorizontalMin8(m);
      AddWide<NB>(acc, l);
    }
    const std::size_t at = static_cast<std::size_t>(x) * kS;
    StoreSums<NB>(acc, a.sum_in != nullptr ? a.sum_in + at : nullptr, a.sum_out + at, a.stream);
  }
  if (a.stream) _mm_sfence();
}

bool NarrowFastAvx2(int stride) { return stride % 32 == 0 && stride <= 512; }

void AggregateRowNarrowAvx2(const AggregateRowArgs& a) {
  switch (a.stride / 32) {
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
    case 8:
      return AggregateRowNarrow<8>(a);
    case 9:
      return AggregateRowNarrow<9>(a);
    case 10:
      return AggregateRowNarrow<10>(a);
    case 11:
      return AggregateRowNarrow<11>(a);
    case 12:
      return AggregateRowNarrow<12>(a);
    case 13:
      return AggregateRowNarrow<13>(a);
    case 14:
      return AggregateRowNarrow<14>(a);
    case 15:
      return AggregateRowNarrow<15>(a);
    default:
      return AggregateRowNarrow<16>(a);
  }
}

void AggregateRowAvx2(const AggregateRowArgs& a) {
  if (a.narrow) {
    int horizontal = 0;
    for (int k = 0; k < a.num_directions; ++k) {
      if (a.directions[k].ry == 0) ++horizontal;
    }
    if (horizontal <= 1 && NarrowFastAvx2(a.stride)) {
      AggregateRowNarrowAvx2(a);
      return;
    }
  }
  AggregateRowLoop<Avx2Step>(a);
}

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
                                 RightWtaAvx2, AggregateRowAvx2, NarrowFastAvx2};
  return &table;
}

}  // namespace aeroscan::stereo::internal
