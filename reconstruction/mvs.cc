#include "reconstruction/mvs.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <list>
#include <memory>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/rectification.h"
#include "scenes/colmap_model.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
// The coarsest resolution, relative to MvsOptions::scale, at which a pair
// deeper than the disparity search is matched; deeper still, its nearest
// part is cut off.
constexpr double kMinRangeScale = 0.25;
// Views matched at once at most: each worker holds its own SGM volume and
// photo cache.
constexpr int kMaxStereoWorkers = 4;

struct Photo {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

Photo ReadPhoto(const fs::path& path, const scenes::Camera& camera) {
  cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw BadInputError("cannot read photo " + path.string());
  if (bgr.cols != camera.width || bgr.rows != camera.height) {
    // COLMAP may have worked on downscaled photos: match the model's size.
    cv::resize(bgr, bgr, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_AREA);
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  Photo p;
  p.width = rgb.cols;
  p.height = rgb.rows;
  p.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return p;
}

// The last few photos read, decoded: a source view serves several
// reference views in a row, and decoding is a good part of a pair's time.
class PhotoCache {
 public:
  explicit PhotoCache(size_t capacity) : capacity_(capacity) {}
  const Photo& Get(const fs::path& path, const scenes::Camera& camera) {
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->first == path) {
        entries_.splice(entries_.begin(), entries_, it);  // most recent first
        return entries_.front().second;
      }
    }
    entries_.emplace_front(path, ReadPhoto(path, camera));
    if (entries_.size() > capacity_) entries_.pop_back();
    return entries_.front().second;
  }

 private:
  size_t capacity_;
  std::list<std::pair<fs::path, Photo>> entries_;
};

double Percentile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

// Normals in the camera frame from depth differences (zero where unknown).
std::vector<float> NormalsFromDepth(const scenes::Camera& camera, const std::vector<float>& depth) {
  const int w = camera.width, h = camera.height;
  const size_t pixels = static_cast<size_t>(w) * h;
  std::vector<float> normals(3 * pixels, 0.0f);
  auto point = [&](int x, int y) -> Eigen::Vector3d {
    return depth[static_cast<size_t>(y) * w + x] * camera.Unproject({x + 0.5, y + 0.5});
  };
#pragma omp parallel for schedule(static)
  for (int y = 1; y < h - 1; ++y) {
    for (int x = 1; x + 1 < w; ++x) {
      const float zl = depth[static_cast<size_t>(y) * w + x - 1],
                  zr = depth[static_cast<size_t>(y) * w + x + 1];
      const float zu = depth[static_cast<size_t>(y - 1) * w + x],
                  zd = depth[static_cast<size_t>(y + 1) * w + x];
      if (!std::isfinite(zl) || !std::isfinite(zr) || !std::isfinite(zu) || !std::isfinite(zd))
        continue;
      Eigen::Vector3d n =
          (point(x, y + 1) - point(x, y - 1)).cross(point(x + 1, y) - point(x - 1, y));
      if (n.norm() == 0) continue;
      n.normalize();
      if (n.z() > 0) n = -n;  // face the camera (which looks along +z)
      const size_t i = static_cast<size_t>(y) * w + x;
      normals[i] = static_cast<float>(n.x());
      normals[pixels + i] = static_cast<float>(n.y());
      normals[2 * pixels + i] = static_cast<float>(n.z());
    }
  }
  return normals;
}

stereo::Image ToStereoImage(const std::vector<std::uint8_t>& rgb, int width, int height) {
  stereo::Image image;
  image.width = width;
  image.height = height;
  image.channels = 3;
  image.bit_depth = 8;
  image.data8 = rgb;
  return image;
}

