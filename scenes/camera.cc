#include "scenes/camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::scenes {
namespace {

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

void Camera::Check(const std::string& what) const {
  // The option-check format, with the camera's own name before the field.
  auto fail = [&](const std::string& field, double value, const std::string& rule) {
    throw BadInputError(fmt::format("{}.{} = {}: {}", what, field, FormatOptionValue(value), rule));
  };
  if (width <= 0) fail("width", width, "must be a positive pixel count");
  if (height <= 0) fail("height", height, "must be a positive pixel count");
  if (!PositiveFinite(fx)) fail("fx", fx, "focal length must be positive (pixels)");
  if (!PositiveFinite(fy)) fail("fy", fy, "focal length must be positive (pixels)");
  if (!std::isfinite(cx) || cx <= 0 || cx >= width) fail("cx", cx, "must lie inside the image");
  if (!std::isfinite(cy) || cy <= 0 || cy >= height) fail("cy", cy, "must lie inside the image");
  const std::pair<const char*, double> terms[] = {{"k1", k1}, {"k2", k2}, {"k3", k3}, {"k4", k4},
                                                  {"k5", k5}, {"k6", k6}, {"p1", p1}, {"p2", p2}};
  for (const auto& [name, value] : terms) {
    if (!std::isfinite(value) || std::abs(value) > 2)
      fail(name, value, "must be finite and within [-2, 2]");
  }
  if (!std::isfinite(sensor_width_mm) || sensor_width_mm < 0)
    fail("sensor_width_mm", sensor_width_mm, "must be zero (unknown) or positive");
  if (!std::isfinite(sensor_height_mm) || sensor_height_mm < 0)
    fail("sensor_height_mm", sensor_height_mm, "must be zero (unknown) or positive");
}

bool Camera::HasDistortion() const {
  return k1 != 0 || k2 != 0 || k3 != 0 || k4 != 0 || k5 != 0 || k6 != 0 || p1 != 0 || p2 != 0;
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& xy) const {
  const std::array<double, 8> k = DistortionCoefficients();
  Eigen::Vector2d d;
  DistortNormalised(k.data(), xy.x(), xy.y(), &d.x(), &d.y());
  return d;
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = Distort({p.x() / p.z(), p.y() / p.z()});
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const double u = (pixel.x() - cx) / fx, v = (pixel.y() - cy) / fy;
  double x = u, y = v;
  if (HasDistortion()) {
    // Newton's method on Distort(x, y) = (u, v) with the analytic Jacobian:
    // strong barrel lenses (DJI's k1 of -0.4) defeat a fixed-point
    // iteration in the corners; Newton converges there in a few steps.
    for (int i = 0; i < 20; ++i) {
      const Eigen::Vector2d residual = Distort({x, y}) - Eigen::Vector2d(u, v);
      // The Jacobian of Distort (see the formula in camera.h).
      const double r2 = x * x + y * y;
      const double num = 1 + r2 * (k1 + r2 * (k2 + r2 * k3)),
                   den = 1 + r2 * (k4 + r2 * (k5 + r2 * k6));
      const double radial = num / den;
      const double dnum = k1 + r2 * (2 * k2 + 3 * r2 * k3), dden = k4 + r2 * (2 * k5 + 3 * r2 * k6);
      const double dradial = (dnum * den - num * dden) / (den * den);  // d radial / d r²
      const double jxx = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
      const double jxy = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
      const double jyy = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
      const double det = jxx * jyy - jxy * jxy;
      const double sx = (jyy * residual.x() - jxy * residual.y()) / det;
      const double sy = (jxx * residual.y() - jxy * residual.x()) / det;
      x -= sx;
      y -= sy;
      if (sx * sx + sy * sy < 1e-30) break;
    }
  }
  return {x, y, 1.0};
}

double Camera::FocalLengthMm() const {
  if (sensor_width_mm <= 0) return 0;
  return fx * sensor_width_mm / width;
}

double Camera::FocalLength35mmEquivalent() const {
  // 35 mm equivalent by the diagonal (36 x 24 mm frame, diagonal 43.27 mm).
  if (sensor_width_mm <= 0 || sensor_height_mm <= 0) return 0;
  const double diagonal = std::hypot(sensor_width_mm, sensor_height_mm);
  return FocalLengthMm() * std::hypot(36.0, 24.0) / diagonal;
}

double Camera::HorizontalFovRad() const { return 2 * std::atan(0.5 * width / fx); }
double Camera::VerticalFovRad() const { return 2 * std::atan(0.5 * height / fy); }

Camera Camera::Scaled(int new_width) const {
  Camera c = *this;
  const double s = static_cast<double>(new_width) / width;
  c.width = new_width;
  c.height = std::max(1, static_cast<int>(std::lround(height * s)));
  c.fx = fx * s;
  c.fy = fy * c.height / height;
  c.cx = cx * s;
  c.cy = cy * c.height / height;
  return c;
}

Camera Camera::Oriented(int exif_orientation) const {
  // The shown image's centred coordinates are m times the stored ones
  // (y down). Radial distortion is symmetric; the tangential term
  // r² q + 2 (q·x) x with q = (p2, p1) turns with the image, so q' = m q.
  static const int kM[9][4] = {{1, 0, 0, 1},   {1, 0, 0, 1},   {-1, 0, 0, 1},
                               {-1, 0, 0, -1}, {1, 0, 0, -1},  {0, 1, 1, 0},
                               {0, -1, 1, 0},  {0, -1, -1, 0}, {0, 1, -1, 0}};
  if (exif_orientation < 1 || exif_orientation > 8)
    throw BadInputError("EXIF Orientation " + std::to_string(exif_orientation) +
                        ": must be 1 to 8");
  const int* m = kM[exif_orientation];
  const bool transposed = m[0] == 0;
  Camera c = *this;
  if (transposed) {
    std::swap(c.width, c.height);
    std::swap(c.fx, c.fy);
    std::swap(c.sensor_width_mm, c.sensor_height_mm);
  }
  const double x = cx - 0.5 * width, y = cy - 0.5 * height;
  c.cx = 0.5 * c.width + m[0] * x + m[1] * y;
  c.cy = 0.5 * c.height + m[2] * x + m[3] * y;
  c.p2 = m[0] * p2 + m[1] * p1;
  c.p1 = m[2] * p2 + m[3] * p1;
  return c;
}

Camera Camera::FromFov(int width, int height, double horizontal_fov_rad) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontal_fov_rad);
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

