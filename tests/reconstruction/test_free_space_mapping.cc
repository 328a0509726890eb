#include <gtest/gtest.h>

#include "reconstruction/free_space_mapping.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {
namespace {

// A photo from (0, 0, 10) looking north (+y) at a wall 30.2 m away,
// its depth exact; the upper half of the image is sky (no depth).
DepthView WallView() {
  DepthView view;
  view.camera = scenes::Camera::FromFov(160, 120, 60 * M_PI / 180);
  scenes::DroneAttitude attitude;
  attitude.center = Eigen::Vector3d(0, 0, 10);
  attitude.heading_rad = 0;
  attitude.pitch_rad = 0;
  view.pose = scenes::PoseFromAttitude(attitude);
  view.depth.assign(160 * 120, 0.0f);
  for (int v = 60; v < 120; ++v)
    for (int u = 0; u < 160; ++u) {
      // Along the camera z (north) every pixel meets the plane y = 30.2 at depth 30.2.
      view.depth[v * 160 + u] = 30.2f;
    }
  return view;
}

TEST(FreeSpaceMapping, DepthsCarveFreeSpaceUpToTheWallAndLeaveSkyAndBehindUnknown) {
  const DepthView view = WallView();
  FreeSpaceOptions options;
  options.resolution_m = 0.5;
  FreeSpaceSummary summary;
  const scenes::FreeSpaceMap map = BuildFreeSpaceMap(
      {view}, Eigen::Vector3d(-30, -2, 0), Eigen::Vector3d(30, 40, 20), options, &summary);
  EXPECT_EQ(summary.views, 1);
  EXPECT_GT(summary.rays, 100);
  EXPECT_EQ(map.State({0, 15, 8}),
            scenes::SpaceState::kFree);  // below the axis, in front of the wall
  EXPECT_EQ(map.State({0, 30.1, 5}), scenes::SpaceState::kOccupied);  // the wall
  EXPECT_EQ(map.State({0, 35, 5}), scenes::SpaceState::kUnknown);     // behind it
  EXPECT_EQ(map.State({0, 15, 14}),
            scenes::SpaceState::kUnknown);  // seen only as sky: no depth, no knowledge
  EXPECT_EQ(map.State({-25, 15, 5}), scenes::SpaceState::kUnknown);  // outside the field of view
  const auto& v = summary.volumes;
  EXPECT_NEAR(v.free_m3 + v.occupied_m3 + v.unknown_m3, 60.0 * 42 * 20, 1e-6);
  EXPECT_GT(v.free_m3, 1000);
}

TEST(FreeSpaceMapping, ResolutionFollowsTheSiteSize) {
  EXPECT_DOUBLE_EQ(FreeSpaceResolution({0, 0, 0}, {60, 40, 30}), 0.25);
  EXPECT_DOUBLE_EQ(FreeSpaceResolution({0, 0, 0}, {200, 100, 30}), 0.5);
  EXPECT_DOUBLE_EQ(FreeSpaceResolution({0, 0, 0}, {2000, 100, 30}), 1.0);
}

}  // namespace
}  // namespace aeroscan::reconstruction
