// aeroscan reconstruct end to end on a simulated flight, from the command
// line: COLMAP features and triangulation with the true poses, SGM
// multi-view stereo, fusion, meshing, then evaluate against the true scene.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "drone_io/photo_metadata.h"
#include "reconstruction/sparse_model.h"
#include "scenes/colmap_model.h"
#include "scenes/flight_plan.h"
#include "scenes/las_io.h"
#include "scenes/mesh_io.h"
#include "scenes/projected_crs.h"
#include "scenes/ray_caster.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

bool ColmapInstalled() { return std::system("command -v colmap >/dev/null 2>&1") == 0; }

// Runs one aeroscan command in `dir`, expecting it to succeed.
testing::CommandResult RunOk(const testing::TempDir& dir, const std::string& args) {
  const auto r = testing::RunAeroscan(args, dir.path());
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.err;
  return r;
}

using aeroscan::testing::Capture;

// The integration tests' flight: the tower scene (tower.ply) and a two-ring
// orbit of 24 photos (plan.json), simulated at 640 px into `flight` unless
// that is empty.
void TowerOrbit(const testing::TempDir& dir, const std::string& flight) {
  RunOk(dir, "scene --preset tower -o tower.ply");
  RunOk(dir,
        "orbit --scene tower --center 25,25 --ring 55,45 --ring 40,75 --target-height 30 --step "
        "30 -o plan.json");
  if (!flight.empty())
    RunOk(dir,
          "simulate --scene tower.ply --plan plan.json --image-width 640 --no-depth -o " + flight);
}

// dsm.tif as GDAL's own tools read it: the CRS, a north-up pixel of the
// stated cell, and at five surveyed points of the true scene (flat within
// a cell each way, with a height in the DSM) the height within 2 x GSD.
void CheckDsmWithGdal(const testing::TempDir& dir, const nlohmann::json& model,
                      const scenes::ProjectedCrs& crs, const scenes::Georeference& frame,
                      const scenes::Mesh& truth) {
  if (std::system("command -v gdalinfo >/dev/null 2>&1") != 0) {
    std::printf("gdalinfo is not installed: dsm.tif not checked\n");
    return;
  }
  const std::string dsm = dir.File("rec/dsm.tif");
  const auto info = nlohmann::json::parse(Capture("gdalinfo -json " + dsm));
  const double cell = model["dsm"]["cell_m"].get<double>(),
               gsd = model["dsm"]["gsd_m"].get<double>();
  EXPECT_NE(info["coordinateSystem"]["wkt"].get<std::string>().find("UTM zone 32N"),
            std::string::npos);
  EXPECT_NEAR(info["geoTransform"][1].get<double>(), cell, 1e-9);
  EXPECT_NEAR(info["geoTransform"][5].get<double>(), -cell, 1e-9);  // north up, not mirrored
  EXPECT_EQ(info["metadata"]["IMAGE_STRUCTURE"]["LAYOUT"], "COG");
  const scenes::RayCaster caster(truth);
  auto ground = [&](double x, double y) {
    scenes::Ray ray;
    ray.origin = Eigen::Vector3f(x, y, 500);
    ray.direction = -Eigen::Vector3f::UnitZ();
    const scenes::Hit hit = caster.Intersect(ray);
    return hit.hit() ? 500.0 - hit.t : NAN;
  };
  int surveyed = 0;
  for (double x = -20; x <= 70 && surveyed < 5; x += 7.3)
    for (double y = -20; y <= 70 && surveyed < 5; y += 9.1) {
      const double z = ground(x, y);
      bool flat = std::isfinite(z);
      for (double dx : {-cell, cell})
        for (double dy : {-cell, cell}) flat = flat && std::abs(ground(x + dx, y + dy) - z) < 0.02;
      if (!flat) continue;
      const Eigen::Vector3d p = crs.FromGeodetic(frame.ToGeodetic(Eigen::Vector3d(x, y, z)));
      const std::string value = Capture(
          fmt::format("gdallocationinfo -valonly -geoloc {} {:.3f} {:.3f}", dsm, p.x(), p.y()));
      const double h = std::atof(value.c_str());
      if (value.empty() || h == -9999) continue;  // nothing seen there
      EXPECT_NEAR(h, p.z(), 2 * gsd) << "at ENU " << x << ", " << y;
      std::printf("DSM at ENU (%.1f, %.1f): %.3f m against the true %.3f m (GSD %.3f m)\n", x, y, h,
                  p.z(), gsd);
      ++surveyed;
    }
  EXPECT_EQ(surveyed, 5);
}

