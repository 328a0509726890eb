#include "reconstruction/free_space_mapping.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::reconstruction {

void FreeSpaceOptions::Check() const {
  const OptionCheck check("FreeSpaceOptions");
  check.Require(resolution_m == 0 || (resolution_m >= 0.05 && resolution_m <= 10), "resolution_m",
                resolution_m, "use 0 (from the scene) or 0.05–10 m");
  check.Require(endpoint_spacing_voxels > 0 && endpoint_spacing_voxels <= 4,
                "endpoint_spacing_voxels", endpoint_spacing_voxels, "use (0, 4]");
  check.Require(min_free_photos >= 1, "min_free_photos", min_free_photos, "must be >= 1");
}

double FreeSpaceResolution(const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi) {
  const double side = std::max(box_hi.x() - box_lo.x(), box_hi.y() - box_lo.y());
  const double r = std::clamp(side / 400, 0.25, 1.0);
  return std::round(r * 20) / 20;
}

namespace {

// The voxels of the site's box, on the map's key lattice (faces at
// multiples of the resolution).
struct VoxelBox {
  Eigen::Vector3i first;  // world index of voxel (0, 0, 0): floor(coordinate / resolution)
  Eigen::Vector3i dims;
  double res = 1;
  long Index(const Eigen::Vector3i& v) const {
    return (static_cast<long>(v.z()) * dims.y() + v.y()) * dims.x() + v.x();
  }
  bool Inside(const Eigen::Vector3i& v) const {
    return (v.array() >= 0).all() && (v.array() < dims.array()).all();
  }
  Eigen::Vector3i Local(const Eigen::Vector3d& p) const {
    return (p / res).array().floor().cast<int>().matrix() - first;
  }
};

// Voxels from the one holding `a` towards `b` (Amanatides and Woo), the one
// holding `b` excluded, while inside the box and `visit(index)` returns true.
template <typename Visit>
void TraverseRay(const VoxelBox& box, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                 Visit visit) {
  Eigen::Vector3i v = box.Local(a);
  const Eigen::Vector3i end = box.Local(b);
  const Eigen::Vector3d d = b - a;
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;
  for (int k = 0; k < 3; ++k) {
    const double lo = (v[k] + box.first[k]) * box.res;
    if (d[k] > 0) {
      step[k] = 1;
      t_max[k] = (lo + box.res - a[k]) / d[k];
      t_delta[k] = box.res / d[k];
    } else if (d[k] < 0) {
      step[k] = -1;
      t_max[k] = (lo - a[k]) / d[k];
      t_delta[k] = -box.res / d[k];
    } else {
      step[k] = 0;
      t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
    }
  }
  const int limit = (end - v).cwiseAbs().sum() + 3;
  for (int i = 0; i < limit && v != end; ++i) {
    if (!box.Inside(v)) return;
    if (!visit(box.Index(v))) return;
    int k = 0;
    if (t_max[1] < t_max[k]) k = 1;
    if (t_max[2] < t_max[k]) k = 2;
    if (t_max[k] > 1) return;  // b's voxel reached (round-off)
    v[k] += step[k];
    t_max[k] += t_delta[k];
  }
}

// Rays walking back to the camera stop after this many voxels in a row that
// their photo has already marked free.
constexpr int kMarkedRunToStop = 12;

// The box's voxels, padded by two, on the map's key lattice.
VoxelBox MakeVoxelBox(const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi, double res) {
  VoxelBox box;
  box.res = res;
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(2 * res);
  box.first = ((box_lo - pad) / res).array().floor().cast<int>();
  box.dims = (((box_hi + pad) / res).array().ceil().cast<int>().matrix() - box.first).cwiseMax(1);
  const long total = static_cast<long>(box.dims.x()) * box.dims.y() * box.dims.z();
  if (total > 400l * 1000 * 1000)
    throw BadInputError("free-space map: " + std::to_string(total) + " voxels of " +
                        std::to_string(res) +
                        " m over the site's box; pass a coarser --free-space-resolution");
  return box;
}

// Every step-th pixel in each direction, so that endpoints lie
// `endpoint_spacing_voxels` apart at the photo's median depth (a pixel's
// footprint there is median / fx metres); 0 for a view without depths.
int RayStep(const DepthView& view, double res, double endpoint_spacing_voxels) {
  std::vector<float> valid;
  for (size_t k = 0; k < view.depth.size(); k += 7)
    if (std::isfinite(view.depth[k]) && view.depth[k] > 0) valid.push_back(view.depth[k]);
  if (valid.empty()) return 0;
  std::nth_element(valid.begin(), valid.begin() + valid.size() / 2, valid.end());
  const double median = valid[valid.size() / 2];
  return std::max(
      1, static_cast<int>(std::floor(endpoint_spacing_voxels * res * view.camera.fx / median)));
}

// One photo's rays into the shared counts, as OctoMap counts one scan: a
// voxel at most once per photo, occupied where a depth ends, free where a
// ray passed before it ended; a ray leaving the box marks free space up to
// the box's face. `mark` is the calling thread's own (2·i for photo i's
// endpoints, 2·i + 1 for its free voxels). Returns the rays cast.
long CastViewRays(const DepthView& view, int i, int step, const VoxelBox& box, bool beyond_box,
                  std::vector<std::int32_t>& mark, std::vector<std::uint32_t>& hits,
                  std::vector<std::uint32_t>& misses) {
  const scenes::Camera& cam = view.camera;
  const int w = cam.width, h = cam.height;
  const double res = box.res;
  const Eigen::Vector3d origin = view.pose.Center();
  const std::int32_t occupied_mark = 2 * i, free_mark = 2 * i + 1;
  // Endpoints: one ray per distinct voxel, to its centre.
  std::vector<long> ends;
  std::vector<Eigen::Vector3d> outside;  // depths beyond the box
  for (int v = step / 2; v < h; v += step) {
    for (int u = step / 2; u < w; u += step) {
      const float z = view.depth[static_cast<size_t>(v) * w + u];
      if (!(std::isfinite(z) && z > 0)) continue;
      const Eigen::Vector3d p =
          view.pose.ToWorld(cam.Unproject(Eigen::Vector2d(u + 0.5, v + 0.5)) * z);
      const Eigen::Vector3i local = box.Local(p);
      if (!box.Inside(local)) {
        if (beyond_box) outside.push_back(p);
        continue;
      }
      const long index = box.Index(local);
      if (mark[index] == occupied_mark) continue;
      mark[index] = occupied_mark;
      ends.push_back(index);
    }
  }
  auto centre_of = [&](long index) {
    const long x = index % box.dims.x(), y = (index / box.dims.x()) % box.dims.y(),
               zz = index / (static_cast<long>(box.dims.x()) * box.dims.y());
    return Eigen::Vector3d((box.first.x() + x + 0.5) * res, (box.first.y() + y + 0.5) * res,
                           (box.first.z() + zz + 0.5) * res);
  };
  auto free_voxel = [&](long index) {
    if (mark[index] == occupied_mark || mark[index] == free_mark) return true;
    mark[index] = free_mark;
#pragma omp atomic
    ++misses[index];
    return true;
  };
  // From each endpoint back towards the camera: near the camera every voxel
  // is on many rays, so a ray stops after a run of voxels this photo has
  // already marked free. A voxel missed that way stays unknown, which the
  // planner treats as an obstacle.
  for (long index : ends) {
    int marked_run = 0;
    bool first = true;
    TraverseRay(box, centre_of(index), origin, [&](long v) {
      if (first) {  // the endpoint's own voxel: occupied
        first = false;
        return true;
      }
      if (mark[v] == free_mark) return ++marked_run < kMarkedRunToStop;
      marked_run = 0;
      return free_voxel(v);
    });
  }
  for (const Eigen::Vector3d& p : outside) TraverseRay(box, origin, p, free_voxel);
  for (long index : ends) {
#pragma omp atomic
    ++hits[index];
  }
  return static_cast<long>(ends.size() + outside.size());
}

// Log-odds of each voxel a ray reached: hits and misses summed, then
// clamped to OctoMap's bounds (the same counts in any order of photos).
scenes::FreeSpaceMap MapOfCounts(const VoxelBox& box, const std::vector<std::uint32_t>& hits,
                                 const std::vector<std::uint32_t>& misses, int min_free_photos) {
  scenes::FreeSpaceMap map(box.res);
  const float hit = scenes::FreeSpaceMap::HitLogOdds(), miss = scenes::FreeSpaceMap::MissLogOdds();
  for (int z = 0; z < box.dims.z(); ++z)
    for (int y = 0; y < box.dims.y(); ++y)
      for (int x = 0; x < box.dims.x(); ++x) {
        const long index = box.Index({x, y, z});
        if (hits[index] == 0 && misses[index] == 0) continue;
        const float log_odds = hits[index] * hit + misses[index] * miss;
        if (log_odds < 0 && misses[index] < static_cast<std::uint32_t>(min_free_photos)) continue;
        map.SetLogOdds(box.first + Eigen::Vector3i(x, y, z), log_odds);
      }
  map.FinishUpdates();
  return map;
}

}  // namespace

