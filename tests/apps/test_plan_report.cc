#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <string>
#include <tuple>

#include "apps/plan_report.h"
#include "planner/planner.h"
#include "scenes/mesh_io.h"
#include "tests/planner/planner_test_meshes.h"
#include "tests/test_support.h"

namespace aeroscan::apps {
namespace {

using planner::Planner;
using planner::PlannerOptions;
using planner::PlannerSummary;

PlannerOptions SmallOptions() {
  PlannerOptions o;
  o.budget_s = 240;
  o.ilp_time_limit_s = 5;
  o.ilp_max_nodes = 60;
  o.threads = 2;
  return o;
}

TEST(PlanReport, WritesCoverageBothPicturesAndTheSummary) {
  aeroscan::testing::TempDir dir;
  PlannerOptions o = SmallOptions();
  o.sample_count = 1000;
  o.candidate_count = 100;
  Planner planner(planner::testing::GroundWithBox(), o);
  PlannerSummary s;
  const scenes::FlightPlan plan = planner.PlanOptimized(&s);
  ASSERT_FALSE(plan.waypoints.empty());
  WritePlanReport(planner, plan, s, dir.File("report"));
  // The coverage mesh is the planner's mesh, coloured: some of it covered
  // (not the grey of surface without samples, nor all one colour).
  const scenes::Mesh coverage = scenes::ReadMesh(dir.File("report/coverage.ply"));
  EXPECT_EQ(coverage.vertices.size(), planner.mesh().vertices.size());
  EXPECT_EQ(coverage.triangles.size(), planner.mesh().triangles.size());
  ASSERT_EQ(coverage.vertex_colors.size(), coverage.vertices.size());
  std::set<std::tuple<int, int, int>> colours;
  for (const Eigen::Vector3f& c : coverage.vertex_colors) {
    colours.insert({static_cast<int>(255 * c.x()), static_cast<int>(255 * c.y()),
                    static_cast<int>(255 * c.z())});
  }
  EXPECT_GE(colours.size(), 3u);
  // Both pictures are at the report's size and show the tour: pixels in the
  // path's colour (BGR 0, 220, 255) over the rendered mesh.
  for (const char* f : {"top.png", "oblique.png"}) {
    const cv::Mat image = cv::imread((dir.path() / "report" / f).string(), cv::IMREAD_COLOR);
    ASSERT_EQ(image.cols, 1200) << f;
    ASSERT_EQ(image.rows, 900) << f;
    cv::Mat path;
    cv::inRange(image, cv::Scalar(0, 200, 235), cv::Scalar(30, 240, 255), path);
    EXPECT_GT(cv::countNonZero(path), 200) << f;
  }
  // The summary is the plan's: its photos, coverage and verdict.
  const std::string json = aeroscan::testing::ReadText(dir.File("report/summary.json"));
  EXPECT_NE(json.find("\"photo_count\": " + std::to_string(plan.CaptureCount())), std::string::npos)
      << json;
  EXPECT_NE(json.find("\"strategy\": \"optimized\""), std::string::npos) << json;
  EXPECT_NEAR(planner.Coverage(plan), s.coverage_m2, 1e-9);
  EXPECT_NE(json.find("\"safe\": true"), std::string::npos) << json;
}

}  // namespace
}  // namespace aeroscan::apps
