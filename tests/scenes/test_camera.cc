// Tests for scenes/camera.h: validation, projection with radial distortion,
// field of view, physical focal lengths and the named presets.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "base/error.h"
#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::scenes {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Diagonal of the 36 x 24 mm frame.
const double kFullFrameDiagonal = std::hypot(36.0, 24.0);

Camera ValidCamera() {
  Camera c;
  c.width = 4000;
  c.height = 3000;
  c.fx = 3000;
  c.fy = 3010;
  c.cx = 2001.5;
  c.cy = 1498.25;
  return c;
}

// Expects Check() to throw BadInputError whose message names `field`.
void ExpectCheckFails(const Camera& camera, const std::string& field) {
  try {
    camera.Check("cam");
    ADD_FAILURE() << "Check() accepted a camera with a bad " << field;
  } catch (const BadInputError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("cam." + field), std::string::npos) << message;
  }
}

// Under every EXIF orientation, a stored pixel's ray, turned or mirrored
// with the image, leaves the oriented camera through the pixel the stored
// one is shown at: principal point, focal lengths and the tangential
// distortion all follow the pixels.
TEST(Camera, OrientedFollowsThePixelsUnderEveryExifOrientation) {
  Camera stored;
  stored.width = 640;
  stored.height = 480;
  stored.fx = 500;
  stored.fy = 520;
  stored.cx = 300;
  stored.cy = 260;
  stored.k1 = -0.12;
  stored.k2 = 0.03;
  stored.p1 = 0.004;
  stored.p2 = -0.007;
  // Where a stored pixel (x, y) is shown, and the ray's turn (y down).
  struct Turn {
    int tag;
    int m[4];
  };
  const Turn turns[] = {{1, {1, 0, 0, 1}},   {2, {-1, 0, 0, 1}}, {3, {-1, 0, 0, -1}},
                        {4, {1, 0, 0, -1}},  {5, {0, 1, 1, 0}},  {6, {0, -1, 1, 0}},
                        {7, {0, -1, -1, 0}}, {8, {0, 1, -1, 0}}};
  for (const Turn& t : turns) {
    SCOPED_TRACE(t.tag);
    const Camera shown = stored.Oriented(t.tag);
    const bool transposed = t.m[0] == 0;
    EXPECT_EQ(shown.width, transposed ? 480 : 640);
    EXPECT_EQ(shown.height, transposed ? 640 : 480);
    EXPECT_NO_THROW(shown.Check());
    for (const Eigen::Vector2d& pixel :
         {Eigen::Vector2d(20, 30), Eigen::Vector2d(600, 70), Eigen::Vector2d(333, 444)}) {
      const Eigen::Vector3d ray = stored.Unproject(pixel);
      const Eigen::Vector3d turned(t.m[0] * ray.x() + t.m[1] * ray.y(),
                                   t.m[2] * ray.x() + t.m[3] * ray.y(), 1);
      const Eigen::Vector2d centred(pixel.x() - 320, pixel.y() - 240);
      const Eigen::Vector2d expected(
          0.5 * shown.width + t.m[0] * centred.x() + t.m[1] * centred.y(),
          0.5 * shown.height + t.m[2] * centred.x() + t.m[3] * centred.y());
      EXPECT_LT((shown.Project(turned) - expected).norm(), 1e-6);
    }
  }
  EXPECT_THROW(stored.Oriented(0), BadInputError);
  EXPECT_THROW(stored.Oriented(9), BadInputError);
}

TEST(Camera, CheckAcceptsAValidCamera) {
  EXPECT_NO_THROW(ValidCamera().Check());
  Camera distorted = ValidCamera();
  distorted.k1 = -0.1;
  distorted.k2 = 0.02;
  EXPECT_NO_THROW(distorted.Check());
}

TEST(Camera, CheckRejectsZeroNegativeAndNonFiniteFocalLength) {
  for (double f : {0.0, -1.0, -3000.0, kNaN, kInf, -kInf}) {
    SCOPED_TRACE(testing::Message() << "f = " << f);
    Camera cx = ValidCamera();
    cx.fx = f;
    EXPECT_THROW(cx.Check(), BadInputError);
    ExpectCheckFails(cx, "fx");
    Camera cy = ValidCamera();
    cy.fy = f;
    EXPECT_THROW(cy.Check(), BadInputError);
    ExpectCheckFails(cy, "fy");
  }
}

