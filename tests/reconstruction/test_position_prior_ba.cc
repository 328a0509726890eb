// Tests for reconstruction/position_prior_ba.h: a synthetic two-strip nadir
// block whose mapped shape is bent (a dome in the camera heights, a sunken
// ground), adjusted with position priors at the true camera centres; and
// WriteSparseModelText, which carries the adjusted model to the next stage.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "base/error.h"
#include "reconstruction/position_prior_ba.h"
#include "reconstruction/sparse_model.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

struct Block {
  SparseModel truth, mapped;
  std::map<std::string, PositionPrior> priors;
};

scenes::Camera BlockCamera() {
  scenes::Camera c;
  c.width = 800;
  c.height = 600;
  c.fx = c.fy = 700;
  c.cx = 400;
  c.cy = 300;
  c.k1 = -0.15;
  c.k2 = 0.05;
  return c;
}

// Two strips of 8 nadir photos 40 m above a rough ground, flown in opposite
// directions; observations with 0.3 px noise.
Block MakeBlock() {
  Block b;
  std::mt19937 rng(7);
  std::normal_distribution<double> pixel_noise(0, 0.3);
  std::uniform_real_distribution<double> uniform(0, 1);
  const scenes::Camera camera = BlockCamera();
  b.truth.cameras[1] = camera;
  // Nadir: camera x east, y south, z down; the return strip turned 180°.
  const Eigen::Matrix3d down = (Eigen::Matrix3d() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  const Eigen::Matrix3d turned =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down;
  int id = 1;
  for (int strip = 0; strip < 2; ++strip) {
    for (int i = 0; i < 8; ++i, ++id) {
      SparseImage image;
      image.image_id = id;
      image.camera_id = 1;
      image.name = "P" + std::to_string(id) + ".JPG";
      const Eigen::Vector3d centre(strip ? 28 - 4.0 * i : 4.0 * i, 12.0 * strip, 40);
      image.pose.R = strip ? turned : down;
      image.pose.t = -image.pose.R * centre;
      b.truth.images[id] = image;
      b.priors[image.name] = {centre, Eigen::Vector3d(0.02, 0.02, 0.03)};
    }
  }
  std::int64_t point_id = 1;
  for (int n = 0; n < 1500; ++n) {
    SparsePoint p;
    p.xyz = {-12 + 52 * uniform(rng), -16 + 44 * uniform(rng),
             3 * std::sin(0.3 * n) * uniform(rng)};
    for (auto& [image_id, image] : b.truth.images) {
      const Eigen::Vector3d pc = image.pose.ToCamera(p.xyz);
      const Eigen::Vector2d px = camera.Project(pc);
      if (pc.z() <= 0 || px.x() < 0 || px.y() < 0 || px.x() > camera.width ||
          px.y() > camera.height)
        continue;
      p.track.emplace_back(image_id, static_cast<int>(image.points2d.size()));
      image.points2d.push_back(px + Eigen::Vector2d(pixel_noise(rng), pixel_noise(rng)));
      image.point3d_ids.push_back(point_id);
    }
    if (p.track.size() >= 2) b.truth.points[point_id] = p;
    ++point_id;
  }
  // The mapped model: camera heights bent into a dome of 0.6 m, the photos
  // tilted a little, the ground 0.4 m too low.
  b.mapped = b.truth;
  for (auto& [image_id, image] : b.mapped.images) {
    Eigen::Vector3d c = image.pose.Center();
    const double r2 = (c.head<2>() - Eigen::Vector2d(14, 6)).squaredNorm() / (16.0 * 16.0);
    c.z() += 0.6 * (1 - r2);
    c.x() += 0.2 * (uniform(rng) - 0.5);
    image.pose.R = Eigen::AngleAxisd(0.004 * (uniform(rng) - 0.5), Eigen::Vector3d::UnitX())
                       .toRotationMatrix() *
                   image.pose.R;
    image.pose.t = -image.pose.R * c;
  }
  for (auto& [pid, p] : b.mapped.points) p.xyz.z() -= 0.4;
  return b;
}

double PointRms(const SparseModel& a, const SparseModel& b) {
  double sum = 0;
  for (const auto& [id, p] : a.points) sum += (p.xyz - b.points.at(id).xyz).squaredNorm();
  return std::sqrt(sum / a.points.size());
}

TEST(PositionPriorBa, PriorsStraightenABentBlock) {
  Block b = MakeBlock();
  ASSERT_GT(b.truth.points.size(), 1000u);
  const double points_before = PointRms(b.mapped, b.truth);
  PositionPriorBaOptions options;
  options.refine_distortion = false;
  const PositionPriorBaReport report = AdjustWithPositionPriors(b.mapped, b.priors, options);
  std::printf("[ position priors ] %s; points %.3f m RMS from the truth before\n",
              report.Summary().c_str(), points_before);
  EXPECT_EQ(report.images, 16);
  EXPECT_EQ(report.priors, 16);
  EXPECT_GT(report.initial_centre_rms_m, 0.3);
  EXPECT_LT(report.final_centre_rms_m, 0.03);
  EXPECT_GT(report.initial_reprojection_rms_px, 1.0);
  EXPECT_LT(report.final_reprojection_rms_px, 0.45);  // the 0.3 px noise, per axis
  EXPECT_TRUE(report.converged) << report.Summary();
  // The points follow the cameras back to the true surface.
  EXPECT_GT(points_before, 0.35);
  EXPECT_LT(PointRms(b.mapped, b.truth), 0.05);
  int matched = 0;
  std::map<std::string, Eigen::Vector3d> centres;
  for (const auto& [name, prior] : b.priors) centres[name] = prior.position;
  EXPECT_LT(CentreRms(b.mapped, centres, &matched), 0.03);
  EXPECT_EQ(matched, 16);
}

TEST(PositionPriorBa, RefinesDistortionButNotFocalLength) {
  Block b = MakeBlock();
  b.mapped.cameras[1].k1 = -0.1;
  b.mapped.cameras[1].k2 = 0;
  const PositionPriorBaReport report = AdjustWithPositionPriors(b.mapped, b.priors);
  const scenes::Camera& c = b.mapped.cameras.at(1);
  EXPECT_NEAR(c.k1, -0.15, 0.01) << report.Summary();
  EXPECT_NEAR(c.k2, 0.05, 0.02);
  EXPECT_EQ(c.fx, 700);
  EXPECT_EQ(c.cx, 400);
  EXPECT_LT(report.final_reprojection_rms_px, 0.45);
  EXPECT_LT(report.final_centre_rms_m, 0.03);
}

TEST(PositionPriorBa, RefusesTooFewPriorsAndBadSigmas) {
  Block b = MakeBlock();
  std::map<std::string, PositionPrior> two(b.priors.begin(), std::next(b.priors.begin(), 2));
  EXPECT_THROW(AdjustWithPositionPriors(b.mapped, two), BadInputError);
  auto bad = b.priors;
  bad.begin()->second.sigma_m.z() = 0;
  EXPECT_THROW(AdjustWithPositionPriors(b.mapped, bad), BadInputError);
  PositionPriorBaOptions options;
  options.huber_px = -1;
  EXPECT_THROW(AdjustWithPositionPriors(b.mapped, b.priors, options), BadInputError);
}

TEST(SparseModelText, WritesWhatReadsBack) {
  const Block b = MakeBlock();
  SparseModel model = b.truth;
  model.cameras[1].p1 = 0.001;
  model.cameras[1].k3 = -0.01;  // FULL_OPENCV
  const fs::path dir =
      fs::temp_directory_path() / ("aeroscan_sparse_text_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "cameras.bin") << "stale";  // a binary model would be read first
  WriteSparseModelText(model, dir.string());
  EXPECT_FALSE(fs::exists(dir / "cameras.bin"));
  const SparseModel back = ReadSparseModel(dir.string());
  ASSERT_EQ(back.images.size(), model.images.size());
  ASSERT_EQ(back.points.size(), model.points.size());
  EXPECT_EQ(back.cameras.at(1).DistortionCoefficients(),
            model.cameras.at(1).DistortionCoefficients());
  for (const auto& [id, image] : model.images) {
    const SparseImage& other = back.images.at(id);
    EXPECT_EQ(other.name, image.name);
    EXPECT_LT((other.pose.Center() - image.pose.Center()).norm(), 1e-9);
    ASSERT_EQ(other.points2d.size(), image.points2d.size());
    EXPECT_EQ(other.point3d_ids, image.point3d_ids);
  }
  for (const auto& [id, p] : model.points) {
    EXPECT_EQ(back.points.at(id).track, p.track);
    EXPECT_LT((back.points.at(id).xyz - p.xyz).norm(), 1e-12);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aeroscan::reconstruction
