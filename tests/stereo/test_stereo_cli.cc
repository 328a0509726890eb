// aeroscan stereo / stereo-eval as a user runs them.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "stereo/internal/kernels.h"
#include "stereo/pfm.h"
#include "tests/apps/cli_runner.h"
#include "tests/stereo/synthetic_pairs.h"
#include "tests/test_support.h"

namespace aeroscan::stereo {
namespace {

using aeroscan::testing::RunAeroscan;
using aeroscan::testing::TempDir;

void WritePair(const std::filesystem::path& dir, int w, int h, int shift) {
  const auto p = stereo::testing::PlanePair(w, h, shift, 0, 0, stereo::testing::Texture(21));
  std::filesystem::create_directories(dir);
  cv::imwrite((dir / "im0.png").string(),
              cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(p.left.data8.data())));
  cv::imwrite((dir / "im1.png").string(),
              cv::Mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(p.right.data8.data())));
  cv::Mat gt(h, w, CV_8UC1, cv::Scalar(shift * 4));
  cv::imwrite((dir / "disp0GT.png").string(), gt);
  aeroscan::testing::WriteText(
      (dir / "meta.json").string(),
      "{\"name\": \"shift\", \"disp_scale\": 4, \"ndisp\": 16, \"width\": " + std::to_string(w) +
          ", \"height\": " + std::to_string(h) + "}\n");
}

TEST(StereoCli, WritesDisparityAndConfidence) {
  TempDir dir;
  WritePair(dir.path() / "pair", 96, 48, 6);
  const auto r = RunAeroscan(
      "stereo pair/im0.png pair/im1.png --num-disparities 16 -o d.pfm --confidence c.png",
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const FloatImage d = ReadPfm(dir.File("d.pfm"));
  EXPECT_EQ(d.width, 96);
  EXPECT_NEAR(d.at(60, 24), 6.0f, 0.25f);
  EXPECT_TRUE(std::filesystem::exists(dir.File("c.png")));
}

TEST(StereoCli, BadInputIsOneLineExitTwoAndNoOutput) {
  TempDir dir;
  WritePair(dir.path() / "a", 96, 48, 6);
  WritePair(dir.path() / "b", 80, 48, 6);
  const char* cases[] = {
      "stereo a/im0.png b/im1.png --num-disparities 16 -o d.pfm",    // size mismatch
      "stereo a/im0.png a/im1.png --num-disparities 200 -o d.pfm",   // range wider than the image
      "stereo a/im0.png missing.png --num-disparities 16 -o d.pfm",  // unreadable
      "stereo a/im0.png a/meta.json --num-disparities 16 -o d.pfm",  // not an image
      "stereo a/im0.png a/im1.png --num-disparities 16 --preset best -o d.pfm",  // unknown preset
      "stereo a/im0.png a/im1.png --num-disparities 16 --slants 0,x -o d.pfm",   // not a number
      "stereo a/im0.png a/im1.png --num-disparities 16 --slants 0,3 -o d.pfm",   // out of range
  };
  for (const char* c : cases) {
    const auto r = RunAeroscan(c, dir.path());
    EXPECT_EQ(r.exit_code, 2) << c << "\n" << r.err;
    EXPECT_EQ(aeroscan::testing::CountLines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.File("d.pfm"))) << c;
  }
}

// Kernels this CPU lacks are the user's choice to change: exit 2 with one
// line naming the option, like any other bad input. Where the CPU has them,
// the same command runs.
TEST(StereoCli, KernelsTheCpuLacksAreBadInput) {
  TempDir dir;
  WritePair(dir.path() / "a", 96, 48, 6);
  const struct {
    const char* isa;
    bool available;
  } cases[] = {{"avx512", internal::CpuHasAvx512() && internal::Avx512Kernels() != nullptr},
               {"avx2", internal::CpuHasAvx2() && internal::Avx2Kernels() != nullptr}};
  for (const auto& c : cases) {
    const auto r = RunAeroscan(
        std::string("stereo a/im0.png a/im1.png --num-disparities 16 --isa ") + c.isa + " -o d.pfm",
        dir.path());
    if (c.available) {
      EXPECT_EQ(r.exit_code, 0) << c.isa << "\n" << r.err;
    } else {
      EXPECT_EQ(r.exit_code, 2) << c.isa << "\n" << r.err;
      EXPECT_EQ(aeroscan::testing::CountLines(r.err), 1) << r.err;
      EXPECT_NE(r.err.find(std::string("SgmOptions::isa = ") + c.isa), std::string::npos) << r.err;
      EXPECT_FALSE(std::filesystem::exists(dir.File("d.pfm")));
    }
    std::filesystem::remove(dir.File("d.pfm"));
  }
}

