#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "base/error.h"
#include "stereo/metrics.h"
#include "stereo/sgm.h"
#include "tests/stereo/synthetic_pairs.h"

namespace aeroscan::stereo {
namespace {

using testing::PlanePair;
using testing::SyntheticPair;
using testing::Texture;

SgmOptions Basic(int nd) {
  SgmOptions o;
  o.num_disparities = nd;
  o.threads = 2;
  return o;
}

// Fraction of pixels in [x0, w - margin) x [margin, h - margin) with
// |d - truth| <= tol.
double FractionWithin(const FloatImage& d, const FloatImage& truth, double tol, int x0,
                      int margin) {
  int good = 0, n = 0;
  for (int y = margin; y < d.height - margin; ++y) {
    for (int x = x0; x < d.width - margin; ++x) {
      ++n;
      const float v = d.at(x, y);
      if (std::isfinite(v) && std::abs(v - truth.at(x, y)) <= tol) ++good;
    }
  }
  return static_cast<double>(good) / n;
}

TEST(Sgm, RecoversConstantDisparityExactly) {
  const SyntheticPair p = PlanePair(160, 90, 7, 0, 0, Texture(1));
  SgmOptions o = Basic(32);
  o.subpixel = false;
  const SgmResult r = ComputeDisparity(p.left, p.right, o);
  int exact = 0, n = 0;
  for (int y = 4; y < 86; ++y) {
    for (int x = 12; x < 156; ++x) {
      ++n;
      exact += r.disparity.at(x, y) == 7.0f ? 1 : 0;
    }
  }
  EXPECT_EQ(exact, n);
  EXPECT_GT(r.stats.valid_fraction, 0.9);
  EXPECT_GT(r.stats.mde_per_second, 0);
}

TEST(Sgm, RecoversSlantedPlaneWithinATenthOfAPixel) {
  // d = 12 + 0.06 x + 0.03 y: about 12 .. 27 px over the image.
  const SyntheticPair p = PlanePair(200, 120, 12, 0.06, 0.03, Texture(2));
  SgmOptions o = Basic(48);
  o.p1 = 4;  // slanted: many unit steps along every path
  const SgmResult r = ComputeDisparity(p.left, p.right, o);
  double sum = 0;
  int n = 0;
  for (int y = 5; y < 115; ++y) {
    for (int x = 40; x < 195; ++x) {
      const float v = r.disparity.at(x, y);
      if (!std::isfinite(v)) continue;
      sum += std::abs(v - p.disparity.at(x, y));
      ++n;
    }
  }
  ASSERT_GT(n, 0.95 * 110 * 155);
  EXPECT_LT(sum / n, 0.1) << "mean absolute subpixel error";
  EXPECT_GT(FractionWithin(r.disparity, p.disparity, 0.5, 40, 5), 0.97);
}

// Background at disparity 5, a foreground band at 15; left of the band the
// left view sees background that the band hides in the right view.
SyntheticPair OcclusionPair(int w, int h, int x0, int x1) {
  const Texture bg(3), fg(4);
  SyntheticPair p;
  p.left = Image::Grey8(w, h);
  p.right = Image::Grey8(w, h);
  p.disparity = FloatImage(w, h, 5);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool front_l = x >= x0 && x < x1;
      p.left.data8[y * w + x] = testing::ToByte(front_l ? fg(x - 15, y) : bg(x - 5, y));
      if (front_l) p.disparity.at(x, y) = 15;
      const bool front_r = x >= x0 - 15 && x < x1 - 15;
      p.right.data8[y * w + x] = testing::ToByte(front_r ? fg(x, y) : bg(x, y));
    }
  }
  return p;
}

