#include "planner/report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/mesh_io.h"
#include "scenes/renderer.h"

namespace aeroscan::planner {
namespace {

Eigen::Vector3f Ramp(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v < 0.5 ? Eigen::Vector3f(1, float(2 * v), 0) : Eigen::Vector3f(float(2 - 2 * v), 1, 0);
}

void DrawView(const Planner& planner, const scenes::FlightPlan& plan,
              const scenes::Renderer& renderer, const scenes::Camera& camera,
              const scenes::Pose& pose, const std::string& path) {
  scenes::RenderOptions ro;
  ro.samples_per_pixel = 1;
  ro.noise_sigma = 0;
  ro.render_depth = false;
  ro.threads = planner.options().threads;
  const scenes::RenderedImage img = renderer.Render(camera, pose, ro);
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  auto project = [&](const Eigen::Vector3d& p, cv::Point2f* out) {
    const Eigen::Vector3d pc = pose.ToCamera(p);
    if (pc.z() <= 0.1) return false;
    const Eigen::Vector2d px = camera.Project(pc);
    *out = cv::Point2f(float(px.x() - 0.5), float(px.y() - 0.5));  // COLMAP -> OpenCV pixels
    return true;
  };
  std::vector<Eigen::Vector3d> path_points = {plan.home};
  for (const auto& w : plan.waypoints) path_points.push_back(w.position);
  path_points.push_back(plan.home);
  for (size_t i = 0; i + 1 < path_points.size(); ++i) {
    cv::Point2f a, b;
    if (project(path_points[i], &a) && project(path_points[i + 1], &b)) {
      cv::line(bgr, a, b, cv::Scalar(0, 220, 255), 2, cv::LINE_AA);
    }
  }
  const double depth = 0.04 * (planner.mesh().BoundsMax() - planner.mesh().BoundsMin()).norm();
  const scenes::Camera& pc = plan.camera;
  for (const auto& w : plan.waypoints) {
    if (!w.capture) continue;
    const scenes::Pose view = w.CameraPose();
    cv::Point2f c;
    if (!project(w.position, &c)) continue;
    std::vector<cv::Point2f> corners;
    for (const Eigen::Vector2d& px :
         {Eigen::Vector2d(0, 0), Eigen::Vector2d(pc.width, 0), Eigen::Vector2d(pc.width, pc.height),
          Eigen::Vector2d(0, pc.height)}) {
      cv::Point2f q;
      if (project(view.ToWorld(pc.Unproject(px) * depth), &q)) corners.push_back(q);
    }
    if (corners.size() == 4) {
      for (int k = 0; k < 4; ++k) {
        cv::line(bgr, c, corners[k], cv::Scalar(40, 40, 230), 1, cv::LINE_AA);
        cv::line(bgr, corners[k], corners[(k + 1) % 4], cv::Scalar(40, 40, 230), 1, cv::LINE_AA);
      }
    }
    cv::circle(bgr, c, 3, cv::Scalar(0, 0, 255), -1, cv::LINE_AA);
  }
  cv::Point2f h;
  if (project(plan.home, &h)) cv::circle(bgr, h, 6, cv::Scalar(255, 80, 0), -1, cv::LINE_AA);
  WriteFileAtomicallyByName(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, bgr)) throw IoError("cannot write " + path);
  });
}

}  // namespace

scenes::Mesh CoverageMesh(const scenes::Mesh& mesh, const CoverageModel& model,
                          const std::vector<BinMask>& covered) {
  std::vector<double> face_sum(mesh.triangles.size(), 0);
  std::vector<int> face_count(mesh.triangles.size(), 0);
  const auto& samples = model.samples();
  for (size_t s = 0; s < samples.size(); ++s) {
    face_sum[samples[s].triangle] +=
        double(__builtin_popcountll(covered[s])) / (model.bin_count() * model.views_per_bin());
    ++face_count[samples[s].triangle];
  }
  std::vector<double> vsum(mesh.vertices.size(), 0);
  std::vector<int> vcount(mesh.vertices.size(), 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!face_count[t]) continue;
    for (int k = 0; k < 3; ++k) {
      vsum[mesh.triangles[t][k]] += face_sum[t] / face_count[t];
      ++vcount[mesh.triangles[t][k]];
    }
  }
  scenes::Mesh out;
  out.vertices = mesh.vertices;
  out.triangles = mesh.triangles;
  out.vertex_colors.resize(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    out.vertex_colors[v] =
        vcount[v] ? Ramp(2 * vsum[v] / vcount[v]) : Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  }
  return out;
}

void WritePlanReport(const Planner& planner, const scenes::FlightPlan& plan,
                     const PlannerSummary& summary, const std::string& dir) {
  MakeDirectories(dir);
  const std::filesystem::path d(dir);
  scenes::WriteMesh(CoverageMesh(planner.mesh(), planner.model(), planner.CoverPlan(plan)),
                    (d / "coverage.ply").string());
  scenes::Renderer renderer(planner.mesh());
  const Eigen::Vector3d lo = planner.mesh().BoundsMin(), hi = planner.mesh().BoundsMax();
  Eigen::Vector3d plo = lo.cwiseMin(plan.home), phi = hi.cwiseMax(plan.home);
  for (const auto& w : plan.waypoints) {
    plo = plo.cwiseMin(w.position);
    phi = phi.cwiseMax(w.position);
  }
  const Eigen::Vector3d center = 0.5 * (plo + phi);
  const Eigen::Vector3d ext = phi - plo;
  const scenes::Camera camera = scenes::Camera::FromFov(1200, 900, scenes::DegToRad(60));
  const double t = std::tan(scenes::DegToRad(30));
  const double height = 1.1 * std::max(ext.x(), ext.y() * 4.0 / 3.0) / (2 * t);
  scenes::DroneAttitude top;
  top.center = Eigen::Vector3d(center.x(), center.y(), phi.z() + height);
  top.heading_rad = 0;
  top.pitch_rad = -scenes::kPi / 2;
  DrawView(planner, plan, renderer, camera, scenes::PoseFromAttitude(top),
           (d / "top.png").string());
  scenes::DroneAttitude oblique;
  const double back = 1.3 * height;
  const double pitch = scenes::DegToRad(-35);
  oblique.heading_rad = scenes::DegToRad(45);  // from the south-west, looking north-east
  oblique.pitch_rad = pitch;
  oblique.center =
      center -
      back * std::cos(pitch) *
          Eigen::Vector3d(std::sin(oblique.heading_rad), std::cos(oblique.heading_rad), 0) +
      Eigen::Vector3d(0, 0, back * std::sin(-pitch));
  DrawView(planner, plan, renderer, camera, scenes::PoseFromAttitude(oblique),
           (d / "oblique.png").string());
  const std::string json = summary.ToJson();
  WriteFileAtomically((d / "summary.json").string(),
                      [&](std::ostream& out) { out << json << "\n"; });
}

}  // namespace aeroscan::planner