// The accurate preset fills every hole: a dense map, where the default
// leaves the left border (no match there) invalid.
TEST(StereoCli, AccuratePresetGivesADenseMap) {
  TempDir dir;
  WritePair(dir.path() / "pair", 96, 48, 6);
  ASSERT_EQ(
      RunAeroscan("stereo pair/im0.png pair/im1.png --num-disparities 16 -o fast.pfm", dir.path())
          .exit_code,
      0);
  const auto r = RunAeroscan(
      "stereo pair/im0.png pair/im1.png --num-disparities 16 --preset accurate -o acc.pfm",
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto invalid = [](const FloatImage& d) {
    long n = 0;
    for (float v : d.data) n += !std::isfinite(v);
    return n;
  };
  EXPECT_GT(invalid(ReadPfm(dir.File("fast.pfm"))), 0);
  EXPECT_EQ(invalid(ReadPfm(dir.File("acc.pfm"))), 0);
}

TEST(StereoCli, EvalPrintsFiguresAndWritesJson) {
  TempDir dir;
  WritePair(dir.path() / "set" / "one", 96, 48, 6);
  WritePair(dir.path() / "set" / "two", 96, 48, 9);
  const auto r = RunAeroscan("stereo-eval set --json out.json", dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("bad2"), std::string::npos);
  const std::string json = aeroscan::testing::ReadAll(dir.path() / "out.json");
  EXPECT_NE(json.find("\"bad_2\""), std::string::npos);
  EXPECT_NE(json.find("\"density\""), std::string::npos);
  const auto bad = RunAeroscan("stereo-eval nowhere", dir.path());
  EXPECT_EQ(bad.exit_code, 2);
}

// stereo-train writes a forest that stereo --fusion forest runs with; a
// missing, truncated or mismatched forest is one line naming the file.
TEST(StereoCli, TrainedForestRunsAndBadForestsAreRefused) {
  TempDir dir;
  WritePair(dir.path() / "pairs" / "a", 96, 48, 6);
  WritePair(dir.path() / "pairs" / "b", 96, 48, 9);
  const auto train =
      RunAeroscan("stereo-train pairs -o f.forest --trees 3 --samples 2000", dir.path());
  ASSERT_EQ(train.exit_code, 0) << train.err;
  EXPECT_NE(train.out.find("3 trees"), std::string::npos) << train.out;
  const auto run = RunAeroscan(
      "stereo pairs/a/im0.png pairs/a/im1.png --num-disparities 16 --fusion forest --forest "
      "f.forest -o d.pfm",
      dir.path());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NEAR(ReadPfm(dir.File("d.pfm")).at(60, 24), 6.0f, 0.5f);
  const std::string forest = aeroscan::testing::ReadText(dir.File("f.forest"));
  aeroscan::testing::WriteText(dir.File("cut.forest"), forest.substr(0, forest.size() / 3));
  const char* cases[][2] = {
      {"--forest missing.forest", "missing.forest: cannot open"},
      {"--forest cut.forest", "cut.forest: truncated"},
      {"--forest f.forest --paths 4", "trained for 8 paths"},
  };
  for (const auto& c : cases) {
    const auto r = RunAeroscan(std::string("stereo pairs/a/im0.png pairs/a/im1.png "
                                           "--num-disparities 16 --fusion forest ") +
                                   c[0] + " -o e.pfm",
                               dir.path());
    EXPECT_EQ(r.exit_code, 2) << c[0] << "\n" << r.err;
    EXPECT_EQ(aeroscan::testing::CountLines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c[1]), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir.File("e.pfm")));
  }
}

}  // namespace
}  // namespace aeroscan::stereo