// Consistency across one reference's pairs: the median of the pairs'
// depths, kept where enough pairs agree with it (min_agreeing_pairs, or the
// one pair there is); the agreeing depths are averaged.
std::vector<float> AgreedDepth(const std::vector<std::vector<float>>& pair_depths,
                               const MvsOptions& options, long* valid) {
  const int needed =
      pair_depths.size() == 1 ? 1 : std::min<int>(options.min_agreeing_pairs, pair_depths.size());
  const size_t pixels = pair_depths.front().size();
  std::vector<float> depth(pixels, kNaN);
  *valid = 0;
  std::vector<float> values;
  values.reserve(pair_depths.size());
  for (size_t i = 0; i < pixels; ++i) {
    values.clear();
    for (const auto& d : pair_depths) {
      if (std::isfinite(d[i])) values.push_back(d[i]);
    }
    const int n = static_cast<int>(values.size());
    if (n < needed) continue;
    std::sort(values.begin(), values.end());
    const float median = values[n / 2];
    float sum = 0;
    int agree = 0;
    for (int k = 0; k < n; ++k) {
      if (std::abs(values[k] - median) <= options.pair_consistency * median) {
        sum += values[k];
        ++agree;
      }
    }
    if (agree < needed) continue;
    depth[i] = sum / agree;
    ++*valid;
  }
  return depth;
}

// SGM on rectified pairs, each as depth per pixel of its reference photo.
// One matcher for every pair (its options are set per pair): its volume is
// reused, not faulted in anew.
class PairMatcher {
 public:
  PairMatcher(const MvsOptions& options, const scenes::RayCaster* prior_caster, MvsSummary* summary)
      : options_(options), prior_caster_(prior_caster), summary_(summary), matcher_(options.sgm) {}

  // Disparities [d_lo, d_hi] of `pair` (from RectifyPairGeometry; its
  // maps are built here, once, with the offset), in its own pixels.
  std::vector<float> Depth(RectifiedPair pair, double d_lo, double d_hi, const Photo& ref_photo,
                           const scenes::Camera& ref_camera, const scenes::Pose& ref_pose,
                           const Photo& src_photo, const scenes::Camera& src_camera,
                           const scenes::Pose& src_pose) {
    stereo::SgmOptions sgm = options_.sgm;
    sgm.threads = options_.threads;
    // The right view is shifted by the nearest-scene disparity, so the
    // search starts at 0 and every left column can find its match.
    pair.disparity_offset = std::max(0, static_cast<int>(std::floor(d_lo)));
    const int offset = pair.disparity_offset;
    BuildRectificationMaps(&pair, ref_camera, ref_pose, src_camera, src_pose);
    sgm.min_disparity = 0;
    sgm.num_disparities = std::clamp(static_cast<int>(std::ceil(d_hi)) - offset + 1, 16,
                                     std::min(options_.max_disparities, pair.camera.width - 1));
    const int w = pair.camera.width, h = pair.camera.height;
    const auto left = RemapImage(ref_photo.rgb, ref_photo.width, ref_photo.height, 3,
                                 pair.left_map_x, pair.left_map_y, w, h);
    const auto right = RemapImage(src_photo.rgb, src_photo.width, src_photo.height, 3,
                                  pair.right_map_x, pair.right_map_y, w, h);
    matcher_.set_options(sgm);
    stereo::SgmResult result;
    if (prior_caster_) {
      double covered = 0;
      const stereo::DisparityGradientPrior prior =
          PriorFromMesh(*prior_caster_, pair, options_.threads, &covered);
      prior_coverage_sum_ += covered;
      ++prior_runs_;
      result = matcher_.Compute(ToStereoImage(left, w, h), ToStereoImage(right, w, h), prior);
    } else {
      result = matcher_.Compute(ToStereoImage(left, w, h), ToStereoImage(right, w, h));
    }
    summary_->sgm_seconds += result.stats.seconds;
    std::vector<float> disparity = result.disparity.data;
    for (size_t i = 0; i < disparity.size(); ++i) {
      if (!std::isfinite(pair.left_map_x[i])) disparity[i] = kNaN;  // outside the photo
    }
    return DisparityToOriginalDepth(pair, disparity, ref_camera, ref_pose);
  }