TEST(Sgm, LeftRightCheckInvalidatesKnownOcclusion) {
  const int x0 = 80, x1 = 140;
  const SyntheticPair p = OcclusionPair(200, 80, x0, x1);
  SgmOptions o = Basic(32);
  o.speckle_size = 0;
  o.median_filter = false;
  o.uniqueness_ratio = 0;
  const SgmResult checked = ComputeDisparity(p.left, p.right, o);
  o.lr_tolerance = -1;
  const SgmResult unchecked = ComputeDisparity(p.left, p.right, o);
  // Occluded: left background pixels x in [x0 - 10, x0).
  int invalid_checked = 0, invalid_unchecked = 0, n = 0;
  for (int y = 5; y < 75; ++y) {
    for (int x = x0 - 9; x < x0 - 1; ++x) {
      ++n;
      invalid_checked += std::isnan(checked.disparity.at(x, y));
      invalid_unchecked += std::isnan(unchecked.disparity.at(x, y));
    }
  }
  EXPECT_GT(invalid_checked, 0.8 * n);
  EXPECT_EQ(invalid_unchecked, 0);
  // Visible pixels stay valid and right.
  EXPECT_GT(FractionWithin(checked.disparity, p.disparity, 1.0, 40, 5), 0.85);
}

TEST(Sgm, EveryPathCountCensusWindowAndPixelCostRecoversAShift) {
  const SyntheticPair p = PlanePair(120, 60, 9, 0, 0, Texture(5), 1.0);
  for (int paths : {4, 8, 16}) {
    for (CensusWindow win : {CensusWindow::k5x5, CensusWindow::k7x7, CensusWindow::k9x7}) {
      for (PixelCost pc :
           {PixelCost::kNone, PixelCost::kAbsoluteDifference, PixelCost::kBirchfieldTomasi}) {
        SgmOptions o = Basic(24);
        o.num_paths = paths;
        o.census_window = win;
        o.pixel_cost = pc;
        const SgmResult r = ComputeDisparity(p.left, p.right, o);
        EXPECT_GT(FractionWithin(r.disparity, p.disparity, 0.5, 14, 4), 0.97)
            << paths << " paths, window " << static_cast<int>(win) << ", pixel cost "
            << static_cast<int>(pc);
      }
    }
  }
}

TEST(Sgm, NegativeMinimumDisparityIsSearched) {
  const SyntheticPair p = PlanePair(120, 60, -3, 0, 0, Texture(6));
  SgmOptions o = Basic(16);
  o.min_disparity = -8;
  const SgmResult r = ComputeDisparity(p.left, p.right, o);
  EXPECT_GT(FractionWithin(r.disparity, p.disparity, 0.25, 4, 4), 0.97);
}

TEST(Sgm, ScalarAndSimdKernelsGiveIdenticalMaps) {
  const SyntheticPair p = PlanePair(150, 70, 10, 0.04, -0.02, Texture(7), 2.0);
  for (bool prior : {false, true}) {
    SgmOptions o = Basic(40);
    o.p2_alpha = 0.5;
    o.pixel_cost = PixelCost::kBirchfieldTomasi;
    DisparityGradientPrior g;
    g.width = 150;
    g.height = 70;
    g.dx.assign(150 * 70, 0.04f);
    g.dy.assign(150 * 70, -0.02f);
    auto run = [&](KernelIsa isa) {
      o.isa = isa;
      return prior ? ComputeDisparity(p.left, p.right, o, g) : ComputeDisparity(p.left, p.right, o);
    };
    const SgmResult ref = run(KernelIsa::kScalar);
    const SgmResult fast = run(KernelIsa::kAuto);
    ASSERT_EQ(ref.disparity.data.size(), fast.disparity.data.size());
    for (std::size_t i = 0; i < ref.disparity.data.size(); ++i) {
      const float a = ref.disparity.data[i], b = fast.disparity.data[i];
      ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b)
          << "pixel " << i << " " << fast.stats.isa;
    }
  }
}

