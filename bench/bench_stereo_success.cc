// What our multi-view stereo reconstructs from one reference photo and two
// sources, against the geometry that predicted recall models
// (planner/reconstructability.h): the triangulation angle to each source,
// the incidence on the surface, the distance, and how far the baseline tilts
// from across the look toward it (photos along a line that look ahead).
// Each configuration renders a textured plane of one scene material from a
// reference camera and two sources rotated +-theta about the target point
// (across the look direction, as a strip's neighbours are), builds the
// sparse model from the true depth, runs the reconstruction's own MVS (its
// default options), and counts the share of the reference's central pixels
// whose depth lands within tau of the plane. The table it writes is what
// scripts/fit_reconstructability.py fits the model's constants to.
//
//   bench_stereo_success [--out FILE.csv] [--width 1000] [--tau 0.30] [--threads N]
//                        [--sweeps angle,incidence,distance,baseline]
//
// Defaults: the demo's photos (p4pro at 1000 px) and the default block demo's
// tolerance (tau = 3 x GSD = 0.30 m, GSD at 67 m).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base/atomic_file.h"
#include "bench/bench_args.h"
#include "reconstruction/mvs.h"
#include "reconstruction/pipeline.h"
#include "scenes/camera.h"
#include "scenes/colmap_model.h"
#include "scenes/renderer.h"

namespace fs = std::filesystem;
using namespace aeroscan;

