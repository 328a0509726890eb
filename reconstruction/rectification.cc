#include "reconstruction/rectification.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "base/error.h"

namespace aeroscan::reconstruction {

// Largest rectified image, as a multiple of the (scaled) photo's area.
constexpr double kMaxAreaRatio = 1.5;
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Where a rectified pixel samples an original camera: follow the rectified
// ray into that camera and project it (with its distortion).
void BuildMap(const scenes::Camera& rect, const Eigen::Matrix3d& rect_rotation,
              const scenes::Camera& camera, const scenes::Pose& pose, std::vector<float>* map_x,
              std::vector<float>* map_y) {
  const Eigen::Matrix3d rect_to_camera = pose.R * rect_rotation.transpose();
  map_x->assign(static_cast<size_t>(rect.width) * rect.height, kNaN);
  map_y->assign(map_x->size(), kNaN);
  // Rows are independent; with lens distortion each pixel is an iterative
  // projection, a large share of multi-view stereo's time outside SGM.
#pragma omp parallel for schedule(static)
  for (int y = 0; y < rect.height; ++y) {
    for (int x = 0; x < rect.width; ++x) {
      const Eigen::Vector3d ray = rect_to_camera * rect.Unproject({x + 0.5, y + 0.5});
      if (ray.z() <= 1e-6) continue;
      const Eigen::Vector2d px = camera.Project(ray);
      if (px.x() < 0 || px.y() < 0 || px.x() > camera.width || px.y() > camera.height) continue;
      const size_t i = static_cast<size_t>(y) * rect.width + x;
      (*map_x)[i] = static_cast<float>(px.x());
      (*map_y)[i] = static_cast<float>(px.y());
    }
  }
}

}  // namespace

bool CanRectify(const scenes::Pose& left_pose, const scenes::Pose& right_pose,
                double max_axis_angle_deg) {
  const Eigen::Vector3d baseline = right_pose.Center() - left_pose.Center();
  if (baseline.norm() < 1e-9) return false;
  const Eigen::Vector3d a = left_pose.Forward(), b = right_pose.Forward();
  if (a.dot(b) < std::cos(max_axis_angle_deg * M_PI / 180)) return false;
  const Eigen::Vector3d mean = (a + b).normalized();
  return std::abs(mean.dot(baseline.normalized())) < std::cos(15 * M_PI / 180);
}

RectifiedPair RectifyPair(const scenes::Camera& left_camera, const scenes::Pose& left_pose,
                          const scenes::Camera& right_camera, const scenes::Pose& right_pose,
                          double scale, int max_size) {
  RectifiedPair pair =
      RectifyPairGeometry(left_camera, left_pose, right_camera, right_pose, scale, max_size);
  BuildRectificationMaps(&pair, left_camera, left_pose, right_camera, right_pose);
  return pair;
}

void BuildRectificationMaps(RectifiedPair* pair, const scenes::Camera& left_camera,
                            const scenes::Pose& left_pose, const scenes::Camera& right_camera,
                            const scenes::Pose& right_pose) {
  BuildMap(pair->camera, pair->left_pose.R, left_camera, left_pose, &pair->left_map_x,
           &pair->left_map_y);
  SetDisparityOffset(pair, pair->disparity_offset, right_camera, right_pose);
}