Camera Camera::FromSensor(int width, int height, double sensor_width_mm, double sensor_height_mm,
                          double focal_length_mm) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = focal_length_mm * width / sensor_width_mm;
  c.fy = focal_length_mm * height / sensor_height_mm;
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  c.sensor_width_mm = sensor_width_mm;
  c.sensor_height_mm = sensor_height_mm;
  return c;
}

const std::vector<ColmapCameraModel>& ColmapCameraModels() {
  static const std::vector<ColmapCameraModel> kModels = {
      {0, "SIMPLE_PINHOLE", 3, true},  // f cx cy
      {1, "PINHOLE", 4, true},         // fx fy cx cy
      {2, "SIMPLE_RADIAL", 4, true},   // f cx cy k
      {3, "RADIAL", 5, true},          // f cx cy k1 k2
      {4, "OPENCV", 8, true},          // fx fy cx cy k1 k2 p1 p2
      {5, "OPENCV_FISHEYE", 8, false},
      {6, "FULL_OPENCV", 12, true},  // fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
      {7, "FOV", 5, false},
      {8, "SIMPLE_RADIAL_FISHEYE", 4, false},
      {9, "RADIAL_FISHEYE", 5, false},
      {10, "THIN_PRISM_FISHEYE", 12, false},
  };
  return kModels;
}

