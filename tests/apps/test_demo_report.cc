// The demo report from small synthetic results: summary.json's figures, the
// pictures, the files the page is drawn from, and how a missing viewer bundle
// or a failed strategy is recorded. The page as a browser draws it is tested
// in test_report_browser.cc.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "apps/demo_report.h"
#include "base/error.h"
#include "tests/apps/cli_runner.h"
#include "tests/apps/demo_report_inputs.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;
using testing::ReadAll;
using testing::TempDir;
using testing::TinyReportInput;

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// Standard deviation of the picture's grey levels: 0 for a blank one.
double Spread(const std::string& png) {
  const cv::Mat img = cv::imread(png, cv::IMREAD_GRAYSCALE);
  if (img.empty()) return -1;
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  return stddev[0];
}

TEST(DemoReport, SummaryJsonNamesEveryFigurePlainly) {
  TempDir tmp;
  const apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  const auto j = nlohmann::json::parse(apps::DemoSummaryJson(input, true));
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["scene"], "tiny");
  EXPECT_EQ(j["command"], input.command);
  EXPECT_EQ(j["machine"], "2 cores, Debian 12");
  EXPECT_DOUBLE_EQ(j["headline_tau_m"].get<double>(), 0.1);
  EXPECT_EQ(j["winner_at_headline_tau"], "optimized");
  EXPECT_EQ(j["best_at_headline_tau"], nlohmann::json::array({"optimized"}));
  ASSERT_EQ(j["shared_timings"].size(), 3u);
  EXPECT_EQ(j["shared_timings"][1]["stage"], "coarse");
  EXPECT_DOUBLE_EQ(j["shared_timings"][1]["seconds"].get<double>(), 20.25);
  ASSERT_EQ(j["strategies"].size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const auto& s = j["strategies"][k];
    const auto& in = input.strategies[k];
    EXPECT_EQ(s["name"], in.name);
    EXPECT_EQ(s["status"], "ok");
    EXPECT_TRUE(s["failure"].is_null());
    EXPECT_DOUBLE_EQ(s["budget_s"].get<double>(), 300);
    EXPECT_DOUBLE_EQ(s["budget_used_s"].get<double>(), in.flight_time_s);
    EXPECT_EQ(s["photos"], in.photos);
    EXPECT_DOUBLE_EQ(s["coverage_m2"].get<double>(), in.coverage_m2);
    EXPECT_DOUBLE_EQ(s["coverage_fraction"].get<double>(), in.coverage_fraction);
    ASSERT_EQ(s["metrics"].size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_DOUBLE_EQ(s["metrics"][i]["tau_m"].get<double>(), in.taus[i]);
      EXPECT_DOUBLE_EQ(s["metrics"][i]["precision"].get<double>(), in.precision[i]);
      EXPECT_DOUBLE_EQ(s["metrics"][i]["recall"].get<double>(), in.recall[i]);
      EXPECT_DOUBLE_EQ(s["metrics"][i]["fscore"].get<double>(), in.fscore[i]);
    }
    ASSERT_EQ(s["timings"].size(), 3u);
    EXPECT_EQ(s["timings"][0]["stage"], "simulate");
    EXPECT_NEAR(s["total_seconds"].get<double>(), 10.0 + k + 60.5 + 2.25, 1e-9);
  }
  EXPECT_TRUE(j["viewer"]["available"].get<bool>());
}

TEST(DemoReport, WinnerIsTheBestFScoreAtTheNearestTau) {
  apps::StrategyResult a, b;
  a.name = "a";
  a.taus = {0.05, 0.2};
  a.fscore = {0.9, 0.5};
  b.name = "b";
  b.taus = {0.05, 0.2};
  b.fscore = {0.4, 0.8};
  EXPECT_EQ(apps::WinnerAt({a, b}, 0.05), "a");
  EXPECT_EQ(apps::WinnerAt({a, b}, 0.19), "b");
  a.failure = "simulate: out of disk";
  EXPECT_EQ(apps::WinnerAt({a, b}, 0.05), "b");
  b.failure = "reconstruct: no model";
  EXPECT_EQ(apps::WinnerAt({a, b}, 0.05), "");
  EXPECT_TRUE(apps::BestAt({a, b}, 0.05).empty());
  a.failure = b.failure = "";
  b.fscore[0] = 0.9;
  EXPECT_EQ(apps::WinnerAt({a, b}, 0.05), "");  // a tie names no winner
  EXPECT_EQ(apps::BestAt({a, b}, 0.05), (std::vector<std::string>{"a", "b"}));
}

