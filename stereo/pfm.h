// Portable float map I/O in Middlebury's layout: "Pf" header (one channel),
// width height, scale (negative = little endian), rows bottom to top.
// Middlebury marks invalid pixels with +inf; NaN and inf both read as NaN.
#pragma once

#include <string>

#include "stereo/image.h"

namespace aeroscan::stereo {

// Writes atomically (temporary file in the same folder, then rename);
// invalid (NaN) pixels are written as +inf. Throws std::runtime_error.
void WritePfm(const std::string& path, const FloatImage& image);
// Reads a "Pf" or "PF" (first channel) map. Throws BadInputError for
// a missing or malformed file.
FloatImage ReadPfm(const std::string& path);

}  // namespace aeroscan::stereo
