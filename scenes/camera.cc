#include "scenes/camera.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "scenes/error.h"

namespace aeroscan::scenes {
namespace {

bool PositiveFinite(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

void Camera::Check(const std::string& what) const {
  auto fail = [&](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << what << "." << field << " = " << value << ": " << rule;
    throw BadInputError(s.str());
  };
  if (width <= 0) fail("width", width, "must be a positive pixel count");
  if (height <= 0) fail("height", height, "must be a positive pixel count");
  if (!PositiveFinite(fx)) fail("fx", fx, "focal length must be positive (pixels)");
  if (!PositiveFinite(fy)) fail("fy", fy, "focal length must be positive (pixels)");
  if (!std::isfinite(cx) || cx <= 0 || cx >= width) fail("cx", cx, "must lie inside the image");
  if (!std::isfinite(cy) || cy <= 0 || cy >= height) fail("cy", cy, "must lie inside the image");
  if (!std::isfinite(k1) || std::abs(k1) > 2) fail("k1", k1, "must be finite and within [-2, 2]");
  if (!std::isfinite(k2) || std::abs(k2) > 2) fail("k2", k2, "must be finite and within [-2, 2]");
  if (!std::isfinite(sensor_width_mm) || sensor_width_mm < 0)
    fail("sensor_width_mm", sensor_width_mm, "must be zero (unknown) or positive");
  if (!std::isfinite(sensor_height_mm) || sensor_height_mm < 0)
    fail("sensor_height_mm", sensor_height_mm, "must be zero (unknown) or positive");
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const double d = 1 + k1 * r2 + k2 * r2 * r2;
  return {fx * x * d + cx, fy * y * d + cy};
}

Eigen::Vector3d Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const double xd = (pixel.x() - cx) / fx, yd = (pixel.y() - cy) / fy;
  double x = xd, y = yd;
  if (k1 != 0 || k2 != 0) {
    // Fixed-point inversion of the radial model; converges in a few steps
    // for the mild distortion of drone cameras.
    for (int i = 0; i < 20; ++i) {
      const double r2 = x * x + y * y;
      const double d = 1 + k1 * r2 + k2 * r2 * r2;
      x = xd / d;
      y = yd / d;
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

Camera Camera::FromFov(int width, int height, double horizontal_fov_rad) {
  Camera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontal_fov_rad);
  c.cx = 0.5 * width;
  c.cy = 0.5 * height;
  return c;
}

Camera Camera::FromSensor(int width, int height, double sensor_width_mm,
                          double sensor_height_mm, double focal_length_mm) {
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
