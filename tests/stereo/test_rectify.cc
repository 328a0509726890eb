#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "scenes/camera.h"
#include "scenes/pose.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"
#include "stereo/rectify.h"
#include "stereo/sgm.h"

namespace aeroscan::stereo {
namespace {

PinholeIntrinsics ToIntrinsics(const scenes::Camera& c) {
  PinholeIntrinsics k;
  k.width = c.width;
  k.height = c.height;
  k.fx = c.fx;
  k.fy = c.fy;
  k.cx = c.cx;
  k.cy = c.cy;
  k.k1 = c.k1;
  k.k2 = c.k2;
  return k;
}

RigidPose ToPose(const scenes::Pose& p) {
  RigidPose r;
  for (int i = 0; i < 9; ++i) r.R[i] = p.R(i / 3, i % 3);
  for (int i = 0; i < 3; ++i) r.t[i] = p.t[i];
  return r;
}

Image ToImage(const scenes::RenderedImage& im) {
  Image out;
  out.width = im.width;
  out.height = im.height;
  out.channels = 3;
  out.data8 = im.rgb;
  return out;
}

// Two views of the block scene: the right one 3 m to the side, turned 4°
// and pitched 2° against the left, so the pair is far from rectified.
struct Rig {
  scenes::Camera camera;
  scenes::Pose left, right;
};

Rig MakeRig() {
  Rig rig;
  rig.camera = scenes::Camera::FromFov(320, 240, 60.0 * scenes::kPi / 180.0);
  scenes::DroneAttitude a;
  a.center = Eigen::Vector3d(-50, -50, 45);
  a.heading_rad = scenes::DegToRad(45);
  a.pitch_rad = scenes::DegToRad(-35);
  rig.left = scenes::PoseFromAttitude(a);
  scenes::DroneAttitude b = a;
  b.center += 3.0 * rig.left.R.row(0).transpose() + 0.3 * rig.left.R.row(1).transpose();
  b.heading_rad += scenes::DegToRad(4);
  b.pitch_rad += scenes::DegToRad(2);
  rig.right = scenes::PoseFromAttitude(b);
  return rig;
}

TEST(Rectify, WorldPointsLandOnOneRowWithTheirTrueDepth) {
  const Rig rig = MakeRig();
  const StereoRectification r = ComputeRectification(ToIntrinsics(rig.camera), ToPose(rig.left),
                                                     ToIntrinsics(rig.camera), ToPose(rig.right));
  EXPECT_NEAR(r.baseline, std::sqrt(9.0 + 0.09), 1e-6);
  const Eigen::Vector3d points[] = {{0, 0, 0}, {10, -5, 8}, {-20, 15, 2}, {5, 25, 12}};
  for (const Eigen::Vector3d& w : points) {
    const Eigen::Vector3d cl = rig.left.ToCamera(w), cr = rig.right.ToCamera(w);
    ASSERT_GT(cl.z(), 0);
    const Eigen::Vector2d pl = rig.camera.Project(cl), pr = rig.camera.Project(cr);
    const auto ql = r.ToRectified(pl.x(), pl.y(), true), qr = r.ToRectified(pr.x(), pr.y(), false);
    EXPECT_NEAR(ql[1], qr[1], 1e-6) << "rows differ";
    const double disparity = ql[0] - qr[0];
    ASSERT_GT(disparity, 0);
    // Depth along the rectified axis = z of the point in the rectified frame.
    Eigen::Matrix3d r1;
    for (int i = 0; i < 9; ++i) r1(i / 3, i % 3) = r.rotation_left[i];
    EXPECT_NEAR(r.DepthFromDisparity(disparity), (r1 * cl).z(), 1e-6 * cl.z());
  }
}

TEST(Rectify, SgmOnARenderedUnrectifiedPairGivesTrueDepthInTheLeftView) {
  const Rig rig = MakeRig();
  scenes::SceneOptions so;
  const scenes::Scene scene = scenes::GenerateScene(so);
  const scenes::Renderer renderer(scene.mesh);
  scenes::RenderOptions ro;
  ro.samples_per_pixel = 4;
  const scenes::RenderedImage left = renderer.Render(rig.camera, rig.left, ro);
  ro.seed = 1;
  const scenes::RenderedImage right = renderer.Render(rig.camera, rig.right, ro);
  const StereoRectification r = ComputeRectification(ToIntrinsics(rig.camera), ToPose(rig.left),
                                                     ToIntrinsics(rig.camera), ToPose(rig.right));
  const Image rl = RectifyImage(ToImage(left), r, true),
              rr = RectifyImage(ToImage(right), r, false);
  SgmOptions o;
  o.num_disparities = 64;
  o.threads = 2;
  const SgmResult s = ComputeDisparity(rl, rr, o);
  const FloatImage depth = DepthInLeftView(s.disparity, r);
  std::vector<double> rel;
  int known = 0;
  for (std::size_t i = 0; i < depth.data.size(); ++i) {
    const float truth = left.depth[i];
    if (!std::isfinite(truth)) continue;
    ++known;
    if (std::isfinite(depth.data[i])) rel.push_back(std::abs(depth.data[i] - truth) / truth);
  }
  std::printf("depth at %zu of %d pixels with true depth\n", rel.size(), known);
  ASSERT_GT(rel.size(), 0.5 * known);
  std::sort(rel.begin(), rel.end());
  std::printf("relative depth error: median %.4f, 90th percentile %.4f\n", rel[rel.size() / 2],
              rel[rel.size() * 9 / 10]);
  EXPECT_LT(rel[rel.size() / 2], 0.01) << "median relative depth error";
  EXPECT_LT(rel[rel.size() * 9 / 10], 0.05) << "90th percentile";
}

TEST(Rectify, RejectsCoincidentCentresAndSwappedViews) {
  const Rig rig = MakeRig();
  const PinholeIntrinsics k = ToIntrinsics(rig.camera);
  EXPECT_THROW(ComputeRectification(k, ToPose(rig.left), k, ToPose(rig.left)),
               std::invalid_argument);
  EXPECT_THROW(ComputeRectification(k, ToPose(rig.right), k, ToPose(rig.left)),
               std::invalid_argument);
}

}  // namespace
}  // namespace aeroscan::stereo
