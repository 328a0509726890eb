#include "reconstruction/internal/distance_queries.h"

#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Simple_cartesian.h>
#include <omp.h>

#include <boost/iterator/counting_iterator.hpp>
#include <cmath>
#include <string>

#include "base/error.h"

namespace aeroscan::reconstruction {
namespace {

// Distances only, no constructions that need exactness: the plain double
// kernel is the fast and sufficient choice.
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
// The k-d tree stores indices into a point array, so a search returns the
// nearest point's index as well as its distance.
struct IndexedPointMap {
  using key_type = std::size_t;
  using value_type = Point;
  using reference = const Point&;
  using category = boost::lvalue_property_map_tag;
  const std::vector<Point>* points = nullptr;
  friend reference get(const IndexedPointMap& map, key_type i) { return (*map.points)[i]; }
};
using SearchTraits =
    CGAL::Search_traits_adapter<std::size_t, IndexedPointMap, CGAL::Search_traits_3<Kernel>>;
using Search = CGAL::Orthogonal_k_neighbor_search<SearchTraits>;

Point ToCgal(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }

int Threads(int threads) { return threads > 0 ? threads : omp_get_max_threads(); }

}  // namespace

struct PointSetDistance::Impl {
  std::vector<Point> points;
  IndexedPointMap map;
  std::unique_ptr<Search::Tree> tree;

  // Nearest point of q: (index, squared distance).
  std::pair<std::size_t, double> Nearest(const Eigen::Vector3d& q) const {
    const Search::Distance distance(map);
    const Search search(*tree, ToCgal(q), 1, 0, true, distance);
    return {search.begin()->first, search.begin()->second};
  }
};

PointSetDistance::PointSetDistance(const std::vector<Eigen::Vector3d>& points)
    : impl_(std::make_unique<Impl>()) {
  if (points.empty()) throw BadInputError("distance to a point set needs points; got none");
  impl_->points.reserve(points.size());
  for (const auto& p : points) impl_->points.push_back(ToCgal(p));
  impl_->map.points = &impl_->points;
  impl_->tree = std::make_unique<Search::Tree>(boost::counting_iterator<std::size_t>(0),
                                               boost::counting_iterator<std::size_t>(points.size()),
                                               Search::Tree::Splitter(), SearchTraits(impl_->map));
  impl_->tree->build();  // build once here; queries from threads only read it
}

PointSetDistance::~PointSetDistance() = default;

std::vector<double> PointSetDistance::Distances(const std::vector<Eigen::Vector3d>& queries,
                                                int threads) const {
  std::vector<double> out(queries.size());
  const long n = static_cast<long>(queries.size());
#pragma omp parallel for schedule(dynamic, 1024) num_threads(Threads(threads))
  for (long i = 0; i < n; ++i) out[i] = std::sqrt(impl_->Nearest(queries[i]).second);
  return out;
}

std::vector<int> PointSetDistance::NearestIndices(const std::vector<Eigen::Vector3d>& queries,
                                                  int threads) const {
  std::vector<int> out(queries.size());
  const long n = static_cast<long>(queries.size());
#pragma omp parallel for schedule(dynamic, 1024) num_threads(Threads(threads))
  for (long i = 0; i < n; ++i) out[i] = static_cast<int>(impl_->Nearest(queries[i]).first);
  return out;
}

std::vector<double> PointSetDistance::KthDistances(const std::vector<Eigen::Vector3d>& queries,
                                                   int k, int threads) const {
  if (k < 1) throw BadInputError("KthDistances: k = " + std::to_string(k) + ", must be >= 1");
  std::vector<double> out(queries.size());
  const long n = static_cast<long>(queries.size());
#pragma omp parallel for schedule(dynamic, 256) num_threads(Threads(threads))
  for (long i = 0; i < n; ++i) {
    const Search::Distance distance(impl_->map);
    const Search search(*impl_->tree, ToCgal(queries[i]), static_cast<unsigned>(k), 0, true,
                        distance);
    double last = 0;
    for (auto it = search.begin(); it != search.end(); ++it) last = it->second;
    out[i] = std::sqrt(last);
  }
  return out;
}

}  // namespace aeroscan::reconstruction