TEST(Sgm, ThreadCountDoesNotChangeTheResult) {
  const SyntheticPair p = PlanePair(130, 64, 6, 0.02, 0, Texture(8), 2.0);
  SgmOptions o = Basic(32);
  o.threads = 1;
  const SgmResult one = ComputeDisparity(p.left, p.right, o);
  o.threads = 3;
  const SgmResult three = ComputeDisparity(p.left, p.right, o);
  for (std::size_t i = 0; i < one.disparity.data.size(); ++i) {
    const float a = one.disparity.data[i], b = three.disparity.data[i];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;
  }
}

TEST(Sgm, SixteenBitAndColourInputsMatchTheirEightBitGrey) {
  const SyntheticPair p = PlanePair(100, 50, 5, 0, 0, Texture(9), 1.0);
  SgmOptions o = Basic(16);
  const SgmResult ref = ComputeDisparity(p.left, p.right, o);
  Image l16 = Image::Grey16(100, 50), r16 = Image::Grey16(100, 50);
  Image lc, rc;
  lc.width = rc.width = 100;
  lc.height = rc.height = 50;
  lc.channels = rc.channels = 3;
  for (int i = 0; i < 100 * 50; ++i) {
    l16.data16[i] = static_cast<std::uint16_t>(p.left.data8[i] * 256 + 128);
    r16.data16[i] = static_cast<std::uint16_t>(p.right.data8[i] * 256 + 128);
    for (int c = 0; c < 3; ++c) {
      lc.data8.push_back(p.left.data8[i]);
      rc.data8.push_back(p.right.data8[i]);
    }
  }
  const SgmResult r16r = ComputeDisparity(l16, r16, o);
  const SgmResult rcr = ComputeDisparity(lc, rc, o);
  for (int i = 0; i < 100 * 50; ++i) {
    const float a = ref.disparity.data[i];
    for (float b : {r16r.disparity.data[i], rcr.disparity.data[i]}) {
      ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << i;
    }
  }
}

// A noisy weakly textured pair, where the options visibly act.
SyntheticPair HardPair() { return PlanePair(160, 80, 8, 0.03, 0.01, Texture(10, 2.5, 4), 2.0); }

int CountValid(const FloatImage& d) {
  int n = 0;
  for (float v : d.data) n += std::isfinite(v);
  return n;
}

TEST(Sgm, StricterUniquenessLeavesFewerValidPixels) {
  const SyntheticPair p = HardPair();
  SgmOptions o = Basic(32);
  o.uniqueness_ratio = 0;
  const int loose = CountValid(ComputeDisparity(p.left, p.right, o).disparity);
  o.uniqueness_ratio = 30;
  const int strict = CountValid(ComputeDisparity(p.left, p.right, o).disparity);
  EXPECT_LT(strict, loose);
}

TEST(Sgm, SpeckleFilterRemovesSmallRegionsOnly) {
  const SyntheticPair p = HardPair();
  SgmOptions o = Basic(32);
  o.speckle_size = 0;
  const SgmResult none = ComputeDisparity(p.left, p.right, o);
  o.speckle_size = 200;
  const SgmResult filtered = ComputeDisparity(p.left, p.right, o);
  EXPECT_LT(CountValid(filtered.disparity), CountValid(none.disparity));
  for (std::size_t i = 0; i < none.disparity.data.size(); ++i) {
    const float f = filtered.disparity.data[i];
    if (std::isfinite(f)) {
      ASSERT_EQ(f, none.disparity.data[i]);  // only removes
    }
  }
}

