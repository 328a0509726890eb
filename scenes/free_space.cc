#include "scenes/free_space.h"

#include <fcntl.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::scenes {

const char* SpaceStateName(SpaceState state) {
  switch (state) {
    case SpaceState::kFree:
      return "free";
    case SpaceState::kOccupied:
      return "occupied";
    case SpaceState::kUnknown:
      return "unknown";
  }
  return "?";
}

namespace {

// OctoMap's reader and writer report progress on stdout and stderr (its
// debug output, partly through C stdio); users' logs should hold only what
// aeroscan says, so both descriptors point at /dev/null meanwhile.
class QuietStreams {
 public:
  QuietStreams() {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null < 0) return;
    saved_out_ = ::dup(1);
    saved_err_ = ::dup(2);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::close(null);
  }
  ~QuietStreams() {
    std::cout.flush();
    std::cerr.flush();
    std::fflush(stdout);
    std::fflush(stderr);
    if (saved_out_ >= 0) {
      ::dup2(saved_out_, 1);
      ::close(saved_out_);
    }
    if (saved_err_ >= 0) {
      ::dup2(saved_err_, 2);
      ::close(saved_err_);
    }
  }
  QuietStreams(const QuietStreams&) = delete;
  QuietStreams& operator=(const QuietStreams&) = delete;

 private:
  int saved_out_ = -1, saved_err_ = -1;
};

}  // namespace

struct FreeSpaceMap::Impl {
  explicit Impl(double resolution) : tree(resolution) {}
  octomap::OcTree tree;
};

FreeSpaceMap::FreeSpaceMap(double resolution_m) {
  if (!(resolution_m > 0 && resolution_m <= 10))
    throw BadInputError("free-space map resolution " + std::to_string(resolution_m) +
                        " m: use (0, 10] m");
  impl_ = std::make_unique<Impl>(resolution_m);
}
FreeSpaceMap::FreeSpaceMap(FreeSpaceMap&&) noexcept = default;
FreeSpaceMap& FreeSpaceMap::operator=(FreeSpaceMap&&) noexcept = default;
FreeSpaceMap::~FreeSpaceMap() = default;

double FreeSpaceMap::resolution() const { return impl_->tree.getResolution(); }

FreeSpaceMap FreeSpaceMap::Read(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw BadInputError(path +
                        ": no such free-space map (an OctoMap .bt file, as `coarse` writes)");
  std::ifstream in(path, std::ios::binary);
  // OctoMap's reader prints to stderr and returns false on a bad header;
  // a truncated body is caught by the stream state.
  octomap::OcTree probe(0.1);
  bool parsed = false;
  {
    QuietStreams quiet;
    parsed = in && probe.readBinary(in);
  }
  if (!parsed)
    throw BadInputError(path +
                        ": not an OctoMap binary (.bt) file; write one with `aeroscan coarse`");
  if (probe.size() == 0 || probe.getNumLeafNodes() == 0)
    throw BadInputError(
        path + ": the free-space map is empty (no voxel known); rebuild it from the first flight");
  FreeSpaceMap map(probe.getResolution());
  map.impl_->tree.swapContent(probe);
  map.impl_->tree.setResolution(probe.getResolution());
  return map;
}

void FreeSpaceMap::Write(const std::string& path) const {
  WriteFileAtomically(path, [&](std::ostream& out) {
    bool written = false;
    {
      QuietStreams quiet;
      written = impl_->tree.writeBinaryConst(out);
    }
    if (!written) throw IoError("cannot write the free-space map " + path);
  });
}

void FreeSpaceMap::InsertScan(const Eigen::Vector3d& origin,
                              const std::vector<Eigen::Vector3d>& endpoints, double max_range_m) {
  octomap::Pointcloud cloud;
  cloud.reserve(endpoints.size());
  for (const Eigen::Vector3d& p : endpoints)
    if (p.allFinite())
      cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                      static_cast<float>(p.z()));
  // discretize: endpoints in one voxel cast one ray (a dense depth map has
  // many per voxel), as OctoMap recommends for dense scans.
  impl_->tree.insertPointCloud(cloud, octomap::point3d(origin.x(), origin.y(), origin.z()),
                               max_range_m,
                               /*lazy_eval=*/false, /*discretize=*/true);
}

