#include "drone_io/simulator.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "drone_io/photo_metadata.h"
#include "scenes/colmap_model.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;

std::time_t ParseExifTime(const std::string& text) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y:%m:%d %H:%M:%S");
  if (in.fail()) {
    throw BadInputError("SimulatorOptions::start_datetime = '" + text +
                        "': expected \"YYYY:MM:DD HH:MM:SS\"");
  }
  return timegm(&tm);
}

std::string FormatExifTime(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buffer[32];
  std::strftime(buffer, sizeof buffer, "%Y:%m:%d %H:%M:%S", &tm);
  return buffer;
}

std::string PhotoName(int index) {
  char name[32];
  std::snprintf(name, sizeof name, "IMG_%04d.JPG", index);
  return name;
}

}  // namespace

void SimulatorOptions::Check() const {
  render.Check();
  const OptionCheck check("SimulatorOptions");
  check.Require(image_width == 0 || image_width >= 16, "image_width", image_width,
                "must be 0 (full resolution) or at least 16 pixels");
  check.Require(jpeg_quality >= 1 && jpeg_quality <= 100, "jpeg_quality", jpeg_quality,
                "must be in [1, 100]");
  ParseExifTime(start_datetime);
}

namespace {

// The EXIF and DJI XMP of a photo taken at waypoint `wp` at `datetime`, at
// geodetic position `geo` (`amsl` metres above sea level).
PhotoMetadata MetadataOf(const scenes::Camera& camera, const scenes::FlightPlan& plan,
                         const scenes::Waypoint& wp, const std::string& datetime,
                         const scenes::GeodeticPoint& geo, double amsl) {
  PhotoMetadata meta;
  meta.make = camera.make;
  meta.model = camera.model;
  meta.focal_length_mm = camera.FocalLengthMm();
  meta.focal_length_35mm = static_cast<int>(std::lround(camera.FocalLength35mmEquivalent()));
  meta.width = camera.width;
  meta.height = camera.height;
  meta.datetime = datetime;
  meta.latitude_deg = geo.latitude_deg;
  meta.longitude_deg = geo.longitude_deg;
  meta.gps_altitude_m = amsl;  // EXIF GPSAltitude is above sea level, as DJI writes it
  meta.absolute_altitude_m = amsl;
  meta.relative_altitude_m = wp.position.z() - plan.home.z();
  const double heading_deg = scenes::RadToDeg(wp.heading_rad);
  meta.gimbal_yaw_deg = HeadingToDjiYawDeg(heading_deg);
  meta.flight_yaw_deg = HeadingToDjiYawDeg(heading_deg);
  meta.gimbal_pitch_deg = scenes::RadToDeg(wp.gimbal_pitch_rad);
  meta.gimbal_roll_deg = 0;
  meta.flight_pitch_deg = 0;
  meta.flight_roll_deg = 0;
  meta.calibrated_focal_length_px = camera.fx;
  meta.calibrated_optical_center_x_px = camera.cx;
  meta.calibrated_optical_center_y_px = camera.cy;
  if (camera.HasDistortion() && camera.k4 == 0 && camera.k5 == 0 && camera.k6 == 0) {
    // A distorting lens is described as DJI does: the image centre as the
    // nominal optical centre, the calibration in DewarpData.
    meta.calibrated_optical_center_x_px = 0.5 * camera.width;
    meta.calibrated_optical_center_y_px = 0.5 * camera.height;
    meta.dewarp_data =
        DewarpDataOfCamera(camera, 0.5 * camera.width, 0.5 * camera.height, "simulated");
    meta.dewarp_flag = 0;
  }
  return meta;
}

// The photo as a JPEG with its metadata, written atomically.
void WritePhoto(const std::string& path, const scenes::RenderedImage& image,
                const PhotoMetadata& meta, int jpeg_quality) {
  WriteFileAtomicallyByName(path, [&](const std::string& temp) {
    // OpenCV wants BGR; the renderer writes RGB.
    cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(temp, bgr, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality})) {
      throw IoError("cannot write photo " + path);
    }
    WritePhotoMetadata(temp, meta);
  });
}

}  // namespace

