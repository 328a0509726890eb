#include "stereo/image.h"

#include "base/error.h"

namespace aeroscan::stereo {

void Image::Check(const std::string& what) const {
  if (width <= 0 || height <= 0) {
    throw BadInputError(what + " is empty (" + std::to_string(width) + "x" +
                        std::to_string(height) + ")");
  }
  if (channels != 1 && channels != 3 && channels != 4) {
    throw BadInputError(what + " has " + std::to_string(channels) +
                        " channels; expected 1, 3 or 4");
  }
  if (bit_depth != 8 && bit_depth != 16) {
    throw BadInputError(what + " has bit depth " + std::to_string(bit_depth) +
                        "; expected 8 or 16");
  }
  const std::size_t n = static_cast<std::size_t>(width) * height * channels;
  const std::size_t have = bit_depth == 8 ? data8.size() : data16.size();
  if (have != n) {
    throw BadInputError(what + " holds " + std::to_string(have) + " samples; " +
                        std::to_string(width) + "x" + std::to_string(height) + "x" +
                        std::to_string(channels) + " needs " + std::to_string(n));
  }
}

Image Image::Grey8(int width, int height, std::uint8_t value) {
  Image image;
  image.width = width;
  image.height = height;
  image.data8.assign(static_cast<std::size_t>(width) * height, value);
  return image;
}

Image Image::Grey16(int width, int height, std::uint16_t value) {
  Image image;
  image.width = width;
  image.height = height;
  image.bit_depth = 16;
  image.data16.assign(static_cast<std::size_t>(width) * height, value);
  return image;
}

}  // namespace aeroscan::stereo
