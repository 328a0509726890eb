// Plain image types of the stereo core: no library types cross its boundary,
// so stereo/ can be lifted out of aeroscan (ARCHITECTURE.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace aeroscan::stereo {

// An 8- or 16-bit image, row-major, channels interleaved (1 = grey,
// 3 = RGB, 4 = RGBA; the order of colour channels does not matter to the
// matcher). Exactly one of data8 / data16 holds width * height * channels
// samples, according to bit_depth.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;   // 1, 3 or 4
  int bit_depth = 8;  // 8 or 16
  std::vector<std::uint8_t> data8;
  std::vector<std::uint16_t> data16;

  bool empty() const { return width <= 0 || height <= 0; }
  // Throws BadInputError naming `what` when the fields disagree
  // (size, channel count, bit depth, buffer length).
  void Check(const std::string& what) const;

  static Image Grey8(int width, int height, std::uint8_t value = 0);
  static Image Grey16(int width, int height, std::uint16_t value = 0);
  // Sample (x, y, c) as an integer in the image's own range.
  int At(int x, int y, int c = 0) const {
    const std::size_t i = (static_cast<std::size_t>(y) * width + x) * channels + c;
    return bit_depth == 8 ? data8[i] : data16[i];
  }
};

// A float map, row-major, one value per pixel (disparity, confidence, depth).
// NaN marks an invalid pixel.
struct FloatImage {
  int width = 0;
  int height = 0;
  std::vector<float> data;

  FloatImage() = default;
  FloatImage(int w, int h, float value)
      : width(w), height(h), data(static_cast<std::size_t>(w) * h, value) {}
  float& at(int x, int y) { return data[static_cast<std::size_t>(y) * width + x]; }
  float at(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x]; }
  bool empty() const { return width <= 0 || height <= 0; }
};

}  // namespace aeroscan::stereo
