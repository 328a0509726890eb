// Rectification of a calibrated pair for multi-view stereo: both views are
// re-rendered by a common rotation whose x axis runs along the baseline, with
// one shared pinhole, so that a scene point appears on the same row in both
// and disparity = f · B / z exactly (Fusiello, Trucco and Verri, MVA 2000).
// The right view's centre lies at +B on the rectified x axis, so
// disparities are positive. Lens distortion is removed on the way.
#pragma once

#include <vector>

#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {

struct RectifiedPair {
  scenes::Camera camera;    // shared rectified pinhole (no distortion)
  scenes::Pose left_pose;   // rectified left: left centre, common rotation
  scenes::Pose right_pose;  // rectified right: right centre, same rotation
  double baseline_m = 0;
  // The right view's principal point sits this many pixels right of the
  // left's, so a true disparity f·B/z shows as f·B/z − offset: close-range
  // pairs, whose disparities exceed the image width, fit a search from 0.
  int disparity_offset = 0;
  // For each rectified pixel, where it samples the original image (COLMAP
  // pixel convention); NaN outside.
  std::vector<float> left_map_x, left_map_y, right_map_x, right_map_y;
};

// `scale` sets the rectified focal length relative to the left camera's
// (1 keeps it; 0.5 halves the resolution). The rectified image covers the
// left image's footprint, no larger than max_size pixels per side.
// Whether two views make a pair worth rectifying: distinct centres, optical
// axes within `max_axis_angle_deg` of each other, and a baseline at least
// 15 degrees away from their mean viewing direction (else the rectified
// images degenerate).
bool CanRectify(const scenes::Pose& left_pose, const scenes::Pose& right_pose,
                double max_axis_angle_deg = 60);

RectifiedPair RectifyPair(const scenes::Camera& left_camera, const scenes::Pose& left_pose,
                          const scenes::Camera& right_camera, const scenes::Pose& right_pose,
                          double scale = 1.0, int max_size = 4096);

// The same without the maps (the rectified camera, poses and baseline
// only), for choosing the scale and offset before building them once.
RectifiedPair RectifyPairGeometry(const scenes::Camera& left_camera, const scenes::Pose& left_pose,
                                  const scenes::Camera& right_camera,
                                  const scenes::Pose& right_pose, double scale = 1.0,
                                  int max_size = 4096);

// Both maps of a pair from RectifyPairGeometry, the right one shifted by
// the pair's disparity_offset (>= 0).
void BuildRectificationMaps(RectifiedPair* pair, const scenes::Camera& left_camera,
                            const scenes::Pose& left_pose, const scenes::Camera& right_camera,
                            const scenes::Pose& right_pose);

// Re-renders the right view's map with `offset` as the pair's disparity
// offset (>= 0; pass the smallest disparity the scene can have).
void SetDisparityOffset(RectifiedPair* pair, int offset, const scenes::Camera& right_camera,
                        const scenes::Pose& right_pose);

// Resamples an 8-bit image (channels interleaved) through a rectification map.
std::vector<std::uint8_t> RemapImage(const std::vector<std::uint8_t>& image, int width, int height,
                                     int channels, const std::vector<float>& map_x,
                                     const std::vector<float>& map_y, int out_width,
                                     int out_height);

// Depth (camera z) in the original left view from a disparity map of the
// rectified left view: each original pixel's ray is followed into the
// rectified frame, the disparity there (bilinear, NaN-aware) plus the
// pair's disparity offset gives the point, and its z in the original camera is the depth. NaN where
// unknown.
std::vector<float> DisparityToOriginalDepth(const RectifiedPair& pair,
                                            const std::vector<float>& disparity,
                                            const scenes::Camera& left_camera,
                                            const scenes::Pose& left_pose);

}  // namespace aeroscan::reconstruction
