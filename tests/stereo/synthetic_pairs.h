// Synthetic rectified pairs with exact disparity for the stereo tests: a
// smooth procedural texture sampled at continuous coordinates, so planes of
// any slant have an exact right view.
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "stereo/image.h"

namespace aeroscan::stereo::testing {

// Texture: bilinear interpolation of a random grid with `cell` px cells,
// contrast `amplitude` grey levels around 128.
class Texture {
 public:
  Texture(unsigned seed, double cell = 1.6, double amplitude = 60)
      : cell_(cell), amplitude_(amplitude) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1, 1);
    grid_.resize(kN * kN);
    for (auto& g : grid_) g = u(rng);
  }
  double operator()(double x, double y) const {
    const double gx = x / cell_ + 8, gy = y / cell_ + 8;
    const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
    const double fx = gx - ix, fy = gy - iy;
    auto at = [&](int i, int j) { return grid_[((j % kN + kN) % kN) * kN + ((i % kN + kN) % kN)]; };
    const double v = (1 - fy) * ((1 - fx) * at(ix, iy) + fx * at(ix + 1, iy)) +
                     fy * ((1 - fx) * at(ix, iy + 1) + fx * at(ix + 1, iy + 1));
    return 128 + amplitude_ * v;
  }

 private:
  static constexpr int kN = 1024;
  double cell_, amplitude_;
  std::vector<double> grid_;
};

struct SyntheticPair {
  Image left, right;
  FloatImage disparity;  // left view, exact
};

inline std::uint8_t ToByte(double v) {
  return static_cast<std::uint8_t>(std::lround(std::fmin(255, std::fmax(0, v))));
}

// Plane d(x, y) = a + b x + c y in left coordinates (x, y pixel centres);
// the right pixel xr sees the left point xl with xl - d(xl) = xr.
inline SyntheticPair PlanePair(int w, int h, double a, double b, double c, const Texture& tex,
                               double noise_sigma = 0, unsigned seed = 1) {
  SyntheticPair p;
  p.left = Image::Grey8(w, h);
  p.right = Image::Grey8(w, h);
  p.disparity = FloatImage(w, h, 0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_sigma > 0 ? noise_sigma : 1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double n1 = noise_sigma > 0 ? noise(rng) : 0, n2 = noise_sigma > 0 ? noise(rng) : 0;
      p.left.data8[y * w + x] = ToByte(tex(x, y) + n1);
      p.disparity.at(x, y) = static_cast<float>(a + b * x + c * y);
      const double xl = (x + a + c * y) / (1 - b);
      p.right.data8[y * w + x] = ToByte(tex(xl, y) + n2);
    }
  }
  return p;
}

}  // namespace aeroscan::stereo::testing
