// The demo report as a person sees it: opened from file:// in headless
// Chromium with no network, the page is drawn from the run's summary without
// errors, shows its tables, pictures and links, and its 3D viewer draws.
// WebGL without a GPU goes through SwiftShader (ANGLE's software Vulkan).
// Skips only when no Chromium is installed (scripts/install_deps.sh installs it).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "apps/demo_report.h"
#include "reconstruction/texturing.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "tests/apps/cli_runner.h"
#include "tests/apps/demo_report_inputs.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;
using testing::ReadAll;

// AEROSCAN_CHROMIUM, else the first of the usual names on PATH; "" if none.
std::string FindChromium() {
  if (const char* env = std::getenv("AEROSCAN_CHROMIUM")) return env;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    const std::string probe = std::string("command -v ") + name + " >/dev/null 2>&1";
    if (std::system(probe.c_str()) == 0) return name;
  }
  return "";
}

// The flags that give headless Chromium a working WebGL without a GPU, as root,
// with nothing reaching the network.
std::string ChromiumCommand(const std::string& chromium, const fs::path& profile) {
  return "timeout 120 " + chromium +
         " --headless --no-sandbox --disable-gpu --disable-background-networking"
         " --use-angle=swiftshader --enable-unsafe-swiftshader"
         " --no-first-run --no-default-browser-check --disable-extensions --mute-audio"
         " --user-data-dir='" +
         profile.string() +
         "'"
         " --enable-logging=stderr --v=0 --virtual-time-budget=15000";
}

// Console lines Chromium logs for the page (script errors, console.*),
// less the GL driver's performance notes that software rendering makes.
std::vector<std::string> PageConsoleLines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find(":CONSOLE") == std::string::npos) continue;
    if (line.find("GL Driver Message") != std::string::npos &&
        line.find("Performance") != std::string::npos)
      continue;
    lines.push_back(line);
  }
  return lines;
}

// A textured model of the tiny scene as reconstruct's preview.glb is: every
// face mapped into one checkered atlas page, stored as JPEG.
std::string WriteTinyTexturedModel(const fs::path& path) {
  reconstruction::TexturedMesh textured;
  textured.mesh = testing::BlockOnGround();
  textured.pages.push_back(cv::Mat(256, 256, CV_8UC3));
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      textured.pages[0].at<cv::Vec3b>(y, x) =
          ((x / 32 + y / 32) % 2) ? cv::Vec3b(40, 90, 200) : cv::Vec3b(230, 230, 230);
  for (size_t f = 0; f < textured.mesh.triangles.size(); ++f) {
    const float u = float(f % 16) * 16, v = float(f / 16 % 16) * 16;
    textured.corner_pixels.insert(textured.corner_pixels.end(), {{u, v}, {u + 15, v}, {u, v + 15}});
    textured.face_page.push_back(0);
  }
  reconstruction::WriteTexturedGlb(textured, path.string(), /*jpeg_quality=*/85);
  return path.string();
}

class ReportBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    if (chromium_.empty())
      GTEST_SKIP() << "no chromium on PATH (scripts/install_deps.sh installs Debian's chromium)";
    ASSERT_TRUE(fs::is_regular_file(apps::DemoReportInput::DefaultViewerBundlePath()))
        << "viewer bundle missing at " << apps::DemoReportInput::DefaultViewerBundlePath()
        << ": run scripts/install_deps.sh and rebuild";
  }
  std::string chromium_;
  testing::TempDir tmp_;
};