TEST(Sgm, MedianFilterChangesValuesAndFillHolesMakesMapDense) {
  const SyntheticPair p = HardPair();
  SgmOptions o = Basic(32);
  o.median_filter = false;
  const SgmResult raw = ComputeDisparity(p.left, p.right, o);
  o.median_filter = true;
  const SgmResult med = ComputeDisparity(p.left, p.right, o);
  int changed = 0;
  for (std::size_t i = 0; i < raw.disparity.data.size(); ++i) {
    const float a = raw.disparity.data[i], b = med.disparity.data[i];
    if (std::isfinite(a) && std::isfinite(b) && a != b) ++changed;
  }
  EXPECT_GT(changed, 0);
  ASSERT_LT(CountValid(med.disparity), 160 * 80);
  o.fill_holes = true;
  const SgmResult dense = ComputeDisparity(p.left, p.right, o);
  EXPECT_EQ(CountValid(dense.disparity), 160 * 80);
  EXPECT_DOUBLE_EQ(dense.stats.valid_fraction, 1.0);
  for (std::size_t i = 0; i < dense.disparity.data.size(); ++i) {
    if (std::isnan(med.disparity.data[i])) {
      ASSERT_EQ(dense.confidence.data[i], 0.0f);
    }
  }
}

TEST(Sgm, OcclusionAwareFillingFillsKnownOcclusionFromBackground) {
  const int x0 = 80, x1 = 140;
  const SyntheticPair p = OcclusionPair(200, 80, x0, x1);
  SgmOptions o = Basic(32);
  o.fill_holes = true;
  o.hole_filling = HoleFilling::kOcclusionAware;
  const SgmResult r = ComputeDisparity(p.left, p.right, o);
  EXPECT_EQ(CountValid(r.disparity), 200 * 80);
  // Occluded strip left of the band: background (5), not the band (15).
  int background = 0, n = 0;
  for (int y = 5; y < 75; ++y) {
    for (int x = x0 - 9; x < x0 - 1; ++x) {
      ++n;
      background += std::abs(r.disparity.at(x, y) - 5.0f) <= 1.0f;
    }
  }
  EXPECT_GT(background, 0.9 * n);
  EXPECT_GT(FractionWithin(r.disparity, p.disparity, 1.0, 40, 5), 0.9);
}

TEST(Sgm, GuidedMedianChangesValuesButNotWhichPixelsAreValid) {
  const SyntheticPair p = HardPair();
  SgmOptions o = Basic(32);
  const SgmResult plain = ComputeDisparity(p.left, p.right, o);
  o.guided_median_radius = 4;
  const SgmResult guided = ComputeDisparity(p.left, p.right, o);
  int changed = 0;
  for (std::size_t i = 0; i < plain.disparity.data.size(); ++i) {
    const float a = plain.disparity.data[i], b = guided.disparity.data[i];
    ASSERT_EQ(std::isnan(a), std::isnan(b)) << i;
    if (!std::isnan(a) && a != b) ++changed;
  }
  EXPECT_GT(changed, 0);
}

TEST(Sgm, SubpixelOffTurnsOutputIntoIntegers) {
  const SyntheticPair p = PlanePair(120, 60, 8, 0.05, 0, Texture(11));
  SgmOptions o = Basic(24);
  o.subpixel = false;
  o.median_filter = false;
  for (float v : ComputeDisparity(p.left, p.right, o).disparity.data) {
    if (std::isfinite(v)) {
      ASSERT_EQ(v, std::round(v));
    }
  }
}

TEST(Sgm, LargerP2SmoothsWeakTexture) {
  const SyntheticPair p = HardPair();
  SgmOptions o = Basic(32);
  o.fill_holes = true;
  o.p2 = 10;
  o.p1 = 3;
  const double weak =
      FractionWithin(ComputeDisparity(p.left, p.right, o).disparity, p.disparity, 1, 40, 4);
  o.p2 = 120;
  o.p1 = 7;
  const double strong =
      FractionWithin(ComputeDisparity(p.left, p.right, o).disparity, p.disparity, 1, 40, 4);
  EXPECT_GT(strong, weak);
}

