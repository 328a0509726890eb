#include "reconstruction/fusion.h"

#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::reconstruction {
namespace {

bool ValidDepth(float z) { return std::isfinite(z) && z > 0; }

Eigen::Vector3d BackProject(const DepthView& v, int x, int y, double z) {
  return v.pose.ToWorld(z * v.camera.Unproject({x + 0.5, y + 0.5}));
}

// Normal from the depth map's neighbours when the view carries none.
Eigen::Vector3f NormalFromDepth(const DepthView& v, int x, int y) {
  const int w = v.camera.width, h = v.camera.height;
  if (x <= 0 || y <= 0 || x >= w - 1 || y >= h - 1) return Eigen::Vector3f::Zero();
  const auto at = [&](int px, int py) { return v.depth[static_cast<size_t>(py) * w + px]; };
  const float zl = at(x - 1, y), zr = at(x + 1, y), zu = at(x, y - 1), zd = at(x, y + 1);
  if (!ValidDepth(zl) || !ValidDepth(zr) || !ValidDepth(zu) || !ValidDepth(zd))
    return Eigen::Vector3f::Zero();
  const Eigen::Vector3d dx = BackProject(v, x + 1, y, zr) - BackProject(v, x - 1, y, zl);
  const Eigen::Vector3d dy = BackProject(v, x, y + 1, zd) - BackProject(v, x, y - 1, zu);
  Eigen::Vector3d n = dy.cross(dx);
  if (n.norm() == 0) return Eigen::Vector3f::Zero();
  n.normalize();
  if (n.dot(v.pose.Center() - BackProject(v, x, y, at(x, y))) < 0) n = -n;  // face the camera
  return n.cast<float>();
}

// Rows of reference pixels checked against each other view at a time.
constexpr int kBandRows = 16;

// A reference pixel's point and what the views that agree with it add up to.
struct Candidate {
  int x = 0, y = 0;
  Eigen::Vector3d point, sum;
  Eigen::Vector3f normal, normal_sum, color_sum = Eigen::Vector3f::Zero();
  int agree = 1;
  bool owned = true;
};

}  // namespace

void FusionOptions::Check() const {
  const OptionCheck check("FusionOptions");
  if (min_views < 1) check.Fail("min_views", min_views, "must be >= 1");
  if (!(max_relative_depth_error > 0))
    check.Fail("max_relative_depth_error", max_relative_depth_error, "must be > 0");
  if (!(max_reprojection_error_px > 0))
    check.Fail("max_reprojection_error_px", max_reprojection_error_px, "must be > 0");
  if (!(max_normal_error_deg > 0 && max_normal_error_deg <= 180))
    check.Fail("max_normal_error_deg", max_normal_error_deg, "must be in (0, 180]");
  if (pixel_step < 1) check.Fail("pixel_step", pixel_step, "must be >= 1");
}

