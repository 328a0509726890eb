// The proof that rendered photos look real enough: COLMAP's own pipeline
// (SIFT on CPU, sequential matching in flight order, incremental mapping)
// registers a simulated orbit of the block scene, and the cameras it finds
// agree with the true ones up to a similarity transform.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <map>

#include "scenes/colmap_model.h"
#include "tests/apps/cli_runner.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;

int RunLogged(const std::string& command, const fs::path& log) {
  const std::string line = "timeout 900 " + command + " >'" + log.string() + "' 2>&1";
  const int status = std::system(line.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ColmapRegistration, RegistersAtLeast95PercentOfASimulatedOrbit) {
  if (std::system("command -v colmap >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed (scripts/install_deps.sh installs it)";
  }
  const fs::path dir = fs::temp_directory_path() / ("aeroscan_colmap_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  // 24 photos, 800 px wide, one ring around the block: a small first flight.
  auto r = testing::RunAeroscan("orbit --scene block --ring 85,62 --target-height 12 --step 15 -o plan.json", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = testing::RunAeroscan("simulate --scene block --plan plan.json --image-width 800 --no-depth -o flight", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path images = dir / "flight" / "images", db = dir / "database.db";
  const fs::path sparse = dir / "sparse", text = dir / "text";
  fs::create_directories(sparse);
  fs::create_directories(text);
  ASSERT_EQ(RunLogged("colmap feature_extractor --database_path " + db.string() + " --image_path " +
                    images.string() +
                    " --ImageReader.single_camera 1 --ImageReader.camera_model PINHOLE"
                    " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2",
                dir / "feature_extractor.log"), 0);
  ASSERT_EQ(RunLogged("colmap sequential_matcher --database_path " + db.string() +
                    " --SiftMatching.use_gpu 0 --SequentialMatching.overlap 6"
                    " --SequentialMatching.quadratic_overlap 0",
                dir / "matcher.log"), 0);
  ASSERT_EQ(RunLogged("colmap mapper --database_path " + db.string() + " --image_path " + images.string() +
                    " --output_path " + sparse.string() + " --Mapper.num_threads 2",
                dir / "mapper.log"), 0);
  // Take the largest model the mapper wrote.
  size_t best = 0;
  scenes::ColmapTextModel model;
  for (const auto& entry : fs::directory_iterator(sparse)) {
    const fs::path out = text / entry.path().filename();
    fs::create_directories(out);  // model_converter needs it to exist
    ASSERT_EQ(RunLogged("colmap model_converter --input_path " + entry.path().string() + " --output_path " +
                      out.string() + " --output_type TXT",
                  dir / "converter.log"), 0);
    scenes::ColmapTextModel m = scenes::ReadColmapTextModel(out.string());
    if (m.images.size() > best) {
      best = m.images.size();
      model = std::move(m);
    }
  }
  const int photos = 24;
  std::printf("COLMAP registered %zu of %d simulated photos\n", best, photos);
  EXPECT_GE(static_cast<double>(best), 0.95 * photos);

  // Registered centres match the true ones after a similarity transform.
  const scenes::ColmapTextModel truth = scenes::ReadColmapTextModel((dir / "flight" / "true" / "sparse").string());
  std::map<std::string, Eigen::Vector3d> true_centres;
  for (const auto& image : truth.images) true_centres[image.name] = image.pose.Center();
  Eigen::Matrix3Xd src(3, model.images.size()), dst(3, model.images.size());
  for (size_t i = 0; i < model.images.size(); ++i) {
    src.col(i) = model.images[i].pose.Center();
    dst.col(i) = true_centres.at(model.images[i].name);
  }
  const Eigen::Matrix4d similarity = Eigen::umeyama(src, dst, true);
  double sum2 = 0;
  for (int i = 0; i < src.cols(); ++i) {
    const Eigen::Vector3d p = (similarity * src.col(i).homogeneous()).head<3>();
    sum2 += (p - dst.col(i)).squaredNorm();
  }
  const double rms = std::sqrt(sum2 / src.cols());
  std::printf("camera centre RMS after similarity alignment: %.3f m (orbit radius 85 m)\n", rms);
  EXPECT_LT(rms, 0.5);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aeroscan