TEST(DemoReport, DescribesTheMachineByCoresAndSystem) {
  const std::string machine = apps::DescribeMachine();
  EXPECT_TRUE(Contains(machine, " core")) << machine;
  EXPECT_FALSE(Contains(machine, "\"")) << machine;
}

TEST(DemoReport, TieIsSaidAsATie) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  input.strategies[1].fscore = input.strategies[0].fscore;
  const auto j = nlohmann::json::parse(apps::DemoSummaryJson(input, false));
  EXPECT_TRUE(j["winner_at_headline_tau"].is_null());
  EXPECT_EQ(j["best_at_headline_tau"], nlohmann::json::array({"optimized", "orbit"}));
  const fs::path out = tmp.path() / "report";
  EXPECT_EQ(apps::WriteDemoReport(input, out.string()).winner, "");
}

TEST(DemoReport, WritesPageTablesPicturesAndViewer) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  input.viewer_max_triangles = 300;  // forces decimation of the 812-triangle scene
  const fs::path out = tmp.path() / "report";
  const apps::DemoReportSummary summary = apps::WriteDemoReport(input, out.string());
  ASSERT_TRUE(fs::exists(apps::DemoReportInput::DefaultViewerBundlePath()))
      << "the viewer bundle is part of the build: run scripts/install_deps.sh and rebuild";
  EXPECT_TRUE(summary.viewer_available);
  EXPECT_EQ(summary.winner, "optimized");
  EXPECT_EQ(summary.index_html, (out / "index.html").string());
  for (const char* name : {"index.html", "summary.json", "report_data.js", "report_page.js",
                           "viewer_data.js", "report_viewer.js"}) {
    EXPECT_TRUE(fs::is_regular_file(out / name)) << name;
  }
  for (const std::string s : {"optimized", "orbit", "grid"}) {
    for (const std::string kind : {"_top.png", "_oblique.png", "_error.png"}) {
      EXPECT_GT(Spread((out / (s + kind)).string()), 5.0) << s + kind;
    }
  }
  EXPECT_GT(Spread((out / "optimized_coverage.png").string()), 5.0);
  EXPECT_FALSE(fs::exists(out / "orbit_coverage.png"));  // the baseline has no planner report
  // No temporaries are left behind.
  for (const auto& e : fs::directory_iterator(out)) {
    EXPECT_FALSE(Contains(e.path().filename().string(), "tmp")) << e.path();
  }
  EXPECT_EQ(ReadAll(out / "report_viewer.js"),
            ReadAll(apps::DemoReportInput::DefaultViewerBundlePath()));
  const std::string data = ReadAll(out / "viewer_data.js");
  EXPECT_TRUE(Contains(data, "window.AEROSCAN_VIEWER_DATA"));
  bool decimated = false;
  for (const auto& note : summary.notes) decimated |= Contains(note, "decimated from 812");
  EXPECT_TRUE(decimated);

  // Offline and file://-safe: no network, no ES modules; the page is drawn
  // from report_data.js, which holds summary.json as it was written.
  const std::string page = ReadAll(out / "index.html");
  for (const std::string& script : {page, ReadAll(out / "report_page.js")}) {
    EXPECT_FALSE(Contains(script, "http://"));
    EXPECT_FALSE(Contains(script, "https://"));
    EXPECT_FALSE(Contains(script, "type=\"module\""));
    EXPECT_FALSE(Contains(script, "fetch("));
  }
  EXPECT_TRUE(Contains(page, "<script src=\"report_data.js\"></script>"));
  EXPECT_TRUE(Contains(page, "<script src=\"report_page.js\"></script>"));
  const std::string report_data = ReadAll(out / "report_data.js");
  const std::string prefix = "window.AEROSCAN_REPORT = ";
  const size_t at = report_data.find(prefix);
  ASSERT_NE(at, std::string::npos) << report_data.substr(0, 200);
  const std::string summary_json = ReadAll(out / "summary.json");
  EXPECT_EQ(report_data.substr(at + prefix.size()),
            summary_json.substr(0, summary_json.size() - 1) + ";\n");
  // Every picture the page shows, and why one is missing, is in the summary.
  const auto j = nlohmann::json::parse(summary_json);
  const auto& optimized = j["strategies"][0];
  EXPECT_EQ(optimized["color"], "#e4572e");
  EXPECT_EQ(optimized["pictures"]["top"], "optimized_top.png");
  EXPECT_EQ(optimized["pictures"]["coverage"], "optimized_coverage.png");
  EXPECT_EQ(j["strategies"][2]["pictures"]["oblique"], "grid_oblique.png");
  EXPECT_EQ(j["strategies"][1]["pictures"]["error"], "orbit_error.png");
  EXPECT_TRUE(j["strategies"][1]["pictures"]["coverage"].is_null());
  EXPECT_TRUE(Contains(j["strategies"][1]["picture_notes"]["coverage"].get<std::string>(),
                       "No coverage map"));
  EXPECT_TRUE(j["viewer"]["note"].is_null());
}

