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

}  // namespace

void MedianFilter3x3(FloatImage& d) {
  const FloatImage src = d;
  const int w = d.width, h = d.height;
#pragma omp parallel for schedule(static)
  for (int y = 0; y < h; ++y) {
    float v[9];
    for (int x = 0; x < w; ++x) {
      if (std::isnan(src.at(x, y))) continue;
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
      if (n == 9) {
        d.at(x, y) = Median9(v);
        continue;
      }
      std::nth_element(v, v + n / 2, v + n);
      float m = v[n / 2];
      if (n % 2 == 0) m = 0.5f * (m + *std::max_element(v, v + n / 2));
      d.at(x, y) = m;
    }
  }
}

void FilterSpeckles(FloatImage& d, int max_size, double max_diff) {
  if (max_size <= 0) return;
  const int w = d.width, h = d.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  std::vector<std::int32_t> label(n, 0);
  std::vector<std::int32_t> stack;
  std::vector<std::int32_t> region;
  int next = 0;
  for (std::size_t start = 0; start < n; ++start) {
    if (label[start] != 0 || std::isnan(d.data[start])) continue;
    ++next;
    stack.assign(1, static_cast<std::int32_t>(start));
    region.clear();
    label[start] = next;
    while (!stack.empty()) {
      const std::int32_t p = stack.back();
      stack.pop_back();
      region.push_back(p);
      const int x = p % w, y = p / w;
      const float v = d.data[p];
      const int nx[4] = {x - 1, x + 1, x, x};
      const int ny[4] = {y, y, y - 1, y + 1};
      for (int k = 0; k < 4; ++k) {
        if (nx[k] < 0 || nx[k] >= w || ny[k] < 0 || ny[k] >= h) continue;
        const std::int32_t q = ny[k] * w + nx[k];
        if (label[q] != 0 || std::isnan(d.data[q])) continue;
        if (std::abs(d.data[q] - v) > max_diff) continue;
        label[q] = next;
        stack.push_back(q);
      }
    }
    if (static_cast<int>(region.size()) < max_size) {
      for (std::int32_t p : region) d.data[p] = NAN;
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