  // Mean share of rectified pixels the prior mesh covered, over SGM runs.
  double prior_coverage() const { return prior_runs_ ? prior_coverage_sum_ / prior_runs_ : 0; }

 private:
  const MvsOptions& options_;
  const scenes::RayCaster* prior_caster_;
  MvsSummary* summary_;
  stereo::SgmMatcher matcher_;
  double prior_coverage_sum_ = 0;
  long prior_runs_ = 0;
};

}  // namespace

void MvsOptions::Check() const {
  view_selection.Check();
  const OptionCheck check("MvsOptions");
  if (!(scale > 0 && scale <= 2)) check.Fail("scale", scale, "must be in (0, 2]");
  if (max_disparities < 16 || max_disparities > 512)
    check.Fail("max_disparities", max_disparities, "must be in [16, 512]");
  if (!(depth_margin >= 0 && depth_margin <= 1))
    check.Fail("depth_margin", depth_margin, "must be in [0, 1]");
  if (!(pair_consistency > 0 && pair_consistency <= 0.2))
    check.Fail("pair_consistency", pair_consistency, "must be in (0, 0.2]");
  if (min_agreeing_pairs < 1) check.Fail("min_agreeing_pairs", min_agreeing_pairs, "must be >= 1");
  try {
    sgm.Check();
  } catch (const std::invalid_argument& e) {
    throw BadInputError(std::string("MvsOptions::sgm: ") + e.what());
  }
}

stereo::DisparityGradientPrior PriorFromMesh(const scenes::RayCaster& caster,
                                             const RectifiedPair& pair, int threads,
                                             double* covered, float max_jump) {
  const scenes::Camera& cam = pair.camera;
  const int w = cam.width, h = cam.height;
  std::vector<scenes::Ray> rays(static_cast<size_t>(w) * h);
  const Eigen::Matrix3d to_world = pair.left_pose.R.transpose();
  const Eigen::Vector3f origin = pair.left_pose.Center().cast<float>();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      scenes::Ray& ray = rays[static_cast<size_t>(y) * w + x];
      ray.origin = origin;
      // Unit camera z, so a hit's t is the rectified depth.
      ray.direction = (to_world * cam.Unproject({x + 0.5, y + 0.5})).cast<float>();
    }
  }
  const std::vector<scenes::Hit> hits = caster.Intersect(rays, threads);
  std::vector<float> disparity(hits.size(), kNaN);
  long seen = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].hit() && hits[i].t > 0) {
      disparity[i] = static_cast<float>(cam.fx * pair.baseline_m / hits[i].t);
      ++seen;
    }
  }
  if (covered) *covered = hits.empty() ? 0 : static_cast<double>(seen) / hits.size();
  // Slope between two samples `gap` pixels apart, or NaN across a hole or
  // a jump (an occluding edge has no slope to follow).
  auto slope = [&](float a, float b, float gap) {
    if (!std::isfinite(a) || !std::isfinite(b) || std::abs(b - a) > max_jump * gap) return kNaN;
    return (b - a) / gap;
  };
  auto gradient = [&](float before, float here, float after) {
    const float central = slope(before, after, 2);
    if (std::isfinite(central)) return central;
    const float forward = slope(here, after, 1);
    if (std::isfinite(forward)) return forward;
    const float backward = slope(before, here, 1);
    return std::isfinite(backward) ? backward : 0.0f;
  };
  stereo::DisparityGradientPrior prior;
  prior.width = w;
  prior.height = h;
  prior.dx.assign(hits.size(), 0.0f);
  prior.dy.assign(hits.size(), 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (!std::isfinite(disparity[i])) continue;
      prior.dx[i] = gradient(x > 0 ? disparity[i - 1] : kNaN, disparity[i],
                             x + 1 < w ? disparity[i + 1] : kNaN);
      prior.dy[i] = gradient(y > 0 ? disparity[i - w] : kNaN, disparity[i],
                             y + 1 < h ? disparity[i + w] : kNaN);
    }
  }
  return prior;
}

