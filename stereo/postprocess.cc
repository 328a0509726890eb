#include "stereo/internal/postprocess.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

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
  std::nth_element(v, v + n / 2, v + n);
  float m = v[n / 2];
  if (n % 2 == 0) m = 0.5f * (m + *std::max_element(v, v + n / 2));
  return m;
}

inline float Med3(float a, float b, float c) {
  return std::max(std::min(a, b), std::min(std::max(a, b), c));
}

}  // namespace

// Rows are done in two steps that vectorise: each column of three is sorted
// once, and the median of nine is the median of (largest column minimum,
// median of column medians, smallest column maximum), exact for any nine
// values. Pixels with an invalid neighbour take the general path.
void MedianFilter3x3(FloatImage& d) {
  const FloatImage src = d;
  const int w = d.width, h = d.height;
#pragma omp parallel
  {
    std::vector<float> lo(w), mid(w), hi(w);
    std::vector<std::uint8_t> bad(w);
#pragma omp for schedule(static)
    for (int y = 0; y < h; ++y) {
      float* out = &d.at(0, y);
      const float* b = src.data.data() + static_cast<std::size_t>(y) * w;
      if (y == 0 || y == h - 1 || w < 3) {
        for (int x = 0; x < w; ++x) {
          if (!std::isnan(b[x])) out[x] = MedianOfValid(src, x, y);
        }
        continue;
      }
      const float* a = src.data.data() + static_cast<std::size_t>(y - 1) * w;
      const float* c = src.data.data() + static_cast<std::size_t>(y + 1) * w;
      for (int x = 0; x < w; ++x) {
        const float p = a[x], q = b[x], r = c[x];
        const float l1 = std::min(p, q), h1 = std::max(p, q);
        const float t = std::max(l1, r);
        lo[x] = std::min(l1, r);
        mid[x] = std::min(h1, t);
        hi[x] = std::max(h1, t);
        bad[x] = static_cast<std::uint8_t>(std::isnan(p) | std::isnan(q) | std::isnan(r));
      }
      for (int x = 1; x < w - 1; ++x) {
        const float mx = std::max(std::max(lo[x - 1], lo[x]), lo[x + 1]);
        const float mn = std::min(std::min(hi[x - 1], hi[x]), hi[x + 1]);
        const float md = Med3(mid[x - 1], mid[x], mid[x + 1]);
        const float m = Med3(mx, md, mn);
        out[x] = (bad[x - 1] | bad[x] | bad[x + 1]) ? out[x] : m;
      }
      for (int x = 0; x < w; ++x) {
        const bool edge = x == 0 || x == w - 1;
        if (!std::isnan(b[x]) && (edge || (bad[x - 1] | bad[x] | bad[x + 1])))
          out[x] = MedianOfValid(src, x, y);
      }
    }
  }
}

// Breadth-first flood fill; the queue of one region is also its pixel list.
void FilterSpeckles(FloatImage& d, int max_size, double max_diff) {
  if (max_size <= 0) return;
  const int w = d.width, h = d.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  float* v = d.data.data();
  std::vector<std::uint8_t> seen(n, 0);
  std::vector<std::int32_t> queue(n);
  for (std::size_t start = 0; start < n; ++start) {
    if (seen[start] != 0 || std::isnan(v[start])) continue;
    seen[start] = 1;
    queue[0] = static_cast<std::int32_t>(start);
    std::size_t head = 0, tail = 1;
    while (head < tail) {
      const std::int32_t p = queue[head++];
      const int y = p / w, x = p - y * w;
      const float vp = v[p];
      auto visit = [&](std::int32_t q) {
        if (seen[q] != 0 || std::isnan(v[q]) || std::abs(v[q] - vp) > max_diff) return;
        seen[q] = 1;
        queue[tail++] = q;
      };
      if (x > 0) visit(p - 1);
      if (x + 1 < w) visit(p + 1);
      if (y > 0) visit(p - w);
      if (y + 1 < h) visit(p + w);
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