TEST_F(ReportBrowser, OpensOfflineWithoutErrorsAndTheViewerDraws) {
  apps::DemoReportInput input = testing::TinyReportInput(tmp_.path() / "in");
  input.strategies[0].outputs = {{"fused.las", "optimized/reconstruction/fused.las"},
                                 {"model.glb", "optimized/reconstruction/textured/model.glb"}};
  auto& c = input.strategies[1].colmap_poses;  // demo --colmap-poses
  c.photos = input.strategies[1].photos;
  c.registered = c.photos - 1;
  c.gps_rms_m = 0.06;
  c.precision = {0.7, 0.8, 0.9};
  c.recall = {0.6, 0.7, 0.7};
  c.fscore = {0.65, 0.75, 0.8};
  input.strategies[2].colmap_poses.photos = 16;
  input.strategies[2].colmap_poses.failure = "sparse: COLMAP registered 2 of 16 photos";
  input.strategies[0].viewer_model_path =
      WriteTinyTexturedModel(tmp_.path() / "in" / "preview.glb");
  const fs::path report = tmp_.path() / "report";
  ASSERT_TRUE(apps::WriteDemoReport(input, report.string()).viewer_available);
  // AEROSCAN_KEEP_REPORT=DIR keeps a copy of the report to look at.
  if (const char* keep = std::getenv("AEROSCAN_KEEP_REPORT")) {
    fs::remove_all(keep);
    fs::copy(report, keep, fs::copy_options::recursive);
  }
  const std::string url = "file://" + fs::absolute(report / "index.html").string();

  const fs::path dom = tmp_.path() / "dom.html", log = tmp_.path() / "chromium.log";
  const std::string dump = ChromiumCommand(chromium_, tmp_.path() / "profile") +
                           " --window-size=1280,900" + " --dump-dom '" + url + "' >'" +
                           dom.string() + "' 2>'" + log.string() + "'";
  ASSERT_EQ(std::system(dump.c_str()), 0) << ReadAll(log);
  std::string page = ReadAll(dom);
  if (page.find("data-models=") == std::string::npos) {
    // The textured models parse after the first frame; on a loaded machine
    // once seen to miss the virtual-time budget (the frame drawn, the models
    // not yet in). One more look, which must then have them.
    ASSERT_EQ(std::system(dump.c_str()), 0) << ReadAll(log);
    page = ReadAll(dom);
  }
  ASSERT_FALSE(page.empty()) << ReadAll(log);

  // The page's own record of script errors and failed loads (see index.html).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(page, m, std::regex("<html[^>]*data-errors=\"(\\d+)\"")))
      << page.substr(0, 400);
  EXPECT_EQ(m[1], "0") << std::regex_replace(
      page, std::regex("[\\s\\S]*<pre id=\"page-errors\">([^<]*)[\\s\\S]*"), "$1");
  EXPECT_TRUE(PageConsoleLines(ReadAll(log)).empty()) << PageConsoleLines(ReadAll(log))[0];

  // The page drawn from report_data.js: headline, tables, pictures, links.
  EXPECT_NE(page.find("<main id=\"report\" data-state=\"rendered\">"), std::string::npos);
  for (const std::string& text : std::vector<std::string>{
           "<title>aeroscan demo report: tiny</title>",
           "<b>optimized</b> has the best F-score",
           "budget used (s)",
           "photos",
           "coverage f (m²)",
           "precision @ τ = 0.05 m",
           "recall @ τ = 0.10 m",
           "F-score @ τ = 0.20 m",
           "reconstruct (s)",
           "first flight",
           "<img src=\"optimized_top.png\"",
           "<img src=\"grid_oblique.png\"",
           "<img src=\"optimized_coverage.png\"",
           "<img src=\"orbit_error.png\"",
           "No coverage map",
           "<a href=\"../optimized/reconstruction/fused.las\">fused.las</a>",
           "<a href=\"../optimized/reconstruction/textured/model.glb\">model.glb</a>",
           "COLMAP poses, EXIF GPS",
           std::to_string(c.registered) + " of " + std::to_string(c.photos) + ", 0.060 m RMS",
           "F-score @ τ = 0.20 m, COLMAP poses",
           "registered 2 of 16 photos"}) {
    EXPECT_NE(page.find(text), std::string::npos) << text;
  }

  // The viewer read its frame back and counted pixels off the background.
  ASSERT_TRUE(std::regex_search(page, m, std::regex("<p id=\"viewer-status\"([^>]*)>([^<]*)<")));
  const std::string attributes = m[1], status = m[2];
  EXPECT_NE(attributes.find("data-state=\"rendered\""), std::string::npos)
      << attributes << " " << status;
  ASSERT_TRUE(std::regex_search(attributes, m, std::regex("data-drawn-pixels=\"(\\d+)\"")))
      << status;
  const long drawn = std::stol(m[1]);
  EXPECT_GT(drawn, 30000) << status;  // of about 1200 × 600; the tiny scene fills about 15 %
  EXPECT_NE(status.find("3 tours"), std::string::npos) << status;

  // The optimized flight's textured model was parsed from its script, and
  // it and every strategy's error colours draw when chosen alone.
  EXPECT_NE(attributes.find("data-models=\"loaded\""), std::string::npos) << attributes;
  ASSERT_TRUE(std::regex_search(attributes, m, std::regex("data-surfaces=\"([^\"]*)\"")))
      << attributes;
  const std::string surfaces = m[1];
  for (const std::string& name : std::vector<std::string>{
           "true scene", "optimized model", "optimized errors", "orbit errors", "grid errors"}) {
    std::smatch n;
    ASSERT_TRUE(std::regex_search(surfaces, n, std::regex(name + ":(\\d+)")))
        << name << " in " << surfaces;
    EXPECT_GT(std::stol(n[1]), 10000) << name << " in " << surfaces;
  }
  EXPECT_EQ(surfaces.find("orbit model"), std::string::npos) << surfaces;

  // And a screenshot shows it: the canvas's place in the page, as the viewer
  // reported it, is not blank. The layout does not depend on window height.
  ASSERT_TRUE(
      std::regex_search(attributes, m, std::regex("data-rect=\"(\\d+),(\\d+),(\\d+),(\\d+)\"")))
      << attributes;
  const cv::Rect canvas(std::stoi(m[1]), std::stoi(m[2]), std::stoi(m[3]), std::stoi(m[4]));
  ASSERT_GT(canvas.area(), 100000) << attributes;
  const fs::path shot = tmp_.path() / "shot.png";
  const std::string screenshot =
      ChromiumCommand(chromium_, tmp_.path() / "profile") + " --window-size=1280," +
      std::to_string(canvas.y + canvas.height + 40) + " --hide-scrollbars --screenshot='" +
      shot.string() + "' '" + url + "' >/dev/null 2>>'" + log.string() + "'";
  ASSERT_EQ(std::system(screenshot.c_str()), 0) << ReadAll(log);
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  ASSERT_TRUE((canvas & cv::Rect(0, 0, img.cols, img.rows)) == canvas)
      << img.size() << " " << canvas;
  cv::Scalar mean, stddev;
  cv::meanStdDev(img(canvas), mean, stddev);
  EXPECT_GT(stddev[0], 8.0) << "the viewer in screenshot " << shot << " looks blank";
}

