#include "stereo/rectify.h"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace aeroscan::stereo {
namespace {

void CheckCamera(const PinholeIntrinsics& c, const std::string& what) {
  if (c.width <= 0 || c.height <= 0 || !(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.cx) ||
      !std::isfinite(c.cy)) {
    throw std::invalid_argument(what + " camera needs a positive size and focal length");
  }
}

// COLMAP -> OpenCV: the principal point moves by half a pixel.
cv::Matx33d K(const PinholeIntrinsics& c) {
  return {c.fx, 0, c.cx - 0.5, 0, c.fy, c.cy - 0.5, 0, 0, 1};
}
cv::Vec4d Dist(const PinholeIntrinsics& c) { return {c.k1, c.k2, 0, 0}; }
cv::Matx33d R(const std::array<double, 9>& r) { return cv::Matx33d(r.data()); }

std::array<double, 9> ToArray(const cv::Mat& m) {
  std::array<double, 9> a{};
  for (int i = 0; i < 9; ++i) a[i] = m.at<double>(i / 3, i % 3);
  return a;
}

}  // namespace

void RectifyOptions::Check() const {
  if (!(alpha >= -1 && alpha <= 1)) {
    throw std::invalid_argument("Invalid configuration. RectifyOptions::alpha = " +
                                std::to_string(alpha) + ". Violated constraint: -1 <= alpha <= 1");
  }
}

StereoRectification ComputeRectification(const PinholeIntrinsics& left, const RigidPose& left_pose,
                                         const PinholeIntrinsics& right,
                                         const RigidPose& right_pose,
                                         const RectifyOptions& options) {
  options.Check();
  CheckCamera(left, "left");
  CheckCamera(right, "right");
  if (left.width != right.width || left.height != right.height) {
    throw std::invalid_argument("rectification needs two views of the same size");
  }
  const cv::Matx33d rl = R(left_pose.R), rr = R(right_pose.R);
  const cv::Vec3d tl(left_pose.t.data()), tr(right_pose.t.data());
  // x_right = Rrel x_left + Trel
  const cv::Matx33d rrel = rr * rl.t();
  const cv::Vec3d trel = tr - rrel * tl;
  if (cv::norm(trel) < 1e-9)
    throw std::invalid_argument("rectification: the two camera centres coincide");
  cv::Mat r1, r2, p1, p2, q;
  const cv::Size size(left.width, left.height);
  cv::stereoRectify(cv::Mat(K(left)), cv::Mat(Dist(left)), cv::Mat(K(right)), cv::Mat(Dist(right)),
                    size, cv::Mat(rrel), cv::Mat(trel), r1, r2, p1, p2, q, cv::CALIB_ZERO_DISPARITY,
                    options.alpha, size);
  const double tx = p2.at<double>(0, 3), ty = p2.at<double>(1, 3);
  if (std::abs(ty) > std::abs(tx)) {
    throw std::invalid_argument(
        "rectification: the baseline is mostly vertical; rotate the images for a horizontal pair");
  }
  StereoRectification s;
  s.original_left = left;
  s.original_right = right;
  s.rectified.width = left.width;
  s.rectified.height = left.height;
  s.rectified.fx = p1.at<double>(0, 0);
  s.rectified.fy = p1.at<double>(1, 1);
  s.rectified.cx = p1.at<double>(0, 2) + 0.5;
  s.rectified.cy = p1.at<double>(1, 2) + 0.5;
  s.baseline = -tx / p2.at<double>(0, 0);
  if (!(s.baseline > 0)) {
    throw std::invalid_argument(
        "rectification: the right camera lies left of the left camera; swap the views");
  }
  s.rotation_left = ToArray(r1);
  s.rotation_right = ToArray(r2);
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(cv::Mat(K(left)), cv::Mat(Dist(left)), r1, p1, size, CV_32FC1, mx,
                              my);
  s.map_left_x.assign(mx.ptr<float>(), mx.ptr<float>() + mx.total());
  s.map_left_y.assign(my.ptr<float>(), my.ptr<float>() + my.total());
  cv::initUndistortRectifyMap(cv::Mat(K(right)), cv::Mat(Dist(right)), r2, p2, size, CV_32FC1, mx,
                              my);
  s.map_right_x.assign(mx.ptr<float>(), mx.ptr<float>() + mx.total());
  s.map_right_y.assign(my.ptr<float>(), my.ptr<float>() + my.total());
  return s;
}