TEST(Camera, CheckRejectsZeroOrNegativeSize) {
  for (int size : {0, -1}) {
    Camera w = ValidCamera();
    w.width = size;
    EXPECT_THROW(w.Check(), BadInputError);
    ExpectCheckFails(w, "width");
    Camera h = ValidCamera();
    h.height = size;
    EXPECT_THROW(h.Check(), BadInputError);
    ExpectCheckFails(h, "height");
  }
  EXPECT_THROW(Camera().Check(), BadInputError);  // default: all zero
}

TEST(Camera, CheckRejectsPrincipalPointOutsideTheImage) {
  for (double cx : {-1.0, 0.0, 4000.0, 4000.5, 1e6, kNaN}) {
    SCOPED_TRACE(testing::Message() << "cx = " << cx);
    Camera c = ValidCamera();
    c.cx = cx;
    EXPECT_THROW(c.Check(), BadInputError);
    ExpectCheckFails(c, "cx");
  }
  for (double cy : {-0.5, 0.0, 3000.0, 3001.0, kNaN}) {
    SCOPED_TRACE(testing::Message() << "cy = " << cy);
    Camera c = ValidCamera();
    c.cy = cy;
    EXPECT_THROW(c.Check(), BadInputError);
    ExpectCheckFails(c, "cy");
  }
  // Just inside the edges is fine.
  Camera edge = ValidCamera();
  edge.cx = 0.5;
  edge.cy = 2999.5;
  EXPECT_NO_THROW(edge.Check());
}

TEST(Camera, CheckRejectsNonFiniteOrHugeDistortionAndBadSensor) {
  Camera k1 = ValidCamera();
  k1.k1 = kNaN;
  ExpectCheckFails(k1, "k1");
  Camera k2 = ValidCamera();
  k2.k2 = 5;
  ExpectCheckFails(k2, "k2");
  Camera sensor = ValidCamera();
  sensor.sensor_width_mm = -1;
  ExpectCheckFails(sensor, "sensor_width_mm");
}

TEST(Camera, CheckMessageNamesTheObjectValueAndRule) {
  Camera c = ValidCamera();
  c.fx = -2;
  try {
    c.Check("preset p4pro");
    FAIL() << "no throw";
  } catch (const BadInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("preset p4pro.fx"), std::string::npos) << m;
    EXPECT_NE(m.find("-2"), std::string::npos) << m;
    EXPECT_NE(m.find("positive"), std::string::npos) << m;
  }
}

TEST(Camera, PointOnOpticalAxisProjectsToPrincipalPoint) {
  Camera c = ValidCamera();
  c.k1 = -0.1;
  c.k2 = 0.02;
  const Eigen::Vector2d px = c.Project({0, 0, 7.5});
  EXPECT_DOUBLE_EQ(px.x(), c.cx);
  EXPECT_DOUBLE_EQ(px.y(), c.cy);
}

TEST(Camera, ProjectWithoutDistortionIsPinhole) {
  const Camera c = ValidCamera();
  const Eigen::Vector2d px = c.Project({1, -2, 10});
  EXPECT_NEAR(px.x(), c.cx + c.fx * 0.1, 1e-12);
  EXPECT_NEAR(px.y(), c.cy - c.fy * 0.2, 1e-12);
  // Depth does not matter along a ray.
  EXPECT_LT((c.Project({3, -6, 30}) - px).norm(), 1e-9);
}

TEST(Camera, DistortionFollowsTheRadialModel) {
  Camera c = ValidCamera();
  c.k1 = -0.1;
  c.k2 = 0.02;
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const double d = 1 - 0.1 * r2 + 0.02 * r2 * r2;
  const Eigen::Vector2d px = c.Project({x, y, 1});
  EXPECT_NEAR(px.x(), c.fx * x * d + c.cx, 1e-9);
  EXPECT_NEAR(px.y(), c.fy * y * d + c.cy, 1e-9);
  // And it moves the pixel noticeably, so the round trips below test something.
  EXPECT_GT((px - ValidCamera().Project({x, y, 1})).norm(), 10);
}

