#include "reconstruction/view_selection.h"

#include <algorithm>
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
}

std::vector<ViewSelection> SelectViews(const SparseModel& model,
                                       const ViewSelectionOptions& options) {
  options.Check();
  std::map<int, Eigen::Vector3d> centres;
  for (const auto& [id, image] : model.images) centres[id] = image.pose.Center();
  // Triangulation angles of every image pair over the points both observe.
  std::map<std::pair<int, int>, std::vector<double>> angles;
  for (const auto& [pid, point] : model.points) {
    std::vector<int> seen;
    for (const auto& [image_id, index] : point.track) {
      if (centres.count(image_id)) seen.push_back(image_id);
    }
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (size_t a = 0; a < seen.size(); ++a) {
      const Eigen::Vector3d ra = (centres[seen[a]] - point.xyz).normalized();
      for (size_t b = a + 1; b < seen.size(); ++b) {
        const Eigen::Vector3d rb = (centres[seen[b]] - point.xyz).normalized();
        const double angle =
            std::acos(std::clamp(ra.dot(rb), -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
        angles[{seen[a], seen[b]}].push_back(angle);
      }
    }
  }
  std::map<int, std::vector<SourceView>> candidates;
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
    candidates[pair.second].push_back(backward);
  }
  std::vector<ViewSelection> selections;
  for (auto& [id, list] : candidates) {
    if (static_cast<int>(list.size()) < options.min_sources) continue;
    std::sort(list.begin(), list.end(), [](const SourceView& a, const SourceView& b) {
      return a.score != b.score ? a.score > b.score : a.image_id < b.image_id;
    });
    if (static_cast<int>(list.size()) > options.max_sources) list.resize(options.max_sources);
    selections.push_back({id, list});
  }
  return selections;
}

std::vector<std::vector<int>> CovisibleViews(const SparseModel& model,
                                             const std::vector<std::string>& names,
                                             int min_shared_points, int max_neighbours) {
  if (max_neighbours < 1) throw BadInputError("CovisibleViews: max_neighbours must be >= 1");
  std::map<int, int> index;  // image id → index into names
  {
    std::map<std::string, int> by_name;
    for (size_t i = 0; i < names.size(); ++i) by_name[names[i]] = static_cast<int>(i);
    for (const auto& [id, image] : model.images) {
      const auto it = by_name.find(image.name);
      if (it != by_name.end()) index[id] = it->second;
    }
  }
  std::map<std::pair<int, int>, int> shared;
  for (const auto& [pid, point] : model.points) {
    std::vector<int> seen;
    for (const auto& [image_id, feature] : point.track) {
      const auto it = index.find(image_id);
      if (it != index.end()) seen.push_back(it->second);
    }
    std::sort(seen.begin(), seen.end());
    seen.erase(std::unique(seen.begin(), seen.end()), seen.end());
    for (size_t a = 0; a < seen.size(); ++a)
      for (size_t b = a + 1; b < seen.size(); ++b) ++shared[{seen[a], seen[b]}];
  }
  std::vector<std::vector<std::pair<int, int>>> ranked(names.size());  // (−shared, index)
  for (const auto& [pair, count] : shared) {
    if (count < min_shared_points) continue;
    ranked[pair.first].emplace_back(-count, pair.second);
    ranked[pair.second].emplace_back(-count, pair.first);
  }
  std::vector<std::vector<int>> neighbours(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    std::sort(ranked[i].begin(), ranked[i].end());
    for (size_t k = 0; k < ranked[i].size() && static_cast<int>(k) < max_neighbours; ++k)
      neighbours[i].push_back(ranked[i][k].second);
    // Fusion sums in view order; ascending keeps it independent of the ranking.
    std::sort(neighbours[i].begin(), neighbours[i].end());
  }
  return neighbours;
}

}  // namespace aeroscan::reconstruction