// orthophoto.tif as GDAL reads it: RGB + alpha, north up, and at fused
// points on top of the surface the colour of those points (fusion's own,
// from the photos): a mirrored or shifted image would not match them, so
// the same points read at the mirror image's places must match worse.
void CheckOrthophotoWithGdal(const testing::TempDir& dir, const scenes::LasCloud& las) {
  if (std::system("command -v gdallocationinfo >/dev/null 2>&1") != 0) return;
  const std::string ortho = dir.File("rec/orthophoto.tif");
  const auto info = nlohmann::json::parse(Capture("gdalinfo -json " + ortho));
  ASSERT_EQ(info["bands"].size(), 4u);
  EXPECT_EQ(info["bands"][3]["colorInterpretation"], "Alpha");
  EXPECT_LT(info["geoTransform"][5].get<double>(), 0);
  const double top = info["cornerCoordinates"]["upperLeft"][1].get<double>();
  const double bottom = info["cornerCoordinates"]["lowerRight"][1].get<double>();
  auto rgba_at = [&](double e, double n) {
    std::istringstream in(
        Capture(fmt::format("gdallocationinfo -valonly -geoloc {} {:.3f} {:.3f}", ortho, e, n)));
    Eigen::Vector4d v = Eigen::Vector4d::Constant(-1);
    for (int b = 0; b < 4; ++b) in >> v[b];
    return v;
  };
  double same = 0, mirrored = 0;
  int n = 0;
  for (size_t i = 0; i < las.points.size() && n < 40; i += las.points.size() / 97) {
    const Eigen::Vector3d& p = las.points[i];
    const Eigen::Vector4d here = rgba_at(p.x(), p.y());
    const Eigen::Vector4d there = rgba_at(p.x(), top + bottom - p.y());  // north-south mirror
    if (here[3] != 255 || there[3] != 255) continue;
    const Eigen::Vector3d colour = las.colors[i].cast<double>();
    same += (here.head<3>() - colour).cwiseAbs().mean();
    mirrored += (there.head<3>() - colour).cwiseAbs().mean();
    ++n;
  }
  ASSERT_GE(n, 20);
  std::printf("orthophoto against fused colours: %.1f grey levels; mirrored north-south: %.1f\n",
              same / n, mirrored / n);
  EXPECT_LT(same / n, 0.7 * mirrored / n);
}