// Unproject then Project over a grid of pixels covering the image, corners
// included; returns the worst pixel error.
double WorstPixelRoundTrip(const Camera& c) {
  double worst = 0;
  for (int j = 0; j <= 20; ++j) {
    for (int i = 0; i <= 20; ++i) {
      const Eigen::Vector2d px(c.width * i / 20.0, c.height * j / 20.0);
      const Eigen::Vector3d ray = c.Unproject(px);
      EXPECT_EQ(ray.z(), 1.0);
      worst = std::max(worst, (c.Project(ray) - px).norm());
      // Any depth along the ray gives the same pixel.
      worst = std::max(worst, (c.Project(ray * 37.5) - px).norm());
    }
  }
  return worst;
}

TEST(Camera, UnprojectInvertsProjectWithoutDistortion) {
  EXPECT_LT(WorstPixelRoundTrip(ValidCamera()), 1e-9);
  EXPECT_LT(WorstPixelRoundTrip(CameraPreset("mavic3e")), 1e-9);
}

TEST(Camera, UnprojectInvertsProjectWithRadialDistortion) {
  Camera c = ValidCamera();
  c.k1 = -0.1;
  c.k2 = 0.02;
  EXPECT_LT(WorstPixelRoundTrip(c), 1e-9);
  Camera wide = CameraPreset("mavic3e");  // corners at normalised radius ≈ 0.88
  wide.k1 = -0.1;
  wide.k2 = 0.02;
  EXPECT_LT(WorstPixelRoundTrip(wide), 1e-9);
}

// DJI's factory calibration of the P4 Multispectral RGB camera (the Turin
// photos' DewarpData): strong barrel distortion with tangential terms.
Camera DjiP4mCalibrated() {
  Camera c = CameraPreset("p4m");
  c.fx = 1973.0899658;
  c.fy = 1955.6500244;
  c.cx = 800 - 19.0419922;
  c.cy = 650 - 11.4249878;
  c.k1 = -0.42275;
  c.k2 = 0.369101;
  c.p1 = 0.0040638;
  c.p2 = 0.0040638;
  c.k3 = -0.264306;
  return c;
}

TEST(Camera, UnprojectInvertsProjectWithOpenCvDistortion) {
  EXPECT_LT(WorstPixelRoundTrip(DjiP4mCalibrated()), 1e-9);
  Camera rational = DjiP4mCalibrated();
  rational.k4 = 0.05;
  rational.k5 = -0.01;
  rational.k6 = 0.002;
  EXPECT_LT(WorstPixelRoundTrip(rational), 1e-9);
}

TEST(Camera, DistortFollowsOpenCvsFormula) {
  Camera c = ValidCamera();
  c.k1 = -0.3, c.k2 = 0.1, c.k3 = -0.02, c.k4 = 0.01, c.k5 = 0.002, c.k6 = -0.001;
  c.p1 = 0.003, c.p2 = -0.004;
  const double x = 0.31, y = -0.22, r2 = x * x + y * y;
  const double radial = (1 - 0.3 * r2 + 0.1 * r2 * r2 - 0.02 * r2 * r2 * r2) /
                        (1 + 0.01 * r2 + 0.002 * r2 * r2 - 0.001 * r2 * r2 * r2);
  const Eigen::Vector2d d = c.Distort({x, y});
  EXPECT_NEAR(d.x(), x * radial + 2 * 0.003 * x * y - 0.004 * (r2 + 2 * x * x), 1e-15);
  EXPECT_NEAR(d.y(), y * radial + 0.003 * (r2 + 2 * y * y) + 2 * -0.004 * x * y, 1e-15);
  const Eigen::Vector2d px = c.Project({x, y, 1});
  EXPECT_NEAR(px.x(), c.fx * d.x() + c.cx, 1e-9);
  EXPECT_NEAR(px.y(), c.fy * d.y() + c.cy, 1e-9);
}

TEST(Camera, CheckRejectsNonFiniteOrHugeDistortionTerms) {
  const std::pair<const char*, double Camera::*> terms[] = {
      {"k3", &Camera::k3}, {"k4", &Camera::k4}, {"k5", &Camera::k5},
      {"k6", &Camera::k6}, {"p1", &Camera::p1}, {"p2", &Camera::p2}};
  for (const auto& [name, member] : terms) {
    for (double bad : {kNaN, 3.0}) {
      Camera c = ValidCamera();
      c.*member = bad;
      ExpectCheckFails(c, name);
    }
  }
}

