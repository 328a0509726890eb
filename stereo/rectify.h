// Rectification of a calibrated pair (Fusiello, Trucco & Verri, MVA 12(1),
// 2000, as OpenCV's stereoRectify computes it), the disparity -> depth
// mapping of the rectified pair, and the way back to the original left view.
// Cameras come in as plain numbers so that stereo/ stays free of scenes/;
// conventions are COLMAP's: x_cam = R x_world + t, camera x right, y down,
// z forward, and the centre of the first pixel is (0.5, 0.5).
#pragma once

#include <array>
#include <vector>

#include "stereo/image.h"

namespace aeroscan::stereo {

struct PinholeIntrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels, COLMAP convention
  double k1 = 0, k2 = 0;                  // radial distortion
};

struct RigidPose {
  std::array<double, 9> R = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // world -> camera, row-major
  std::array<double, 3> t = {0, 0, 0};
};

struct RectifyOptions {
  // OpenCV's free scaling: 0 keeps only valid pixels, 1 keeps every source
  // pixel, -1 its default. [-1, 1].
  double alpha = 0;
  void Check() const;
};

struct StereoRectification {
  PinholeIntrinsics rectified;            // both rectified views (no distortion)
  std::array<double, 9> rotation_left{};  // original left camera frame -> rectified frame
  std::array<double, 9> rotation_right{};
  double baseline = 0;  // metres; the right rectified camera sits at +baseline along x
  // Source coordinates (OpenCV convention) of every rectified pixel.
  std::vector<float> map_left_x, map_left_y, map_right_x, map_right_y;
  PinholeIntrinsics original_left, original_right;

  // Depth along the rectified optical axis for a rectified disparity.
  double DepthFromDisparity(double disparity) const { return rectified.fx * baseline / disparity; }
  // An original pixel (COLMAP convention) in rectified coordinates.
  std::array<double, 2> ToRectified(double x, double y, bool left) const;
};

// Throws std::invalid_argument for invalid cameras, coincident centres, a
// baseline that is not mostly horizontal, or a right camera left of the left
// one (swap the views).
StereoRectification ComputeRectification(const PinholeIntrinsics& left, const RigidPose& left_pose,
                                         const PinholeIntrinsics& right,
                                         const RigidPose& right_pose,
                                         const RectifyOptions& options = RectifyOptions());

// Resamples an original view (bilinear) into the rectified geometry.
Image RectifyImage(const Image& image, const StereoRectification& rect, bool left);

// Camera z (metres) of the original left view from a rectified left
// disparity map; NaN where the disparity is unknown or not positive.
FloatImage DepthInLeftView(const FloatImage& rectified_disparity, const StereoRectification& rect);

}  // namespace aeroscan::stereo