// A brighter square in front of a weakly textured background: the depth
// edge is an intensity edge, where adaptive P2 lets the disparity jump.
SyntheticPair BrightSquarePair(int w, int h, int x0, int x1, int y0, int y1, int d_back,
                               int d_front) {
  const Texture back(31, 6.0, 4), front(32, 6.0, 4);
  auto in_square = [&](int x, int y) { return x >= x0 && x < x1 && y >= y0 && y < y1; };
  SyntheticPair p;
  p.left = Image::Grey8(w, h);
  p.right = Image::Grey8(w, h);
  p.disparity = FloatImage(w, h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool f = in_square(x, y);
      p.left.data8[y * w + x] = testing::ToByte(f ? front(x, y) + 60 : back(x, y) - 30);
      p.disparity.at(x, y) = static_cast<float>(f ? d_front : d_back);
      // The right view sees the square where it has moved to, the
      // background elsewhere.
      const bool fr = in_square(x + d_front, y);
      p.right.data8[y * w + x] =
          testing::ToByte(fr ? front(x + d_front, y) + 60 : back(x + d_back, y) - 30);
    }
  }
  return p;
}

TEST(Sgm, AdaptiveP2KeepsDepthEdgesAtIntensityEdges) {
  const int w = 180, h = 90, x0 = 70, x1 = 130, y0 = 25, y1 = 65, d_back = 4, d_front = 16;
  const SyntheticPair p = BrightSquarePair(w, h, x0, x1, y0, y1, d_back, d_front);
  // Pixels within 4 px of the square's edge, left out where the background
  // is hidden from the right view (the strip left of the square).
  auto bad_near_edge = [&](double alpha) {
    SgmOptions o = Basic(32);
    o.p1 = 2;
    o.p2 = 240;
    o.p2_alpha = alpha;
    const SgmResult r = ComputeDisparity(p.left, p.right, o);
    int bad = 0, n = 0;
    for (int y = y0 - 4; y < y1 + 4; ++y) {
      for (int x = x0 - 4; x < x1 + 4; ++x) {
        const bool inside = x >= x0 && x < x1 && y >= y0 && y < y1;
        const bool near = !(x >= x0 + 4 && x < x1 - 4 && y >= y0 + 4 && y < y1 - 4);
        const bool occluded =
            !inside && y >= y0 && y < y1 && x >= x0 - (d_front - d_back) && x < x0;
        if (!near || occluded) continue;
        ++n;
        const float d = r.disparity.at(x, y);
        if (!std::isfinite(d) || std::abs(d - p.disparity.at(x, y)) > 1) ++bad;
      }
    }
    return static_cast<double>(bad) / n;
  };
  const double fixed = bad_near_edge(0), adaptive = bad_near_edge(0.1);
  std::printf("bad-1 within 4 px of the depth edge: P2 fixed %.3f, adaptive %.3f\n", fixed,
              adaptive);
  // Strong smoothing over weak texture: a fixed P2 smears the edge (about
  // half the band wrong), the adaptive one keeps it.
  EXPECT_GT(fixed, 0.2);
  EXPECT_LT(adaptive, 0.25 * fixed);
}

// SGM-P: a weakly textured, strongly slanted plane; the true gradient as a
// prior lowers bad-1.
TEST(SgmPrior, TruePriorLowersBadOneOnWeakSlantedSurface) {
  const int w = 220, h = 110;
  const double b = 0.25, c = 0.15;
  const SyntheticPair p = PlanePair(w, h, 4, b, c, Texture(12, 2.0, 3), 1.5);
  SgmOptions o = Basic(96);
  o.fill_holes = true;
  const SgmResult plain = ComputeDisparity(p.left, p.right, o);
  DisparityGradientPrior g;
  g.width = w;
  g.height = h;
  g.dx.assign(w * h, static_cast<float>(b));
  g.dy.assign(w * h, static_cast<float>(c));
  const SgmResult with_prior = ComputeDisparity(p.left, p.right, o, g);
  const auto e0 = EvaluateDisparity(plain.disparity, p.disparity);
  const auto e1 = EvaluateDisparity(with_prior.disparity, p.disparity);
  std::printf("bad-1 without prior %.2f %%, with true prior %.2f %%\n", e0.all.bad_1, e1.all.bad_1);
  EXPECT_LT(e1.all.bad_1, e0.all.bad_1);
}

