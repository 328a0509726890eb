// Pinhole camera with OpenCV's lens distortion (the model of COLMAP's OPENCV
// and FULL_OPENCV cameras and of DJI's DewarpData), in COLMAP's conventions:
// camera frame x right, y down, z forward; the centre of the first pixel is
// (0.5, 0.5).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace aeroscan::scenes {

// OpenCV's distortion of normalised coordinates (x, y) with coefficients
// k = {k1, k2, p1, p2, k3, k4, k5, k6}; templated for automatic
// differentiation (bundle adjustment) as well as plain doubles.
template <typename T, typename K>
void DistortNormalised(const K* k, const T& x, const T& y, T* xd, T* yd) {
  const T r2 = x * x + y * y;
  const T radial = (T(1) + r2 * (k[0] + r2 * (k[1] + r2 * k[4]))) /
                   (T(1) + r2 * (k[5] + r2 * (k[6] + r2 * k[7])));
  *xd = x * radial + T(2) * k[2] * x * y + k[3] * (r2 + T(2) * x * x);
  *yd = y * radial + k[2] * (r2 + T(2) * y * y) + T(2) * k[3] * x * y;
}

struct Camera {
  int width = 0;                          // pixels
  int height = 0;                         // pixels
  double fx = 0, fy = 0, cx = 0, cy = 0;  // pixels
  // Distortion of normalised coordinates (x, y), r² = x² + y²:
  //   radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)
  //   x' = x radial + 2 p1 x y + p2 (r² + 2 x²)
  //   y' = y radial + p1 (r² + 2 y²) + 2 p2 x y
  double k1 = 0, k2 = 0;
  double p1 = 0, p2 = 0;
  double k3 = 0, k4 = 0, k5 = 0, k6 = 0;
  // Physical description, carried into EXIF. Zero / empty when unknown.
  double sensor_width_mm = 0;
  double sensor_height_mm = 0;
  std::string make;
  std::string model;

  // Throws BadInputError naming `what` on a size or focal length that is not
  // positive and finite, a principal point outside the image, or a distortion
  // coefficient that is not finite or beyond any real lens.
  void Check(const std::string& what = "camera") const;

  bool HasDistortion() const;
  // {k1, k2, p1, p2, k3, k4, k5, k6}, the order DistortNormalised takes.
  std::array<double, 8> DistortionCoefficients() const { return {k1, k2, p1, p2, k3, k4, k5, k6}; }
  // Distorted normalised coordinates of an undistorted (x, y).
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;

  // Pixel (COLMAP convention) of a point in camera coordinates (z > 0).
  Eigen::Vector2d Project(const Eigen::Vector3d& point_camera) const;
  // Unit-depth ray (x, y, 1) in camera coordinates through a pixel; the
  // distortion is inverted by Newton's method.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;

  double FocalLengthMm() const;              // 0 without a sensor size
  double FocalLength35mmEquivalent() const;  // from the sensor diagonal
  double HorizontalFovRad() const;
  double VerticalFovRad() const;

  // Same field of view at another resolution (sensor size kept).
  Camera Scaled(int new_width) const;
  // The camera of the photo as shown under an EXIF Orientation tag (1-8:
  // 6 turns the stored pixels 90° clockwise, 8 counter-clockwise, 3 half a
  // turn, 2, 4, 5 and 7 mirror), this camera being the stored pixels': a
  // ray leaves through the shown pixel that the stored one moves to.
  // Throws BadInputError for a tag outside 1-8.
  Camera Oriented(int exif_orientation) const;

  // Camera from horizontal field of view and resolution, square pixels,
  // principal point at the image centre.
  static Camera FromFov(int width, int height, double horizontal_fov_rad);
  // Camera from a physical sensor and lens.
  static Camera FromSensor(int width, int height, double sensor_width_mm, double sensor_height_mm,
                           double focal_length_mm);
};

// COLMAP's camera models (its sensor/models.h): the id its binary models
// store, the name its text models and options use, the parameter count, and
// whether Camera projects with it (the fisheye and thin-prism ones it does
// not). The one table every COLMAP reader, writer and option check uses.
struct ColmapCameraModel {
  int id;
  const char* name;
  int param_count;
  bool supported;
};
const std::vector<ColmapCameraModel>& ColmapCameraModels();
// nullptr for a name or id COLMAP does not have.
const ColmapCameraModel* FindColmapCameraModel(const std::string& name);
const ColmapCameraModel* FindColmapCameraModel(int id);
// "SIMPLE_PINHOLE, PINHOLE, ... or FULL_OPENCV": the supported ones, for messages.
std::string SupportedColmapModelList();

// The camera as a COLMAP model: the simplest of PINHOLE, OPENCV (k1, k2,
// p1, p2) and FULL_OPENCV that holds it, and its parameters in COLMAP's order.
std::string ColmapModelName(const Camera& camera);
std::vector<double> ColmapParams(const Camera& camera, const std::string& model);
// A camera from COLMAP's model name and parameters. Throws BadInputError
// starting with `where` for a model we do not project with (the fisheye and
// thin-prism ones) or a wrong parameter count.
Camera CameraFromColmap(const std::string& model, int width, int height,
                        const std::vector<double>& params, const std::string& where);

// Named presets of real drone cameras (full-resolution stills).
//   "mavic3e"   DJI Mavic 3 Enterprise wide camera
//   "p4pro"     DJI Phantom 4 Pro (FC6310)
//   "p4m"       DJI P4 Multispectral RGB camera (FC6360)
// Throws BadInputError listing the names for an unknown one.
Camera CameraPreset(const std::string& name);
std::vector<std::string> CameraPresetNames();

}  // namespace aeroscan::scenes
