#include "reconstruction/levelled_alignment.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "base/error.h"

namespace aeroscan::reconstruction {
namespace {

// A flight at one height puts its centres on a plane: the smallest spread
// across the plane below this share of the largest one along it.
constexpr double kPlanarRatio = 0.05;

Eigen::Vector3d UpInModel(const SparseModel& model, std::string* from) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), view = Eigen::Vector3d::Zero();
  for (const auto& [id, image] : model.images) {
    mean += image.pose.Center() / model.images.size();
    view += image.pose.Forward();
  }
  Eigen::MatrixXd centred(3, model.images.size());
  int column = 0;
  for (const auto& [id, image] : model.images) centred.col(column++) = image.pose.Center() - mean;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeFullU);
  const Eigen::Vector3d spread = svd.singularValues();
  Eigen::Vector3d up;
  if (spread(2) < kPlanarRatio * spread(0)) {
    up = svd.matrixU().col(2);
    *from = "the plane of the camera centres";
  } else {
    up = -view.normalized();
    *from = "the cameras' mean viewing direction";
  }
  // The cameras are above what they photographed.
  std::vector<double> points;
  for (const auto& [id, p] : model.points) points.push_back((p.xyz - mean).dot(up));
  if (!points.empty()) {
    std::nth_element(points.begin(), points.begin() + points.size() / 2, points.end());
    if (points[points.size() / 2] > 0) up = -up;
  } else if (view.dot(up) > 0) {
    up = -up;
  }
  return up.normalized();
}

}  // namespace

LevelledAlignment AlignHorizontally(SparseModel& model,
                                    const std::map<std::string, Eigen::Vector3d>& references) {
  LevelledAlignment result;
  const Eigen::Vector3d up = UpInModel(model, &result.up_from);
  const Eigen::Matrix3d level =
      Eigen::Quaterniond::FromTwoVectors(up, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<Eigen::Vector2d> from, to;
  for (const auto& [id, image] : model.images) {
    const auto it = references.find(image.name);
    if (it == references.end()) continue;
    from.push_back((level * image.pose.Center()).head<2>());
    to.push_back(it->second.head<2>());
  }
  result.matched = static_cast<int>(from.size());
  if (from.size() < 3)
    throw Error(std::to_string(from.size()) +
                " registered photos have a GPS position; georegistration needs 3");
  // The least-squares similarity of the plane, as a complex factor: with
  // both sets centred, z = sum(conj(a) b) / sum(|a|^2) turns and scales.
  Eigen::Vector2d mean_from = Eigen::Vector2d::Zero(), mean_to = Eigen::Vector2d::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    mean_from += from[i] / from.size();
    mean_to += to[i] / to.size();
  }
  std::complex<double> numerator = 0;
  double denominator = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const std::complex<double> a(from[i].x() - mean_from.x(), from[i].y() - mean_from.y());
    const std::complex<double> b(to[i].x() - mean_to.x(), to[i].y() - mean_to.y());
    numerator += std::conj(a) * b;
    denominator += std::norm(a);
  }
  if (!(denominator > 0)) throw Error("the registered photos' centres coincide: nothing to align");
  const std::complex<double> z = numerator / denominator;
  const double scale = std::abs(z);
  const double angle = std::arg(z);
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  turn.topLeftCorner<2, 2>() << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Eigen::Matrix3d rotation = turn * level;
  const Eigen::Vector2d plane_shift = mean_to - scale * turn.topLeftCorner<2, 2>() * mean_from;
  Eigen::Vector3d shift(plane_shift.x(), plane_shift.y(), 0);
  // The ground at height 0: the densest 0.2 m layer of the lower half of
  // the points (the ground is the widest flat surface below the roofs; a
  // low percentile would sit on the noise beneath it).
  std::vector<double> heights;
  for (const auto& [id, p] : model.points) heights.push_back(scale * (rotation * p.xyz).z());
  if (!heights.empty()) {
    std::sort(heights.begin(), heights.end());
    heights.resize((heights.size() + 1) / 2);
    constexpr double kLayer = 0.2;
    size_t best = 0, best_count = 0;
    for (size_t i = 0, j = 0; i < heights.size(); ++i) {
      while (heights[j] < heights[i] - kLayer) ++j;
      if (i - j + 1 > best_count) {
        best_count = i - j + 1;
        best = i;
      }
    }
    // The layer's mean.
    double sum = 0;
    int n = 0;
    for (size_t k = 0; k <= best; ++k)
      if (heights[k] >= heights[best] - kLayer) {
        sum += heights[k];
        ++n;
      }
    shift.z() = -sum / n;
  }
  TransformSparseModel(model, scale, rotation, shift);
  double sum = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector2d moved = scale * turn.topLeftCorner<2, 2>() * from[i] + shift.head<2>();
    sum += (moved - to[i]).squaredNorm();
  }
  result.horizontal_rms_m = std::sqrt(sum / from.size());
  return result;
}

ResidualSplit SplitResiduals(const SparseModel& model,
                             const std::map<std::string, Eigen::Vector3d>& references) {
  ResidualSplit split;
  double horizontal = 0, vertical = 0;
  for (const auto& [id, image] : model.images) {
    const auto it = references.find(image.name);
    if (it == references.end()) continue;
    const Eigen::Vector3d d = image.pose.Center() - it->second;
    horizontal += d.head<2>().squaredNorm();
    vertical += d.z() * d.z();
    ++split.matched;
  }
  if (split.matched > 0) {
    split.horizontal_rms_m = std::sqrt(horizontal / split.matched);
    split.vertical_rms_m = std::sqrt(vertical / split.matched);
  }
  return split;
}

}  // namespace aeroscan::reconstruction
