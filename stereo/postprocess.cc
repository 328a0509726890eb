#include "stereo/internal/postprocess.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace aeroscan::stereo::internal {

namespace {

// Median of nine by the 19-exchange network (Paeth, Graphics Gems 1990).
inline float Median9(float* p) {
  auto s = [&](int a, int b) {
    if (p[a] > p[b]) std::swap(p[a], p[b]);
  };
  s(1, 2);
  s(4, 5);
  s(7, 8);
  s(0, 1);
  s(3, 4);
  s(6, 7);
  s(1, 2);
  s(4, 5);
  s(7, 8);
  s(0, 3);
  s(5, 8);
  s(4, 7);
  s(3, 6);
  s(1, 4);
  s(2, 5);
  s(4, 7);
  s(4, 2);
  s(6, 4);
  s(4, 2);
  return p[4];
}

// Median of the valid pixels of the 3x3 neighbourhood of (x, y); an even
// count takes the mean of the two middle values.
float MedianOfValid(const FloatImage& src, int x, int y) {
  const int w = src.width, h = src.height;
  float v[9] = {};
  int n = 0;
  for (int dy = -1; dy <= 1; ++dy) {
    const int yy = y + dy;
    if (yy < 0 || yy >= h) continue;
    for (int dx = -1; dx <= 1; ++dx) {
      const int xx = x + dx;
      if (xx < 0 || xx >= w) continue;
      const float s = src.at(xx, yy);
      if (!std::isnan(s)) v[n++] = s;
    }
  }
  if (n == 9) return Median9(v);
  for (int i = 1; i < n; ++i) {  // insertion sort: at most 8 values
    const float t = v[i];
    int k = i;
    for (; k > 0 && v[k - 1] > t; --k) v[k] = v[k - 1];
    v[k] = t;
  }
  return n % 2 == 1 ? v[n / 2] : 0.5f * (v[n / 2] + v[n / 2 - 1]);
}

// Interior pixel with an invalid neighbour: invalid values become +inf, a
// 25-exchange sorting network (Floyd; checked on all 0/1 inputs) sorts the
// nine without branches, and the valid ones are the first n.
float MedianOfValidInterior(const float* a, const float* b, const float* c, int x) {
  const float in[9] = {a[x - 1], a[x],     a[x + 1], b[x - 1], b[x],
                       b[x + 1], c[x - 1], c[x],     c[x + 1]};
  float v[9];
  int n = 0;
  for (int i = 0; i < 9; ++i) {
    const bool valid = !std::isnan(in[i]);
    v[i] = valid ? in[i] : INFINITY;
    n += valid ? 1 : 0;
  }
  static constexpr int kNet[25][2] = {{0, 1}, {3, 4}, {6, 7}, {1, 2}, {4, 5}, {7, 8}, {0, 1},
                                      {3, 4}, {6, 7}, {0, 3}, {3, 6}, {0, 3}, {1, 4}, {4, 7},
                                      {1, 4}, {2, 5}, {5, 8}, {2, 5}, {1, 3}, {5, 7}, {2, 6},
                                      {4, 6}, {2, 4}, {2, 3}, {5, 6}};
  for (const auto& e : kNet) {
    const float lo = std::min(v[e[0]], v[e[1]]), hi = std::max(v[e[0]], v[e[1]]);
    v[e[0]] = lo;
    v[e[1]] = hi;
  }
  return n % 2 == 1 ? v[n / 2] : 0.5f * (v[n / 2] + v[n / 2 - 1]);
}

inline float Med3(float a, float b, float c) {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

}  // namespace

// Rows are done in two steps that vectorise: each column of three is sorted
// once, and the median of nine is the median of (largest column minimum,
// median of column medians, smallest column maximum), exact for any nine
// values. Pixels with an invalid neighbour take the general path.
MedianScratch::MedianScratch(int width) : lo(width), mid(width), hi(width), bad(width) {}

void MedianFilterRow(const FloatImage& src, int y, float* out, MedianScratch& scratch) {
  const int w = src.width, h = src.height;
  std::vector<float>& lo = scratch.lo;
  std::vector<float>& mid = scratch.mid;
  std::vector<float>& hi = scratch.hi;
  std::vector<std::uint32_t>& bad =
      scratch.bad;  // all ones where the column holds an invalid pixel
  {
    {
      const float* b = src.data.data() + static_cast<std::size_t>(y) * w;
      std::memcpy(out, b, sizeof(float) * w);
      if (y == 0 || y == h - 1 || w < 3) {
        for (int x = 0; x < w; ++x) {
          if (!std::isnan(b[x])) out[x] = MedianOfValid(src, x, y);
        }
        return;
      }
      const float* a = b - w;
      const float* c = b + w;
      int x = 0;
#if defined(__SSE2__)
      for (; x + 4 <= w; x += 4) {
        const __m128 p = _mm_loadu_ps(a + x), q = _mm_loadu_ps(b + x), r = _mm_loadu_ps(c + x);
        const __m128 l1 = _mm_min_ps(p, q), h1 = _mm_max_ps(p, q), t = _mm_max_ps(l1, r);
        _mm_storeu_ps(lo.data() + x, _mm_min_ps(l1, r));
        _mm_storeu_ps(mid.data() + x, _mm_min_ps(h1, t));
        _mm_storeu_ps(hi.data() + x, _mm_max_ps(h1, t));
        const __m128 nan = _mm_or_ps(_mm_or_ps(_mm_cmpunord_ps(p, p), _mm_cmpunord_ps(q, q)),
                                     _mm_cmpunord_ps(r, r));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(bad.data() + x), _mm_castps_si128(nan));
      }
#endif
      for (; x < w; ++x) {
        const float p = a[x], q = b[x], r = c[x];
        const float l1 = std::min(p, q), h1 = std::max(p, q);
        const float t = std::max(l1, r);
        lo[x] = std::min(l1, r);
        mid[x] = std::min(h1, t);
        hi[x] = std::max(h1, t);
        bad[x] = std::isnan(p) || std::isnan(q) || std::isnan(r) ? 0xFFFFFFFFu : 0u;
      }
      x = 1;
#if defined(__SSE2__)
      for (; x + 5 <= w; x += 4) {
        auto med3 = [](__m128 u, __m128 v, __m128 t) {
          return _mm_max_ps(_mm_min_ps(u, v), _mm_min_ps(_mm_max_ps(u, v), t));
        };
        const __m128 mx =
            _mm_max_ps(_mm_max_ps(_mm_loadu_ps(lo.data() + x - 1), _mm_loadu_ps(lo.data() + x)),
                       _mm_loadu_ps(lo.data() + x + 1));
        const __m128 mn =
            _mm_min_ps(_mm_min_ps(_mm_loadu_ps(hi.data() + x - 1), _mm_loadu_ps(hi.data() + x)),
                       _mm_loadu_ps(hi.data() + x + 1));
        const __m128 md = med3(_mm_loadu_ps(mid.data() + x - 1), _mm_loadu_ps(mid.data() + x),
                               _mm_loadu_ps(mid.data() + x + 1));
        const __m128 m = med3(mx, md, mn);
        auto flags = [&](int i) {
          return _mm_castsi128_ps(
              _mm_loadu_si128(reinterpret_cast<const __m128i*>(bad.data() + i)));
        };
        const __m128 any = _mm_or_ps(_mm_or_ps(flags(x - 1), flags(x)), flags(x + 1));
        const __m128 o = _mm_loadu_ps(out + x);
        _mm_storeu_ps(out + x, _mm_or_ps(_mm_and_ps(any, o), _mm_andnot_ps(any, m)));
      }
#endif
      for (; x < w - 1; ++x) {
        const float mx = std::max(std::max(lo[x - 1], lo[x]), lo[x + 1]);
        const float mn = std::min(std::min(hi[x - 1], hi[x]), hi[x + 1]);
        const float md = Med3(mid[x - 1], mid[x], mid[x + 1]);
        const float m = Med3(mx, md, mn);
        out[x] = (bad[x - 1] | bad[x] | bad[x + 1]) != 0 ? out[x] : m;
      }
      if (!std::isnan(b[0])) out[0] = MedianOfValid(src, 0, y);
      if (!std::isnan(b[w - 1])) out[w - 1] = MedianOfValid(src, w - 1, y);
      for (x = 1; x < w - 1; ++x) {
        if (!std::isnan(b[x]) && (bad[x - 1] | bad[x] | bad[x + 1]) != 0)
          out[x] = MedianOfValidInterior(a, b, c, x);
      }
    }
  }
}