namespace {

// One reference view's depth and normal maps from SGM against its sources,
// written into depth_dir and normal_dir; false when it has too few sparse
// points or matchable sources. Counts go to `summary`.
bool DepthMapOfView(const ViewSelection& selection, const SparseModel& model,
                    const fs::path& image_dir, const fs::path& depth_dir,
                    const fs::path& normal_dir, const MvsOptions& options, PairMatcher& matcher,
                    PhotoCache& photos, MvsSummary* summary, double* valid_fraction) {
  const SparseImage& ref = model.images.at(selection.reference_id);
  const scenes::Camera& ref_camera = model.cameras.at(ref.camera_id);
  // A copy: reading the sources may evict it from the cache.
  const Photo ref_photo = photos.Get(image_dir / ref.name, ref_camera);
  // The reference image's sparse points fix the depth range.
  std::vector<Eigen::Vector3d> sparse_points;
  for (std::int64_t id : ref.point3d_ids) {
    if (id < 0) continue;
    const auto it = model.points.find(id);
    if (it != model.points.end()) sparse_points.push_back(it->second.xyz);
  }
  if (sparse_points.size() < 10) return false;
  std::vector<std::vector<float>> pair_depths;
  for (const SourceView& source : selection.sources) {
    const SparseImage& src = model.images.at(source.image_id);
    const scenes::Camera& src_camera = model.cameras.at(src.camera_id);
    if (!CanRectify(ref.pose, src.pose)) continue;
    const Photo& src_photo = photos.Get(image_dir / src.name, src_camera);
    const RectifiedPair pair =
        RectifyPairGeometry(ref_camera, ref.pose, src_camera, src.pose, options.scale);
    std::vector<double> disparities;
    for (const auto& p : sparse_points) {
      const double z = pair.left_pose.ToCamera(p).z();
      if (z > 0) disparities.push_back(pair.camera.fx * pair.baseline_m / z);
    }
    if (disparities.size() < 10) continue;
    const double d_lo = Percentile(disparities, 0.02) * (1 - options.depth_margin);
    const double d_hi = Percentile(disparities, 0.98) * (1 + options.depth_margin);
    ++summary->pairs;
    const double needed = std::ceil(d_hi) - std::floor(d_lo) + 1;
    if (needed <= options.max_disparities) {
      pair_depths.push_back(matcher.Depth(pair, d_lo, d_hi, ref_photo, ref_camera, ref.pose,
                                          src_photo, src_camera, src.pose));
      continue;
    }
    // A scene deeper than the search (a roof a few metres under the
    // camera and the ground far beyond it) would lose its nearest part:
    // match such a pair at the resolution where its whole range fits.
    // (Matching it again at full resolution over the window that holds
    // most sparse points, where the two agree, moved F by at most 0.003 at
    // 3 x GSD on the default block run, at a second full SGM run for a
    // third of its pairs: not kept.)
    const double shrink = std::max(kMinRangeScale, (options.max_disparities - 2) / needed);
    const RectifiedPair coarse_pair =
        RectifyPairGeometry(ref_camera, ref.pose, src_camera, src.pose, options.scale * shrink);
    pair_depths.push_back(matcher.Depth(coarse_pair, d_lo * shrink, d_hi * shrink, ref_photo,
                                        ref_camera, ref.pose, src_photo, src_camera, src.pose));
    ++summary->reduced_pairs;
  }
  if (pair_depths.empty()) return false;
  long valid = 0;
  std::vector<float> depth = AgreedDepth(pair_depths, options, &valid);
  const std::vector<float> normals = NormalsFromDepth(ref_camera, depth);
  for (float& z : depth) {
    if (!std::isfinite(z)) z = 0;  // COLMAP's mark for "no depth"
  }
  scenes::WriteColmapDenseMap((depth_dir / (ref.name + ".geometric.bin")).string(),
                              ref_camera.width, ref_camera.height, 1, depth);
  scenes::WriteColmapDenseMap((normal_dir / (ref.name + ".geometric.bin")).string(),
                              ref_camera.width, ref_camera.height, 3, normals);
  *valid_fraction = static_cast<double>(valid) / depth.size();
  return true;
}

}  // namespace

