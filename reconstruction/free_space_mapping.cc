#include "reconstruction/free_space_mapping.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "scenes/error.h"

namespace aeroscan::reconstruction {

void FreeSpaceOptions::Check() const {
  if (!(resolution_m == 0 || (resolution_m >= 0.05 && resolution_m <= 10)))
    throw BadInputError("FreeSpaceOptions::resolution_m = " + std::to_string(resolution_m) +
                        ": use 0 (from the scene) or 0.05–10 m");
  if (!(endpoint_spacing_voxels > 0 && endpoint_spacing_voxels <= 4))
    throw BadInputError("FreeSpaceOptions::endpoint_spacing_voxels = " + std::to_string(endpoint_spacing_voxels) +
                        ": use (0, 4]");
}

double FreeSpaceResolution(const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi) {
  const double side = std::max(box_hi.x() - box_lo.x(), box_hi.y() - box_lo.y());
  const double r = std::clamp(side / 400, 0.25, 1.0);
  return std::round(r * 20) / 20;
}

scenes::FreeSpaceMap BuildFreeSpaceMap(const std::vector<DepthView>& views, const Eigen::Vector3d& box_lo,
                                       const Eigen::Vector3d& box_hi, const FreeSpaceOptions& options,
                                       FreeSpaceSummary* summary) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const double res = options.resolution_m > 0 ? options.resolution_m : FreeSpaceResolution(box_lo, box_hi);
  scenes::FreeSpaceMap map(res);
  FreeSpaceSummary s;
  s.resolution_m = res;
  s.box_lo = box_lo;
  s.box_hi = box_hi;
  // Longer rays than the site's diagonal are not depths of this site.
  const double max_range = 2 * (box_hi - box_lo).norm();
  for (const DepthView& view : views) {
    const scenes::Camera& cam = view.camera;
    const int w = cam.width, h = cam.height;
    if (w <= 0 || h <= 0 || static_cast<int>(view.depth.size()) != w * h) continue;
    std::vector<float> valid;
    for (size_t i = 0; i < view.depth.size(); i += 7)
      if (std::isfinite(view.depth[i]) && view.depth[i] > 0) valid.push_back(view.depth[i]);
    if (valid.empty()) continue;
    std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
    const double median = valid[valid.size() / 2];
    // Pixel footprint at the median depth is median / fx metres.
    const int step = std::max(1, static_cast<int>(std::floor(options.endpoint_spacing_voxels * res * cam.fx / median)));
    const Eigen::Vector3d origin = view.pose.Center();
    std::vector<Eigen::Vector3d> endpoints;
    endpoints.reserve(static_cast<size_t>(w / step + 1) * (h / step + 1));
    for (int v = step / 2; v < h; v += step) {
      for (int u = step / 2; u < w; u += step) {
        const float z = view.depth[static_cast<size_t>(v) * w + u];
        if (!(std::isfinite(z) && z > 0)) continue;
        const Eigen::Vector3d ray = cam.Unproject(Eigen::Vector2d(u + 0.5, v + 0.5));
        endpoints.push_back(view.pose.ToWorld(ray * z));
      }
    }
    map.InsertScan(origin, endpoints, max_range);
    s.rays += static_cast<long>(endpoints.size());
    ++s.views;
  }
  map.Prune();
  s.volumes = map.Volumes(box_lo, box_hi);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return map;
}

}  // namespace aeroscan::reconstruction