RectifiedPair RectifyPairGeometry(const scenes::Camera& left_camera, const scenes::Pose& left_pose,
                                  const scenes::Camera& right_camera,
                                  const scenes::Pose& right_pose, double scale, int max_size) {
  left_camera.Check("left camera");
  right_camera.Check("right camera");
  if (!(scale > 0 && scale <= 4)) throw BadInputError("rectification scale must be in (0, 4]");
  const Eigen::Vector3d c1 = left_pose.Center(), c2 = right_pose.Center();
  const Eigen::Vector3d baseline = c2 - c1;
  RectifiedPair pair;
  pair.baseline_m = baseline.norm();
  if (pair.baseline_m < 1e-9)
    throw BadInputError("rectification: the two cameras share one centre");
  // Common rotation: x along the baseline, z as close as possible to the
  // mean viewing direction, y completing a right-handed frame.
  const Eigen::Vector3d x_axis = baseline / pair.baseline_m;
  const Eigen::Vector3d mean_forward = (left_pose.Forward() + right_pose.Forward()).normalized();
  Eigen::Vector3d z_axis = mean_forward - mean_forward.dot(x_axis) * x_axis;
  if (z_axis.norm() < 1e-6)
    throw BadInputError("rectification: the cameras look along their baseline");
  z_axis.normalize();
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);
  Eigen::Matrix3d rotation;  // world → rectified camera
  rotation.row(0) = x_axis.transpose();
  rotation.row(1) = y_axis.transpose();
  rotation.row(2) = z_axis.transpose();
  // Shared pinhole; its image covers where the left image lands.
  double f = scale * 0.5 * (left_camera.fx + left_camera.fy);
  const Eigen::Matrix3d camera_to_rect = rotation * left_pose.R.transpose();
  double min_x = 1e300, min_y = 1e300, max_x = -1e300, max_y = -1e300;
  const int steps = 16;
  for (int k = 0; k <= steps; ++k) {
    for (int side = 0; side < 4; ++side) {
      const double t = static_cast<double>(k) / steps;
      const double px = side == 0   ? t * left_camera.width
                        : side == 1 ? left_camera.width
                        : side == 2 ? (1 - t) * left_camera.width
                                    : 0;
      const double py = side == 0   ? 0
                        : side == 1 ? t * left_camera.height
                        : side == 2 ? left_camera.height
                                    : (1 - t) * left_camera.height;
      const Eigen::Vector3d r = camera_to_rect * left_camera.Unproject({px, py});
      if (r.z() <= 1e-3) continue;
      min_x = std::min(min_x, f * r.x() / r.z());
      max_x = std::max(max_x, f * r.x() / r.z());
      min_y = std::min(min_y, f * r.y() / r.z());
      max_y = std::max(max_y, f * r.y() / r.z());
    }
  }
  // A pair whose rectified view would spread the left image far wider (a
  // baseline near the viewing direction) gets a shorter focal length, so
  // the matching cost stays near that of the photo itself.
  const double photo_area =
      scale * scale * left_camera.width * static_cast<double>(left_camera.height);
  const double area = (max_x - min_x) * (max_y - min_y);
  if (area > kMaxAreaRatio * photo_area) {
    const double shrink = std::sqrt(kMaxAreaRatio * photo_area / area);
    f *= shrink;
    min_x *= shrink;
    max_x *= shrink;
    min_y *= shrink;
    max_y *= shrink;
  }
  if (!(min_x < max_x && min_y < max_y)) {
    throw BadInputError("rectification: the left image does not face the common viewing direction");
  }
  scenes::Camera& rect = pair.camera;
  rect.width = std::clamp(static_cast<int>(std::ceil(max_x - min_x)), 16, max_size);
  rect.height = std::clamp(static_cast<int>(std::ceil(max_y - min_y)), 16, max_size);
  rect.fx = rect.fy = f;
  // The image starts where the left photo's footprint does, even when the
  // principal point lies outside it: an oblique photo whose baseline runs
  // along its heading (a grid strip) looks away from the common axis, and
  // centring the axis instead would cut its footprint in half.
  rect.cx = -min_x;
  rect.cy = -min_y;
  pair.left_pose.R = rotation;
  pair.left_pose.t = -rotation * c1;
  pair.right_pose.R = rotation;
  pair.right_pose.t = -rotation * c2;
  return pair;
}

void SetDisparityOffset(RectifiedPair* pair, int offset, const scenes::Camera& right_camera,
                        const scenes::Pose& right_pose) {
  if (offset < 0)
    throw BadInputError("rectification: disparity offset " + std::to_string(offset) + " < 0");
  scenes::Camera shifted = pair->camera;
  shifted.cx += offset;  // may leave the image: the map only needs the ray
  pair->disparity_offset = offset;
  BuildMap(shifted, pair->right_pose.R, right_camera, right_pose, &pair->right_map_x,
           &pair->right_map_y);
}

