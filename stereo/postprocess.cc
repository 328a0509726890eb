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

std::vector<std::uint8_t> OccludedInvalidPixels(const FloatImage& d,
                                                const std::vector<int>& right_disparity) {
  const int w = d.width, h = d.height;
  std::vector<std::uint8_t> occluded(static_cast<std::size_t>(w) * h, 0);
  std::vector<std::uint8_t> seen(w);
  for (int y = 0; y < h; ++y) {
    const int* dr = right_disparity.data() + static_cast<std::size_t>(y) * w;
    std::fill(seen.begin(), seen.end(), 0);
    auto mark = [&](long long x0, long long x1) {
      for (long long x = std::max(0LL, x0); x <= std::min<long long>(w - 1, x1); ++x) seen[x] = 1;
    };
    for (int xr = 0; xr < w; ++xr) {
      if (dr[xr] == kNoRightDisparity) continue;
      const long long xl = static_cast<long long>(xr) + dr[xr];
      mark(xl, xl);
      if (xr + 1 < w && dr[xr + 1] != kNoRightDisparity && std::abs(dr[xr + 1] - dr[xr]) <= 1) {
        mark(xl, static_cast<long long>(xr) + 1 + dr[xr + 1]);
      }
    }
    const float* row = &d.data[static_cast<std::size_t>(y) * w];
    for (int x = 0; x < w; ++x) {
      if (std::isnan(row[x]) && seen[x] == 0) occluded[static_cast<std::size_t>(y) * w + x] = 1;
    }
  }
  return occluded;
}

