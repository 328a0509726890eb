#include "apps/model_pictures.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/ray_caster.h"

namespace aeroscan::apps {

const cv::Scalar kBackgroundBgr(248, 246, 244);

// Moves the camera (keeping its orientation) until the box's corners fill
// `fill` of the image and are centred in it: a few steps of re-centring
// on the projected bounds and stepping along the view axis.
void FitToBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double fill, View* view) {
  const scenes::Camera& cam = view->camera;
  const Eigen::Matrix3d R = view->pose.R;
  Eigen::Vector3d center = view->pose.Center();
  for (int step = 0; step < 8; ++step) {
    const Eigen::Vector3d t = -R * center;
    double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300, z_sum = 0;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(),
                                   k & 4 ? hi.z() : lo.z());
      const Eigen::Vector3d pc = R * corner + t;
      const double z = std::max(pc.z(), 1e-3);
      u0 = std::min(u0, cam.fx * pc.x() / z), u1 = std::max(u1, cam.fx * pc.x() / z);
      v0 = std::min(v0, cam.fy * pc.y() / z), v1 = std::max(v1, cam.fy * pc.y() / z);
      z_sum += z;
    }
    const double z = z_sum / 8;
    // Re-centre: shift sideways by the projected offset at the mean depth.
    center += R.transpose() *
              Eigen::Vector3d(0.5 * (u0 + u1) / cam.fx * z, 0.5 * (v0 + v1) / cam.fy * z, 0);
    // Fit: step along the view axis so the larger extent fills `fill`.
    const double ratio = std::max((u1 - u0) / (fill * cam.width), (v1 - v0) / (fill * cam.height));
    center -= R.row(2).transpose() * (z * (ratio - 1));
  }
  view->pose.t = -R * center;
}

// Frames the box from straight above and from the south-west at 35° down
// (the planner report's directions), each fitted to the box.
Views FrameViews(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int width) {
  const int height = width * 3 / 4;
  Views views;
  const scenes::Camera camera = scenes::Camera::FromFov(width, height, scenes::DegToRad(60));
  const Eigen::Vector3d center = 0.5 * (lo + hi);
  const double size = std::max((hi - lo).norm(), 1.0);
  scenes::DroneAttitude top;
  top.center = Eigen::Vector3d(center.x(), center.y(), hi.z() + size);
  top.heading_rad = 0;
  top.pitch_rad = -scenes::kPi / 2;
  views.top = {camera, scenes::PoseFromAttitude(top)};
  scenes::DroneAttitude oblique;
  const double pitch = scenes::DegToRad(-35);
  oblique.heading_rad = scenes::DegToRad(45);
  oblique.pitch_rad = pitch;
  oblique.center =
      center -
      size * std::cos(pitch) *
          Eigen::Vector3d(std::sin(oblique.heading_rad), std::cos(oblique.heading_rad), 0) +
      Eigen::Vector3d(0, 0, size * std::sin(-pitch));
  views.oblique = {camera, scenes::PoseFromAttitude(oblique)};
  FitToBox(lo, hi, 0.92, &views.top);
  FitToBox(lo, hi, 0.92, &views.oblique);
  return views;
}

bool ProjectTo(const View& view, const Eigen::Vector3d& p, cv::Point2f* out) {
  const Eigen::Vector3d pc = view.pose.ToCamera(p);
  if (pc.z() <= 0.1) return false;
  const Eigen::Vector2d px = view.camera.Project(pc);
  *out = cv::Point2f(float(px.x() - 0.5), float(px.y() - 0.5));  // COLMAP -> OpenCV pixels
  return true;
}

void WritePng(const cv::Mat& bgr, const std::string& path) {
  WriteFileAtomicallyByName(path, [&](const std::string& tmp) {
    if (!cv::imwrite(tmp, bgr)) throw IoError("cannot write " + path);
  });
}

cv::Mat RenderMesh(const scenes::Renderer& renderer, const View& view, int threads) {
  scenes::RenderOptions ro;
  ro.samples_per_pixel = 1;
  ro.noise_sigma = 0;
  ro.render_depth = false;
  ro.threads = threads;
  const scenes::RenderedImage img = renderer.Render(view.camera, view.pose, ro);
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

cv::Mat RenderVertexColors(const scenes::Mesh& mesh, const View& view, int threads,
                           std::vector<float>* depth) {
  const scenes::RayCaster caster(mesh);
  const int w = view.camera.width, h = view.camera.height;
  std::vector<scenes::Ray> rays(size_t(w) * h);
  const Eigen::Vector3d origin = view.pose.Center();
  const Eigen::Matrix3d to_world = view.pose.R.transpose();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      scenes::Ray& ray = rays[size_t(y) * w + x];
      ray.origin = origin.cast<float>();
      ray.direction =
          (to_world * view.camera.Unproject(Eigen::Vector2d(x + 0.5, y + 0.5))).cast<float>();
    }
  }
  const std::vector<scenes::Hit> hits = caster.Intersect(rays, threads);
  const Eigen::Vector3d light = Eigen::Vector3d(0.35, -0.45, 0.82).normalized();
  cv::Mat bgr(h, w, CV_8UC3, kBackgroundBgr);
  if (depth) depth->assign(size_t(w) * h, std::numeric_limits<float>::infinity());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const scenes::Hit& hit = hits[size_t(y) * w + x];
      if (!hit.hit()) continue;
      if (depth) (*depth)[size_t(y) * w + x] = hit.t;  // rays have unit camera z
      const Eigen::Vector3i& tri = mesh.triangles[hit.triangle];
      Eigen::Vector3f c(0.6f, 0.6f, 0.6f);
      if (mesh.HasColors()) {
        c = (1 - hit.u - hit.v) * mesh.vertex_colors[tri[0]] + hit.u * mesh.vertex_colors[tri[1]] +
            hit.v * mesh.vertex_colors[tri[2]];
      }
      const float shade =
          float(0.45 + 0.55 * std::abs(mesh.FaceNormal(hit.triangle).normalized().dot(light)));
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(cv::saturate_cast<uchar>(255 * shade * c.z()),
                                          cv::saturate_cast<uchar>(255 * shade * c.y()),
                                          cv::saturate_cast<uchar>(255 * shade * c.x()));
    }
  }
  return bgr;
}

