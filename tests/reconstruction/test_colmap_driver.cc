// COLMAP through the driver on a simulated first flight: the proof that the
// renderer's photos look real enough for SIFT and incremental mapping, and
// that georegistration and triangulation with known poses land in the
// scene's ENU metres.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <memory>

#include "base/error.h"
#include "reconstruction/colmap_driver.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/position_prior_ba.h"
#include "reconstruction/sparse_model.h"
#include "scenes/colmap_model.h"
#include "scenes/synthetic_scene.h"
#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

constexpr int kPhotos = 24;

// One simulated orbit and one COLMAP run, checked in one test: CTest runs
// each test in its own process, and COLMAP takes about a minute on 2 cores.
class ColmapOnSimulatedOrbit : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::system("command -v colmap >/dev/null 2>&1") != 0) {
      skip_ = "colmap is not installed (scripts/install_deps.sh installs it)";
      return;
    }
    dir_ = fs::temp_directory_path() / ("aeroscan_colmap_driver_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // 24 photos, 800 px wide, one ring around the block.
    auto r = testing::RunAeroscan(
        "orbit --scene block --ring 85,62 --target-height 12 --step 15 -o plan.json", dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = testing::RunAeroscan(
        "simulate --scene block --plan plan.json --image-width 800 --no-depth -o flight", dir_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    truth_ = std::make_unique<scenes::ColmapTextModel>(
        scenes::ReadColmapTextModel((dir_ / "flight/true/sparse").string()));
    ColmapOptions options;
    options.threads = 2;
    options.known_camera = truth_->cameras.front().second;
    options.matcher = MatcherKind::kSequential;  // flight order; the fastest here
    options.sequential_overlap = 6;
    driver_ = std::make_unique<ColmapDriver>(options, (dir_ / "work").string());
    images_ = (dir_ / "flight/images").string();
    database_ = (dir_ / "work/database.db").string();
    driver_->ExtractFeatures(images_, database_);
    driver_->Match(database_, kPhotos, true);
    model_dir_ = driver_->Map(database_, images_, (dir_ / "work/sparse").string());
  }
  static void TearDownTestSuite() {
    driver_.reset();
    truth_.reset();
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
  }

  static double CentreRms(const SparseModel& model, bool align) {
    std::map<std::string, Eigen::Vector3d> truth;
    for (const auto& image : truth_->images) truth[image.name] = image.pose.Center();
    Eigen::Matrix3Xd src(3, model.images.size()), dst(3, model.images.size());
    int k = 0;
    for (const auto& [id, image] : model.images) {
      src.col(k) = image.pose.Center();
      dst.col(k++) = truth.at(image.name);
    }
    const Eigen::Matrix4d t = align ? Eigen::umeyama(src, dst, true) : Eigen::Matrix4d::Identity();
    double sum2 = 0;
    for (int i = 0; i < src.cols(); ++i)
      sum2 += ((t * src.col(i).homogeneous()).head<3>() - dst.col(i)).squaredNorm();
    return std::sqrt(sum2 / src.cols());
  }

  static inline std::string skip_;
  static inline fs::path dir_;
  static inline std::unique_ptr<scenes::ColmapTextModel> truth_;
  static inline std::unique_ptr<ColmapDriver> driver_;
  static inline std::string images_, database_, model_dir_;
};

// Registration, georegistration and triangulation with known poses.
TEST_F(ColmapOnSimulatedOrbit, RegistersAlignsAndTriangulatesInTheSceneFrame) {
  {
    SCOPED_TRACE("mapper");
    const SparseModel model = ReadSparseModel(model_dir_);
    std::printf("COLMAP registered %zu of %d simulated photos, %zu points\n", model.images.size(),
                kPhotos, model.points.size());
    EXPECT_GE(static_cast<double>(model.images.size()), 0.95 * kPhotos);
    const double rms = CentreRms(model, true);
    std::printf("camera centre RMS after similarity alignment: %.3f m (orbit radius 85 m)\n", rms);
    EXPECT_LT(rms, 0.5);
    for (const auto& call : driver_->calls()) {
      EXPECT_TRUE(fs::exists(call.log_path)) << call.stage;
      EXPECT_NE(call.command.find(call.stage), std::string::npos);
    }
  }
  SCOPED_TRACE("model_aligner");
  const fs::path reference = dir_ / "reference.txt";
  {
    std::ofstream out(reference);
    out.precision(12);
    for (const auto& image : truth_->images) {
      const Eigen::Vector3d c = image.pose.Center();
      out << image.name << " " << c.x() << " " << c.y() << " " << c.z() << "\n";
    }
  }
  const std::string aligned = (dir_ / "work/aligned").string();
  driver_->AlignToReference(model_dir_, reference.string(), aligned, 1.0);
  const double rms = CentreRms(ReadSparseModel(aligned), false);
  std::printf("camera centre RMS in ENU after model_aligner: %.3f m\n", rms);
  EXPECT_LT(rms, 0.5);

  SCOPED_TRACE("position priors");
  SparseModel adjusted = ReadSparseModel(aligned);
  std::map<std::string, PositionPrior> priors;
  for (const auto& image : truth_->images)
    priors[image.name] = {image.pose.Center(), Eigen::Vector3d(0.02, 0.02, 0.02)};
  PositionPriorBaOptions ba;
  ba.refine_distortion = false;  // the simulator's camera is a pinhole
  const PositionPriorBaReport report = AdjustWithPositionPriors(adjusted, priors, ba);
  std::printf("%s\n", report.Summary().c_str());
  EXPECT_LT(report.final_centre_rms_m, std::min(0.05, rms));
  EXPECT_LT(report.final_reprojection_rms_px, 1.0);
  EXPECT_NEAR(CentreRms(adjusted, false), report.final_centre_rms_m, 1e-9);

  SCOPED_TRACE("point_triangulator");
  const std::string out = (dir_ / "work/known").string();
  driver_->TriangulateKnownPoses(database_, images_, (dir_ / "flight/true/sparse").string(), out);
  const SparseModel known = ReadSparseModel(out);
  ASSERT_GT(known.points.size(), 1000u);
  scenes::Mesh cloud;
  for (const auto& [id, p] : known.points) cloud.vertices.push_back(p.xyz);
  scenes::SceneOptions scene_options;
  const scenes::Scene scene = scenes::GenerateScene(scene_options);
  // 800 px photos 85-120 m away: one pixel is about 0.2 m on the surface.
  EvaluationOptions options;
  options.taus_m = {0.1, 0.2, 0.4};
  options.sample_spacing_m = 0.5;
  const EvaluationResult r = Evaluate(scene.mesh, cloud, {}, options);
  std::printf(
      "%zu triangulated points: median error %.3f m, precision at 0.2 / 0.4 m: %.3f / %.3f\n",
      known.points.size(), r.accuracy_median_m, r.scores[1].precision, r.scores[2].precision);
  EXPECT_LT(r.accuracy_median_m, 0.1);    // half a pixel
  EXPECT_GT(r.scores[2].precision, 0.9);  // two pixels
}

TEST(ColmapDriver, MissingExecutableIsAClearError) {
  testing::TempDir dir;
  ColmapOptions options;
  options.executable = "colmap-that-does-not-exist";
  ColmapDriver driver(options, dir.path().string());
  try {
    driver.ExtractFeatures(dir.File("images"), dir.File("db.db"));
    FAIL() << "expected ExternalToolError";
  } catch (const ExternalToolError& e) {
    EXPECT_NE(std::string(e.what()).find("install COLMAP"), std::string::npos) << e.what();
  }
}

TEST(ColmapDriver, RefusesBadOptions) {
  ColmapOptions options;
  options.camera_model = "FISHEYE9";
  EXPECT_THROW(options.Check(), BadInputError);
  options = ColmapOptions{};
  options.timeout_s = 0;
  EXPECT_THROW(options.Check(), BadInputError);
  options = ColmapOptions{};
  options.sift_first_octave = 1;
  EXPECT_THROW(options.Check(), BadInputError);
  options.sift_first_octave = 0;
  EXPECT_NO_THROW(options.Check());
}

TEST(SparseModel, MissingFolderIsBadInput) {
  EXPECT_THROW(ReadSparseModel("/nonexistent/model"), BadInputError);
}

}  // namespace
}  // namespace aeroscan::reconstruction