TEST(ReconstructCli, SimulatedOrbitWithKnownPosesReconstructsTheTower) {
  if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  testing::TempDir dir;
  auto run = [&](const std::string& args) { return RunOk(dir, args); };
  TowerOrbit(dir, "flight");
  const auto r = run(
      "reconstruct --photos flight/images --known-poses flight/true/sparse --frame plan.json -o "
      "rec");
  std::printf("%s", r.out.c_str());
  // fused.las: the fused cloud in the site's UTM zone; each point taken back
  // to WGS84 by PROJ and into the ENU frame by GeographicLib lands within
  // 1 cm of the same point of fused.ply.
  scenes::LasHeader header;
  const scenes::LasCloud las =
      scenes::ReadLas((dir.path() / "rec" / "fused.las").string(), &header);
  const scenes::Mesh fused = scenes::ReadPointCloud((dir.path() / "rec" / "fused.ply").string());
  ASSERT_EQ(las.points.size(), fused.vertices.size());
  const scenes::Georeference frame = scenes::ReadFlightPlan(dir.File("plan.json")).georeference;
  const scenes::ProjectedCrs crs("auto", frame.origin());
  EXPECT_EQ(las.wkt, crs.wkt());
  double worst = 0;
  for (size_t i = 0; i < las.points.size(); i += 97)
    worst =
        std::max(worst, (frame.ToEnu(crs.ToGeodetic(las.points[i])) - fused.vertices[i]).norm());
  EXPECT_LT(worst, 0.01);
  const auto model = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "model.json"));
  EXPECT_EQ(model["crs"]["epsg"].get<int>(), 32632);
  CheckDsmWithGdal(dir, model, crs, frame, scenes::ReadMesh(dir.File("tower.ply")));
  CheckOrthophotoWithGdal(dir, las);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec" / "textured" / "model.glb"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec" / "textured" / "preview.glb"));
  // model.obj is in the CRS less model.json's offset: its extent, offset
  // back, is the fused cloud's in fused.las.
  const auto offset = model["textured_mesh_offset_in_crs"];
  ASSERT_EQ(offset.size(), 3u);
  Eigen::Vector3d obj_lo = Eigen::Vector3d::Constant(1e300), obj_hi = -obj_lo;
  Eigen::Vector3d las_lo = obj_lo, las_hi = obj_hi;
  std::istringstream obj(testing::ReadAll(dir.path() / "rec" / "textured" / "model.obj"));
  for (std::string line; std::getline(obj, line);) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream v(line.substr(2));
    Eigen::Vector3d p;
    v >> p.x() >> p.y() >> p.z();
    p += Eigen::Vector3d(offset[0].get<double>(), offset[1].get<double>(), offset[2].get<double>());
    obj_lo = obj_lo.cwiseMin(p);
    obj_hi = obj_hi.cwiseMax(p);
  }
  for (const Eigen::Vector3d& p : las.points) {
    las_lo = las_lo.cwiseMin(p);
    las_hi = las_hi.cwiseMax(p);
  }
  EXPECT_LT((obj_lo - las_lo).cwiseAbs().maxCoeff(), 3.0)
      << obj_lo.transpose() << " vs " << las_lo.transpose();
  EXPECT_LT((obj_hi - las_hi).cwiseAbs().maxCoeff(), 3.0)
      << obj_hi.transpose() << " vs " << las_hi.transpose();
  EXPECT_GT(obj_lo.x(), 1e5);  // easting, not the ENU frame's metres
  const std::string glb = testing::ReadAll(dir.path() / "rec" / "textured" / "model.glb");
  EXPECT_NE(glb.find("UTM zone 32N less"), std::string::npos);
  run("evaluate --gt tower.ply --model rec/mesh.ply --views flight/true/sparse --tau 0.1,0.3 -o "
      "eval.json");
  const auto eval = nlohmann::json::parse(testing::ReadAll(dir.path() / "eval.json"));
  const auto summary = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "summary.json"));
  std::printf("mesh vs truth at 0.3 m: precision %.3f recall %.3f F %.3f\n",
              eval["scores"][1]["precision"].get<double>(),
              eval["scores"][1]["recall"].get<double>(),
              eval["scores"][1]["f_score"].get<double>());
  EXPECT_EQ(summary["registered"].get<int>(), 24);
  EXPECT_GT(summary["fused_points"].get<long>(), 10000);
  EXPECT_GT(eval["scores"][1]["f_score"].get<double>(), 0.6);
}