namespace {

struct Config {
  scenes::Material material;
  bool vertical;  // a facade (normal south) or a horizontal surface (normal up)
  double theta_deg, incidence_deg, distance_m;
  std::string sweep;  // which variable this configuration varies
  // Baseline sweep: the sources sit on a line through the reference tilted
  // this far from across-the-look toward the target, and all three share
  // the reference's attitude (as photos along a grid line do); 0 otherwise.
  double baseline_deg = 0;
};

// A 600 m square plane through the origin, so it fills the view at any
// incidence the sweep asks for.
scenes::Mesh Plane(scenes::Material material, bool vertical) {
  scenes::Mesh m;
  const double h = 300;
  if (vertical)
    m.vertices = {{-h, 0, -h}, {h, 0, -h}, {h, 0, h}, {-h, 0, h}};
  else
    m.vertices = {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
  // Wound to face the cameras: south (-y) for the facade, up for the ground.
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.face_materials = {material, material};
  return m;
}

scenes::Pose LookAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target) {
  const Eigen::Vector3d f = (target - centre).normalized();
  scenes::DroneAttitude a;
  a.center = centre;
  a.heading_rad = scenes::WrapTwoPi(std::atan2(f.x(), f.y()));
  a.pitch_rad = std::asin(std::clamp(f.z(), -1.0, 1.0));
  return scenes::PoseFromAttitude(a);
}

// Rotates v about unit axis k by angle a (Rodrigues).
Eigen::Vector3d Rotate(const Eigen::Vector3d& v, const Eigen::Vector3d& k, double a) {
  return v * std::cos(a) + k.cross(v) * std::sin(a) + k * k.dot(v) * (1 - std::cos(a));
}

struct Measured {
  long pixels = 0, with_depth = 0, correct = 0;
};

Measured RunConfig(const Config& cfg, const scenes::Camera& camera, double tau, int threads,
                   const fs::path& work) {
  const scenes::Mesh plane = Plane(cfg.material, cfg.vertical);
  const Eigen::Vector3d normal =
      cfg.vertical ? Eigen::Vector3d(0, -1, 0) : Eigen::Vector3d(0, 0, 1);
  // The reference sits at `incidence` from the normal, tilted in the vertical
  // plane for a facade (looking up or down at it) and toward south for the
  // ground; the sources swing +-theta about the axis normal to the look
  // direction and the horizontal baseline.
  const double inc = cfg.incidence_deg * M_PI / 180;
  const Eigen::Vector3d tilt = cfg.vertical ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d to_ref = std::cos(inc) * normal + std::sin(inc) * tilt;
  const Eigen::Vector3d target = Eigen::Vector3d::Zero();
  const Eigen::Vector3d ref_centre = target + cfg.distance_m * to_ref;
  Eigen::Vector3d baseline = Eigen::Vector3d::UnitZ().cross(to_ref);
  if (baseline.norm() < 1e-6) baseline = Eigen::Vector3d::UnitX();
  baseline.normalize();
  const Eigen::Vector3d axis = to_ref.cross(baseline).normalized();
  const double th = cfg.theta_deg * M_PI / 180;
  std::vector<Eigen::Vector3d> centres = {ref_centre,
                                          target + Rotate(ref_centre - target, axis, th),
                                          target + Rotate(ref_centre - target, axis, -th)};
  const bool one_attitude = cfg.sweep == "baseline";
  if (one_attitude) {
    // The across-the-look offset keeps theta; the along-the-look part moves
    // one source toward the target and the other away.
    const double psi = cfg.baseline_deg * M_PI / 180;
    const Eigen::Vector3d line = std::cos(psi) * baseline - std::sin(psi) * to_ref;
    const double offset = cfg.distance_m * std::tan(th) / std::cos(psi);
    centres = {ref_centre, ref_centre + offset * line, ref_centre - offset * line};
  }

  const scenes::Renderer renderer(plane);
  scenes::RenderOptions render;
  render.threads = threads;
  render.seed = 7;
  reconstruction::SparseModel model;
  model.cameras[1] = camera;
  std::vector<std::vector<float>> depths;
  fs::create_directories(work);
  for (size_t k = 0; k < centres.size(); ++k) {
    reconstruction::SparseImage image;
    image.image_id = static_cast<int>(k) + 1;
    image.camera_id = 1;
    image.name = "photo" + std::to_string(k) + ".png";
    image.pose = LookAt(one_attitude ? centres[0] : centres[k], target);
    image.pose = scenes::Pose{image.pose.R, -image.pose.R * centres[k]};
    render.seed = 7 + k;
    const scenes::RenderedImage r = renderer.Render(camera, image.pose, render);
    cv::Mat rgb(r.height, r.width, CV_8UC3, const_cast<std::uint8_t*>(r.rgb.data())), bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite((work / image.name).string(), bgr);
    depths.push_back(r.depth);
    model.images[image.image_id] = image;
  }
  // Sparse points from the true depth, as triangulation with known poses
  // would give them: 400 per photo, tracked in every photo that sees them.
  std::mt19937 rng(3);
  std::int64_t next_id = 0;
  for (auto& [id, image] : model.images) {
    for (int s = 0; s < 400; ++s) {
      const int x = std::uniform_int_distribution<int>(0, camera.width - 1)(rng);
      const int y = std::uniform_int_distribution<int>(0, camera.height - 1)(rng);
      const float z = depths[id - 1][static_cast<size_t>(y) * camera.width + x];
      if (!std::isfinite(z)) continue;
      reconstruction::SparsePoint point;
      point.xyz = image.pose.ToWorld(z * camera.Unproject({x + 0.5, y + 0.5}));
      for (auto& [other_id, other] : model.images) {
        const Eigen::Vector3d c = other.pose.ToCamera(point.xyz);
        if (c.z() <= 0) continue;
        const Eigen::Vector2d px = camera.Project(c);
        if (px.x() < 0 || px.y() < 0 || px.x() >= camera.width || px.y() >= camera.height) continue;
        point.track.emplace_back(other_id, static_cast<int>(other.points2d.size()));
        other.points2d.push_back(px);
        other.point3d_ids.push_back(next_id);
      }
      if (point.track.size() >= 2) model.points[next_id] = point;
      ++next_id;
    }
  }
  const reconstruction::ReconstructOptions defaults;
  reconstruction::MvsOptions mvs = defaults.mvs;
  mvs.threads = threads;
  const fs::path dense = work / "dense";
  Measured m;
  try {
    reconstruction::ComputeDepthMaps(model, work.string(), dense.string(), mvs);
  } catch (const std::exception& e) {
    // Counted as nothing reconstructed, and said.
    std::fprintf(stderr, "bench_stereo_success: MVS failed at theta %.1f: %s\n", cfg.theta_deg,
                 e.what());
  }
  // The reference's central half (what all three photos see at every angle
  // swept): the share of its pixels on the plane whose depth is within tau.
  const fs::path map = dense / "stereo" / "depth_maps" / "photo0.png.geometric.bin";
  std::vector<float> depth;
  if (fs::exists(map)) {
    int w, h, c;
    depth = scenes::ReadColmapDenseMap(map.string(), &w, &h, &c);
  }
  const scenes::Pose& ref = model.images.at(1).pose;
  for (int y = camera.height / 4; y < 3 * camera.height / 4; ++y)
    for (int x = camera.width / 4; x < 3 * camera.width / 4; ++x) {
      const size_t i = static_cast<size_t>(y) * camera.width + x;
      if (!std::isfinite(depths[0][i])) continue;
      ++m.pixels;
      if (depth.empty() || !(depth[i] > 0)) continue;
      ++m.with_depth;
      const Eigen::Vector3d p = ref.ToWorld(depth[i] * camera.Unproject({x + 0.5, y + 0.5}));
      if (std::abs((p - target).dot(normal)) <= tau) ++m.correct;
    }
  fs::remove_all(work);
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_path = "stereo_success.csv";
  int width = 1000, threads = 0;
  double tau = 0.30;
  std::string sweeps;  // empty = all
  CLI::App app{"Stereo success against view geometry: predicted recall's calibration table",
               "bench_stereo_success"};
  app.add_option("--out", out_path, "CSV to write")->capture_default_str();
  app.add_option("--width", width, "photo width, px")
      ->check(CLI::Range(64, 100000))
      ->capture_default_str();
  app.add_option("--tau", tau, "tolerance, m")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--threads", threads, "threads (0: all cores)")->capture_default_str();
  app.add_option("--sweeps", sweeps, "comma-separated sweeps (empty: all)");
  aeroscan::bench::ParseOrExit(app, argc, argv);
  const scenes::Camera camera = scenes::CameraPreset("p4pro").Scaled(width);
  const double nominal_m = tau / 3 * camera.fx;  // where GSD = tau / 3

  // One factor at a time around a strip's working point (5 degrees, 20
  // degrees incidence, the nominal distance), on two facade and two
  // horizontal materials of the scenes.
  const std::vector<std::pair<scenes::Material, bool>> materials = {
      {scenes::Material::kPlaster, true},
      {scenes::Material::kBrick, true},
      {scenes::Material::kRoofGravel, false},
      {scenes::Material::kPaving, false}};
  std::vector<Config> configs;
  for (const auto& [material, vertical] : materials) {
    for (double theta :
         {1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0})
      configs.push_back({material, vertical, theta, 20, nominal_m, "angle"});
    for (double inc : {0.0, 30.0, 45.0, 55.0, 65.0, 72.0, 78.0, 84.0})
      configs.push_back({material, vertical, 5, inc, nominal_m, "incidence"});
    for (double f : {0.5, 0.75, 1.25, 1.5, 2.0, 2.5, 3.0})
      configs.push_back({material, vertical, 5, 20, f * nominal_m, "distance"});
    for (double psi : {0.0, 20.0, 40.0, 50.0, 60.0, 70.0, 80.0})
      configs.push_back({material, vertical, 10, 30, nominal_m, "baseline", psi});
  }
  if (!sweeps.empty())
    configs.erase(
        std::remove_if(configs.begin(), configs.end(),
                       [&](const Config& c) { return sweeps.find(c.sweep) == std::string::npos; }),
        configs.end());
  const fs::path work =
      fs::temp_directory_path() / ("bench_stereo_success_" + std::to_string(::getpid()));
  std::ostringstream csv;
  csv << "material,surface,sweep,theta_deg,incidence_deg,distance_m,baseline_deg,gsd_m,tau_m,"
         "pixels,with_depth,correct,share\n";
  std::printf("%-11s %-8s %-9s %6s %6s %7s %6s %8s %8s\n", "material", "surface", "sweep", "theta",
              "incid", "dist_m", "base", "depth", "correct");
  for (const Config& c : configs) {
    const Measured m = RunConfig(c, camera, tau, threads, work);
    const double share = m.pixels ? static_cast<double>(m.correct) / m.pixels : 0;
    const double with = m.pixels ? static_cast<double>(m.with_depth) / m.pixels : 0;
    const char* surface = c.vertical ? "facade" : "ground";
    std::printf("%-11s %-8s %-9s %6.1f %6.1f %7.1f %6.1f %8.3f %8.3f\n",
                scenes::MaterialName(c.material), surface, c.sweep.c_str(), c.theta_deg,
                c.incidence_deg, c.distance_m, c.baseline_deg, with, share);
    std::fflush(stdout);
    char line[256];
    std::snprintf(line, sizeof line, "%s,%s,%s,%.1f,%.1f,%.2f,%.1f,%.4f,%.3f,%ld,%ld,%ld,%.4f\n",
                  scenes::MaterialName(c.material), surface, c.sweep.c_str(), c.theta_deg,
                  c.incidence_deg, c.distance_m, c.baseline_deg, c.distance_m / camera.fx, tau,
                  m.pixels, m.with_depth, m.correct, share);
    csv << line;
  }
  WriteFileAtomically(out_path, [&](std::ostream& o) { o << csv.str(); });
  std::printf("wrote %zu configurations to %s\n", configs.size(), out_path.c_str());
  return 0;
}