SimulationSummary SimulateFlight(const scenes::Scene& scene, const scenes::FlightPlan& plan,
                                 const SimulatorOptions& options, const std::string& output_dir,
                                 const ProgressCallback& progress) {
  options.Check();
  plan.camera.Check("plan camera");
  const auto start = std::chrono::steady_clock::now();
  scenes::Camera camera =
      options.image_width > 0 ? plan.camera.Scaled(options.image_width) : plan.camera;
  if (camera.make.empty()) camera.make = "aeroscan";
  if (camera.model.empty()) camera.model = "simulated";

  const std::string images_dir = (fs::path(output_dir) / "images").string();
  const std::string depth_dir = (fs::path(output_dir) / "true" / "depth").string();
  // Photos of an earlier flight into this folder would be taken for this
  // one's by whatever reads the folder next.
  fs::remove_all(images_dir);
  fs::remove_all(depth_dir);
  MakeDirectories(images_dir);
  if (options.write_depth) MakeDirectories(depth_dir);

  const scenes::Renderer renderer(scene.mesh);
  const std::time_t t0 = ParseExifTime(options.start_datetime);
  const int total = plan.CaptureCount();
  std::vector<scenes::ColmapImage> colmap_images;
  nlohmann::json photos = nlohmann::json::array();
  double elapsed_s = 0;
  Eigen::Vector3d previous = plan.home;
  int index = 0;
  for (const scenes::Waypoint& wp : plan.waypoints) {
    const double speed = wp.speed_mps > 0 ? wp.speed_mps : plan.budget.cruise_speed_mps;
    elapsed_s += (wp.position - previous).norm() / std::max(speed, 1e-3);
    previous = wp.position;
    if (!wp.capture) continue;
    ++index;
    const std::string name = PhotoName(index);
    const scenes::Pose pose = wp.CameraPose();
    scenes::RenderOptions render = options.render;
    render.seed = options.render.seed * 1000003ull + index;
    render.render_depth = options.write_depth;
    const scenes::RenderedImage image = renderer.Render(camera, pose, render);

    const scenes::GeodeticPoint geo = plan.georeference.ToGeodetic(wp.position);
    const double amsl =
        scenes::EllipsoidalToAmsl(geo.latitude_deg, geo.longitude_deg, geo.ellipsoidal_height_m);
    const double heading_deg = scenes::RadToDeg(wp.heading_rad);
    const PhotoMetadata meta = MetadataOf(
        camera, plan, wp, FormatExifTime(t0 + static_cast<std::time_t>(std::lround(elapsed_s))),
        geo, amsl);
    const std::string path = (fs::path(images_dir) / name).string();
    WritePhoto(path, image, meta, options.jpeg_quality);
    if (options.write_depth) {
      scenes::WriteColmapDenseMap((fs::path(depth_dir) / (name + ".bin")).string(), image.width,
                                  image.height, 1, image.depth);
    }
    colmap_images.push_back({index, 1, name, pose});
    photos.push_back({{"name", name},
                      {"east_m", wp.position.x()},
                      {"north_m", wp.position.y()},
                      {"up_m", wp.position.z()},
                      {"heading_deg", heading_deg},
                      {"gimbal_pitch_deg", meta.gimbal_pitch_deg.value()},
                      {"latitude_deg", geo.latitude_deg},
                      {"longitude_deg", geo.longitude_deg},
                      {"ellipsoidal_height_m", geo.ellipsoidal_height_m},
                      {"amsl_m", amsl},
                      {"time_s", elapsed_s}});
    elapsed_s += plan.budget.hover_time_s;
    if (progress) progress("render", index, total);
  }
  scenes::WriteColmapTextModel((fs::path(output_dir) / "true" / "sparse").string(), camera,
                               colmap_images);
  nlohmann::json summary = {
      {"schema", "aeroscan.photos"},
      {"version", 1},
      {"camera",
       {{"width", camera.width},
        {"height", camera.height},
        {"fx", camera.fx},
        {"fy", camera.fy},
        {"cx", camera.cx},
        {"cy", camera.cy}}},
      {"altitude_references", "up_m: above take-off; amsl_m: EGM96; ellipsoidal_height_m: WGS84"},
      {"photos", photos}};
  WriteFileAtomically((fs::path(output_dir) / "photos.json").string(),
                      [&](std::ostream& out) { out << summary.dump(2) << "\n"; });
  SimulationSummary result;
  result.photos = index;
  result.images_dir = images_dir;
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace aeroscan::drone_io