// Photos without GPS (PNG copies: no EXIF at all) georegistered by ground
// control: marks on the true scene, picked in the photos that see them
// unoccluded, written in UTM as gcp_list.txt. The model's cameras land on
// the true ones, and bad control files are refused naming what is wrong.
TEST(ReconstructCli, GroundControlGeoregistersPhotosWithoutGps) {
  if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  testing::TempDir dir;
  auto run = [&](const std::string& args) { return RunOk(dir, args); };
  TowerOrbit(dir, "flight");
  std::filesystem::create_directories(dir.path() / "plain");
  const scenes::ColmapTextModel truth = scenes::ReadColmapTextModel(dir.File("flight/true/sparse"));
  for (const auto& image : truth.images) {
    const cv::Mat photo = cv::imread(dir.File("flight/images/" + image.name));
    const std::string png = std::filesystem::path(image.name).stem().string() + ".png";
    ASSERT_TRUE(cv::imwrite(dir.File("plain/" + png), photo));
  }
  const scenes::Camera& camera = truth.cameras.front().second;
  const scenes::Mesh scene = scenes::ReadMesh(dir.File("tower.ply"));
  const scenes::RayCaster caster(scene);
  const scenes::Georeference frame = scenes::ReadFlightPlan(dir.File("plan.json")).georeference;
  const scenes::ProjectedCrs utm("EPSG:32632", frame.origin());
  // Marks at triangle centres seen unoccluded by at least three photos.
  std::mt19937 random(7);
  std::ostringstream gcp;
  gcp << "EPSG:32632\n";
  int marks = 0;
  for (int tries = 0; tries < 5000 && marks < 10; ++tries) {
    const auto& t = scene.triangles[random() % scene.triangles.size()];
    const Eigen::Vector3d x =
        (scene.vertices[t[0]] + scene.vertices[t[1]] + scene.vertices[t[2]]) / 3;
    std::vector<std::pair<std::string, Eigen::Vector2d>> seen;
    for (const auto& image : truth.images) {
      const Eigen::Vector3d c = image.pose.ToCamera(x);
      if (c.z() <= 0) continue;
      const Eigen::Vector2d pixel = camera.Project(c);
      if (pixel.x() < 20 || pixel.y() < 20 || pixel.x() > camera.width - 20 ||
          pixel.y() > camera.height - 20 || caster.Occluded(image.pose.Center(), x, 0.05))
        continue;
      seen.emplace_back(std::filesystem::path(image.name).stem().string() + ".png", pixel);
    }
    if (seen.size() < 3) continue;
    const Eigen::Vector3d p = utm.FromGeodetic(frame.ToGeodetic(x));
    for (const auto& [photo, pixel] : seen)
      gcp << fmt::format("{:.3f} {:.3f} {:.3f} {:.2f} {:.2f} {} gcp{}\n", p.x(), p.y(), p.z(),
                         pixel.x(), pixel.y(), photo, marks);
    ++marks;
  }
  ASSERT_EQ(marks, 10);
  std::ofstream(dir.path() / "gcp_list.txt") << gcp.str();
  const std::string params = fmt::format("{},{},{},{}", camera.fx, camera.fy, camera.cx, camera.cy);
  const auto r = run("reconstruct --photos plain --camera-params " + params +
                     " --gcp gcp_list.txt --frame plan.json --no-texture -o rec");
  std::printf("%s", r.out.c_str());
  const auto summary = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "summary.json"));
  EXPECT_EQ(summary["registered"].get<int>(), 24);
  EXPECT_GE(summary["ground_control_marks"].get<int>(), 8);
  EXPECT_LT(summary["ground_control_rms_m"].get<double>(), 0.1);
  // The cameras where the simulator put them, in the plan's frame.
  const scenes::ColmapTextModel model = scenes::ReadColmapTextModel(dir.File("rec/sparse"));
  double sum = 0;
  int n = 0;
  for (const auto& image : model.images)
    for (const auto& t : truth.images)
      if (std::filesystem::path(t.name).stem() == std::filesystem::path(image.name).stem()) {
        sum += (image.pose.Center() - t.pose.Center()).squaredNorm();
        ++n;
      }
  ASSERT_EQ(n, 24);
  const double rms = std::sqrt(sum / n);
  std::printf("camera centres after the ground-control fit: %.3f m RMS from the true ones\n", rms);
  EXPECT_LT(rms, 0.15);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec" / "fused.las"));
  // A mark picked in a photo the folder does not hold, and too few marks.
  std::ofstream(dir.path() / "unknown.txt")
      << "EPSG:32632\n1 2 3 10 10 IMG_0001.png a\n1 2 3 10 10 nowhere.png a\n4 5 6 1 1 "
         "IMG_0001.png b\n7 8 9 1 1 IMG_0001.png c\n";
  auto bad = testing::RunAeroscan(
      "reconstruct --photos plain --camera-params " + params + " --gcp unknown.txt -o bad",
      dir.path());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("nowhere.png, which is not a photo in plain"), std::string::npos)
      << bad.err;
  std::ofstream(dir.path() / "two.txt")
      << "WGS84 UTM 32N\n1 2 3 10 10 IMG_0001.png a\n4 5 6 1 1 IMG_0001.png b\n";
  bad = testing::RunAeroscan(
      "reconstruct --photos plain --camera-params " + params + " --gcp two.txt -o bad", dir.path());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("2 marks; georegistration needs at least 3"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "bad"));
}