void FreeSpaceMap::Prune() { impl_->tree.prune(); }

void FreeSpaceMap::SetLogOdds(const Eigen::Vector3i& index, float log_odds) {
  const octomap::OcTreeKey key(static_cast<octomap::key_type>(index.x() + 32768),
                               static_cast<octomap::key_type>(index.y() + 32768),
                               static_cast<octomap::key_type>(index.z() + 32768));
  impl_->tree.setNodeValue(key, std::clamp(log_odds, MinLogOdds(), MaxLogOdds()),
                           /*lazy_eval=*/true);
}

void FreeSpaceMap::FinishUpdates() {
  impl_->tree.updateInnerOccupancy();
  impl_->tree.prune();
}

// OctoMap's defaults, the values its own scan insertion uses.
float FreeSpaceMap::HitLogOdds() { return octomap::logodds(0.7); }
float FreeSpaceMap::MissLogOdds() { return octomap::logodds(0.4); }
float FreeSpaceMap::MinLogOdds() { return octomap::logodds(0.1192); }
float FreeSpaceMap::MaxLogOdds() { return octomap::logodds(0.971); }

SpaceState FreeSpaceMap::State(const Eigen::Vector3d& p) const {
  const octomap::OcTreeNode* node = impl_->tree.search(p.x(), p.y(), p.z());
  if (!node) return SpaceState::kUnknown;
  return impl_->tree.isNodeOccupied(node) ? SpaceState::kOccupied : SpaceState::kFree;
}

bool FreeSpaceMap::KnownBounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const {
  if (impl_->tree.size() == 0) return false;
  double x0, y0, z0, x1, y1, z1;
  impl_->tree.getMetricMin(x0, y0, z0);
  impl_->tree.getMetricMax(x1, y1, z1);
  *lo = Eigen::Vector3d(x0, y0, z0);
  *hi = Eigen::Vector3d(x1, y1, z1);
  return true;
}

void FreeSpaceMap::ForEachLeaf(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                               const std::function<void(const Eigen::Vector3d& corner, double size,
                                                        SpaceState)>& visit) const {
  const octomap::OcTree& tree = impl_->tree;
  if (tree.size() == 0) return;
  // OctoMap's key space covers ±32768 voxels; clamp the box into it.
  const double reach = 32767.0 * tree.getResolution();
  auto clamp = [&](double v) { return std::clamp(v, -reach, reach); };
  const octomap::point3d a(clamp(lo.x()), clamp(lo.y()), clamp(lo.z()));
  const octomap::point3d b(clamp(hi.x()), clamp(hi.y()), clamp(hi.z()));
  for (auto it = tree.begin_leafs_bbx(a, b), end = tree.end_leafs_bbx(); it != end; ++it) {
    const double size = it.getSize();
    const Eigen::Vector3d corner(it.getX() - size / 2, it.getY() - size / 2, it.getZ() - size / 2);
    visit(corner, size, tree.isNodeOccupied(*it) ? SpaceState::kOccupied : SpaceState::kFree);
  }
}

SpaceVolumes FreeSpaceMap::Volumes(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  SpaceVolumes v;
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(0.0);
  const double box = extent.prod();
  ForEachLeaf(lo, hi, [&](const Eigen::Vector3d& corner, double size, SpaceState state) {
    // Only the part of a leaf inside the box counts.
    const Eigen::Vector3d a = corner.cwiseMax(lo);
    const Eigen::Vector3d b = (corner + Eigen::Vector3d::Constant(size)).cwiseMin(hi);
    const double inside = (b - a).cwiseMax(0.0).prod();
    (state == SpaceState::kOccupied ? v.occupied_m3 : v.free_m3) += inside;
  });
  v.unknown_m3 = std::max(0.0, box - v.free_m3 - v.occupied_m3);
  return v;
}

long FreeSpaceMap::leaf_count() const { return static_cast<long>(impl_->tree.getNumLeafNodes()); }

}  // namespace aeroscan::scenes