TEST(Camera, ColmapModelsRoundTrip) {
  Camera pinhole = ValidCamera();
  EXPECT_EQ(ColmapModelName(pinhole), "PINHOLE");
  Camera opencv = ValidCamera();
  opencv.k1 = -0.1, opencv.k2 = 0.02, opencv.p1 = 0.001, opencv.p2 = -0.002;
  EXPECT_EQ(ColmapModelName(opencv), "OPENCV");
  const Camera full = DjiP4mCalibrated();
  EXPECT_EQ(ColmapModelName(full), "FULL_OPENCV");
  for (const Camera& c : {pinhole, opencv, full}) {
    const std::string model = ColmapModelName(c);
    const Camera back = CameraFromColmap(model, c.width, c.height, ColmapParams(c, model), "test");
    EXPECT_EQ(back.width, c.width);
    EXPECT_EQ(back.DistortionCoefficients(), c.DistortionCoefficients()) << model;
    EXPECT_EQ(back.fx, c.fx);
    EXPECT_EQ(back.fy, c.fy);
    EXPECT_EQ(back.cx, c.cx);
    EXPECT_EQ(back.cy, c.cy);
  }
  // RADIAL shares one focal length and has k1, k2 only.
  const Camera radial = CameraFromColmap("RADIAL", 100, 80, {90, 50, 40, -0.1, 0.01}, "test");
  EXPECT_EQ(radial.fx, 90);
  EXPECT_EQ(radial.fy, 90);
  EXPECT_EQ(radial.k2, 0.01);
  EXPECT_EQ(ColmapParams(full, "RADIAL").size(), 5u);
}

TEST(Camera, CameraFromColmapNamesWhatIsWrong) {
  try {
    CameraFromColmap("OPENCV_FISHEYE", 100, 80, {90, 90, 50, 40, 0, 0, 0, 0}, "cameras.txt:4");
    ADD_FAILURE() << "a fisheye model was accepted";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt:4: camera model OPENCV_FISHEYE"),
              std::string::npos)
        << e.what();
  }
  try {
    CameraFromColmap("FULL_OPENCV", 100, 80, {90, 90, 50, 40, 0, 0, 0, 0}, "cameras.txt:4");
    ADD_FAILURE() << "a short parameter list was accepted";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("FULL_OPENCV takes 12 parameters, found 8"),
              std::string::npos)
        << e.what();
  }
}

TEST(Camera, OneTableOfColmapModelsServesNamesIdsAndParameterCounts) {
  const auto& models = ColmapCameraModels();
  ASSERT_EQ(models.size(), 11u);  // COLMAP's ids 0 to 10
  for (size_t i = 0; i < models.size(); ++i) {
    EXPECT_EQ(models[i].id, static_cast<int>(i));
    EXPECT_EQ(FindColmapCameraModel(models[i].id), &models[i]);
    EXPECT_EQ(FindColmapCameraModel(std::string(models[i].name)), &models[i]);
    if (!models[i].supported) continue;
    // Every supported model reads back the parameter count it declares.
    std::vector<double> p(models[i].param_count, 0.0);
    p[0] = 90;
    if (models[i].param_count == 3 || models[i].name == std::string("SIMPLE_RADIAL") ||
        models[i].name == std::string("RADIAL")) {
      p[1] = 50, p[2] = 40;
    } else {
      p[1] = 90, p[2] = 50, p[3] = 40;
    }
    const Camera c = CameraFromColmap(models[i].name, 100, 80, p, "test");
    EXPECT_EQ(ColmapParams(c, models[i].name).size(), static_cast<size_t>(models[i].param_count));
  }
  EXPECT_EQ(FindColmapCameraModel(11), nullptr);
  EXPECT_EQ(FindColmapCameraModel(std::string("PINHOLE_X")), nullptr);
  EXPECT_EQ(SupportedColmapModelList(),
            "SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV or FULL_OPENCV");
}

TEST(Camera, ProjectThenUnprojectRecoversTheRay) {
  Camera c = ValidCamera();
  c.k1 = -0.1;
  c.k2 = 0.02;
  for (double x = -0.6; x <= 0.6; x += 0.1) {
    for (double y = -0.45; y <= 0.45; y += 0.15) {
      const Eigen::Vector3d ray = c.Unproject(c.Project({x, y, 1}));
      EXPECT_NEAR(ray.x(), x, 1e-12);
      EXPECT_NEAR(ray.y(), y, 1e-12);
    }
  }
}

