// Regression guard on the shared Middlebury pairs: dense bad-2 (non-occluded,
// holes filled) stays below thresholds set about 25 % above the figures
// measured when the stereo core landed (cloth3 0.84, cones 2.74, teddy 4.45,
// tsukuba 2.48, venus 1.27).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "stereo/metrics.h"
#include "stereo/sgm.h"

namespace aeroscan::stereo {
namespace {

namespace fs = std::filesystem;

fs::path StereoData() {
  const char* env = std::getenv("AEROSCAN_DATA_DIR");
  return fs::path(env ? env : "../shared/data") / "stereo";
}

Image Load(const fs::path& p) {
  const cv::Mat m = cv::imread(p.string(), cv::IMREAD_COLOR);
  Image im;
  im.width = m.cols;
  im.height = m.rows;
  im.channels = 3;
  im.data8.assign(m.data, m.data + m.total() * 3);
  return im;
}

double DenseBad2(const std::string& name) {
  const fs::path dir = StereoData() / name;
  std::ifstream in(dir / "meta.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  const double scale = meta.at("disp_scale").get<double>();
  const cv::Mat g = cv::imread((dir / "disp0GT.png").string(), cv::IMREAD_UNCHANGED);
  FloatImage gt(g.cols, g.rows, NAN);
  for (int y = 0; y < g.rows; ++y) {
    for (int x = 0; x < g.cols; ++x) {
      const double v = g.depth() == CV_16U ? g.at<std::uint16_t>(y, x) : g.at<std::uint8_t>(y, x);
      if (v > 0) gt.at(x, y) = static_cast<float>(v / scale);
    }
  }
  std::vector<std::uint8_t> mask;
  if (fs::exists(dir / "mask0nocc.png")) {
    const cv::Mat m = cv::imread((dir / "mask0nocc.png").string(), cv::IMREAD_GRAYSCALE);
    for (std::size_t i = 0; i < m.total(); ++i) mask.push_back(m.data[i] == 255);
  }
  SgmOptions o;
  o.num_disparities = (meta.at("ndisp").get<int>() + 15) / 16 * 16;
  o.fill_holes = true;
  o.threads = 2;
  const SgmResult r = ComputeDisparity(Load(dir / "im0.png"), Load(dir / "im1.png"), o);
  return EvaluateDisparity(r.disparity, gt, mask).nonocc.bad_2;
}

class Middlebury : public ::testing::TestWithParam<std::pair<const char*, double>> {};

TEST_P(Middlebury, DenseBadTwoStaysBelowRegressionThreshold) {
  const auto [name, threshold] = GetParam();
  if (!fs::exists(StereoData() / name / "im0.png")) {
    GTEST_SKIP() << "shared data absent: " << (StereoData() / name).string()
                 << " (set AEROSCAN_DATA_DIR)";
  }
  const double bad2 = DenseBad2(name);
  std::printf("%s: dense bad-2 (non-occluded) %.2f %%\n", name, bad2);
  EXPECT_LT(bad2, threshold);
}

INSTANTIATE_TEST_SUITE_P(SharedPairs, Middlebury,
                         ::testing::Values(std::make_pair("tsukuba", 3.1),
                                           std::make_pair("venus", 1.6),
                                           std::make_pair("teddy", 5.6),
                                           std::make_pair("cones", 3.5),
                                           std::make_pair("cloth3", 1.1)),
                         [](const auto& info) { return std::string(info.param.first); });

}  // namespace
}  // namespace aeroscan::stereo