void FillHolesByClass(FloatImage& d, const std::vector<std::uint8_t>& occluded) {
  const int w = d.width, h = d.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int32_t> hole_index(n, -1);
  std::int32_t holes = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isnan(d.data[i])) hole_index[i] = holes++;
  }
  if (holes == 0) return;
  constexpr int kDirs = 8;
  // found[hole * kDirs + k]: nearest valid value seen from the hole along
  // direction k (NaN: none). One pass per direction, in an order where the
  // pixel one step back has been visited: its value or what it saw carries on.
  std::vector<float> found(static_cast<std::size_t>(holes) * kDirs, NAN);
  std::vector<float> carried(n);
  static constexpr int kStep[kDirs][2] = {{1, 0}, {-1, 0}, {0, 1},  {0, -1},
                                          {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  for (int k = 0; k < kDirs; ++k) {
    const int sx = kStep[k][0], sy = kStep[k][1];  // look back towards p - s
    for (int i = 0; i < h; ++i) {
      const int y = sy >= 0 ? i : h - 1 - i;
      for (int j = 0; j < w; ++j) {
        const int x = sx >= 0 ? j : w - 1 - j;
        const int xp = x - sx, yp = y - sy;
        float seen = NAN;
        if (xp >= 0 && xp < w && yp >= 0 && yp < h) {
          const std::size_t q = static_cast<std::size_t>(yp) * w + xp;
          seen = std::isnan(d.data[q]) ? carried[q] : d.data[q];
        }
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        carried[p] = seen;
        if (hole_index[p] >= 0) found[static_cast<std::size_t>(hole_index[p]) * kDirs + k] = seen;
      }
    }
  }
  for (std::size_t p = 0; p < n; ++p) {
    if (hole_index[p] < 0) continue;
    float v[kDirs];
    int m = 0;
    for (int k = 0; k < kDirs; ++k) {
      const float f = found[static_cast<std::size_t>(hole_index[p]) * kDirs + k];
      if (!std::isnan(f)) v[m++] = f;
    }
    if (m == 0) continue;
    std::sort(v, v + m);
    if (occluded[p] != 0) {
      d.data[p] = v[std::min(1, m - 1)];
    } else {
      d.data[p] = m % 2 == 1 ? v[m / 2] : 0.5f * (v[m / 2 - 1] + v[m / 2]);
    }
  }
}

namespace {

// Samples are binned by disparity (1/64 px bins, in value order): the bin
// holding the median is found from the bin weights, and only its few
// samples are sorted. The result is the weighted median of a full sort at a
// fraction of its cost.
constexpr float kBinsPerPixel = 64;
// Every second row and column of the window: a quarter of the work, and on
// the shared Middlebury pairs as accurate as the full window.
constexpr int kSampleStep = 2;

// One window's samples (every kSampleStep-th row and column, even offsets
// from the centre): bin, colour weight against the centre (0 for an invalid
// sample, which sits in bin 0) and disparity; returns how many. Branch-free,
// since whether a sample is valid does not follow a pattern.
inline int GatherWindow(const FloatImage& src, const GuidedMedianGuide& guide, int radius, int x,
                        int y, int band_begin, const std::int32_t* bin_of, const float* weight_of,
                        std::int32_t* sample_bin, float* sample_weight, float* sample_value) {
  const int w = src.width, h = src.height, c = guide.channels, step = guide.pixel_stride;
  // The first row and column at or inside the border with the centre's parity.
  const int y0 = y - std::min(y, radius) / kSampleStep * kSampleStep;
  const int y1 = std::min(h - 1, y + radius);
  const int x0 = x - std::min(x, radius) / kSampleStep * kSampleStep;
  const int x1 = std::min(w - 1, x + radius);
  const std::uint8_t* centre = guide.pixels + (static_cast<std::size_t>(y) * w + x) * step;
  int n = 0;
  for (int yy = y0; yy <= y1; yy += kSampleStep) {
    const std::int32_t* brow = bin_of + static_cast<std::size_t>(yy - band_begin) * w;
    const float* drow = &src.data[static_cast<std::size_t>(yy) * w];
    const std::uint8_t* grow = guide.pixels + static_cast<std::size_t>(yy) * w * step;
    for (int xx = x0; xx <= x1; xx += kSampleStep, ++n) {
      const std::uint8_t* p = grow + xx * step;
      int diff = 0;
      for (int k = 0; k < c; ++k) diff = std::max(diff, std::abs(p[k] - centre[k]));
      const int bin = brow[xx];
      sample_bin[n] = std::max(bin, 0);
      sample_weight[n] = bin < 0 ? 0.0f : weight_of[diff];
      sample_value[n] = drow[xx];
    }
  }
  return n;
}

// The weighted median of n gathered samples: the bin where the running
// weight reaches half, then a sort of that bin's samples only (`centre`, the
// window's own value, when that bin holds none). Leaves bin_weight all zero
// for the next window.
inline float MedianOfSamples(float centre, int n, int bins, const std::int32_t* sample_bin,
                             const float* sample_weight, const float* sample_value,
                             double* bin_weight, std::vector<std::pair<float, float>>* in_bin) {
  double total = 0;
  int first_bin = bins, last_bin = 0;
  for (int k = 0; k < n; ++k) {
    bin_weight[sample_bin[k]] += sample_weight[k];
    total += sample_weight[k];
    const bool valid = sample_weight[k] > 0;
    first_bin = std::min(first_bin, valid ? sample_bin[k] : bins);
    last_bin = std::max(last_bin, sample_bin[k]);
  }
  first_bin = std::min(first_bin, last_bin);
  const double half = 0.5 * total;
  double below = 0;
  int median_bin = last_bin;
  for (int b = first_bin; b <= last_bin; ++b) {
    if (below + bin_weight[b] >= half) {
      median_bin = b;
      break;
    }
    below += bin_weight[b];
  }
  bin_weight[0] = 0;
  for (int b = first_bin; b <= last_bin; ++b) bin_weight[b] = 0;
  in_bin->resize(n);
  std::pair<float, float>* candidates = in_bin->data();
  int m = 0;
  float bin_lo = INFINITY, bin_hi = -INFINITY;
  for (int k = 0; k < n; ++k) {
    candidates[m] = {sample_value[k], sample_weight[k]};
    const bool take = sample_bin[k] == median_bin && sample_weight[k] > 0;
    bin_lo = take ? std::min(bin_lo, sample_value[k]) : bin_lo;
    bin_hi = take ? std::max(bin_hi, sample_value[k]) : bin_hi;
    m += take ? 1 : 0;
  }
  // After the median and the hole filling, the bin often holds one value
  // only: then it is the answer, without sorting.
  if (bin_lo == bin_hi) return bin_lo;
  std::sort(candidates, candidates + m);
  double acc = below;
  float out = centre;
  for (int k = 0; k < m; ++k) {
    acc += candidates[k].second;
    out = candidates[k].first;
    if (acc >= half) break;
  }
  return out;
}

}  // namespace

void GuidedWeightedMedianRows(const FloatImage& src, const GuidedMedianGuide& guide, int radius,
                              double sigma, int row_begin, int row_end, FloatImage* dst,
                              GuidedMedianScratch* scratch, const std::uint8_t* centres) {
  const int w = src.width, h = src.height;
  float weight_of[256];
  for (int i = 0; i < 256; ++i) weight_of[i] = static_cast<float>(std::exp(-i / sigma));
  float lowest = INFINITY, highest = -INFINITY;
  for (float v : src.data) {
    if (std::isnan(v)) continue;
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
  }
  if (!(lowest <= highest)) {
    for (int y = row_begin; y < row_end; ++y) {
      for (int x = 0; x < w; ++x) {
        if (centres == nullptr || centres[static_cast<std::size_t>(y) * w + x] != 0)
          dst->at(x, y) = src.at(x, y);
      }
    }
    return;
  }
  const int bins = static_cast<int>((highest - lowest) * kBinsPerPixel) + 1;
  std::vector<double>& bin_weight = scratch->bin_weight;
  bin_weight.assign(bins, 0.0);
  // Bin of every pixel of the rows the windows reach (-1: invalid).
  const int band_begin = std::max(0, row_begin - radius);
  const int band_end = std::min(h, row_end + radius);
  std::vector<std::int32_t>& bin_of = scratch->bin_of;
  bin_of.resize(static_cast<std::size_t>(band_end - band_begin) * w);
  for (int y = band_begin; y < band_end; ++y) {
    for (int x = 0; x < w; ++x) {
      const float v = src.at(x, y);
      bin_of[static_cast<std::size_t>(y - band_begin) * w + x] =
          std::isnan(v) ? -1 : static_cast<std::int32_t>((v - lowest) * kBinsPerPixel);
    }
  }
  const int max_samples = (radius / kSampleStep * 2 + 1) * (radius / kSampleStep * 2 + 1);
  scratch->sample_bin.resize(max_samples);
  scratch->sample_weight.resize(max_samples);
  scratch->sample_value.resize(max_samples);
  for (int y = row_begin; y < row_end; ++y) {
    for (int x = 0; x < w; ++x) {
      if (centres != nullptr && centres[static_cast<std::size_t>(y) * w + x] == 0) continue;
      float& out = dst->at(x, y);
      out = src.at(x, y);
      if (std::isnan(out)) continue;
      const int n = GatherWindow(src, guide, radius, x, y, band_begin, bin_of.data(), weight_of,
                                 scratch->sample_bin.data(), scratch->sample_weight.data(),
                                 scratch->sample_value.data());
      out = MedianOfSamples(out, n, bins, scratch->sample_bin.data(), scratch->sample_weight.data(),
                            scratch->sample_value.data(), bin_weight.data(), &scratch->in_bin);
    }
  }
}

}  // namespace aeroscan::stereo::internal
