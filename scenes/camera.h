// Pinhole camera with two radial terms, in COLMAP's conventions: camera frame
// x right, y down, z forward; the centre of the first pixel is (0.5, 0.5).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace aeroscan::scenes {

struct Camera {
  int width = 0;   // pixels
  int height = 0;  // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  double k1 = 0, k2 = 0;  // radial distortion on normalised coordinates
  // Physical description, carried into EXIF. Zero / empty when unknown.
  double sensor_width_mm = 0;
  double sensor_height_mm = 0;
  std::string make;
  std::string model;

  // Throws BadInputError naming `what` on a size or focal length that is not
  // positive and finite, or a principal point outside the image.
  void Check(const std::string& what = "camera") const;

  // Pixel (COLMAP convention) of a point in camera coordinates (z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_camera) const;
  // Unit-depth ray (x, y, 1) in camera coordinates through a pixel; the
  // distortion is inverted iteratively.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;

  double FocalLengthMm() const;           // 0 without a sensor size
  double FocalLength35mmEquivalent() const;  // from the sensor diagonal
  double HorizontalFovRad() const;
  double VerticalFovRad() const;

  // Same field of view at another resolution (sensor size kept).
  Camera Scaled(int new_width) const;

  // Camera from horizontal field of view and resolution, square pixels,
  // principal point at the image centre.
  static Camera FromFov(int width, int height, double horizontal_fov_rad);
  // Camera from a physical sensor and lens.
  static Camera FromSensor(int width, int height, double sensor_width_mm,
                           double sensor_height_mm, double focal_length_mm);
};

// Named presets of real drone cameras (full-resolution stills).
//   "mavic3e"   DJI Mavic 3 Enterprise wide camera
//   "p4pro"     DJI Phantom 4 Pro (FC6310)
//   "p4m"       DJI P4 Multispectral RGB camera (FC6360)
// Throws BadInputError listing the names for an unknown one.
Camera CameraPreset(const std::string& name);
std::vector<std::string> CameraPresetNames();

}  // namespace aeroscan::scenes