scenes::Mesh FuseDepthMaps(const std::vector<DepthView>& views,
                           const std::vector<std::vector<int>>& neighbours,
                           const FusionOptions& options, FusionSummary* summary) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  if (views.empty()) throw BadInputError("fusion needs at least one depth map");
  for (size_t i = 0; i < views.size(); ++i) {
    const DepthView& v = views[i];
    v.camera.Check("depth view " + std::to_string(i));
    const size_t pixels = static_cast<size_t>(v.camera.width) * v.camera.height;
    if (v.depth.size() != pixels) {
      throw BadInputError("depth view " + std::to_string(i) + ": " +
                          std::to_string(v.depth.size()) + " depths for a " +
                          std::to_string(v.camera.width) + "x" + std::to_string(v.camera.height) +
                          " camera");
    }
    if (!v.normals.empty() && v.normals.size() != pixels)
      throw BadInputError("depth view " + std::to_string(i) +
                          ": normal map size differs from the depth map");
    if (!v.rgb.empty() && v.rgb.size() != 3 * pixels)
      throw BadInputError("depth view " + std::to_string(i) +
                          ": colour image size differs from the depth map");
  }
  if (!neighbours.empty() && neighbours.size() != views.size())
    throw BadInputError("fusion: " + std::to_string(neighbours.size()) + " neighbour lists for " +
                        std::to_string(views.size()) + " views");
  const bool colored =
      std::all_of(views.begin(), views.end(), [](const DepthView& v) { return !v.rgb.empty(); });
  const double cos_limit = std::cos(options.max_normal_error_deg * 3.14159265358979323846 / 180);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();

  std::vector<scenes::Mesh> parts(views.size());
  std::vector<long> candidates(views.size(), 0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long r = 0; r < static_cast<long>(views.size()); ++r) {
    const DepthView& ref = views[r];
    std::vector<int> others;
    if (neighbours.empty() || neighbours[r].empty()) {
      for (int i = 0; i < static_cast<int>(views.size()); ++i) {
        if (i != r) others.push_back(i);
      }
    } else {
      others = neighbours[r];
    }
    scenes::Mesh& out = parts[r];
    const int w = ref.camera.width, h = ref.camera.height;
    // A band of rows at a time, each other view in turn over all of the
    // band's pixels: the other view's depths are then read where the band
    // lands in it, not one view after another per pixel (which missed the
    // cache on every read). The sums run in the same view order per pixel,
    // so the points are the same as pixel by pixel.
    const int band_rows = kBandRows * options.pixel_step;
    std::vector<Candidate> band;
    for (int y0 = 0; y0 < h; y0 += band_rows) {
      band.clear();
      for (int y = y0; y < std::min(h, y0 + band_rows); y += options.pixel_step) {
        for (int x = 0; x < w; x += options.pixel_step) {
          const size_t i = static_cast<size_t>(y) * w + x;
          const float z = ref.depth[i];
          if (!ValidDepth(z)) continue;
          Candidate c;
          c.x = x;
          c.y = y;
          c.point = BackProject(ref, x, y, z);
          c.normal = ref.normals.empty() ? NormalFromDepth(ref, x, y) : ref.normals[i];
          c.sum = c.point;
          c.normal_sum = c.normal;
          if (colored)
            c.color_sum = Eigen::Vector3f(ref.rgb[3 * i], ref.rgb[3 * i + 1], ref.rgb[3 * i + 2]);
          band.push_back(c);
        }
      }
      candidates[r] += static_cast<long>(band.size());
      for (int o : others) {
        const DepthView& v = views[o];
        for (Candidate& c : band) {
          if (!c.owned) continue;
          const Eigen::Vector3d cam = v.pose.ToCamera(c.point);
          if (cam.z() <= 0) continue;
          const Eigen::Vector2d px = v.camera.Project(cam);
          const int ox = static_cast<int>(std::floor(px.x())),
                    oy = static_cast<int>(std::floor(px.y()));
          if (ox < 0 || oy < 0 || ox >= v.camera.width || oy >= v.camera.height) continue;
          const size_t j = static_cast<size_t>(oy) * v.camera.width + ox;
          const float zo = v.depth[j];
          if (!ValidDepth(zo)) continue;
          if (std::abs(zo - cam.z()) > options.max_relative_depth_error * cam.z()) continue;
          const Eigen::Vector3d q = BackProject(v, ox, oy, zo);
          const Eigen::Vector2d back = ref.camera.Project(ref.pose.ToCamera(q));
          if ((back - Eigen::Vector2d(c.x + 0.5, c.y + 0.5)).norm() >
              options.max_reprojection_error_px)
            continue;
          Eigen::Vector3f no = v.normals.empty() ? NormalFromDepth(v, ox, oy) : v.normals[j];
          if (!c.normal.isZero() && !no.isZero() && c.normal.dot(no) < cos_limit) continue;
          if (o < r) {
            c.owned = false;  // an earlier view emits this surface element
            continue;
          }
          ++c.agree;
          c.sum += q;
          c.normal_sum += no;
          if (colored)
            c.color_sum += Eigen::Vector3f(v.rgb[3 * j], v.rgb[3 * j + 1], v.rgb[3 * j + 2]);
        }
      }
      for (const Candidate& c : band) {
        if (!c.owned || c.agree < options.min_views) continue;
        out.vertices.push_back(c.sum / c.agree);
        out.vertex_normals.push_back(c.normal_sum.isZero() ? Eigen::Vector3f(0, 0, 1)
                                                           : c.normal_sum.normalized());
        if (colored) out.vertex_colors.push_back(c.color_sum / (255.0f * c.agree));
      }
    }
  }
  scenes::Mesh cloud;
  for (const auto& part : parts) cloud.Append(part);
  FusionSummary s;
  for (long c : candidates) s.candidate_pixels += c;
  s.points = static_cast<long>(cloud.vertices.size());
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return cloud;
}

}  // namespace aeroscan::reconstruction
