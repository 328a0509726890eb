#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "stereo/metrics.h"
#include "stereo/pfm.h"

namespace aeroscan::stereo {
namespace {

FloatImage Row(std::initializer_list<float> v) {
  FloatImage m(static_cast<int>(v.size()), 1, 0);
  m.data.assign(v);
  return m;
}

TEST(Metrics, HandMadeMapsGiveHandComputedFigures) {
  // truth: 10 everywhere but one unknown pixel; errors 0, 0.6, 1.5, 3, invalid.
  const FloatImage gt = Row({10, 10, 10, 10, 10, 0});
  const FloatImage est = Row({10, 10.6f, 11.5f, 13, NAN, 42});
  const DisparityEvaluation ev = EvaluateDisparity(est, gt);
  const DisparityMetrics& m = ev.all;
  EXPECT_EQ(m.pixels, 5);
  EXPECT_NEAR(m.bad_0_5, 80, 1e-9);  // 0.6, 1.5, 3, invalid
  EXPECT_NEAR(m.bad_1, 60, 1e-9);
  EXPECT_NEAR(m.bad_2, 40, 1e-9);
  EXPECT_NEAR(m.bad_4, 20, 1e-9);  // only the invalid one
  EXPECT_NEAR(m.density, 80, 1e-9);
  EXPECT_NEAR(m.avgerr, (0 + 0.6 + 1.5 + 3) / 4, 1e-6);
  EXPECT_NEAR(m.rms, std::sqrt((0.36 + 2.25 + 9) / 4), 1e-6);
  EXPECT_NEAR(m.a50, 0.6, 1e-6);  // nearest rank of 4 sorted errors
  EXPECT_NEAR(m.a90, 3, 1e-6);
  EXPECT_NEAR(m.d1, 20, 1e-9);  // 3 px is not > 3 px: only the invalid
}

TEST(Metrics, MaskRestrictsNonOccludedFiguresAndKittiD1NeedsBothRules) {
  const FloatImage gt = Row({100, 100, 20, 20});
  const FloatImage est = Row({104, 106, 24, 20});
  const DisparityEvaluation ev = EvaluateDisparity(est, gt, {1, 1, 0, 1});
  EXPECT_EQ(ev.nonocc.pixels, 3);
  EXPECT_EQ(ev.all.pixels, 4);
  // D1: 4 px of 100 is under 5 %, 6 px of 100 over, 4 px of 20 over.
  EXPECT_NEAR(ev.all.d1, 50, 1e-9);
  EXPECT_NEAR(ev.nonocc.d1, 100.0 / 3, 1e-9);
  EXPECT_NEAR(ev.all.bad_3, 75, 1e-9);
}

TEST(Metrics, RejectsSizeMismatch) {
  EXPECT_THROW(EvaluateDisparity(Row({1, 2}), Row({1})), BadInputError);
}

TEST(Pfm, RoundTripsAndStoresRowsBottomToTopLittleEndian) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "aeroscan_pfm_test.pfm").string();
  FloatImage m(3, 2, 0);
  m.data = {1, 2, 3, 4, NAN, 6.5f};
  WritePfm(path, m);
  std::ifstream in(path, std::ios::binary);
  std::string magic, scale;
  int w, h;
  in >> magic >> w >> h >> scale;
  in.get();
  EXPECT_EQ(magic, "Pf");
  EXPECT_EQ(w, 3);
  EXPECT_EQ(h, 2);
  EXPECT_EQ(scale.front(), '-');
  float first;
  in.read(reinterpret_cast<char*>(&first), 4);
  EXPECT_EQ(first, 4.0f) << "first stored row is the bottom row";
  const FloatImage back = ReadPfm(path);
  ASSERT_EQ(back.width, 3);
  ASSERT_EQ(back.height, 2);
  for (int i = 0; i < 6; ++i) {
    if (std::isnan(m.data[i])) {
      EXPECT_TRUE(std::isnan(back.data[i]));
    } else {
      EXPECT_EQ(back.data[i], m.data[i]);
    }
  }
  std::filesystem::remove(path);
  EXPECT_THROW(ReadPfm(path), BadInputError);
}

}  // namespace
}  // namespace aeroscan::stereo