// Slant hypotheses: a finely textured floor seen at a grazing angle
// (disparity +0.8 px per row). A 9x7 window spans 5 px of disparity there;
// the sheared windows and the SGM-P slope of the nearest hypothesis follow it.
TEST(SgmSlants, HypothesesLowerBadOneOnASteepFloor) {
  const int w = 200, h = 120;
  const SyntheticPair p = PlanePair(w, h, 4, 0, 0.8, Texture(21, 1.1, 50), 1.0);
  SgmOptions o = SgmOptions::Accurate();
  o.num_disparities = 112;
  o.threads = 2;
  ASSERT_FALSE(o.slant_hypotheses.empty());
  const SgmResult slanted = ComputeDisparity(p.left, p.right, o);
  o.slant_hypotheses.clear();
  const SgmResult plain = ComputeDisparity(p.left, p.right, o);
  const auto e0 = EvaluateDisparity(plain.disparity, p.disparity);
  const auto e1 = EvaluateDisparity(slanted.disparity, p.disparity);
  std::printf("floor bad-1: one plain run %.2f %%, slant hypotheses %.2f %%\n", e0.all.bad_1,
              e1.all.bad_1);
  EXPECT_LT(e1.all.bad_1, 0.8 * e0.all.bad_1);
  EXPECT_DOUBLE_EQ(slanted.stats.valid_fraction, 1.0);
}

// One hypothesis of slope 0 is the plain run, bit for bit; each other
// hypothesis changes the map, and the fused map's values come from its runs.
TEST(SgmSlants, ZeroHypothesisIsThePlainRunAndFusionPicksFromTheRuns) {
  const SyntheticPair p = PlanePair(120, 60, 5, 0.05, 0.3, Texture(22), 1.0);
  SgmOptions o = Basic(40);
  const SgmResult plain = ComputeDisparity(p.left, p.right, o);
  o.slant_hypotheses = {0.0f};
  const SgmResult zero = ComputeDisparity(p.left, p.right, o);
  o.slant_hypotheses = {0.5f};
  const SgmResult half = ComputeDisparity(p.left, p.right, o);
  o.slant_hypotheses = {0.0f, 0.5f};
  const SgmResult both = ComputeDisparity(p.left, p.right, o);
  int changed = 0;
  for (std::size_t i = 0; i < plain.disparity.data.size(); ++i) {
    const float a = plain.disparity.data[i], b = zero.disparity.data[i];
    ASSERT_TRUE((std::isnan(a) && std::isnan(b)) || a == b) << "pixel " << i;
    ASSERT_EQ(plain.confidence.data[i], zero.confidence.data[i]);
    const float c = half.disparity.data[i];
    changed += (std::isnan(a) != std::isnan(c)) || (!std::isnan(a) && a != c) ? 1 : 0;
    const float f = both.disparity.data[i];
    const bool from_runs = (std::isnan(f) && std::isnan(a) && std::isnan(c)) || f == a || f == c;
    ASSERT_TRUE(from_runs) << "pixel " << i;
  }
  EXPECT_GT(changed, 100);
}

TEST(SgmPrior, RejectsNanAndWrongSize) {
  const SyntheticPair p = PlanePair(64, 32, 4, 0, 0, Texture(13));
  DisparityGradientPrior g;
  g.width = 64;
  g.height = 32;
  g.dx.assign(64 * 32, 0);
  g.dy.assign(64 * 32, 0);
  g.dy[100] = NAN;
  EXPECT_THROW(ComputeDisparity(p.left, p.right, Basic(16), g), BadInputError);
  g.dy[100] = 0;
  g.width = 63;
  EXPECT_THROW(ComputeDisparity(p.left, p.right, Basic(16), g), BadInputError);
}

