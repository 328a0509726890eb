// COLMAP text models (cameras.txt, images.txt, points3D.txt) and COLMAP's
// dense-map layout (ASCII "W&H&C&" header, then float32 planes), so
// ground truth and our outputs open in COLMAP's tools.
#pragma once

#include <ios>
#include <ostream>
#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::scenes {

struct ColmapImage {
  int image_id = 0;
  int camera_id = 1;
  std::string name;
  Pose pose;
};

// Makes a stream write numbers that read back bit-exactly, whatever the
// global locale.
void UseExactNumbers(std::ios_base& stream);
// One cameras.txt line, "ID MODEL WIDTH HEIGHT PARAMS...", without the
// newline: PINHOLE, OPENCV or FULL_OPENCV, the simplest that holds the
// camera (each keeps fx != fy where the SIMPLE and RADIAL models would
// average them). Numbers as the stream writes them.
void WriteColmapCameraLine(std::ostream& out, int camera_id, const Camera& camera);

// Writes a model with one camera (PINHOLE, OPENCV or FULL_OPENCV: the
// simplest that holds its distortion), the
// images' poses and an empty points3D.txt, into `folder` (created).
void WriteColmapTextModel(const std::string& folder, const Camera& camera,
                          const std::vector<ColmapImage>& images);

// Reads cameras.txt and images.txt of a text model (the pinhole, radial and
// OpenCV camera models; fisheye ones are refused).
struct ColmapTextModel {
  std::vector<std::pair<int, Camera>> cameras;  // (camera_id, camera)
  std::vector<ColmapImage> images;
};
ColmapTextModel ReadColmapTextModel(const std::string& folder);

// Dense maps in COLMAP's .bin layout; data is channel-major (all of channel
// 0, then channel 1, ...), each plane row-major.
void WriteColmapDenseMap(const std::string& path, int width, int height, int channels,
                         const std::vector<float>& data);
std::vector<float> ReadColmapDenseMap(const std::string& path, int* width, int* height,
                                      int* channels);

}  // namespace aeroscan::scenes