TEST_F(ReportBrowser, ReportWithoutBundleSaysSoAndStillRunsCleanly) {
  apps::DemoReportInput input = testing::TinyReportInput(tmp_.path() / "in", /*grid_fails=*/true);
  input.viewer_bundle_path.clear();
  const fs::path report = tmp_.path() / "report";
  ASSERT_FALSE(apps::WriteDemoReport(input, report.string()).viewer_available);
  const fs::path dom = tmp_.path() / "dom.html", log = tmp_.path() / "chromium.log";
  const std::string dump = ChromiumCommand(chromium_, tmp_.path() / "profile") +
                           " --dump-dom 'file://" + fs::absolute(report / "index.html").string() +
                           "' >'" + dom.string() + "' 2>'" + log.string() + "'";
  ASSERT_EQ(std::system(dump.c_str()), 0) << ReadAll(log);
  const std::string page = ReadAll(dom);
  EXPECT_NE(page.find("data-errors=\"0\""), std::string::npos);
  EXPECT_NE(
      page.find(
          "data-state=\"unavailable\">3D viewer unavailable: the viewer bundle was not built"),
      std::string::npos);
  EXPECT_EQ(page.find("report_viewer.js"), std::string::npos);
  // The failed strategy is shown with its reason wherever its figures would be.
  const std::string reason = "reconstruct: COLMAP registered 2 of 16 photos";
  for (const std::string& text :
       std::vector<std::string>{"Failed: " + reason, "No reconstruction: " + reason,
                                "grid <span class=\"failed\">failed</span>"}) {
    EXPECT_NE(page.find(text), std::string::npos) << text;
  }
}