cv::Mat SplatPoints(const scenes::Mesh& cloud, const View& view, const SurfaceBackdrop& backdrop) {
  const int w = view.camera.width, h = view.camera.height;
  cv::Mat bgr = backdrop.bgr.clone();
  std::vector<float> zbuf = backdrop.depth;
  for (float& z : zbuf) z += std::max(0.3f, 0.01f * z);
  const int r = cloud.vertices.size() > 300000 ? 1 : 2;
  for (size_t i = 0; i < cloud.vertices.size(); ++i) {
    const Eigen::Vector3d pc = view.pose.ToCamera(cloud.vertices[i]);
    if (pc.z() <= 0.1) continue;
    const Eigen::Vector2d px = view.camera.Project(pc);
    const int cx = int(std::floor(px.x())), cy = int(std::floor(px.y()));
    const Eigen::Vector3f c =
        cloud.HasColors() ? cloud.vertex_colors[i] : Eigen::Vector3f(0.35f, 0.4f, 0.5f);
    const cv::Vec3b color(cv::saturate_cast<uchar>(255 * c.z()),
                          cv::saturate_cast<uchar>(255 * c.y()),
                          cv::saturate_cast<uchar>(255 * c.x()));
    for (int y = std::max(0, cy - r); y <= std::min(h - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(w - 1, cx + r); ++x) {
        float& z = zbuf[size_t(y) * w + x];
        if (pc.z() < z) {
          z = float(pc.z());
          bgr.at<cv::Vec3b>(y, x) = color;
        }
      }
    }
  }
  return bgr;
}

std::vector<Eigen::Vector3d> FrustumCorners(const scenes::Camera& camera, const scenes::Pose& pose,
                                            double depth) {
  std::vector<Eigen::Vector3d> corners;
  for (const Eigen::Vector2d& px :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(camera.width, 0),
        Eigen::Vector2d(camera.width, camera.height), Eigen::Vector2d(0, camera.height)}) {
    corners.push_back(pose.ToWorld(camera.Unproject(px) * depth));
  }
  return corners;
}

std::vector<Eigen::Vector3d> TourPoints(const scenes::FlightPlan& plan) {
  std::vector<Eigen::Vector3d> points = {plan.home};
  for (const auto& w : plan.waypoints) points.push_back(w.position);
  points.push_back(plan.home);
  return points;
}

void DrawTour(cv::Mat& bgr, const View& view, const scenes::FlightPlan& plan,
              const cv::Scalar& path_bgr, const cv::Scalar& photo_bgr, double frustum_depth) {
  const auto points = TourPoints(plan);
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    cv::Point2f a, b;
    if (ProjectTo(view, points[i], &a) && ProjectTo(view, points[i + 1], &b)) {
      cv::line(bgr, a, b, path_bgr, 2, cv::LINE_AA);
    }
  }
  for (const auto& w : plan.waypoints) {
    if (!w.capture) continue;
    cv::Point2f c;
    if (!ProjectTo(view, w.position, &c)) continue;
    std::vector<cv::Point2f> q;
    for (const auto& corner : FrustumCorners(plan.camera, w.CameraPose(), frustum_depth)) {
      cv::Point2f p;
      if (ProjectTo(view, corner, &p)) q.push_back(p);
    }
    if (q.size() == 4) {
      for (int k = 0; k < 4; ++k) {
        cv::line(bgr, c, q[k], photo_bgr, 1, cv::LINE_AA);
        cv::line(bgr, q[k], q[(k + 1) % 4], photo_bgr, 1, cv::LINE_AA);
      }
    }
    cv::circle(bgr, c, 2, photo_bgr, -1, cv::LINE_AA);
  }
  cv::Point2f h;
  if (ProjectTo(view, plan.home, &h))
    cv::circle(bgr, h, 6, cv::Scalar(255, 80, 0), -1, cv::LINE_AA);
}

}  // namespace aeroscan::apps
