#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.h"
#include "drone_io/photo_import.h"
#include "drone_io/simulator.h"
#include "scenes/geoid.h"
#include "tests/test_support.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::DataDir;
using aeroscan::testing::ErrorMessage;
using aeroscan::testing::TempDir;
using aeroscan::testing::WriteText;

double AngleDiff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// A plan of nadir photos at `positions` (ENU metres) in `frame`.
scenes::FlightPlan NadirPhotos(const scenes::Camera& camera, const scenes::Georeference& frame,
                               const std::vector<Eigen::Vector3d>& positions) {
  scenes::FlightPlan plan;
  plan.camera = camera;
  plan.georeference = frame;
  for (const Eigen::Vector3d& position : positions) {
    scenes::Waypoint w;
    w.position = position;
    w.gimbal_pitch_rad = scenes::DegToRad(-90);
    w.capture = true;
    plan.waypoints.push_back(w);
  }
  plan.UpdateSummary();
  return plan;
}

// The plan's photos at `width` pixels into `folder`/images, one sample a
// pixel, no depth.
void SimulatePhotos(const scenes::Scene& scene, const scenes::FlightPlan& plan, int width,
                    const std::string& folder) {
  SimulatorOptions sim;
  sim.image_width = width;
  sim.write_depth = false;
  sim.render.samples_per_pixel = 1;
  SimulateFlight(scene, plan, sim, folder);
}

const std::vector<Eigen::Vector3d> kThreeInALine = {{0, 0, 40}, {10, 0, 40}, {20, 0, 40}};

TEST(PhotoImport, SimulatedPhotosImportToTheirTruePoses) {
  TempDir dir;
  scenes::SceneOptions scene_options;
  const scenes::Scene scene = scenes::GenerateScene(scene_options);
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4pro");
  plan.georeference = scene.georeference;
  const double headings[] = {0, 359.9, 90.25, 181, 270, 12.34, 200};
  for (int i = 0; i < 7; ++i) {
    scenes::Waypoint w;
    const double a = scenes::DegToRad(51.0 * i);
    w.position = {120 * std::sin(a), 90 * std::cos(a), 35.0 + 7 * i};
    w.heading_rad = scenes::DegToRad(headings[i]);
    w.gimbal_pitch_rad = scenes::DegToRad(-90 + 12.5 * i);
    w.capture = true;
    plan.waypoints.push_back(w);
  }
  plan.UpdateSummary();
  SimulatorOptions sim;
  sim.image_width = 48;
  sim.write_depth = false;
  SimulateFlight(scene, plan, sim, dir.path().string());

  PhotoImportOptions options;
  options.georeference = plan.georeference;
  const PhotoSet set = ImportPhotos(dir.File("images"), options);
  ASSERT_EQ(set.photos.size(), 7u);
  EXPECT_EQ(set.UsableCount(), 7);
  double worst_m = 0, worst_deg = 0;
  for (size_t i = 0; i < set.photos.size(); ++i) {
    const ImportedPhoto& p = set.photos[i];
    const scenes::Waypoint& w = plan.waypoints[i];
    EXPECT_TRUE(p.usable) << p.reason;
    EXPECT_TRUE(p.has_attitude);
    worst_m = std::max(worst_m, (p.position - w.position).norm());
    worst_deg = std::max({worst_deg, AngleDiff(p.heading_deg, scenes::RadToDeg(w.heading_rad)),
                          std::abs(p.pitch_deg - scenes::RadToDeg(w.gimbal_pitch_rad))});
  }
  EXPECT_LT(worst_m, 0.01);
  EXPECT_LT(worst_deg, 0.1);
  std::printf("[ photo import ] simulator: worst position error %.4f m, angle %.4f deg\n", worst_m,
              worst_deg);
  // The intrinsics guess is the simulator's camera, from DJI's calibrated XMP.
  const scenes::Camera truth = plan.camera.Scaled(48);
  EXPECT_NEAR(set.camera.fx, truth.fx, 1e-3);
  EXPECT_NEAR(set.camera.cx, truth.cx, 1e-3);
  EXPECT_EQ(set.camera.width, truth.width);

  // Without a georeference: origin at the take-off point found from the
  // photos (AMSL − relative altitude), so heights are above take-off.
  const PhotoSet own = ImportPhotos(dir.File("images"));
  for (size_t i = 0; i < own.photos.size(); ++i) {
    EXPECT_NEAR(own.photos[i].position.z() - own.photos[0].position.z(),
                plan.waypoints[i].position.z() - plan.waypoints[0].position.z(), 0.05);
  }
  EXPECT_NEAR(own.photos[0].position.z(), plan.waypoints[0].position.z(), 0.05);

  // COLMAP inputs.
  WriteColmapReferencePositions(set, dir.File("refs.txt"));
  std::ifstream refs(dir.File("refs.txt"));
  std::string name;
  double x, y, z;
  refs >> name >> x >> y >> z;
  EXPECT_EQ(name, "IMG_0001.JPG");
  EXPECT_NEAR(x, plan.waypoints[0].position.x(), 0.01);
  EXPECT_NEAR(z, plan.waypoints[0].position.z(), 0.01);
  EXPECT_NE(FeatureExtractorArguments(set).find("--ImageReader.camera_params "), std::string::npos);
}

