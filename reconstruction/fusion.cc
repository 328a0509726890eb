#include "reconstruction/fusion.h"

#include <omp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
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

// Each pixel centre's ray (x, y, 1) of a distorting camera, unprojected
// once: inverting the lens (Newton's method) for every view that agrees
// took a quarter of fusion's time (60 photos of 1280 px: 45 s, 33 s with
// the table, the points bit for bit the same). Empty for a pinhole, whose
// rays cost nothing to compute.
std::vector<Eigen::Vector2d> PixelRays(const scenes::Camera& camera, int threads) {
  if (!camera.HasDistortion()) return {};
  std::vector<Eigen::Vector2d> rays(static_cast<size_t>(camera.width) * camera.height);
#pragma omp parallel for schedule(static) num_threads(threads)
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d r = camera.Unproject({x + 0.5, y + 0.5});
      rays[static_cast<size_t>(y) * camera.width + x] = r.head<2>();
    }
  }
  return rays;
}

bool SameCamera(const scenes::Camera& a, const scenes::Camera& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.DistortionCoefficients() == b.DistortionCoefficients();
}

// BackProject through the view's unprojected rays when it has them: the
// same point, as Unproject returns z = 1.
Eigen::Vector3d BackProject(const DepthView& v, const std::vector<Eigen::Vector2d>& rays, int x,
                            int y, double z) {
  if (rays.empty()) return BackProject(v, x, y, z);
  const Eigen::Vector2d& r = rays[static_cast<size_t>(y) * v.camera.width + x];
  return v.pose.ToWorld(z * Eigen::Vector3d(r.x(), r.y(), 1.0));
}

// The normalised image coordinates (x/z, y/z) a view's pixels see: the
// bounds of its border pixels unprojected, widened by a tenth for a lens
// whose distortion bends the border outwards between the samples.
struct Footprint {
  double min_x, max_x, min_y, max_y;
};

Footprint FootprintOf(const scenes::Camera& camera) {
  Footprint f{1e300, -1e300, 1e300, -1e300};
  const int steps = 32;
  for (int k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) / steps;
    const Eigen::Vector2d border[4] = {{t * camera.width, 0},
                                       {t * camera.width, camera.height},
                                       {0, t * camera.height},
                                       {camera.width, t * camera.height}};
    for (const Eigen::Vector2d& b : border) {
      const Eigen::Vector3d ray = camera.Unproject(b);
      f.min_x = std::min(f.min_x, ray.x() / ray.z());
      f.max_x = std::max(f.max_x, ray.x() / ray.z());
      f.min_y = std::min(f.min_y, ray.y() / ray.z());
      f.max_y = std::max(f.max_y, ray.y() / ray.z());
    }
  }
  const double wx = 0.1 * (f.max_x - f.min_x), wy = 0.1 * (f.max_y - f.min_y);
  return {f.min_x - wx, f.max_x + wx, f.min_y - wy, f.max_y + wy};
}

// Whether any point of the box [lo, hi] can land in view v's footprint:
// false when all of it lies behind the camera, or when it lies in front and
// its projection (the hull of its corners' projections, as a perspective
// projection keeps a convex set in front of the camera convex) misses the
// footprint.
bool BoxMaySeeView(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const DepthView& v,
                   const Footprint& footprint) {
  bool all_behind = true, all_in_front = true;
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                            (corner & 4) ? hi.z() : lo.z());
    const Eigen::Vector3d c = v.pose.ToCamera(p);
    if (c.z() > 0) {
      all_behind = false;
      min_x = std::min(min_x, c.x() / c.z());
      max_x = std::max(max_x, c.x() / c.z());
      min_y = std::min(min_y, c.y() / c.z());
      max_y = std::max(max_y, c.y() / c.z());
    } else {
      all_in_front = false;
    }
  }
  if (all_behind) return false;
  if (!all_in_front) return true;  // straddles the camera's plane: no bound
  return max_x >= footprint.min_x && min_x <= footprint.max_x && max_y >= footprint.min_y &&
         min_y <= footprint.max_y;
}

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
  if (max_neighbours < 0) check.Fail("max_neighbours", max_neighbours, "must be >= 0");
  if (neighbour_min_shared_points < 1)
    check.Fail("neighbour_min_shared_points", neighbour_min_shared_points, "must be >= 1");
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

  std::vector<Footprint> footprints;
  for (const DepthView& v : views) footprints.push_back(FootprintOf(v.camera));
  // One table per distinct camera: a set from one camera shares one.
  std::vector<std::shared_ptr<const std::vector<Eigen::Vector2d>>> ray_tables(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t u = 0; u < v && !ray_tables[v]; ++u)
      if (SameCamera(views[u].camera, views[v].camera)) ray_tables[v] = ray_tables[u];
    if (!ray_tables[v])
      ray_tables[v] =
          std::make_shared<const std::vector<Eigen::Vector2d>>(PixelRays(views[v].camera, threads));
  }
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
          c.point = BackProject(ref, *ray_tables[r], x, y, z);
          c.normal = ref.normals.empty() ? NormalFromDepth(ref, x, y) : ref.normals[i];
          c.sum = c.point;
          c.normal_sum = c.normal;
          if (colored)
            c.color_sum = Eigen::Vector3f(ref.rgb[3 * i], ref.rgb[3 * i + 1], ref.rgb[3 * i + 2]);
          band.push_back(c);
        }
      }
      candidates[r] += static_cast<long>(band.size());
      if (band.empty()) continue;
      Eigen::Vector3d lo = band.front().point, hi = lo;
      for (const Candidate& c : band) {
        lo = lo.cwiseMin(c.point);
        hi = hi.cwiseMax(c.point);
      }
      for (int o : others) {
        const DepthView& v = views[o];
        if (!BoxMaySeeView(lo, hi, v, footprints[o])) continue;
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
          const Eigen::Vector3d q = BackProject(v, *ray_tables[o], ox, oy, zo);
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