MvsSummary ComputeDepthMaps(const SparseModel& model, const std::string& image_dir,
                            const std::string& dense_dir, const MvsOptions& options,
                            const ProgressCallback& progress, const scenes::Mesh* prior_mesh) {
  options.Check();
  std::unique_ptr<scenes::RayCaster> prior_caster;
  if (prior_mesh) prior_caster = std::make_unique<scenes::RayCaster>(*prior_mesh);
  const auto start = std::chrono::steady_clock::now();
  const fs::path depth_dir = fs::path(dense_dir) / "stereo" / "depth_maps";
  const fs::path normal_dir = fs::path(dense_dir) / "stereo" / "normal_maps";
  MakeDirectories(depth_dir.string());
  MakeDirectories(normal_dir.string());
  const std::vector<ViewSelection> selections = SelectViews(model, options.view_selection);
  MvsSummary summary;
  summary.skipped_images = static_cast<int>(model.images.size() - selections.size());
  // Views go to `workers` threads, each with its own SGM matcher (and
  // volume) and photo cache, the cores split among them: the parts of a
  // view that run on one core (remapping, the pairs' agreement, normals,
  // writing the maps) then overlap another view's SGM. Each map depends on
  // its view alone, so the maps are the same for any number of workers.
  const int cores = options.threads > 0 ? options.threads : omp_get_max_threads();
  const int workers =
      std::max(1, std::min({cores, kMaxStereoWorkers, static_cast<int>(selections.size())}));
  MvsOptions worker_options = options;
  worker_options.threads = std::max(1, cores / workers);
  std::atomic<size_t> next{0};
  std::mutex mutex;  // guards summary, valid_sum, done, progress and failure
  double valid_sum = 0, prior_coverage_sum = 0;
  int done = 0;
  std::exception_ptr failure;
  auto work = [&] {
    omp_set_num_threads(worker_options.threads);
    MvsSummary part;
    PairMatcher matcher(worker_options, prior_caster.get(), &part);
    PhotoCache photos(16);
    try {
      for (size_t k = next++; k < selections.size(); k = next++) {
        {
          const std::lock_guard<std::mutex> lock(mutex);
          if (failure) return;
        }
        double valid = 0;
        const bool made = DepthMapOfView(selections[k], model, image_dir, depth_dir, normal_dir,
                                         worker_options, matcher, photos, &part, &valid);
        const std::lock_guard<std::mutex> lock(mutex);
        if (!made) {
          ++summary.skipped_images;
          continue;
        }
        valid_sum += valid;
        ++summary.images;
        if (progress) progress("stereo", ++done, static_cast<long>(selections.size()));
      }
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      if (!failure) failure = std::current_exception();
    }
    const std::lock_guard<std::mutex> lock(mutex);
    summary.pairs += part.pairs;
    summary.reduced_pairs += part.reduced_pairs;
    summary.sgm_seconds += part.sgm_seconds;
    prior_coverage_sum += matcher.prior_coverage() * part.pairs;
  };
  // Every worker on a thread of its own: each sets its OpenMP thread count,
  // which would otherwise stay set on the caller for the stages after.
  std::vector<std::thread> threads;
  for (int w = 0; w < workers; ++w) threads.emplace_back(work);
  for (std::thread& t : threads) t.join();
  if (failure) std::rethrow_exception(failure);
  summary.workers = workers;
  summary.valid_fraction = summary.images ? valid_sum / summary.images : 0;
  summary.prior_coverage = summary.pairs ? prior_coverage_sum / summary.pairs : 0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace aeroscan::reconstruction
