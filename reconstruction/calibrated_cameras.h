// Calibrated photo sets that come with their own camera file instead of
// EXIF (laboratory multi-view sets): read into a COLMAP-style model, so
// that the cameras can serve as known poses or as the reference that a
// mapper's model is aligned to and measured against.
#pragma once

#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/colmap_model.h"

namespace aeroscan::reconstruction {

struct CalibratedImages {
  scenes::Camera camera;  // shared by every image
  std::vector<scenes::ColmapImage> images;
};

// Reads a camera file of the Middlebury multi-view layout ("_par.txt"): the
// image count, then per image "NAME k11 .. k33 r11 .. r33 t1 t2 t3" with
// x = K [R | t] X and integer pixel centres (converted to COLMAP's, where the
// top-left pixel's centre is (0.5, 0.5)). The image size is not in the file:
// width and height must be given. Throws BadInputError naming the file and
// line on a malformed line, a count that does not match, a skewed or
// non-rotation matrix, or intrinsics that differ between images.
CalibratedImages ReadMiddleburyCameras(const std::string& path, int width, int height);

// "NAME X Y Z" per image (camera centres), the reference-positions file that
// ReconstructOptions::reference_positions takes. Written atomically.
void WriteReferencePositions(const std::vector<scenes::ColmapImage>& images,
                             const std::string& path);

}  // namespace aeroscan::reconstruction
