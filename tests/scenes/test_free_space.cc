#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "scenes/free_space.h"

namespace aeroscan::scenes {
namespace {

// A wall of endpoints at x = 20.25 (the centre of the voxels [20, 20.5)),
// seen from (0, 0, 10).
FreeSpaceMap WallScan() {
  FreeSpaceMap map(0.5);
  std::vector<Eigen::Vector3d> wall;
  for (double y = -2; y <= 2; y += 0.25)
    for (double z = 8; z <= 12; z += 0.25) wall.emplace_back(20.25, y, z);
  map.InsertScan(Eigen::Vector3d(0, 0, 10), wall, 100);
  return map;
}

TEST(FreeSpaceMap, ARayMarksFreeThenOccupiedAndLeavesTheRestUnknown) {
  const FreeSpaceMap map = WallScan();
  EXPECT_EQ(map.State({5, 0, 10}), SpaceState::kFree);
  EXPECT_EQ(map.State({19.75, 0, 10}), SpaceState::kFree);
  EXPECT_EQ(map.State({20.25, 0, 10}), SpaceState::kOccupied);
  EXPECT_EQ(map.State({22, 0, 10}), SpaceState::kUnknown);  // behind the wall
  EXPECT_EQ(map.State({5, 10, 10}), SpaceState::kUnknown);  // no ray went there
  EXPECT_EQ(map.State({5, 0, 20}), SpaceState::kUnknown);
}

TEST(FreeSpaceMap, VolumesAddUpToTheBox) {
  const FreeSpaceMap map = WallScan();
  const Eigen::Vector3d lo(-1, -3, 7), hi(22, 3, 13);
  const SpaceVolumes v = map.Volumes(lo, hi);
  EXPECT_GT(v.free_m3, 0);
  EXPECT_GT(v.occupied_m3, 0);
  EXPECT_GT(v.unknown_m3, v.free_m3);
  EXPECT_NEAR(v.free_m3 + v.occupied_m3 + v.unknown_m3, (hi - lo).prod(), 1e-6);
  // The wall's voxels: a 4.5 m x 4.5 m face (endpoints -2..2 fill the voxels -2..2.5), one voxel
  // thick.
  EXPECT_NEAR(v.occupied_m3, 4.5 * 4.5 * 0.5, 1.0);
}

TEST(FreeSpaceMap, WritesAndReadsBackTheSameMap) {
  const FreeSpaceMap map = WallScan();
  const std::string path =
      (std::filesystem::temp_directory_path() / "aeroscan_free_space_test.bt").string();
  map.Write(path);
  const FreeSpaceMap back = FreeSpaceMap::Read(path);
  EXPECT_DOUBLE_EQ(back.resolution(), 0.5);
  EXPECT_EQ(back.leaf_count(), map.leaf_count());
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(5, 0, 10), Eigen::Vector3d(20.25, 0, 10), Eigen::Vector3d(5, 10, 10)})
    EXPECT_EQ(back.State(p), map.State(p));
  std::filesystem::remove(path);
}

TEST(FreeSpaceMap, RefusesFilesThatAreNotMapsOrAreEmpty) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string garbage = (dir / "aeroscan_not_a_map.bt").string();
  std::ofstream(garbage) << "# not an octree\n1 2 3\n";
  try {
    FreeSpaceMap::Read(garbage);
    FAIL() << "a text file read as a map";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
  }
  const std::string empty = (dir / "aeroscan_empty_map.bt").string();
  FreeSpaceMap(0.5).Write(empty);
  try {
    FreeSpaceMap::Read(empty);
    FAIL() << "an empty map read";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
  }
  EXPECT_THROW(FreeSpaceMap::Read((dir / "aeroscan_no_such_map.bt").string()), BadInputError);
  std::filesystem::remove(garbage);
  std::filesystem::remove(empty);
}

}  // namespace
}  // namespace aeroscan::scenes