std::array<double, 2> StereoRectification::ToRectified(double x, double y, bool left) const {
  const PinholeIntrinsics& c = left ? original_left : original_right;
  const cv::Matx33d rot = R(left ? rotation_left : rotation_right);
  const cv::Matx33d kr(rectified.fx, 0, rectified.cx - 0.5, 0, rectified.fy, rectified.cy - 0.5, 0,
                       0, 1);
  std::vector<cv::Point2d> in{{x - 0.5, y - 0.5}}, out;
  cv::undistortPoints(in, out, cv::Mat(K(c)), cv::Mat(Dist(c)), cv::Mat(rot), cv::Mat(kr));
  return {out[0].x + 0.5, out[0].y + 0.5};
}

Image RectifyImage(const Image& image, const StereoRectification& rect, bool left) {
  image.Check(left ? "left image" : "right image");
  const PinholeIntrinsics& c = left ? rect.original_left : rect.original_right;
  if (image.width != c.width || image.height != c.height) {
    throw std::invalid_argument("image size differs from its camera in the rectification");
  }
  const int type = CV_MAKETYPE(image.bit_depth == 8 ? CV_8U : CV_16U, image.channels);
  void* data = image.bit_depth == 8
                   ? static_cast<void*>(const_cast<std::uint8_t*>(image.data8.data()))
                   : static_cast<void*>(const_cast<std::uint16_t*>(image.data16.data()));
  const cv::Mat src(image.height, image.width, type, data);
  const int w = rect.rectified.width, h = rect.rectified.height;
  const cv::Mat mx(h, w, CV_32FC1,
                   const_cast<float*>(left ? rect.map_left_x.data() : rect.map_right_x.data()));
  const cv::Mat my(h, w, CV_32FC1,
                   const_cast<float*>(left ? rect.map_left_y.data() : rect.map_right_y.data()));
  cv::Mat dst;
  cv::remap(src, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  Image out;
  out.width = w;
  out.height = h;
  out.channels = image.channels;
  out.bit_depth = image.bit_depth;
  const std::size_t n = static_cast<std::size_t>(w) * h * image.channels;
  if (image.bit_depth == 8) {
    out.data8.assign(dst.ptr<std::uint8_t>(), dst.ptr<std::uint8_t>() + n);
  } else {
    out.data16.assign(dst.ptr<std::uint16_t>(), dst.ptr<std::uint16_t>() + n);
  }
  return out;
}

FloatImage DepthInLeftView(const FloatImage& disparity, const StereoRectification& rect) {
  const PinholeIntrinsics& c = rect.original_left;
  if (disparity.width != rect.rectified.width || disparity.height != rect.rectified.height) {
    throw std::invalid_argument("disparity map size differs from the rectified size");
  }
  std::vector<cv::Point2d> in, out;
  in.reserve(static_cast<std::size_t>(c.width) * c.height);
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) in.emplace_back(x, y);  // OpenCV pixel centres
  }
  const cv::Matx33d kr(rect.rectified.fx, 0, rect.rectified.cx - 0.5, 0, rect.rectified.fy,
                       rect.rectified.cy - 0.5, 0, 0, 1);
  cv::undistortPoints(in, out, cv::Mat(K(c)), cv::Mat(Dist(c)), cv::Mat(R(rect.rotation_left)),
                      cv::Mat(kr));
  const cv::Matx33d rt = R(rect.rotation_left).t();
  FloatImage depth(c.width, c.height, NAN);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int xr = static_cast<int>(std::lround(out[i].x)),
              yr = static_cast<int>(std::lround(out[i].y));
    if (xr < 0 || yr < 0 || xr >= disparity.width || yr >= disparity.height) continue;
    const float d = disparity.at(xr, yr);
    if (!(d > 0)) continue;
    const double z = rect.DepthFromDisparity(d);
    const cv::Vec3d p_rect(z * (out[i].x - (rect.rectified.cx - 0.5)) / rect.rectified.fx,
                           z * (out[i].y - (rect.rectified.cy - 0.5)) / rect.rectified.fy, z);
    const cv::Vec3d p = rt * p_rect;
    depth.data[i] = static_cast<float>(p[2]);
  }
  return depth;
}

}  // namespace aeroscan::stereo
