#include <gtest/gtest.h>

#include <filesystem>

#include "base/error.h"
#include "drone_io/photo_metadata.h"
#include "drone_io/simulator.h"
#include "scenes/colmap_model.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;

class SimulatorTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("aeroscan_sim_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    scenes::SceneOptions scene_options;
    scene_ = scenes::GenerateScene(scene_options);
    plan_.camera = scenes::CameraPreset("p4pro");
    plan_.georeference = scene_.georeference;
    // Six photos around the block, plus a non-capture waypoint.
    for (int i = 0; i < 6; ++i) {
      scenes::Waypoint wp;
      const double bearing = scenes::DegToRad(60.0 * i);
      wp.position = {80 * std::sin(bearing), 80 * std::cos(bearing), 50.0 + i};
      wp.heading_rad = scenes::WrapTwoPi(bearing + scenes::kPi);
      wp.gimbal_pitch_rad = scenes::DegToRad(-30 - i);
      wp.capture = true;
      plan_.waypoints.push_back(wp);
      if (i == 2) {
        scenes::Waypoint transit = wp;
        transit.capture = false;
        transit.position.z() += 10;
        plan_.waypoints.push_back(transit);
      }
    }
    plan_.UpdateSummary();
    options_.image_width = 160;
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  scenes::Scene scene_;
  scenes::FlightPlan plan_;
  SimulatorOptions options_;
};

TEST_F(SimulatorTest, WritesOnePhotoPerCaptureWithTrueMetadata) {
  const SimulationSummary summary = SimulateFlight(scene_, plan_, options_, dir_.string());
  ASSERT_EQ(summary.photos, 6);
  int index = 0;
  for (const scenes::Waypoint& wp : plan_.waypoints) {
    if (!wp.capture) continue;
    ++index;
    char name[32];
    std::snprintf(name, sizeof name, "IMG_%04d.JPG", index);
    const fs::path photo = dir_ / "images" / name;
    ASSERT_TRUE(fs::exists(photo)) << photo;
    const PhotoMetadata meta = ReadPhotoMetadata(photo.string());
    const scenes::GeodeticPoint geo = plan_.georeference.ToGeodetic(wp.position);
    const double amsl =
        scenes::EllipsoidalToAmsl(geo.latitude_deg, geo.longitude_deg, geo.ellipsoidal_height_m);
    EXPECT_NEAR(*meta.latitude_deg, geo.latitude_deg, 1e-7);
    EXPECT_NEAR(*meta.longitude_deg, geo.longitude_deg, 1e-7);
    EXPECT_NEAR(*meta.gps_altitude_m, amsl, 0.01);
    EXPECT_NEAR(*meta.absolute_altitude_m, amsl, 0.01);
    EXPECT_NEAR(*meta.relative_altitude_m, wp.position.z(), 0.01);
    EXPECT_NEAR(*meta.gimbal_pitch_deg, scenes::RadToDeg(wp.gimbal_pitch_rad), 0.01);
    const double yaw = scenes::RadToDeg(wp.heading_rad);
    EXPECT_NEAR(std::fmod(*meta.gimbal_yaw_deg + 360.0, 360.0), yaw, 0.01);
    EXPECT_NEAR(std::fmod(*meta.flight_yaw_deg + 360.0, 360.0), yaw, 0.01);
    EXPECT_EQ(meta.make, "DJI");
    EXPECT_EQ(meta.model, "FC6310");
    EXPECT_NEAR(meta.focal_length_mm, 8.8, 1e-3);
    EXPECT_EQ(meta.focal_length_35mm, 24);
    EXPECT_EQ(meta.width, 160);
    ASSERT_TRUE(meta.calibrated_focal_length_px.has_value());
    EXPECT_NEAR(*meta.calibrated_focal_length_px, plan_.camera.Scaled(160).fx, 1e-3);
  }
}

TEST_F(SimulatorTest, TruePosesAndDepthMatchThePlan) {
  SimulateFlight(scene_, plan_, options_, dir_.string());
  const scenes::ColmapTextModel model =
      scenes::ReadColmapTextModel((dir_ / "true" / "sparse").string());
  ASSERT_EQ(model.images.size(), 6u);
  ASSERT_EQ(model.cameras.size(), 1u);
  const scenes::Camera& camera = model.cameras[0].second;
  EXPECT_EQ(camera.width, 160);
  int k = 0;
  for (const scenes::Waypoint& wp : plan_.waypoints) {
    if (!wp.capture) continue;
    const scenes::Pose truth = wp.CameraPose();
    const scenes::ColmapImage& image = model.images[k++];
    EXPECT_LT((image.pose.R - truth.R).norm(), 1e-9);
    EXPECT_LT((image.pose.Center() - wp.position).norm(), 1e-9);
    int w = 0, h = 0, c = 0;
    const std::vector<float> depth = scenes::ReadColmapDenseMap(
        (dir_ / "true" / "depth" / (image.name + ".bin")).string(), &w, &h, &c);
    ASSERT_EQ(w, camera.width);
    ASSERT_EQ(h, camera.height);
    ASSERT_EQ(c, 1);
    // The centre pixel's depth equals a ray cast through it.
    const scenes::Renderer renderer(scene_.mesh);
    scenes::Ray ray;
    const double px = w / 2 + 0.5, py = h / 2 + 0.5;
    ray.origin = wp.position.cast<float>();
    ray.direction = (truth.R.transpose() * camera.Unproject({px, py})).cast<float>();
    const scenes::Hit hit = renderer.ray_caster().Intersect(ray);
    ASSERT_TRUE(hit.hit());
    EXPECT_NEAR(depth[static_cast<size_t>(h / 2) * w + w / 2], hit.t, 1e-3);
  }
  EXPECT_TRUE(fs::exists(dir_ / "photos.json"));
}

TEST_F(SimulatorTest, LeavesNoTemporaryFiles) {
  SimulateFlight(scene_, plan_, options_, dir_.string());
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST_F(SimulatorTest, RefusesBadOptions) {
  options_.jpeg_quality = 0;
  EXPECT_THROW(SimulateFlight(scene_, plan_, options_, dir_.string()), BadInputError);
  options_.jpeg_quality = 90;
  options_.start_datetime = "yesterday";
  EXPECT_THROW(SimulateFlight(scene_, plan_, options_, dir_.string()), BadInputError);
  options_.start_datetime = "2026:06:21 10:00:00";
  plan_.camera.fx = 0;
  EXPECT_THROW(SimulateFlight(scene_, plan_, options_, dir_.string()), BadInputError);
  EXPECT_FALSE(fs::exists(dir_ / "images" / "IMG_0001.JPG"));
}

}  // namespace
}  // namespace aeroscan::drone_io