void MedianFilter3x3(FloatImage& d, int threads) {
  const FloatImage src = d;
  if (threads <= 0) threads = omp_get_max_threads();
#pragma omp parallel num_threads(threads)
  {
    MedianScratch scratch(d.width);
#pragma omp for schedule(static)
    for (int y = 0; y < d.height; ++y) MedianFilterRow(src, y, &d.at(0, y), scratch);
  }
}

// Breadth-first flood fill; the queue of one region is also its pixel list.
// Which neighbours connect is decided first, in plain loops over rows
// (bit 0: the right neighbour, bit 1: the one below), so that the fill
// itself only follows flags.
void FilterSpeckles(FloatImage& d, int max_size, double max_diff, SpeckleScratch* scratch) {
  if (max_size <= 0) return;
  const int w = d.width, h = d.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  float* v = d.data.data();
  SpeckleScratch own;
  SpeckleScratch& s = scratch != nullptr ? *scratch : own;
  s.link.resize(n);
  s.seen.assign(n, 0);
  s.queue.resize(n);
  std::vector<std::uint8_t>& link = s.link;
  const float diff = static_cast<float>(max_diff);
  // |a - b| <= max_diff as the double comparison, for floats a and b: the
  // float max_diff may round, so the exact test decides near it.
  auto close = [&](float a, float b) {
    const float e = std::abs(a - b);
    return e < diff ? true : (e > diff ? false : static_cast<double>(e) <= max_diff);
  };
  for (int y = 0; y < h; ++y) {
    const float* r = v + static_cast<std::size_t>(y) * w;
    std::uint8_t* l = link.data() + static_cast<std::size_t>(y) * w;
    for (int x = 0; x + 1 < w; ++x) {
      l[x] = (!std::isnan(r[x]) && !std::isnan(r[x + 1]) && close(r[x], r[x + 1])) ? 1 : 0;
    }
    l[w - 1] = 0;
    if (y + 1 < h) {
      const float* r2 = r + w;
      for (int x = 0; x < w; ++x) {
        if (!std::isnan(r[x]) && !std::isnan(r2[x]) && close(r[x], r2[x])) l[x] |= 2;
      }
    }
  }
  std::vector<std::uint8_t>& seen = s.seen;
  std::vector<std::int32_t>& queue = s.queue;
  for (std::size_t start = 0; start < n; ++start) {
    if (seen[start] != 0 || std::isnan(v[start])) continue;
    seen[start] = 1;
    queue[0] = static_cast<std::int32_t>(start);
    std::size_t head = 0, tail = 1;
    while (head < tail) {
      const std::int32_t p = queue[head++];
      const std::uint8_t lp = link[p];
      auto visit = [&](bool linked, std::int32_t q) {
        if (!linked || seen[q] != 0) return;
        seen[q] = 1;
        queue[tail++] = q;
      };
      visit(lp & 1, p + 1);
      visit(lp & 2, p + w);
      if (p >= 1) visit(link[p - 1] & 1, p - 1);
      if (p >= w) visit(link[p - w] & 2, p - w);
    }
    if (static_cast<int>(tail) < max_size) {
      for (std::size_t i = 0; i < tail; ++i) v[queue[i]] = NAN;
    }
  }
}

void FillHolesScanline(FloatImage& d) {
  const int w = d.width;
  for (int y = 0; y < d.height; ++y) {
    int x = 0;
    while (x < w) {
      if (!std::isnan(d.at(x, y))) {
        ++x;
        continue;
      }
      int end = x;
      while (end < w && std::isnan(d.at(end, y))) ++end;
      const float left = x > 0 ? d.at(x - 1, y) : NAN;
      const float right = end < w ? d.at(end, y) : NAN;
      float fill = NAN;
      if (!std::isnan(left) && !std::isnan(right)) {
        fill = std::min(left, right);
      } else if (!std::isnan(left)) {
        fill = left;
      } else {
        fill = right;
      }
      for (int k = x; k < end; ++k) d.at(k, y) = fill;
      x = end;
    }
  }
}

}  // namespace aeroscan::stereo::internal
