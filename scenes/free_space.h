// The first flight's knowledge of the air: an OctoMap occupancy octree in
// the world frame (ENU metres), where every depth a photo measured is a ray
// from its camera centre, free along the way and occupied at the end. Space
// no ray reached is unknown. The reconstruction writes it (`coarse` →
// OUT/free_space.bt, readable by OctoMap's octovis), the planner flies only
// through what it says is free.
//
// Sensor model: OctoMap's defaults (hit 0.7, miss 0.4, clamped to
// [0.12, 0.97]); a voxel is occupied above probability 0.5 and free below.
// Voxel faces lie on multiples of the resolution (OctoMap's key grid).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace aeroscan::scenes {

enum class SpaceState { kFree, kOccupied, kUnknown };
const char* SpaceStateName(SpaceState state);

struct SpaceVolumes {
  double free_m3 = 0, occupied_m3 = 0, unknown_m3 = 0;
};

class FreeSpaceMap {
 public:
  // `resolution_m` in (0, 10].
  explicit FreeSpaceMap(double resolution_m);
  FreeSpaceMap(FreeSpaceMap&&) noexcept;
  FreeSpaceMap& operator=(FreeSpaceMap&&) noexcept;
  ~FreeSpaceMap();

  // Reads an OctoMap .bt file. Throws BadInputError naming `path` when it
  // does not exist, does not parse, or holds no known voxel.
  static FreeSpaceMap Read(const std::string& path);
  // Writes OctoMap's binary format atomically.
  void Write(const std::string& path) const;

  double resolution() const;
  // One scan: a ray from `origin` to every endpoint. Endpoints further than
  // `max_range_m` (> 0) mark free space up to that range and nothing occupied.
  void InsertScan(const Eigen::Vector3d& origin, const std::vector<Eigen::Vector3d>& endpoints,
                  double max_range_m);
  // Sets one voxel's occupancy log-odds directly (clamped to the sensor
  // model's bounds); `index` is floor(coordinate / resolution). For
  // mappers that count hits and misses themselves; call FinishUpdates after.
  void SetLogOdds(const Eigen::Vector3i& index, float log_odds);
  // Brings inner nodes up to date after SetLogOdds, then prunes.
  void FinishUpdates();
  // Merges and prunes equal children (smaller file, same content).
  void Prune();

  // OctoMap's sensor model in log-odds: a hit, a miss, the clamping bounds.
  static float HitLogOdds();
  static float MissLogOdds();
  static float MinLogOdds();
  static float MaxLogOdds();

  SpaceState State(const Eigen::Vector3d& p) const;
  // The box of every known voxel; false when the map is empty.
  bool KnownBounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const;
  // Free, occupied and unknown volume inside the box [lo, hi].
  SpaceVolumes Volumes(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;
  // Every known leaf that meets the box: its lower corner, edge length and
  // state (a pruned leaf spans several voxels).
  void ForEachLeaf(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                   const std::function<void(const Eigen::Vector3d& corner, double size,
                                            SpaceState)>& visit) const;
  long leaf_count() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aeroscan::scenes