TEST(PhotoImport, SimulatedLensCalibrationComesBackAsTheCamera) {
  // A distorting lens is written as DJI does (DewarpData against the image
  // centre) and read back as the same camera; DewarpFlag 1 (already
  // undistorted) falls back to the pinhole of CalibratedFocalLength.
  TempDir dir;
  const scenes::Scene scene = scenes::GenerateScene(scenes::SceneOptions());
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4m");
  plan.camera.fx = 1973.09;
  plan.camera.fy = 1955.65;
  plan.camera.cx = 780.96;
  plan.camera.cy = 638.58;
  plan.camera.k1 = -0.42275;
  plan.camera.k2 = 0.369101;
  plan.camera.p1 = 0.002;
  plan.camera.p2 = 0.0005;
  plan.camera.k3 = -0.264306;
  plan = NadirPhotos(plan.camera, scene.georeference, kThreeInALine);
  // The distortion is on normalised coordinates: it scales.
  SimulatePhotos(scene, plan, 200, dir.path().string());
  const scenes::Camera truth = plan.camera.Scaled(200);
  const PhotoSet set = ImportPhotos(dir.File("images"));
  EXPECT_NE(set.camera_source.find("DewarpData"), std::string::npos) << set.camera_source;
  EXPECT_NEAR(set.camera.fx, truth.fx, 1e-5);
  EXPECT_NEAR(set.camera.fy, truth.fy, 1e-5);
  EXPECT_NEAR(set.camera.cx, truth.cx, 1e-5);
  EXPECT_NEAR(set.camera.cy, truth.cy, 1e-5);
  EXPECT_EQ(set.camera.DistortionCoefficients(), truth.DistortionCoefficients());
  EXPECT_FALSE(set.rtk_sigma_m.has_value());  // the simulator writes no RTK fields

  for (const ImportedPhoto& p : set.photos) {
    PhotoMetadata m = ReadPhotoMetadata(p.path);
    m.dewarp_flag = 1;
    WritePhotoMetadata(p.path, m);
  }
  const PhotoSet undistorted = ImportPhotos(dir.File("images"));
  EXPECT_FALSE(undistorted.camera.HasDistortion());
  EXPECT_EQ(undistorted.camera_source.find("DewarpData"), std::string::npos)
      << undistorted.camera_source;
  EXPECT_NEAR(undistorted.camera.cx, 100, 1e-4);
}