TEST(DemoReport, MissingViewerBundleIsOneClearLine) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  input.viewer_bundle_path = (tmp.path() / "nowhere" / "report_viewer.js").string();
  const fs::path out = tmp.path() / "report";
  const apps::DemoReportSummary summary = apps::WriteDemoReport(input, out.string());
  EXPECT_FALSE(summary.viewer_available);
  EXPECT_FALSE(fs::exists(out / "report_viewer.js"));
  const std::string line =
      "3D viewer unavailable: the viewer bundle was not found at " + input.viewer_bundle_path;
  ASSERT_FALSE(summary.notes.empty());
  EXPECT_TRUE(Contains(summary.notes[0], line));
  const auto j = nlohmann::json::parse(ReadAll(out / "summary.json"));
  EXPECT_FALSE(j["viewer"]["available"].get<bool>());
  EXPECT_TRUE(Contains(j["viewer"]["note"].get<std::string>(), line));
  // The rest of the report is there all the same.
  EXPECT_GT(Spread((out / "optimized_top.png").string()), 5.0);
}

TEST(DemoReport, ViewerBundleFromTheEnvironmentWins) {
  const char* given = std::getenv("AEROSCAN_VIEWER_BUNDLE");
  const std::string saved = given ? given : "";
  ::unsetenv("AEROSCAN_VIEWER_BUNDLE");
  const std::string built = apps::DemoReportInput::DefaultViewerBundlePath();
  EXPECT_TRUE(Contains(built, "web/report_viewer.js")) << built;
  ::setenv("AEROSCAN_VIEWER_BUNDLE", "/elsewhere/report_viewer.js", 1);
  EXPECT_EQ(apps::DemoReportInput().viewer_bundle_path, "/elsewhere/report_viewer.js");
  ::unsetenv("AEROSCAN_VIEWER_BUNDLE");
  EXPECT_EQ(apps::DemoReportInput().viewer_bundle_path, built);
  if (given) ::setenv("AEROSCAN_VIEWER_BUNDLE", saved.c_str(), 1);
}

TEST(DemoReport, FailedStrategyIsShownWithItsReason) {
  TempDir tmp;
  const apps::DemoReportInput input = TinyReportInput(tmp.path() / "in", /*grid_fails=*/true);
  const fs::path out = tmp.path() / "report";
  const apps::DemoReportSummary summary = apps::WriteDemoReport(input, out.string());
  const std::string reason = "reconstruct: COLMAP registered 2 of 16 photos";
  const auto j = nlohmann::json::parse(ReadAll(out / "summary.json"));
  EXPECT_EQ(j["strategies"][2]["status"], "failed");
  EXPECT_EQ(j["strategies"][2]["failure"], reason);
  EXPECT_TRUE(j["strategies"][2]["metrics"].empty());
  EXPECT_TRUE(j["strategies"][2]["model"].is_null());
  EXPECT_EQ(j["winner_at_headline_tau"], "optimized");
  EXPECT_EQ(j["strategies"][2]["picture_notes"]["error"], "No reconstruction: " + reason);
  EXPECT_TRUE(j["strategies"][2]["pictures"]["error"].is_null());
  EXPECT_FALSE(fs::exists(out / "grid_error.png"));
  EXPECT_TRUE(fs::exists(out / "grid_top.png"));  // its plan was flown and is still drawn
  bool noted = false;
  for (const auto& note : summary.notes) noted |= note == "grid failed: " + reason;
  EXPECT_TRUE(noted);
}