// The camera centres of a model against the simulator's, in one ENU frame:
// east-north RMS, and the vertical differences' mean and spread about it.
struct CentreErrors {
  int matched = 0;
  double horizontal_rms = 0, vertical_mean = 0, vertical_spread = 0;
};
CentreErrors CompareCentres(const std::string& model_dir, const std::string& truth_dir) {
  const scenes::ColmapTextModel model = scenes::ReadColmapTextModel(model_dir);
  const scenes::ColmapTextModel truth = scenes::ReadColmapTextModel(truth_dir);
  std::vector<Eigen::Vector3d> d;
  for (const auto& a : model.images)
    for (const auto& b : truth.images)
      if (a.name == b.name) d.push_back(a.pose.Center() - b.pose.Center());
  CentreErrors e;
  e.matched = static_cast<int>(d.size());
  if (d.empty()) return e;
  for (const auto& v : d) {
    e.horizontal_rms += v.head<2>().squaredNorm() / d.size();
    e.vertical_mean += v.z() / d.size();
  }
  for (const auto& v : d) e.vertical_spread += std::pow(v.z() - e.vertical_mean, 2) / d.size();
  e.horizontal_rms = std::sqrt(e.horizontal_rms);
  e.vertical_spread = std::sqrt(e.vertical_spread);
  return e;
}

// GPS altitudes that are wrong as a set, below sea level or jumping between
// photos (with the DJI XMP removed: EXIF only), are found at import and
// not used: the model is placed east and north by the GPS, levelled by its
// own cameras, its ground at height 0, where the true ground is.
TEST(ReconstructCli, WrongGpsAltitudesGeoregisterHorizontallyWithTheModelsOwnVertical) {
  if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  testing::TempDir dir;
  auto run = [&](const std::string& args) { return RunOk(dir, args); };
  TowerOrbit(dir, "");
  // Below sea level: the same flight with its frame 200 m under the geoid.
  scenes::FlightPlan low = scenes::ReadFlightPlan(dir.File("plan.json"));
  scenes::GeodeticPoint origin = low.georeference.origin();
  origin.ellipsoidal_height_m = -200;
  low.georeference = scenes::Georeference(origin);
  scenes::WriteFlightPlan(low, dir.File("low.json"));
  run("simulate --scene tower.ply --plan low.json --image-width 640 --no-depth -o low");
  std::vector<std::pair<std::string, std::string>> cases = {{"low", "below sea level"}};
  if (std::system("command -v exiv2 >/dev/null 2>&1") == 0) {
    // Jumping: each photo's EXIF altitude 8-25 m off, alternately up and
    // down, and no XMP.
    run("simulate --scene tower.ply --plan plan.json --image-width 640 --no-depth -o jumpy");
    int k = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path() / "jumpy" / "images")) {
      const std::string photo = e.path().string();
      const std::string value =
          Capture("exiv2 -Pv -g Exif.GPSInfo.GPSAltitude '" + photo + "' 2>/dev/null");
      const double altitude =
          std::atof(value.c_str()) / std::atof(value.substr(value.find('/') + 1).c_str());
      const double wrong = altitude + (k % 2 ? 1 : -1) * (8 + (k * 7) % 18);
      ++k;
      ASSERT_EQ(std::system(fmt::format("exiv2 -M'set Exif.GPSInfo.GPSAltitude Rational {}/100' "
                                        "'{}' && exiv2 -d x '{}'",
                                        std::lround(wrong * 100), photo, photo)
                                .c_str()),
                0);
    }
    cases.push_back({"jumpy", "jump between photos"});
  }
  for (const auto& [name, why] : cases) {
    SCOPED_TRACE(name);
    const auto r = run("reconstruct --photos " + name +
                       "/images --frame plan.json --no-texture -o rec_" + name);
    const auto summary =
        nlohmann::json::parse(testing::ReadAll(dir.path() / ("rec_" + name) / "summary.json"));
    EXPECT_NE(summary["gps_altitudes_not_used"].get<std::string>().find(why), std::string::npos)
        << r.out;
    const CentreErrors e =
        CompareCentres(dir.File("rec_" + name + "/sparse"), dir.File(name + "/true/sparse"));
    std::printf("%s: %d cameras, %.3f m RMS east-north, heights %+.3f m (spread %.3f m)\n",
                name.c_str(), e.matched, e.horizontal_rms, e.vertical_mean, e.vertical_spread);
    EXPECT_EQ(e.matched, 24);
    EXPECT_LT(e.horizontal_rms, 0.2);
    EXPECT_LT(e.vertical_spread, 0.2);          // levelled
    EXPECT_LT(std::abs(e.vertical_mean), 0.6);  // the ground at the true ground
  }
}