const ColmapCameraModel* FindColmapCameraModel(const std::string& name) {
  for (const ColmapCameraModel& m : ColmapCameraModels()) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

const ColmapCameraModel* FindColmapCameraModel(int id) {
  for (const ColmapCameraModel& m : ColmapCameraModels()) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

std::string SupportedColmapModelList() {
  std::vector<std::string> names;
  for (const ColmapCameraModel& m : ColmapCameraModels()) {
    if (m.supported) names.push_back(m.name);
  }
  std::string list;
  for (size_t i = 0; i < names.size(); ++i) {
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  }
  return list;
}

std::string ColmapModelName(const Camera& c) {
  if (!c.HasDistortion()) return "PINHOLE";
  if (c.k3 == 0 && c.k4 == 0 && c.k5 == 0 && c.k6 == 0) return "OPENCV";
  return "FULL_OPENCV";
}

std::vector<double> ColmapParams(const Camera& c, const std::string& model) {
  const double f = 0.5 * (c.fx + c.fy);
  if (model == "SIMPLE_PINHOLE") return {f, c.cx, c.cy};
  if (model == "PINHOLE") return {c.fx, c.fy, c.cx, c.cy};
  if (model == "SIMPLE_RADIAL") return {f, c.cx, c.cy, c.k1};
  if (model == "RADIAL") return {f, c.cx, c.cy, c.k1, c.k2};
  if (model == "OPENCV") return {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2};
  if (model == "FULL_OPENCV")
    return {c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.p1, c.p2, c.k3, c.k4, c.k5, c.k6};
  throw BadInputError("COLMAP camera model " + model + ": use " + SupportedColmapModelList());
}

Camera CameraFromColmap(const std::string& model, int width, int height,
                        const std::vector<double>& p, const std::string& where) {
  const ColmapCameraModel* known = FindColmapCameraModel(model);
  if (!known || !known->supported) {
    throw BadInputError(where + ": camera model " + model + " is not supported; use " +
                        SupportedColmapModelList() + " (undistort fisheye photos first)");
  }
  if (p.size() != static_cast<size_t>(known->param_count)) {
    throw BadInputError(where + ": " + model + " takes " + std::to_string(known->param_count) +
                        " parameters, found " + std::to_string(p.size()));
  }
  Camera c;
  c.width = width;
  c.height = height;
  if (model == "SIMPLE_PINHOLE" || model == "SIMPLE_RADIAL" || model == "RADIAL") {
    c.fx = c.fy = p[0], c.cx = p[1], c.cy = p[2];
    if (p.size() > 3) c.k1 = p[3];
    if (p.size() > 4) c.k2 = p[4];
  } else {  // PINHOLE, OPENCV, FULL_OPENCV
    c.fx = p[0], c.fy = p[1], c.cx = p[2], c.cy = p[3];
    if (p.size() > 4) c.k1 = p[4], c.k2 = p[5], c.p1 = p[6], c.p2 = p[7];
    if (p.size() > 8) c.k3 = p[8], c.k4 = p[9], c.k5 = p[10], c.k6 = p[11];
  }
  return c;
}

std::vector<std::string> CameraPresetNames() { return {"mavic3e", "p4pro", "p4m"}; }

Camera CameraPreset(const std::string& name) {
  Camera c;
  if (name == "mavic3e") {
    // Mavic 3 Enterprise wide camera: 4/3" CMOS 17.3 mm wide with square
    // 3.28 um pixels (so 12.96 mm high), 12.29 mm lens (24 mm nominal
    // equivalent), 5280 x 3956 stills.
    c = Camera::FromSensor(5280, 3956, 17.3, 17.3 * 3956 / 5280, 12.29);
    c.make = "DJI";
    c.model = "M3E";
  } else if (name == "p4pro") {
    // Phantom 4 Pro FC6310: 1" CMOS 13.2 x 8.8 mm, 8.8 mm lens (24 mm
    // equivalent), 5472 x 3648 stills.
    c = Camera::FromSensor(5472, 3648, 13.2, 8.8, 8.8);
    c.make = "DJI";
    c.model = "FC6310";
  } else if (name == "p4m") {
    // P4 Multispectral RGB camera FC6360: 1600 x 1300 stills, 5.74 mm lens,
    // f = 1913.33 px as DJI calibrates it (XMP CalibratedFocalLength), so
    // the active sensor area is 4.80 x 3.90 mm (40 mm equivalent, as EXIF says).
    c.width = 1600;
    c.height = 1300;
    c.fx = c.fy = 1913.333374;
    c.cx = 800;
    c.cy = 650;
    c.sensor_width_mm = 5.74 * 1600 / 1913.333374;
    c.sensor_height_mm = 5.74 * 1300 / 1913.333374;
    c.make = "DJI";
    c.model = "FC6360";
  } else {
    std::string names;
    for (const auto& n : CameraPresetNames()) names += (names.empty() ? "" : ", ") + n;
    throw BadInputError("unknown camera preset '" + name + "'; choose one of " + names);
  }
  return c;
}

}  // namespace aeroscan::scenes