TEST(Sgm, RejectsBadInput) {
  const Image a = Image::Grey8(64, 32), b = Image::Grey8(63, 32);
  EXPECT_THROW(ComputeDisparity(a, b, Basic(16)), BadInputError);              // size mismatch
  EXPECT_THROW(ComputeDisparity(Image(), Image(), Basic(16)), BadInputError);  // empty
  EXPECT_THROW(ComputeDisparity(a, a, Basic(65)), BadInputError);              // wider than image
  Image c = Image::Grey16(64, 32);
  EXPECT_THROW(ComputeDisparity(a, c, Basic(16)), BadInputError);  // depth mismatch
  Image short_buffer = Image::Grey8(64, 32);
  short_buffer.data8.pop_back();
  EXPECT_THROW(ComputeDisparity(short_buffer, a, Basic(16)), BadInputError);
  try {
    ComputeDisparity(a, b, Basic(16));
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("sizes differ"), std::string::npos) << e.what();
  }
}

TEST(SgmOptions, CheckNamesTheBrokenField) {
  auto message = [](const SgmOptions& o) -> std::string {
    try {
      o.Check();
    } catch (const BadInputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(SgmOptions()), "");
  SgmOptions o;
  o.num_disparities = 513;
  EXPECT_NE(message(o).find("num_disparities"), std::string::npos);
  o = SgmOptions();
  o.num_paths = 6;
  EXPECT_NE(message(o).find("num_paths"), std::string::npos);
  o = SgmOptions();
  o.p2 = o.p1 - 1;
  // The project's one option-check format: owner::field = value: rule.
  EXPECT_EQ(message(o), "SgmOptions::p2 = " + std::to_string(o.p2) + ": must be >= p1 (" +
                            std::to_string(o.p1) + ")");
  o = SgmOptions();
  o.num_paths = 16;
  o.p2 = 4050;
  EXPECT_NE(message(o).find("16-bit"), std::string::npos);
  o = SgmOptions();
  o.uniqueness_ratio = 100;
  EXPECT_NE(message(o).find("uniqueness_ratio"), std::string::npos);
  o = SgmOptions();
  o.guided_median_radius = 16;
  EXPECT_NE(message(o).find("guided_median_radius"), std::string::npos);
  o = SgmOptions();
  o.guided_median_sigma = 0;
  EXPECT_NE(message(o).find("guided_median_sigma"), std::string::npos);
  o = SgmOptions();
  o.slant_hypotheses.assign(9, 0.0f);
  EXPECT_NE(message(o).find("slant_hypotheses"), std::string::npos);
  o.slant_hypotheses = {0.0f, 2.5f};
  EXPECT_NE(message(o).find("slant_hypotheses"), std::string::npos);
  o.slant_hypotheses = {NAN};
  EXPECT_NE(message(o).find("slant_hypotheses"), std::string::npos);
  o = SgmOptions();
  o.slant_selection_radius = 51;
  EXPECT_NE(message(o).find("slant_selection_radius"), std::string::npos);
  o = SgmOptions();
  o.slant_selection_margin = -0.1;
  EXPECT_NE(message(o).find("slant_selection_margin"), std::string::npos);
}

TEST(SgmOptions, AccuratePresetIsValidAndDense) {
  SgmOptions o = SgmOptions::Accurate();
  EXPECT_NO_THROW(o.Check());
  EXPECT_TRUE(o.fill_holes);
  EXPECT_GT(o.guided_median_radius, 0);
  o.num_disparities = 32;
  o.threads = 2;
  const SyntheticPair p = HardPair();
  const SgmResult r = ComputeDisparity(p.left, p.right, o);
  EXPECT_DOUBLE_EQ(r.stats.valid_fraction, 1.0);
}

TEST(SgmMatcher, ReusesItsVolumeAndGivesTheSameResult) {
  const SyntheticPair p = PlanePair(100, 50, 5, 0.02, 0, Texture(14), 1.0);
  SgmMatcher m(Basic(16));
  const SgmResult a = m.Compute(p.left, p.right);
  const SgmResult b = m.Compute(p.left, p.right);
  const SgmResult c = ComputeDisparity(p.left, p.right, Basic(16));
  for (std::size_t i = 0; i < a.disparity.data.size(); ++i) {
    const float x = a.disparity.data[i];
    for (float y : {b.disparity.data[i], c.disparity.data[i]}) {
      ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y);
    }
  }
}