TEST(ReconstructCli, PositionAccuracyHoldsTheMappedCamerasToTheirGps) {
  // COLMAP's own poses (no known ones), georegistered to the photos' GPS and
  // then adjusted with those positions as priors.
  if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  testing::TempDir dir;
  auto run = [&](const std::string& args) { return RunOk(dir, args); };
  run("orbit --scene block --ring 85,62 --target-height 12 --step 24 -o plan.json");
  run("simulate --scene block --plan plan.json --image-width 480 --no-depth -o flight");
  const auto r = run(
      "coarse --photos flight/images -o rec --max-image-size 480 --position-accuracy 0.03,0.05");
  std::printf("%s", r.out.c_str());
  const auto summary = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "summary.json"));
  EXPECT_EQ(summary["registered"].get<int>(), 15);
  ASSERT_TRUE(summary.contains("position_sigma_m"));
  EXPECT_EQ(summary["position_sigma_m"][2].get<double>(), 0.05);
  const double aligned = summary["aligned_rms_m"].get<double>(),
               adjusted = summary["reference_rms_m"].get<double>();
  EXPECT_GT(aligned, 0);
  EXPECT_LE(adjusted, aligned + 1e-6);
  EXPECT_LT(adjusted, 0.1);  // the simulator's GPS is exact
  EXPECT_NE(summary["stages"][1]["details"].get<std::string>().find("position-prior adjustment"),
            std::string::npos);
  // The aligned model is kept; the adjusted one, in text, is what the later
  // stages used.
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec/colmap/aligned"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec/sparse/points3D.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "rec/sparse/points3D.bin"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "rec/coarse.ply"));
  // Georegistered to the photos' GPS, so georeferenced in the site's UTM zone.
  ASSERT_TRUE(summary.contains("georeferenced"));
  EXPECT_EQ(summary["georeferenced"]["epsg"].get<int>(), 32632);
  EXPECT_EQ(summary["georeferenced"]["points"].get<long>(), summary["fused_points"].get<long>());
}

