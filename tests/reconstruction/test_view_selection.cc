#include <gtest/gtest.h>

#include "base/error.h"
#include "reconstruction/view_selection.h"

namespace aeroscan::reconstruction {
namespace {

// Cameras on a line 10 m from a wall of points, 1 m apart: the angle of a
// pair grows with its separation (about 5.7 degrees per metre).
SparseModel LineOfCameras(int count) {
  SparseModel model;
  model.cameras[1] = scenes::Camera::FromFov(100, 100, 1.0);
  for (int i = 0; i < count; ++i) {
    SparseImage image;
    image.image_id = i + 1;
    image.camera_id = 1;
    image.name = "img" + std::to_string(i);
    image.pose = scenes::PoseFromAttitude({{static_cast<double>(i), -10, 0}, 0, 0});
    model.images[image.image_id] = image;
  }
  for (int k = 0; k < 200; ++k) {
    SparsePoint p;
    p.xyz = {0.05 * (k % 20) + count / 2.0, 0, 0.1 * (k / 20)};
    for (int i = 0; i < count; ++i) p.track.emplace_back(i + 1, k);
    model.points[k] = p;
  }
  return model;
}

TEST(ViewSelection, PrefersPairsNearTheBestAngle) {
  ViewSelectionOptions options;
  options.best_angle_deg = 17;  // about 3 m apart
  options.max_sources = 2;
  const auto selections = SelectViews(LineOfCameras(9), options);
  ASSERT_EQ(selections.size(), 9u);
  const ViewSelection& middle = selections[4];
  EXPECT_EQ(middle.reference_id, 5);
  ASSERT_EQ(middle.sources.size(), 2u);
  // Cameras 3 m away on either side: ids 2 and 8.
  std::vector<int> ids = {middle.sources[0].image_id, middle.sources[1].image_id};
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<int>{2, 8}));
  EXPECT_NEAR(middle.sources[0].median_angle_deg, 17, 1.5);
}

TEST(ViewSelection, DropsPairsOutsideTheAngleRangeAndImagesWithTooFewSources) {
  ViewSelectionOptions options;
  options.min_angle_deg = 4;  // the neighbour 1 m away (5.7 deg) qualifies...
  options.max_angle_deg = 7;  // ...and nothing further
  options.best_angle_deg = 5;
  options.min_sources = 2;
  const auto selections = SelectViews(LineOfCameras(5), options);
  // The end cameras have one neighbour only.
  ASSERT_EQ(selections.size(), 3u);
  for (const auto& s : selections) {
    for (const auto& source : s.sources) EXPECT_EQ(std::abs(source.image_id - s.reference_id), 1);
  }
}

TEST(ViewSelection, NeedsSharedPoints) {
  ViewSelectionOptions options;
  options.min_shared_points = 500;
  EXPECT_TRUE(SelectViews(LineOfCameras(5), options).empty());
  options.min_shared_points = 0;
  EXPECT_THROW(SelectViews(LineOfCameras(5), options), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