// Buffers kept between calls must not leak one image into the next: pairs of
// other sizes and content, in turn, give what a fresh matcher gives.
TEST(SgmMatcher, AlternatingPairsGiveFreshResults) {
  const SyntheticPair p = PlanePair(100, 50, 5, 0.02, 0, Texture(14), 1.0);
  const SyntheticPair q = PlanePair(90, 60, 8, -0.03, 0.01, Texture(15), 1.0);
  SgmMatcher m(Basic(16));
  for (int round = 0; round < 2; ++round) {
    for (const SyntheticPair* s : {&p, &q}) {
      const SgmResult a = m.Compute(s->left, s->right);
      const SgmResult c = ComputeDisparity(s->left, s->right, Basic(16));
      ASSERT_EQ(a.disparity.data.size(), c.disparity.data.size());
      for (std::size_t i = 0; i < a.disparity.data.size(); ++i) {
        const float x = a.disparity.data[i], y = c.disparity.data[i];
        ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << "round " << round << " " << i;
        ASSERT_EQ(a.confidence.data[i], c.confidence.data[i]);
      }
    }
  }
}

// New options between calls (as multi-view stereo changes the disparity
// range per pair, with and without priors): each result is what a fresh
// matcher with those options gives; bad options are refused and leave the
// matcher as it was.
TEST(SgmMatcher, NewOptionsBetweenCallsGiveTheirOwnResults) {
  const SyntheticPair p = PlanePair(100, 50, 5, 0.02, 0, Texture(14), 1.0);
  DisparityGradientPrior prior;
  prior.width = 100;
  prior.height = 50;
  prior.dx.assign(100 * 50, 0.02f);
  prior.dy.assign(100 * 50, 0.0f);
  SgmMatcher m(Basic(16));
  for (int nd : {16, 48, 24}) {
    for (bool with_prior : {false, true}) {
      SgmOptions o = Basic(nd);
      o.p1 = with_prior ? 12 : 8;
      m.set_options(o);
      const SgmResult a =
          with_prior ? m.Compute(p.left, p.right, prior) : m.Compute(p.left, p.right);
      const SgmResult c = with_prior ? ComputeDisparity(p.left, p.right, o, prior)
                                     : ComputeDisparity(p.left, p.right, o);
      for (std::size_t i = 0; i < a.disparity.data.size(); ++i) {
        const float x = a.disparity.data[i], y = c.disparity.data[i];
        ASSERT_TRUE((std::isnan(x) && std::isnan(y)) || x == y) << "nd " << nd << " at " << i;
      }
    }
  }
  SgmOptions bad = Basic(16);
  bad.p2 = 1;
  EXPECT_THROW(m.set_options(bad), BadInputError);
  EXPECT_EQ(m.options().num_disparities, 24);
}

// Run under an emulated CPU (tests/stereo/CMakeLists.txt), the run-time
// choice must be the kernels that CPU has: AEROSCAN_EXPECT_ISA names them.
TEST(Sgm, AutoPicksTheKernelsOfTheCpu) {
  const char* expected = std::getenv("AEROSCAN_EXPECT_ISA");
  if (expected == nullptr) GTEST_SKIP() << "AEROSCAN_EXPECT_ISA is not set";
  EXPECT_EQ(BestKernelIsa(), expected);
}

}  // namespace
}  // namespace aeroscan::stereo