TEST(Camera, FromFovGivesTheRequestedHorizontalFov) {
  for (double deg : {30.0, 60.0, 73.7, 84.0, 90.0, 120.0}) {
    SCOPED_TRACE(testing::Message() << deg << " deg");
    const Camera c = Camera::FromFov(1920, 1080, DegToRad(deg));
    EXPECT_NO_THROW(c.Check());
    EXPECT_NEAR(c.HorizontalFovRad(), DegToRad(deg), 1e-12);
    EXPECT_DOUBLE_EQ(c.fx, c.fy);
    EXPECT_DOUBLE_EQ(c.cx, 960);
    EXPECT_DOUBLE_EQ(c.cy, 540);
    // Square pixels: tan(vfov/2) / tan(hfov/2) = height / width.
    EXPECT_NEAR(std::tan(c.VerticalFovRad() / 2) / std::tan(c.HorizontalFovRad() / 2),
                1080.0 / 1920.0, 1e-12);
  }
  // 90° across 1000 pixels: f = 500.
  EXPECT_NEAR(Camera::FromFov(1000, 800, DegToRad(90)).fx, 500, 1e-9);
}

TEST(Camera, FromFovEdgePixelsSeeHalfTheFieldOfView) {
  const Camera c = Camera::FromFov(1000, 750, DegToRad(70));
  const Eigen::Vector3d right_edge = c.Unproject({1000, c.cy});
  EXPECT_NEAR(std::atan(right_edge.x()), DegToRad(35), 1e-12);
  const Eigen::Vector3d left_edge = c.Unproject({0, c.cy});
  EXPECT_NEAR(std::atan(left_edge.x()), -DegToRad(35), 1e-12);
}

TEST(Camera, FromSensorComputesPixelFocalLengths) {
  const Camera c = Camera::FromSensor(6000, 4000, 24, 16, 12);
  EXPECT_DOUBLE_EQ(c.fx, 3000);
  EXPECT_DOUBLE_EQ(c.fy, 3000);
  EXPECT_DOUBLE_EQ(c.FocalLengthMm(), 12);
  EXPECT_DOUBLE_EQ(c.cx, 3000);
  EXPECT_DOUBLE_EQ(c.cy, 2000);
  // APS-C-sized 24 x 16: crop factor 1.5 by the diagonal.
  EXPECT_NEAR(c.FocalLength35mmEquivalent(), 18, 1e-9);
}

TEST(Camera, FocalLengthsAreZeroWithoutSensorSize) {
  const Camera c = ValidCamera();
  EXPECT_EQ(c.FocalLengthMm(), 0);
  EXPECT_EQ(c.FocalLength35mmEquivalent(), 0);
}

TEST(Camera, PresetNamesAreListedAndAllValid) {
  const std::vector<std::string> names = CameraPresetNames();
  for (const char* expected : {"mavic3e", "p4pro", "p4m"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), expected), names.end()) << expected;
  }
  for (const auto& name : names) {
    SCOPED_TRACE(name);
    const Camera c = CameraPreset(name);
    EXPECT_NO_THROW(c.Check(name));
    EXPECT_EQ(c.make, "DJI");
    EXPECT_FALSE(c.model.empty());
    EXPECT_GT(c.sensor_width_mm, 0);
    EXPECT_GT(c.sensor_height_mm, 0);
    // Drone survey cameras: horizontal FOV between 40° and 90°.
    EXPECT_GT(c.HorizontalFovRad(), DegToRad(40));
    EXPECT_LT(c.HorizontalFovRad(), DegToRad(90));
  }
}

TEST(Camera, PresetsHaveSquarePixels) {
  // All three DJI sensors have square photosites (DJI's own calibrations give
  // fx = fy), so a preset's fy must equal its fx.
  for (const auto& name : CameraPresetNames()) {
    const Camera c = CameraPreset(name);
    EXPECT_NEAR(c.fy / c.fx, 1.0, 1e-6) << name << ": fx = " << c.fx << ", fy = " << c.fy;
  }
}

TEST(Camera, PhantomFourProPresetHasItsEightPointEightMillimetreLens) {
  const Camera c = CameraPreset("p4pro");
  EXPECT_EQ(c.width, 5472);
  EXPECT_EQ(c.height, 3648);
  EXPECT_NEAR(c.FocalLengthMm(), 8.8, 1e-9);
  EXPECT_NEAR(c.FocalLength35mmEquivalent(), 24, 0.5);
  EXPECT_EQ(c.model, "FC6310");
}