std::vector<std::uint8_t> RemapImage(const std::vector<std::uint8_t>& image, int width, int height,
                                     int channels, const std::vector<float>& map_x,
                                     const std::vector<float>& map_y, int out_width,
                                     int out_height) {
  const cv::Mat src(height, width, CV_8UC(channels), const_cast<std::uint8_t*>(image.data()));
  // OpenCV puts the first pixel's centre at (0, 0), COLMAP at (0.5, 0.5).
  cv::Mat mx(out_height, out_width, CV_32FC1), my(out_height, out_width, CV_32FC1);
  for (size_t i = 0; i < map_x.size(); ++i) {
    const bool inside = std::isfinite(map_x[i]);
    mx.ptr<float>()[i] = inside ? map_x[i] - 0.5f : -10.0f;
    my.ptr<float>()[i] = inside ? map_y[i] - 0.5f : -10.0f;
  }
  cv::Mat dst;
  cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return std::vector<std::uint8_t>(dst.data, dst.data + dst.total() * channels);
}

std::vector<float> DisparityToOriginalDepth(const RectifiedPair& pair,
                                            const std::vector<float>& disparity,
                                            const scenes::Camera& left_camera,
                                            const scenes::Pose& left_pose) {
  const scenes::Camera& rect = pair.camera;
  const Eigen::Matrix3d camera_to_rect = pair.left_pose.R * left_pose.R.transpose();
  std::vector<float> depth(static_cast<size_t>(left_camera.width) * left_camera.height, kNaN);
  auto sample = [&](double u, double v) -> float {
    // Bilinear in COLMAP coordinates, NaN if any neighbour is invalid or
    // the four disagree by more than a pixel (a depth edge).
    const double gx = u - 0.5, gy = v - 0.5;
    const int x0 = static_cast<int>(std::floor(gx)), y0 = static_cast<int>(std::floor(gy));
    if (x0 < 0 || y0 < 0 || x0 + 1 >= rect.width || y0 + 1 >= rect.height) return kNaN;
    const float d00 = disparity[static_cast<size_t>(y0) * rect.width + x0];
    const float d10 = disparity[static_cast<size_t>(y0) * rect.width + x0 + 1];
    const float d01 = disparity[static_cast<size_t>(y0 + 1) * rect.width + x0];
    const float d11 = disparity[static_cast<size_t>(y0 + 1) * rect.width + x0 + 1];
    if (!std::isfinite(d00) || !std::isfinite(d10) || !std::isfinite(d01) || !std::isfinite(d11))
      return kNaN;
    const float lo = std::min({d00, d10, d01, d11}), hi = std::max({d00, d10, d01, d11});
    if (hi - lo > 1.0f) return kNaN;
    const double tx = gx - x0, ty = gy - y0;
    return static_cast<float>((d00 * (1 - tx) + d10 * tx) * (1 - ty) +
                              (d01 * (1 - tx) + d11 * tx) * ty);
  };
#pragma omp parallel for schedule(static)
  for (int y = 0; y < left_camera.height; ++y) {
    for (int x = 0; x < left_camera.width; ++x) {
      const Eigen::Vector3d ray = left_camera.Unproject({x + 0.5, y + 0.5});  // z = 1
      const Eigen::Vector3d r = camera_to_rect * ray;
      if (r.z() <= 1e-6) continue;
      const double u = rect.fx * r.x() / r.z() + rect.cx, v = rect.fy * r.y() / r.z() + rect.cy;
      const float d = sample(u, v) + static_cast<float>(pair.disparity_offset);
      if (!std::isfinite(d) || d <= 0) continue;
      const double z_rect = rect.fx * pair.baseline_m / d;
      // The point on this ray at rectified depth z_rect; its original z is
      // the same scale of the unit-depth ray.
      depth[static_cast<size_t>(y) * left_camera.width + x] = static_cast<float>(z_rect / r.z());
    }
  }
  return depth;
}

}  // namespace aeroscan::reconstruction
