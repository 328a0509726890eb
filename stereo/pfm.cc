#include "stereo/pfm.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <vector>

#include "base/error.h"

namespace aeroscan::stereo {
namespace {

bool LittleEndianHost() {
  const std::uint16_t one = 1;
  std::uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

float Swap(float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  u = __builtin_bswap32(u);
  std::memcpy(&v, &u, 4);
  return v;
}

}  // namespace

void WritePfm(const std::string& path, const FloatImage& image) {
  if (image.empty()) throw BadInputError("cannot write an empty disparity map to " + path);
  const std::string temp = path + ".tmp" + std::to_string(std::rand());
  {
    std::ofstream out(temp, std::ios::binary);
    if (!out) throw std::runtime_error("cannot write " + path + " (cannot create " + temp + ")");
    out << "Pf\n"
        << image.width << " " << image.height << "\n"
        << (LittleEndianHost() ? "-1.0" : "1.0") << "\n";
    std::vector<float> row(image.width);
    for (int y = image.height - 1; y >= 0; --y) {
      for (int x = 0; x < image.width; ++x) {
        const float v = image.at(x, y);
        row[x] = std::isnan(v) ? std::numeric_limits<float>::infinity() : v;
      }
      out.write(reinterpret_cast<const char*>(row.data()), sizeof(float) * image.width);
    }
    out.close();
    if (!out) {
      std::remove(temp.c_str());
      throw std::runtime_error("cannot write " + path);
    }
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    std::remove(temp.c_str());
    throw std::runtime_error("cannot rename " + temp + " to " + path);
  }
}

FloatImage ReadPfm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BadInputError("cannot read " + path);
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  if (!in || (magic != "Pf" && magic != "PF") || w <= 0 || h <= 0 || scale == 0) {
    throw BadInputError(path + " is not a PFM file (bad header)");
  }
  in.get();  // the single whitespace after the scale
  const int channels = magic == "PF" ? 3 : 1;
  const bool swap = (scale < 0) != LittleEndianHost();
  FloatImage image(w, h, NAN);
  std::vector<float> row(static_cast<std::size_t>(w) * channels);
  for (int y = h - 1; y >= 0; --y) {
    in.read(reinterpret_cast<char*>(row.data()), sizeof(float) * row.size());
    if (!in) throw BadInputError(path + " is truncated");
    for (int x = 0; x < w; ++x) {
      float v = row[static_cast<std::size_t>(x) * channels];
      if (swap) v = Swap(v);
      image.at(x, y) = std::isfinite(v) ? v : NAN;
    }
  }
  return image;
}

}  // namespace aeroscan::stereo