TEST(Camera, MavicThreeEnterprisePresetIsAbout24MillimetreEquivalent) {
  const Camera c = CameraPreset("mavic3e");
  EXPECT_EQ(c.width, 5280);
  EXPECT_EQ(c.height, 3956);
  EXPECT_NEAR(c.FocalLengthMm(), 12.29, 1e-9);
  // By the diagonal rule, 12.29 mm on the 17.3 mm wide sensor with square
  // pixels (12.96 mm high) is 24.6 mm; DJI rounds it to the nominal "24 mm".
  EXPECT_NEAR(c.FocalLength35mmEquivalent(),
              12.29 * kFullFrameDiagonal / std::hypot(17.3, 17.3 * 3956 / 5280), 1e-9);
  EXPECT_DOUBLE_EQ(c.fx, c.fy);
  EXPECT_NEAR(c.FocalLength35mmEquivalent(), 24, 1.0);
}

TEST(Camera, PhantomFourMultispectralPresetMatchesDjiCalibration) {
  const Camera c = CameraPreset("p4m");
  EXPECT_EQ(c.width, 1600);
  EXPECT_EQ(c.height, 1300);
  EXPECT_DOUBLE_EQ(c.fx, 1913.333374);
  EXPECT_DOUBLE_EQ(c.fy, 1913.333374);
  EXPECT_NEAR(c.FocalLengthMm(), 5.74, 1e-9);
  // DJI's photos say FocalLengthIn35mmFilm = 40.
  EXPECT_NEAR(c.FocalLength35mmEquivalent(), 40, 1.5);
  EXPECT_EQ(c.model, "FC6360");
}

TEST(Camera, UnknownPresetThrowsListingTheNames) {
  try {
    CameraPreset("mavic4");
    FAIL() << "no throw";
  } catch (const BadInputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("mavic4"), std::string::npos) << m;
    for (const auto& name : CameraPresetNames()) {
      EXPECT_NE(m.find(name), std::string::npos) << name << " missing in: " << m;
    }
  }
  EXPECT_THROW(CameraPreset(""), BadInputError);
  EXPECT_THROW(CameraPreset("P4PRO"), BadInputError);
}

TEST(Camera, ScaledKeepsTheFieldOfView) {
  for (const auto& name : CameraPresetNames()) {
    const Camera full = CameraPreset(name);
    for (int w : {full.width / 2, full.width / 4, 1000, 777, 2 * full.width}) {
      SCOPED_TRACE(testing::Message() << name << " width " << w);
      const Camera s = full.Scaled(w);
      EXPECT_NO_THROW(s.Check());
      EXPECT_EQ(s.width, w);
      EXPECT_NEAR(s.height, full.height * static_cast<double>(w) / full.width, 0.5);
      EXPECT_NEAR(s.HorizontalFovRad(), full.HorizontalFovRad(), 1e-12);
      EXPECT_NEAR(s.VerticalFovRad(), full.VerticalFovRad(), 1e-12);
      // The sensor is kept, and so is the lens.
      EXPECT_EQ(s.sensor_width_mm, full.sensor_width_mm);
      EXPECT_EQ(s.sensor_height_mm, full.sensor_height_mm);
      EXPECT_NEAR(s.FocalLengthMm(), full.FocalLengthMm(), 1e-9);
      EXPECT_NEAR(s.FocalLength35mmEquivalent(), full.FocalLength35mmEquivalent(), 1e-9);
      // The principal point keeps its place relative to the image.
      EXPECT_NEAR(s.cx / s.width, full.cx / full.width, 1e-12);
      EXPECT_NEAR(s.cy / s.height, full.cy / full.height, 1e-12);
      EXPECT_EQ(s.k1, full.k1);
      EXPECT_EQ(s.k2, full.k2);
    }
  }
}

TEST(Camera, ScaledCameraSeesThePointAtTheScaledPixel) {
  Camera full = ValidCamera();
  const Camera half = full.Scaled(2000);
  ASSERT_EQ(half.height, 1500);
  const Eigen::Vector3d p(0.7, -0.3, 2.0);
  EXPECT_LT((half.Project(p) - 0.5 * full.Project(p)).norm(), 1e-9);
}

}  // namespace
}  // namespace aeroscan::scenes