// A folder of two cameras (one ring at 640 px, the other at 800 px: two
// sizes, two focal lengths in pixels) with three photos stored turned or
// upside down under an EXIF orientation that shows them upright: one COLMAP
// camera per size, the turned photos staged upright, and every photo
// registered where the simulator flew it.
TEST(ReconstructCli, PhotosOfTwoCamerasAndTurnedPhotosRegisterAsOneSet) {
  if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  testing::TempDir dir;
  TowerOrbit(dir, "small");
  RunOk(dir, "simulate --scene tower.ply --plan plan.json --image-width 800 --no-depth -o large");
  const auto mixed = dir.path() / "mixed";
  std::filesystem::create_directories(mixed);
  int from_large = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path() / "small" / "images")) {
    const std::string name = e.path().filename().string();
    // The second ring (photos 13-24) from the 800 px flight.
    const bool large = std::atoi(name.substr(4, 4).c_str()) > 12;
    from_large += large;
    std::filesystem::copy_file(large ? dir.path() / "large" / "images" / name : e.path(),
                               mixed / name);
  }
  ASSERT_EQ(from_large, 12);
  // Stored turned: the pixels rotated so that the tag shows them upright
  // again (6: turn 90° clockwise to show, 8: counter-clockwise, 3: half).
  const std::vector<std::pair<std::string, int>> turned = {
      {"IMG_0003.JPG", 6}, {"IMG_0007.JPG", 8}, {"IMG_0016.JPG", 3}};
  for (const auto& [name, tag] : turned) {
    const std::string path = (mixed / name).string();
    drone_io::PhotoMetadata metadata = drone_io::ReadPhotoMetadata(path);
    const cv::Mat shown = cv::imread(path, cv::IMREAD_COLOR);
    cv::Mat stored;
    cv::rotate(shown, stored,
               tag == 6   ? cv::ROTATE_90_COUNTERCLOCKWISE
               : tag == 8 ? cv::ROTATE_90_CLOCKWISE
                          : cv::ROTATE_180);
    ASSERT_TRUE(cv::imwrite(path, stored, {cv::IMWRITE_JPEG_QUALITY, 100}));
    metadata.orientation = tag;
    metadata.width = stored.cols;
    metadata.height = stored.rows;
    metadata.calibrated_optical_center_x_px = 0.5 * stored.cols;
    metadata.calibrated_optical_center_y_px = 0.5 * stored.rows;
    drone_io::WritePhotoMetadata(path, metadata);
    const cv::Mat raw = cv::imread(path, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    ASSERT_EQ(raw.size(), stored.size());
    ASSERT_EQ(cv::imread(path, cv::IMREAD_COLOR).size(), shown.size());
  }
  const auto r = RunOk(dir, "reconstruct --photos mixed --frame plan.json --no-texture -o rec");
  std::printf("%s", r.out.c_str());
  const auto summary = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "summary.json"));
  ASSERT_EQ(summary["cameras"].size(), 2u) << r.out;
  EXPECT_EQ(summary["cameras"][0]["photos"].size(), 12u);
  EXPECT_EQ(summary["turned_photos"].get<int>(), 3);
  const std::string photos_line = summary["stages"][0]["details"].get<std::string>();
  EXPECT_NE(photos_line.find("2 cameras"), std::string::npos) << photos_line;
  EXPECT_NE(photos_line.find("3 turned upright by their EXIF orientation"), std::string::npos)
      << photos_line;
  EXPECT_NE(summary["stages"][1]["details"].get<std::string>().find("2 cameras"),
            std::string::npos);
  // The staged copies are upright, without the tag.
  for (const auto& [name, tag] : turned) {
    const std::string staged = dir.File("rec/images/" + name);
    EXPECT_FALSE(std::filesystem::is_symlink(staged)) << name;
    EXPECT_EQ(cv::imread(staged, cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION).size(),
              cv::imread((mixed / name).string(), cv::IMREAD_COLOR).size())
        << name;
  }
  const reconstruction::SparseModel model = reconstruction::ReadSparseModel(dir.File("rec/sparse"));
  ASSERT_EQ(model.cameras.size(), 2u);
  const scenes::ColmapTextModel truth = scenes::ReadColmapTextModel(dir.File("small/true/sparse"));
  int matched = 0;
  double squared = 0;
  for (const scenes::ColmapImage& t : truth.images) {
    const reconstruction::SparseImage* image = model.FindImage(t.name);
    if (!image) continue;
    ++matched;
    squared += (image->pose.Center() - t.pose.Center()).squaredNorm();
    // Each ring's photos on their own camera, of their size.
    const bool large = std::atoi(t.name.substr(4, 4).c_str()) > 12;
    EXPECT_EQ(model.cameras.at(image->camera_id).width, large ? 800 : 640) << t.name;
  }
  const double rms = matched ? std::sqrt(squared / matched) : 0;
  std::printf("two cameras: %d of 24 registered, centres %.3f m RMS from the truth\n", matched,
              rms);
  EXPECT_EQ(matched, 24);
  EXPECT_LT(rms, 0.2);
  EXPECT_GT(summary["fused_points"].get<long>(), 10000);
}

TEST(ReconstructCli, TooFewPhotosIsBadInputNamingTheFolder) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "two");
  const auto r = testing::RunAeroscan("reconstruct --photos two -o rec", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("at least 3"), std::string::npos) << r.err;
}

TEST(ReconstructCli, ACrsProjDoesNotKnowOrThatIsNotProjectedIsRefusedBeforeAnyWork) {
  testing::TempDir dir;
  RunOk(dir, "orbit --scene block --ring 85,62 --target-height 12 --step 24 -o plan.json");
  std::filesystem::create_directories(dir.path() / "photos");
  for (const char* name : {"a.png", "b.png", "c.png"})
    std::ofstream(dir.path() / "photos" / name) << "not decoded before the CRS is checked";
  for (const std::string crs : {"EPSG:4326", "EPSG:999999", "UTM32"}) {
    const auto r = testing::RunAeroscan(
        "reconstruct --photos photos --known-poses none --frame plan.json --crs " + crs + " -o rec",
        dir.path());
    EXPECT_EQ(r.exit_code, 2) << crs;
    EXPECT_NE(r.err.find("--crs"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "rec")) << crs;
  }
}