// Photos of two sizes and one stored turned (EXIF Orientation 6) give a
// camera each, most photos first; the turned photo's intrinsics are those
// of the photo as shown, its stored principal point turned with it.
TEST(PhotoImport, EachCameraAndOrientationGetsItsOwnIntrinsics) {
  TempDir dir;
  const scenes::Scene scene = scenes::GenerateScene(scenes::SceneOptions());
  scenes::Camera camera = scenes::CameraPreset("p4pro");
  camera.cx += 7;  // off-centre, so that turning moves it
  camera.cy -= 5;
  const scenes::FlightPlan plan = NadirPhotos(camera, scene.georeference, kThreeInALine);
  SimulatePhotos(scene, plan, 120, dir.File("small"));
  SimulatePhotos(scene, plan, 200, dir.File("large"));
  fs::create_directories(dir.path() / "mixed");
  for (const char* name : {"IMG_0001.JPG", "IMG_0002.JPG", "IMG_0003.JPG"}) {
    fs::copy_file(dir.path() / "small" / "images" / name, dir.path() / "mixed" / name);
    fs::copy_file(dir.path() / "large" / "images" / name,
                  dir.path() / "mixed" / ("L" + std::string(name)));
  }
  // LIMG_0003 as a camera held the other way would store it: its metadata
  // of the stored pixels, shown turned 90° clockwise.
  const scenes::Camera shown = ImportPhotos(dir.File("large/images")).camera;
  const scenes::Camera stored = shown.Oriented(8);  // the inverse of 6
  const std::string turned = dir.File("mixed/LIMG_0003.JPG");
  PhotoMetadata m = ReadPhotoMetadata(turned);
  m.orientation = 6;
  m.width = stored.width;
  m.height = stored.height;
  m.calibrated_optical_center_x_px = stored.cx;
  m.calibrated_optical_center_y_px = stored.cy;
  WritePhotoMetadata(turned, m);
  EXPECT_EQ(ReadPhotoMetadata(turned).orientation, 6);

  const PhotoSet set = ImportPhotos(dir.File("mixed"));
  ASSERT_EQ(set.cameras.size(), 3u);
  EXPECT_EQ(set.cameras[0].photos.size(), 3u);  // the 120 px ones
  EXPECT_EQ(set.cameras[0].camera.width, 120);
  EXPECT_EQ(set.camera.width, 120);
  EXPECT_NE(set.camera_source.find("3 cameras in the folder"), std::string::npos);
  const PhotoCamera* upright = nullptr;
  const PhotoCamera* turned_camera = nullptr;
  for (const PhotoCamera& c : set.cameras) {
    if (c.photos == std::vector<std::string>{"LIMG_0001.JPG", "LIMG_0002.JPG"}) upright = &c;
    if (c.photos == std::vector<std::string>{"LIMG_0003.JPG"}) turned_camera = &c;
  }
  ASSERT_TRUE(upright && turned_camera);
  EXPECT_EQ(upright->label, "DJI FC6310 200x133");
  for (const scenes::Camera* c : {&upright->camera, &turned_camera->camera}) {
    EXPECT_EQ(c->width, shown.width);
    EXPECT_EQ(c->height, shown.height);
    EXPECT_NEAR(c->fx, shown.fx, 1e-9);
    EXPECT_NEAR(c->cx, shown.cx, 1e-9);
    EXPECT_NEAR(c->cy, shown.cy, 1e-9);
  }
  EXPECT_NE(turned_camera->source.find("turned by EXIF Orientation 6"), std::string::npos)
      << turned_camera->source;
}

// The height above take-off written as EXIF GPSAltitude (it equals the
// XMP RelativeAltitude, and the XMP AbsoluteAltitude is far from it) is
// told apart: the AbsoluteAltitude places the photos where they were, and
// the set says so in one line.
TEST(PhotoImport, ARelativeHeightWrittenAsTheAltitudeIsReadFromTheXmp) {
  TempDir dir;
  const scenes::Scene scene = scenes::GenerateScene(scenes::SceneOptions());
  const scenes::FlightPlan plan = NadirPhotos(scenes::CameraPreset("p4pro"), scene.georeference,
                                              {{0, 0, 40}, {12, 3, 45}, {24, 6, 50}, {36, 9, 55}});
  SimulatePhotos(scene, plan, 48, dir.path().string());
  PhotoImportOptions options;
  options.georeference = plan.georeference;
  const PhotoSet right = ImportPhotos(dir.File("images"), options);
  EXPECT_TRUE(right.altitude_note.empty());
  for (const ImportedPhoto& p : right.photos) {
    PhotoMetadata m = ReadPhotoMetadata(p.path);
    ASSERT_TRUE(m.relative_altitude_m && m.absolute_altitude_m);
    ASSERT_GT(*m.absolute_altitude_m - *m.relative_altitude_m, 100);  // the site is high
    m.gps_altitude_m = m.relative_altitude_m;
    WritePhotoMetadata(p.path, m);
  }
  const PhotoSet set = ImportPhotos(dir.File("images"), options);
  EXPECT_NE(set.altitude_note.find("4 of 4 photos have the height above take-off"),
            std::string::npos)
      << set.altitude_note;
  EXPECT_TRUE(set.altitude_problem.empty());
  ASSERT_EQ(set.photos.size(), right.photos.size());
  for (size_t i = 0; i < set.photos.size(); ++i) {
    EXPECT_TRUE(set.photos[i].usable) << set.photos[i].reason;
    EXPECT_NE(set.photos[i].altitude_source.find("AbsoluteAltitude"), std::string::npos);
    EXPECT_LT((set.photos[i].position - right.photos[i].position).norm(), 0.02);
  }
}