TEST(DemoReport, RefusesMetricsThatDoNotLineUp) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  input.strategies[1].recall.pop_back();
  const std::string message = testing::ErrorMessage(
      [&] { apps::WriteDemoReport(input, (tmp.path() / "report").string()); });
  EXPECT_TRUE(Contains(message, "strategy \"orbit\"")) << message;
  EXPECT_FALSE(fs::exists(tmp.path() / "report"));
  input = TinyReportInput(tmp.path() / "in");
  input.strategies.clear();
  EXPECT_TRUE(Contains(testing::ErrorMessage([&] { apps::DemoSummaryJson(input, false); }),
                       "strategies is empty"));
}

TEST(DemoReport, LinksTheFilesUsersOpenInTheirOwnTools) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  input.strategies[0].outputs = {{"fused.las", "optimized/reconstruction/fused.las"},
                                 {"model.glb", "optimized/reconstruction/textured/model.glb"}};
  const fs::path out = tmp.path() / "report";
  apps::WriteDemoReport(input, out.string());
  const auto j = nlohmann::json::parse(ReadAll(out / "summary.json"));
  EXPECT_EQ(j["strategies"][0]["outputs"]["fused.las"], "optimized/reconstruction/fused.las");
  EXPECT_TRUE(j["strategies"][1]["outputs"].empty());
}

// demo --colmap-poses: each strategy's registration and F from COLMAP's poses
// sit beside its known-pose scores in summary.json, and a failure says why;
// without the flag neither appears.
TEST(DemoReport, ColmapPoseScoresAreShownBesideTheKnownPoseOnes) {
  TempDir tmp;
  apps::DemoReportInput input = TinyReportInput(tmp.path() / "in");
  EXPECT_FALSE(nlohmann::json::parse(apps::DemoSummaryJson(input, false))["strategies"][0].contains(
      "colmap_poses"));
  for (size_t k = 0; k < 2; ++k) {
    auto& c = input.strategies[k].colmap_poses;
    c.photos = input.strategies[k].photos;
    c.registered = c.photos - static_cast<int>(k);
    c.gps_rms_m = 0.05 + 0.01 * k;
    c.precision = {0.7, 0.8, 0.9};
    c.recall = {0.6, 0.7, 0.8 - 0.1 * k};
    c.fscore = {0.65, 0.75, 0.85 - 0.05 * k};
    c.seconds = 100;
  }
  input.strategies[2].colmap_poses.photos = 16;
  input.strategies[2].colmap_poses.failure = "sparse: COLMAP registered 2 of 16 photos";
  const fs::path out = tmp.path() / "report";
  apps::WriteDemoReport(input, out.string());
  const auto j = nlohmann::json::parse(ReadAll(out / "summary.json"));
  const auto& orbit = j["strategies"][1]["colmap_poses"];
  EXPECT_EQ(orbit["photos"], input.strategies[1].photos);
  EXPECT_EQ(orbit["registered"], input.strategies[1].photos - 1);
  EXPECT_NEAR(orbit["registered_fraction"].get<double>(),
              double(input.strategies[1].photos - 1) / input.strategies[1].photos, 1e-12);
  EXPECT_DOUBLE_EQ(orbit["camera_rms_to_gps_m"].get<double>(), 0.06);
  ASSERT_EQ(orbit["metrics"].size(), 3u);
  EXPECT_DOUBLE_EQ(orbit["metrics"][2]["tau_m"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(orbit["metrics"][2]["fscore"].get<double>(), 0.8);
  EXPECT_TRUE(orbit["failure"].is_null());
  const auto& grid = j["strategies"][2]["colmap_poses"];
  EXPECT_EQ(grid["failure"], "sparse: COLMAP registered 2 of 16 photos");
  EXPECT_TRUE(grid["metrics"].empty());
  // Scores that do not line up with the taus are refused.
  input.strategies[0].colmap_poses.recall.pop_back();
  EXPECT_TRUE(Contains(testing::ErrorMessage([&] { apps::DemoSummaryJson(input, false); }),
                       "colmap_poses"));
}

}  // namespace
}  // namespace aeroscan
