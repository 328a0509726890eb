#include "stereo/forest.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::stereo {
namespace {

constexpr const char* kMagic = "aeroscan-sgm-forest";
constexpr int kVersion = 1;

// Floats as the bits of their IEEE representation, so that a file gives
// back exactly what was saved.
std::uint32_t Bits(float v) {
  std::uint32_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}
float FromBits(std::uint32_t b) {
  float v = 0;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

constexpr int kMaxSteps = 64;

const std::vector<std::pair<int, int>>& PathsOf(int k) {
  static const std::vector<std::pair<int, int>> p4 = ScanlinePathDirections(4),
                                                p8 = ScanlinePathDirections(8),
                                                p16 = ScanlinePathDirections(16);
  return k == 4 ? p4 : k == 8 ? p8 : p16;
}

}  // namespace

std::string DefaultForestPath() { return AEROSCAN_DEFAULT_FOREST; }

PixelProposals::PixelProposals(const ScanlineProposalRow& row, int x)
    : k_(row.num_paths),
      winners_(row.winners + static_cast<std::size_t>(x) * row.num_paths),
      costs_(row.costs + static_cast<std::size_t>(x) * row.cost_stride) {
  std::int16_t sorted[16];
  std::copy(winners_, winners_ + k_, sorted);
  std::nth_element(sorted, sorted + (k_ - 1) / 2, sorted + k_);
  median_ = sorted[(k_ - 1) / 2];
  for (int j = 0; j < k_; ++j) {
    float sum = 0;
    for (int i = 0; i < k_; ++i) sum += static_cast<float>(costs_[i * k_ + j]);
    sums_[j] = sum;
    least_ = j == 0 ? sum : std::min(least_, sum);
  }
  const std::vector<std::pair<int, int>>& paths = PathsOf(k_);
  for (int i = 0; i < k_; ++i) {
    const auto [rx, ry] = paths[i];
    int n = kMaxSteps;
    if (rx > 0) n = std::min(n, x / rx);
    if (rx < 0) n = std::min(n, (row.width - 1 - x) / -rx);
    if (ry > 0) n = std::min(n, row.y / ry);
    if (ry < 0) n = std::min(n, (row.height - 1 - row.y) / -ry);
    steps_[i] = static_cast<float>(n);
  }
}

void PixelProposals::Features(int lane, float* out) const {
  const int k = k_;
  int column = 0;  // a path that proposes `lane`
  while (column + 1 < k && winners_[column] != lane) ++column;
  int equal = 0, near = 0, lower = 0;
  for (int j = 0; j < k; ++j) {
    equal += winners_[j] == lane ? 1 : 0;
    near += std::abs(winners_[j] - lane) <= 1 ? 1 : 0;
    lower += sums_[j] < sums_[column] ? 1 : 0;
  }
  out[0] = static_cast<float>(equal);
  out[1] = static_cast<float>(near);
  out[2] = static_cast<float>(lane - median_);
  out[3] = sums_[column] - least_;
  out[4] = static_cast<float>(lower);
  for (int i = 0; i < k; ++i) {
    const float own = costs_[i * k + i];
    out[5 + i] = static_cast<float>(costs_[i * k + column]) - own;
    out[5 + k + i] = own;
    out[5 + 2 * k + i] = steps_[i];
  }
}

void ProposalFeatures(const ScanlineProposalRow& row, int x, int lane, float* out) {
  PixelProposals(row, x).Features(lane, out);
}

SgmForest::SgmForest(int num_paths, std::vector<Node> nodes, std::vector<std::int32_t> roots)
    : num_paths_(num_paths), nodes_(std::move(nodes)), roots_(std::move(roots)) {
  const int features = ForestFeatureCount(num_paths);
  for (const std::int32_t r : roots_) {
    if (r < 0 || r >= static_cast<std::int32_t>(nodes_.size())) {
      throw BadInputError("SGM forest: a tree's root " + std::to_string(r) + " is not a node");
    }
  }
  const auto n = static_cast<std::int32_t>(nodes_.size());
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    const Node& node = nodes_[i];
    const bool ok = node.feature < 0
                        ? node.left == 0 || node.left == 1
                        : node.feature < features && node.left > static_cast<std::int32_t>(i) &&
                              node.left < n && node.right > static_cast<std::int32_t>(i) &&
                              node.right < n;
    if (!ok) throw BadInputError("SGM forest: node " + std::to_string(i) + " is malformed");
  }
}