TEST(PhotoImport, FlagsPhotosWithoutGpsOrWithImplausibleAltitudeAndListsOtherFiles) {
  TempDir dir;
  const cv::Mat image(16, 16, CV_8UC3, cv::Scalar(90, 120, 150));
  auto photo = [&](const std::string& name, const PhotoMetadata& m) {
    const std::string path = dir.File(name);
    cv::imwrite(path, image);
    WritePhotoMetadata(path, m);
  };
  PhotoMetadata good;
  good.make = "DJI";
  good.model = "FC6360";
  good.width = 16;
  good.height = 16;
  good.focal_length_35mm = 40;
  good.latitude_deg = 45.03;
  good.longitude_deg = 7.62;
  good.gps_altitude_m = 349.5;
  good.relative_altitude_m = 44.5;
  good.gimbal_pitch_deg = -90;
  good.gimbal_yaw_deg = -73.2;
  photo("A.JPG", good);
  photo("B.JPG", good);
  PhotoMetadata no_gps = good;
  no_gps.latitude_deg.reset();
  no_gps.longitude_deg.reset();
  photo("C.JPG", no_gps);
  PhotoMetadata high = good;
  high.gps_altitude_m = 12000;
  photo("D.JPG", high);
  PhotoMetadata inconsistent = good;
  inconsistent.gps_altitude_m = 449.5;  // 100 m above, but the same relative altitude
  photo("E.JPG", inconsistent);
  PhotoMetadata below = good;
  below.gps_altitude_m = -20;  // GPSAltitudeRef 1: below sea level, and relative says 44.5
  photo("F.JPG", below);
  WriteText(dir.File("FLIGHT.MRK"), "not a photo");

  const PhotoSet set = ImportPhotos(dir.path().string());
  ASSERT_EQ(set.photos.size(), 6u);
  EXPECT_EQ(set.UsableCount(), 2);
  EXPECT_NEAR(set.photos[0].heading_deg, 360 - 73.2, 1e-6);
  EXPECT_EQ(set.photos[2].reason, "no GPS position (EXIF GPSLatitude/GPSLongitude absent)");
  EXPECT_NE(set.photos[3].reason.find("implausible altitude 12000.0 m AMSL"), std::string::npos);
  EXPECT_NE(set.photos[4].reason.find("altitude inconsistent with the flight"), std::string::npos);
  EXPECT_NE(set.photos[5].reason.find("altitude inconsistent"), std::string::npos)
      << set.photos[5].reason;
  EXPECT_NEAR(set.photos[5].altitude_amsl_m, -20, 1e-6);  // the sign of GPSAltitudeRef kept
  ASSERT_EQ(set.skipped.size(), 1u);
  EXPECT_EQ(set.skipped[0].name, "FLIGHT.MRK");
  const std::string json = PhotoSetToJson(set);
  EXPECT_NE(json.find("\"reason\": \"no GPS position"), std::string::npos);
  // A camera guess from the 35 mm equivalent: 40 mm on the 43.27 mm diagonal.
  EXPECT_NEAR(set.camera.fx, 40 * std::hypot(16, 16) / std::hypot(36, 24), 1e-6);
}

TEST(PhotoImport, AFakeImageAloneIsRefusedNamingIt) {
  TempDir dir;
  WriteText(dir.File("DJI_0001.JPG"), "this is text, not a JPEG");
  EXPECT_NE(ErrorMessage([&] {
              ImportPhotos(dir.path().string());
            }).find("DJI_0001.JPG' is not a readable image"),
            std::string::npos);
  TempDir empty;
  WriteText(empty.File("notes.txt"), "x");
  EXPECT_NE(ErrorMessage([&] { ImportPhotos(empty.path().string()); }).find("no readable photos"),
            std::string::npos);
}

