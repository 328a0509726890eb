// Regression guard on the shared Middlebury pairs, dense (holes filled) and
// non-occluded.
// - The fast default: bad-2 below thresholds set about 25 % above the
//   figures measured when the stereo core landed (cloth3 0.84, cones 2.74,
//   teddy 4.45, tsukuba 2.48, venus 1.27).
// - SgmOptions::Accurate(): bad-1 and bad-2 below thresholds about 10 %
//   above the figures measured with its slant hypotheses (bad-1 / bad-2:
//   tsukuba 2.95 / 1.85, venus 0.88 / 0.39, teddy 4.82 / 2.68, cones
//   2.74 / 2.13, cloth3 1.88 / 0.83). Every bad-1 threshold is also below
//   the published SGM figure (Hirschmüller 2008: tsukuba 3.26, venus 1.00,
//   teddy 6.02, cones 3.06), which the preset must keep beating. The output
//   does not depend on threads or ISA.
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

struct DenseErrors {
  double bad_1 = 0, bad_2 = 0;
};

DenseErrors Evaluate(const std::string& name, SgmOptions o) {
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
  o.num_disparities = (meta.at("ndisp").get<int>() + 15) / 16 * 16;
  o.fill_holes = true;
  o.threads = 2;
  const SgmResult r = ComputeDisparity(Load(dir / "im0.png"), Load(dir / "im1.png"), o);
  const auto ev = EvaluateDisparity(r.disparity, gt, mask).nonocc;
  return {ev.bad_1, ev.bad_2};
}

bool HaveData(const std::string& name) { return fs::exists(StereoData() / name / "im0.png"); }

class Middlebury : public ::testing::TestWithParam<std::pair<const char*, double>> {};

TEST_P(Middlebury, DenseBadTwoStaysBelowRegressionThreshold) {
  const auto [name, threshold] = GetParam();
  if (!HaveData(name)) {
    GTEST_SKIP() << "shared data absent: " << (StereoData() / name).string()
                 << " (set AEROSCAN_DATA_DIR)";
  }
  const double bad2 = Evaluate(name, SgmOptions()).bad_2;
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

struct AccurateThresholds {
  const char* name;
  double bad_1, bad_2;
};

class MiddleburyAccurate : public ::testing::TestWithParam<AccurateThresholds> {};

TEST_P(MiddleburyAccurate, DenseBadOneAndTwoStayBelowRegressionThresholds) {
  const AccurateThresholds t = GetParam();
  if (!HaveData(t.name)) {
    GTEST_SKIP() << "shared data absent: " << (StereoData() / t.name).string()
                 << " (set AEROSCAN_DATA_DIR)";
  }
  const DenseErrors e = Evaluate(t.name, SgmOptions::Accurate());
  std::printf("%s (Accurate): dense bad-1 %.2f %%, bad-2 %.2f %% (non-occluded)\n", t.name, e.bad_1,
              e.bad_2);
  EXPECT_LT(e.bad_1, t.bad_1);
  EXPECT_LT(e.bad_2, t.bad_2);
}

INSTANTIATE_TEST_SUITE_P(SharedPairs, MiddleburyAccurate,
                         ::testing::Values(AccurateThresholds{"tsukuba", 3.25, 2.05},
                                           AccurateThresholds{"venus", 0.99, 0.45},
                                           AccurateThresholds{"teddy", 5.3, 2.95},
                                           AccurateThresholds{"cones", 3.0, 2.35},
                                           AccurateThresholds{"cloth3", 2.1, 0.95}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace aeroscan::stereo