// The block scene and plans made by the aeroscan command line, each with the
// planner's report, as the demo makes them.
TEST_F(ReportBrowser, ReportOfCliPlansOverTheBlockSceneRunsCleanly) {
  const fs::path in = tmp_.path() / "in";
  fs::create_directories(in);
  auto run = [&](const std::string& args) {
    const testing::CommandResult r = testing::RunAeroscan(args, in);
    ASSERT_EQ(r.exit_code, 0) << args << ": " << r.err;
  };
  run("scene --preset block -o scene.ply");
  const scenes::Mesh scene = scenes::ReadMesh((in / "scene.ply").string());
  apps::DemoReportInput input;
  input.scene_name = "block";
  input.command = "aeroscan demo --scene block";
  input.machine = "test";
  input.scene_mesh_path = (in / "scene.ply").string();
  input.coarse_mesh_path = input.scene_mesh_path;
  input.headline_tau = 0.05;
  input.viewer_max_triangles = 4000;  // the block's 7330 are decimated
  input.image_width = 480;
  for (const std::string name : {"optimized", "orbit", "grid"}) {
    run("plan --mesh scene.ply --strategy " + name +
        " --budget-s 400 --samples 3000 --candidates 300 --ilp-time 3 -o " + name +
        ".json --report " + name + "_report");
    const scenes::FlightPlan plan = scenes::ReadFlightPlan((in / (name + ".json")).string());
    apps::StrategyResult s;
    s.name = name;
    s.budget_s = 400;
    s.flight_time_s = plan.Duration();
    s.path_length_m = plan.PathLength();
    s.photos = plan.CaptureCount();
    s.taus = {0.05, 0.1};
    s.precision = {0.5, 0.7};
    s.recall = {0.4, 0.6};
    s.fscore = {0.44, 0.65};
    s.plan_path = (in / (name + ".json")).string();
    s.plan_report_dir = (in / (name + "_report")).string();
    s.error_ply = (in / (name + "_errors.ply")).string();
    scenes::WriteMesh(testing::ErrorPoints(scene, 30000, 0.1, 3), s.error_ply);
    input.strategies.push_back(s);
  }
  const fs::path report = tmp_.path() / "report";
  const apps::DemoReportSummary summary = apps::WriteDemoReport(input, report.string());
  ASSERT_TRUE(summary.viewer_available);
  for (const std::string name : {"optimized", "orbit", "grid"}) {
    EXPECT_TRUE(fs::exists(report / (name + "_coverage.png"))) << name;
  }
  if (const char* keep = std::getenv("AEROSCAN_KEEP_REPORT")) {
    fs::remove_all(keep);
    fs::copy(report, keep, fs::copy_options::recursive);
  }
  const fs::path dom = tmp_.path() / "dom.html", log = tmp_.path() / "chromium.log";
  const std::string dump = ChromiumCommand(chromium_, tmp_.path() / "profile") +
                           " --window-size=1280,900 --dump-dom 'file://" +
                           fs::absolute(report / "index.html").string() + "' >'" + dom.string() +
                           "' 2>'" + log.string() + "'";
  ASSERT_EQ(std::system(dump.c_str()), 0) << ReadAll(log);
  const std::string page = ReadAll(dom);
  EXPECT_NE(page.find("data-errors=\"0\""), std::string::npos) << page.substr(0, 400);
  EXPECT_TRUE(PageConsoleLines(ReadAll(log)).empty()) << PageConsoleLines(ReadAll(log))[0];
  // The three share one F-score, so the page says they tie.
  EXPECT_NE(page.find("<b>optimized</b>, <b>orbit</b> and <b>grid</b> tie for the best F-score"),
            std::string::npos);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(page, m, std::regex("data-drawn-pixels=\"(\\d+)\"")));
  EXPECT_GT(std::stol(m[1]), 30000);
}

}  // namespace
}  // namespace aeroscan