// Found by the photo fuzzer: exiv2 throws std::out_of_range on a tag with no
// values; that must be bad input naming the file, not a crash.
TEST(PhotoImport, EmptyExifTagIsBadInputNotACrash) {
  TempDir dir;
  const std::string path = dir.File("X.JPG");
  cv::imwrite(path, cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
  {
    auto image = Exiv2::ImageFactory::open(path);
    image->readMetadata();
    Exiv2::UShortValue empty;
    image->exifData().add(Exiv2::ExifKey("Exif.Photo.FocalLengthIn35mmFilm"), &empty);
    image->writeMetadata();
  }
  const std::string message = ErrorMessage([&] { ImportPhotos(dir.path().string()); });
  EXPECT_NE(message.find("X.JPG' has corrupt metadata"), std::string::npos) << message;
  std::printf("[ photo import ] empty tag: %s\n", message.c_str());
}

TEST(PhotoImport, RealDjiFlightTurinNadir) {
  const fs::path folder = DataDir() / "drone/turin_nadir";
  if (!fs::exists(folder)) GTEST_SKIP() << "no shared data at " << folder;
  const PhotoSet set = ImportPhotos(folder.string());
  ASSERT_EQ(set.photos.size(), 33u);
  EXPECT_EQ(set.UsableCount(), 33);
  for (const ImportedPhoto& p : set.photos) {
    EXPECT_TRUE(p.usable) << p.name << ": " << p.reason;
    EXPECT_TRUE(p.has_attitude) << p.name;
    EXPECT_NEAR(p.pitch_deg, -90, 0.15) << p.name;
    // About 44 m above take-off (RelativeAltitude 44.44..44.50).
    EXPECT_NEAR(p.position.z(), 44.47, 0.1) << p.name;
    // Two strips flown at about 107 and 287 degrees.
    EXPECT_TRUE(AngleDiff(p.heading_deg, 107) < 2 || AngleDiff(p.heading_deg, 287.3) < 2)
        << p.heading_deg;
  }
  // A photo about every 3 m along a strip.
  const double step = (set.photos[1].position - set.photos[0].position).head<2>().norm();
  EXPECT_GT(step, 1.5);
  EXPECT_LT(step, 6);
  EXPECT_EQ(set.camera.model, "FC6360");
  // DJI's lens calibration (DewarpData) replaces the nominal pinhole: its
  // principal point is an offset from CalibratedOpticalCenterX/Y (800, 650).
  EXPECT_NEAR(set.camera.fx, 1973.0899658, 1e-6);
  EXPECT_NEAR(set.camera.fy, 1955.6500244, 1e-6);
  EXPECT_NEAR(set.camera.cx, 800 - 19.0419922, 1e-6);
  EXPECT_NEAR(set.camera.cy, 650 - 11.4249878, 1e-6);
  EXPECT_NEAR(set.camera.k1, -0.42275, 1e-9);
  EXPECT_NEAR(set.camera.k2, 0.369101, 1e-9);
  EXPECT_NEAR(set.camera.p1, 0.0040638, 1e-9);
  EXPECT_NEAR(set.camera.p2, 0.0040638, 1e-9);
  EXPECT_NEAR(set.camera.k3, -0.264306, 1e-9);
  EXPECT_NE(set.camera_source.find("DewarpData"), std::string::npos) << set.camera_source;
  // Every photo has a fixed RTK solution; the accuracy is the worst per axis.
  ASSERT_TRUE(set.rtk_sigma_m.has_value());
  EXPECT_GT(set.rtk_sigma_m->x(), 0.005);
  EXPECT_LT(set.rtk_sigma_m->maxCoeff(), 0.05);
  std::printf(
      "[ photo import ] turin_nadir: %zu photos, %d usable, origin %.7f %.7f %.2f m (%s), step "
      "%.2f m\n",
      set.photos.size(), set.UsableCount(), set.georeference.origin().latitude_deg,
      set.georeference.origin().longitude_deg, set.georeference.origin().ellipsoidal_height_m,
      set.origin_source.c_str(), step);
}

}  // namespace
}  // namespace aeroscan::drone_io