scenes::FreeSpaceMap BuildFreeSpaceMap(const std::vector<DepthView>& views,
                                       const Eigen::Vector3d& box_lo, const Eigen::Vector3d& box_hi,
                                       const FreeSpaceOptions& options, FreeSpaceSummary* summary) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const double res =
      options.resolution_m > 0 ? options.resolution_m : FreeSpaceResolution(box_lo, box_hi);
  FreeSpaceSummary s;
  s.resolution_m = res;
  s.box_lo = box_lo;
  s.box_hi = box_hi;
  // Rays are counted in a dense grid over the box, in parallel over photos.
  const VoxelBox box = MakeVoxelBox(box_lo, box_hi, res);
  const long total = static_cast<long>(box.dims.x()) * box.dims.y() * box.dims.z();
  std::vector<std::uint32_t> hits(total, 0), misses(total, 0);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  const int n = static_cast<int>(views.size());
  std::vector<long> rays_of(n, 0);
  std::vector<char> used(n, 0);
#pragma omp parallel num_threads(threads)
  {
    std::vector<std::int32_t> mark(total, -1);
#pragma omp for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) {
      const DepthView& view = views[i];
      const int w = view.camera.width, h = view.camera.height;
      if (w <= 0 || h <= 0 || static_cast<long>(view.depth.size()) != static_cast<long>(w) * h)
        continue;
      const int step = RayStep(view, res, options.endpoint_spacing_voxels);
      if (step == 0) continue;
      rays_of[i] = CastViewRays(view, i, step, box, options.free_beyond_box, mark, hits, misses);
      used[i] = 1;
    }
  }
  for (int i = 0; i < n; ++i) {
    s.rays += rays_of[i];
    s.views += used[i];
  }
  scenes::FreeSpaceMap map = MapOfCounts(box, hits, misses, options.min_free_photos);
  s.volumes = map.Volumes(box_lo, box_hi);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary) *summary = s;
  return map;
}

}  // namespace aeroscan::reconstruction
