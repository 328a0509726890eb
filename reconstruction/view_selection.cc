#include "reconstruction/view_selection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::reconstruction {

void ViewSelectionOptions::Check() const {
  const OptionCheck check("ViewSelectionOptions");
  if (min_sources < 1) check.Fail("min_sources", min_sources, "must be >= 1");
  if (max_sources < min_sources) check.Fail("max_sources", max_sources, "must be >= min_sources");
  if (min_shared_points < 1) check.Fail("min_shared_points", min_shared_points, "must be >= 1");
  if (!(min_angle_deg > 0 && min_angle_deg < 90))
    check.Fail("min_angle_deg", min_angle_deg, "must be in (0, 90)");
  if (!(max_angle_deg > min_angle_deg && max_angle_deg < 90))
    check.Fail("max_angle_deg", max_angle_deg, "must be in (min_angle_deg, 90)");
  if (!(best_angle_deg >= min_angle_deg && best_angle_deg <= max_angle_deg))
    check.Fail("best_angle_deg", best_angle_deg, "must lie within [min_angle_deg, max_angle_deg]");
  if (sources_per_region < 1) check.Fail("sources_per_region", sources_per_region, "must be >= 1");
}

namespace {

// The reference image is split into kRegions x kRegions regions; a source
// sees a region in proportion to the share of the reference's points there
// that it shares, in full from kSeenShare of them.
constexpr int kRegions = 4;
constexpr double kSeenShare = 0.5;

using RegionCounts = std::array<int, kRegions * kRegions>;

int RegionOf(const SparseModel& model, int image_id, int point2d_index) {
  const SparseImage& image = model.images.at(image_id);
  if (point2d_index < 0 || point2d_index >= static_cast<int>(image.points2d.size())) return 0;
  const scenes::Camera& camera = model.cameras.at(image.camera_id);
  const Eigen::Vector2d& xy = image.points2d[point2d_index];
  const int col = std::clamp(static_cast<int>(xy.x() * kRegions / camera.width), 0, kRegions - 1);
  const int row = std::clamp(static_cast<int>(xy.y() * kRegions / camera.height), 0, kRegions - 1);
  return row * kRegions + col;
}

// Greedy over a reference's candidates, best first: each next source is the
// one that adds most, weighted by its angle, to the regions fewer than
// `per_region` chosen sources see yet (capped coverage, so a source that
// sees what the others miss beats one more view of the same part); once
// every region is seen that often, the rest go by score.
std::vector<SourceView> ChooseSources(std::vector<SourceView> candidates,
                                      const std::vector<RegionCounts>& shared,
                                      const std::vector<double>& weights,
                                      const RegionCounts& reference, int per_region,
                                      int max_sources) {
  std::array<double, kRegions * kRegions> seen{};
  std::vector<char> taken(candidates.size(), 0);
  std::vector<SourceView> chosen;
  while (static_cast<int>(chosen.size()) < max_sources && chosen.size() < candidates.size()) {
    int best = -1;
    double best_gain = 0;
    for (size_t k = 0; k < candidates.size(); ++k) {
      if (taken[k]) continue;
      double gain = 0;
      for (size_t r = 0; r < seen.size(); ++r) {
        if (reference[r] == 0) continue;
        const double v = std::min(1.0, shared[k][r] / (kSeenShare * reference[r]));
        gain += std::min<double>(per_region, seen[r] + v) - std::min<double>(per_region, seen[r]);
      }
      gain *= weights[k];
      const bool better =
          best < 0 || gain > best_gain + 1e-12 ||
          (gain > best_gain - 1e-12 && candidates[k].score > candidates[best].score);
      if (better) {
        best = static_cast<int>(k);
        best_gain = gain;
      }
    }
    taken[best] = 1;
    for (size_t r = 0; r < seen.size(); ++r) {
      if (reference[r] > 0) seen[r] += std::min(1.0, shared[best][r] / (kSeenShare * reference[r]));
    }
    chosen.push_back(candidates[best]);
  }
  return chosen;
}

}  // namespace

std::vector<ViewSelection> SelectViews(const SparseModel& model,
                                       const ViewSelectionOptions& options) {
  options.Check();
  std::map<int, Eigen::Vector3d> centres;
  for (const auto& [id, image] : model.images) centres[id] = image.pose.Center();
  // Per image pair over the points both observe: the triangulation angles,
  // and in which regions of either image those points lie.
  std::map<std::pair<int, int>, std::vector<double>> angles;
  std::map<std::pair<int, int>, RegionCounts> regions;  // (reference, source)
  std::map<int, RegionCounts> own;                      // an image's triangulated points
  for (const auto& [pid, point] : model.points) {
    std::vector<std::pair<int, int>> seen;  // (image, region), one per image
    for (const auto& [image_id, index] : point.track) {
      if (centres.count(image_id)) seen.emplace_back(image_id, RegionOf(model, image_id, index));
    }
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end(),
                           [](const auto& x, const auto& y) { return x.first == y.first; }),
               seen.end());
    for (size_t a = 0; a < seen.size(); ++a) {
      ++own[seen[a].first][seen[a].second];
      const Eigen::Vector3d ra = (centres[seen[a].first] - point.xyz).normalized();
      for (size_t b = a + 1; b < seen.size(); ++b) {
        const Eigen::Vector3d rb = (centres[seen[b].first] - point.xyz).normalized();
        const double angle =
            std::acos(std::clamp(ra.dot(rb), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
        angles[{seen[a].first, seen[b].first}].push_back(angle);
        ++regions[{seen[a].first, seen[b].first}][seen[a].second];
        ++regions[{seen[b].first, seen[a].first}][seen[b].second];
      }
    }
  }
  std::map<int, std::vector<SourceView>> candidates;
  std::map<int, std::vector<double>> weights;
  for (auto& [pair, list] : angles) {
    if (static_cast<int>(list.size()) < options.min_shared_points) continue;
    std::nth_element(list.begin(), list.begin() + static_cast<long>(list.size() / 2), list.end());
    const double median = list[list.size() / 2];
    if (median < options.min_angle_deg || median > options.max_angle_deg) continue;
    // Shared points, weighted down away from the best angle (a Gaussian of
    // a third of the admissible range), so a wide, well-seen baseline wins.
    const double sigma = (options.max_angle_deg - options.min_angle_deg) / 3;
    const double weight = std::exp(-0.5 * std::pow((median - options.best_angle_deg) / sigma, 2));
    const SourceView forward{pair.second, static_cast<int>(list.size()), median,
                             list.size() * weight};
    const SourceView backward{pair.first, static_cast<int>(list.size()), median,
                              list.size() * weight};
    candidates[pair.first].push_back(forward);
    weights[pair.first].push_back(weight);
    candidates[pair.second].push_back(backward);
    weights[pair.second].push_back(weight);
  }
  std::vector<ViewSelection> selections;
  for (auto& [id, list] : candidates) {
    if (static_cast<int>(list.size()) < options.min_sources) continue;
    std::vector<RegionCounts> shared;
    for (const SourceView& source : list) shared.push_back(regions[{id, source.image_id}]);
    selections.push_back({id, ChooseSources(list, shared, weights[id], own[id],
                                            options.sources_per_region, options.max_sources)});
  }
  return selections;
}

}  // namespace aeroscan::reconstruction