TEST(ReconstructCli, BadPositionAccuracyIsBadInputNamingTheOption) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "photos");
  for (const char* value : {"0,0.02", "0.01", "a,b"}) {
    const auto r = testing::RunAeroscan(
        std::string("reconstruct --photos photos -o rec --position-accuracy ") + value, dir.path());
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_NE(r.err.find("--position-accuracy"), std::string::npos) << r.err;
  }
  // Priors need positions to hold the cameras to; known poses have none.
  std::filesystem::create_directories(dir.path() / "known");
  const auto r = testing::RunAeroscan(
      "reconstruct --photos photos -o rec --known-poses known --position-accuracy 0.02,0.03",
      dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("reference positions"), std::string::npos) << r.err;
}

TEST(ReconstructCli, BadSlantsAreBadInputNamingTheOptionAndWriteNothing) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir.path() / "photos");
  for (const char* value : {"0,x", "0,,1", "0,3"}) {
    const auto r = testing::RunAeroscan(
        std::string("reconstruct --photos photos -o rec --slants ") + value, dir.path());
    EXPECT_EQ(r.exit_code, 2) << value;
    EXPECT_EQ(testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("slant"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.path() / "rec")) << value;
  }
}

TEST(ReconstructCli, ACameraOfFewerThanThreePhotosIsBadInputAndPhotosThatDoNotDecodeAreSkipped) {
  testing::TempDir dir;
  ASSERT_EQ(testing::RunAeroscan("orbit --step 90 -o plan.json", dir.path()).exit_code, 0);
  ASSERT_EQ(testing::RunAeroscan("simulate --plan plan.json --image-width 96 --no-depth -o flight",
                                 dir.path())
                .exit_code,
            0);
  const auto photos = dir.path() / "flight" / "images";
  // A photo of another size.
  ASSERT_EQ(testing::RunAeroscan("simulate --plan plan.json --image-width 128 --no-depth -o other",
                                 dir.path())
                .exit_code,
            0);
  std::filesystem::copy_file(dir.path() / "other" / "images" / "IMG_0002.JPG",
                             photos / "IMG_0009.JPG");
  auto r = testing::RunAeroscan("reconstruct --photos flight/images -o rec", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("IMG_0009.JPG is 128x"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("only 1 of 5 photos share its camera"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stage 'photos'"), std::string::npos) << r.err;
  const auto summary = nlohmann::json::parse(testing::ReadAll(dir.path() / "rec" / "summary.json"));
  EXPECT_EQ(summary["failed"]["stage"], "photos");
  // A file that is no image is skipped, named in the summary and the
  // photos stage's line; the others are reconstructed.
  std::filesystem::remove(photos / "IMG_0009.JPG");
  std::ofstream(photos / "IMG_0005.JPG") << "not a jpeg";
  r = testing::RunAeroscan("reconstruct --photos flight/images -o rec2", dir.path());
  const auto skipped = nlohmann::json::parse(
      testing::ReadAll(dir.path() / "rec2" / "summary.json"))["skipped_photos"];
  ASSERT_EQ(skipped.size(), 1u) << r.err;
  EXPECT_EQ(skipped[0]["name"], "IMG_0005.JPG");
  EXPECT_NE(r.out.find("skipped IMG_0005.JPG: does not decode"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "rec2" / "images" / "IMG_0005.JPG"));
  // With fewer than three photos that decode, nothing is reconstructed.
  const auto few = dir.path() / "few";
  std::filesystem::create_directories(few);
  for (const char* name : {"A.JPG", "B.JPG", "C.JPG"}) std::ofstream(few / name) << "not a jpeg";
  std::filesystem::copy_file(photos / "IMG_0001.JPG", few / "D.JPG");
  r = testing::RunAeroscan("reconstruct --photos few -o rec4", dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("1 of 4 photos decode (A.JPG does not decode"), std::string::npos) << r.err;
  // A prior mesh that is not there is named before any work starts.
  std::filesystem::remove(photos / "IMG_0005.JPG");
  r = testing::RunAeroscan("reconstruct --photos flight/images --prior-mesh nowhere.ply -o rec3",
                           dir.path());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("nowhere.ply"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace aeroscan