void SgmForest::Vote(const float* features, int* votes) const {
  const Node* nodes = nodes_.data();
  for (const std::int32_t root : roots_) {
    const Node* n = nodes + root;
    while (n->feature >= 0) n = nodes + (features[n->feature] <= n->threshold ? n->left : n->right);
    ++votes[n->left];
  }
}

float SgmForest::Probability(const float* features) const {
  int votes[2] = {0, 0};
  Vote(features, votes);
  return roots_.empty() ? 0.0f : static_cast<float>(votes[1]) / static_cast<float>(roots_.size());
}

void SgmForest::Save(const std::string& path) const {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << kMagic << " " << kVersion << "\n";
    out << "paths " << num_paths_ << " features " << kForestFeatureLayout << " "
        << ForestFeatureCount(num_paths_) << "\n";
    out << "trees " << roots_.size() << " nodes " << nodes_.size() << "\n";
    for (const std::int32_t r : roots_) out << r << "\n";
    for (const Node& n : nodes_) {
      out << n.feature << " " << Bits(n.threshold) << " " << n.left << " " << n.right << "\n";
    }
    out << "end\n";
  });
}

SgmForest SgmForest::Load(const std::string& path, int expected_paths) {
  std::ifstream in(path);
  if (!in)
    throw BadInputError(path +
                        ": cannot open the SGM forest file (train one with aeroscan stereo-train)");
  auto fail = [&](const std::string& what) -> SgmForest {
    throw BadInputError(path + ": " + what);
  };
  std::string magic, key, layout, key2;
  int version = 0, paths = 0, features = 0;
  if (!(in >> magic >> version) || magic != kMagic) return fail("not an aeroscan SGM forest file");
  if (version != kVersion) {
    return fail("SGM forest version " + std::to_string(version) + ", this aeroscan reads version " +
                std::to_string(kVersion) + ": train it again with aeroscan stereo-train");
  }
  if (!(in >> key >> paths >> key2 >> layout >> features) || key != "paths" || key2 != "features") {
    return fail("truncated or malformed header");
  }
  if (layout != kForestFeatureLayout || features != ForestFeatureCount(paths)) {
    return fail("feature layout " + layout + " (" + std::to_string(features) +
                " features), this aeroscan computes " + kForestFeatureLayout);
  }
  if (expected_paths > 0 && paths != expected_paths) {
    return fail("trained for " + std::to_string(paths) + " paths, the matcher runs " +
                std::to_string(expected_paths) + " (SgmOptions::num_paths)");
  }
  std::size_t trees = 0, count = 0;
  if (!(in >> key >> trees >> key2 >> count) || key != "trees" || key2 != "nodes" || trees == 0 ||
      count > (std::size_t{1} << 26)) {
    return fail("truncated or malformed header");
  }
  std::vector<std::int32_t> roots(trees);
  for (std::int32_t& r : roots) {
    if (!(in >> r)) return fail("truncated: fewer tree roots than the header says");
  }
  std::vector<Node> nodes(count);
  for (Node& n : nodes) {
    std::uint32_t bits = 0;
    if (!(in >> n.feature >> bits >> n.left >> n.right)) {
      return fail("truncated: fewer nodes than the header says");
    }
    n.threshold = FromBits(bits);
  }
  if (!(in >> key) || key != "end") return fail("truncated: no end line");
  try {
    return SgmForest(paths, std::move(nodes), std::move(roots));
  } catch (const BadInputError& e) {
    return fail(e.what());
  }
}

float FuseProposals(const ScanlineProposalRow& row, int x, const float* probability,
                    float* confidence, int* lane) {
  const int k = row.num_paths;
  const std::int16_t* win = row.winners + static_cast<std::size_t>(x) * k;
  int best = 0;
  for (int i = 1; i < k; ++i) {
    if (probability[i] > probability[best]) best = i;
  }
  double weight = 0, sum = 0;
  for (int j = 0; j < k; ++j) {
    if (std::abs(win[j] - win[best]) <= 1) {
      weight += probability[j];
      sum += static_cast<double>(probability[j]) * win[j];
    }
  }
  *lane = win[best];
  *confidence = probability[best];
  const double refined = weight > 0 ? sum / weight : win[best];
  return static_cast<float>(row.min_disparity + refined);
}

}  // namespace aeroscan::stereo
