// Tests for scenes/pose.h: the one mapping between drone attitude (centre,
// heading clockwise from north, gimbal pitch) and a COLMAP world→camera pose.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::scenes {
namespace {

constexpr double kTwoPi = 2 * kPi;

// Signed difference a − b folded into [−π, π].
double AngleDiff(double a, double b) { return std::remainder(a - b, kTwoPi); }

// A plain 1920 x 1080 pinhole camera, no distortion.
Camera TestCamera() {
  Camera c;
  c.width = 1920;
  c.height = 1080;
  c.fx = c.fy = 1000;
  c.cx = 960;
  c.cy = 540;
  return c;
}

Pose PoseAt(const Eigen::Vector3d& center, double heading_deg, double pitch_deg) {
  DroneAttitude a;
  a.center = center;
  a.heading_rad = DegToRad(heading_deg);
  a.pitch_rad = DegToRad(pitch_deg);
  return PoseFromAttitude(a);
}

Eigen::Vector2d PixelOf(const Pose& pose, const Eigen::Vector3d& world) {
  return TestCamera().Project(pose.ToCamera(world));
}

TEST(Pose, RoundTripsAttitudeAtAllHeadingsAndPitches) {
  const Eigen::Vector3d center(12.5, -340.25, 87.75);
  for (int heading = 0; heading <= 360; heading += 15) {
    for (int pitch = -90; pitch <= 30; pitch += 5) {
      SCOPED_TRACE(testing::Message() << "heading " << heading << " pitch " << pitch);
      DroneAttitude in;
      in.center = center;
      in.heading_rad = DegToRad(heading);
      in.pitch_rad = DegToRad(pitch);
      const DroneAttitude out = AttitudeFromPose(PoseFromAttitude(in));
      EXPECT_NEAR(AngleDiff(out.heading_rad, in.heading_rad), 0, 1e-9);
      EXPECT_GE(out.heading_rad, 0);
      EXPECT_LT(out.heading_rad, kTwoPi);
      EXPECT_NEAR(out.pitch_rad, in.pitch_rad, 1e-9);
      EXPECT_NEAR((out.center - in.center).norm(), 0, 1e-9);
    }
  }
}

TEST(Pose, RotationIsOrthonormalWithDeterminantOne) {
  for (int heading = 0; heading < 360; heading += 15) {
    for (int pitch = -90; pitch <= 30; pitch += 5) {
      SCOPED_TRACE(testing::Message() << "heading " << heading << " pitch " << pitch);
      const Pose pose = PoseAt({1, 2, 3}, heading, pitch);
      EXPECT_LT((pose.R * pose.R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(pose.R.determinant(), 1.0, 1e-12);
    }
  }
}

TEST(Pose, CenterEqualsInputCentre) {
  const Eigen::Vector3d center(-1234.5, 678.25, 120.0);
  for (int heading = 0; heading < 360; heading += 45) {
    for (int pitch = -90; pitch <= 30; pitch += 30) {
      const Pose pose = PoseAt(center, heading, pitch);
      EXPECT_LT((pose.Center() - center).norm(), 1e-9) << heading << " " << pitch;
      EXPECT_LT(pose.ToCamera(center).norm(), 1e-9);
    }
  }
}

TEST(Pose, ToWorldInvertsToCamera) {
  const Pose pose = PoseAt({5, -7, 30}, 33, -47);
  const Eigen::Vector3d p(14.5, 3.25, -2);
  EXPECT_LT((pose.ToWorld(pose.ToCamera(p)) - p).norm(), 1e-12);
}

TEST(Pose, HeadingZeroPitchZeroLooksNorth) {
  const Pose pose = PoseAt({0, 0, 10}, 0, 0);
  EXPECT_LT((pose.Forward() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(Pose, PointStraightAheadProjectsToPrincipalPoint) {
  const Pose pose = PoseAt({0, 0, 10}, 0, 0);
  const Camera cam = TestCamera();
  const Eigen::Vector3d in_camera = pose.ToCamera({0, 20, 10});
  EXPECT_NEAR(in_camera.z(), 20, 1e-12);  // depth along the view
  const Eigen::Vector2d px = PixelOf(pose, {0, 20, 10});
  EXPECT_NEAR(px.x(), cam.cx, 1e-9);
  EXPECT_NEAR(px.y(), cam.cy, 1e-9);
}

TEST(Pose, PointToTheEastProjectsRightOfCentreByFocalOverDepth) {
  // Looking north, east is to the right: x = cx + fx * 1 / 20.
  const Pose pose = PoseAt({0, 0, 10}, 0, 0);
  const Camera cam = TestCamera();
  const Eigen::Vector2d px = PixelOf(pose, {1, 20, 10});
  EXPECT_NEAR(px.x(), cam.cx + cam.fx * 1.0 / 20.0, 1e-9);
  EXPECT_NEAR(px.y(), cam.cy, 1e-9);
}

TEST(Pose, PointBelowProjectsBelowCentreBecauseImageYPointsDown) {
  const Pose pose = PoseAt({0, 0, 10}, 0, 0);
  const Camera cam = TestCamera();
  const Eigen::Vector2d px = PixelOf(pose, {0, 20, 9});
  EXPECT_GT(px.y(), cam.cy);
  EXPECT_NEAR(px.y(), cam.cy + cam.fy * 1.0 / 20.0, 1e-9);
  EXPECT_NEAR(px.x(), cam.cx, 1e-9);
}

TEST(Pose, NadirAtHeadingZeroPutsNorthAtTheTopOfTheImage) {
  const Pose pose = PoseAt({0, 0, 10}, 0, -90);
  const Camera cam = TestCamera();
  EXPECT_LT((pose.Forward() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  // Straight below projects to the principal point.
  const Eigen::Vector2d below = PixelOf(pose, {0, 0, 0});
  EXPECT_NEAR(below.x(), cam.cx, 1e-9);
  EXPECT_NEAR(below.y(), cam.cy, 1e-9);
  // North of the camera: above the centre, same column.
  const Eigen::Vector2d north = PixelOf(pose, {0, 5, 0});
  EXPECT_LT(north.y(), cam.cy);
  EXPECT_NEAR(north.y(), cam.cy - cam.fy * 5.0 / 10.0, 1e-9);
  EXPECT_NEAR(north.x(), cam.cx, 1e-9);
  // East: to the right.
  const Eigen::Vector2d east = PixelOf(pose, {5, 0, 0});
  EXPECT_NEAR(east.x(), cam.cx + cam.fx * 5.0 / 10.0, 1e-9);
  EXPECT_NEAR(east.y(), cam.cy, 1e-9);
}

TEST(Pose, NadirAtHeadingNinetyPutsEastAtTheTopOfTheImage) {
  const Pose pose = PoseAt({0, 0, 10}, 90, -90);
  const Camera cam = TestCamera();
  const Eigen::Vector2d east = PixelOf(pose, {5, 0, 0});
  EXPECT_LT(east.y(), cam.cy);
  EXPECT_NEAR(east.y(), cam.cy - cam.fy * 5.0 / 10.0, 1e-9);
  EXPECT_NEAR(east.x(), cam.cx, 1e-9);
  // Facing east from above, south is to the right.
  const Eigen::Vector2d south = PixelOf(pose, {0, -5, 0});
  EXPECT_NEAR(south.x(), cam.cx + cam.fx * 5.0 / 10.0, 1e-9);
  EXPECT_NEAR(south.y(), cam.cy, 1e-9);
}

TEST(Pose, HeadingNinetyPitchZeroLooksEast) {
  const Pose pose = PoseAt({0, 0, 10}, 90, 0);
  const Camera cam = TestCamera();
  EXPECT_LT((pose.Forward() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);
  const Eigen::Vector2d ahead = PixelOf(pose, {20, 0, 10});
  EXPECT_NEAR(ahead.x(), cam.cx, 1e-9);
  EXPECT_NEAR(ahead.y(), cam.cy, 1e-9);
  // Facing east, south is to the right.
  const Eigen::Vector2d south = PixelOf(pose, {20, -1, 10});
  EXPECT_NEAR(south.x(), cam.cx + cam.fx / 20.0, 1e-9);
}

TEST(Pose, HeadingIsClockwiseFromNorth) {
  // Heading 180 looks south, 270 looks west.
  EXPECT_LT((PoseAt({0, 0, 0}, 180, 0).Forward() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-12);
  EXPECT_LT((PoseAt({0, 0, 0}, 270, 0).Forward() - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-12);
  // Heading 45 looks north-east.
  const Eigen::Vector3d ne = Eigen::Vector3d(1, 1, 0).normalized();
  EXPECT_LT((PoseAt({0, 0, 0}, 45, 0).Forward() - ne).norm(), 1e-12);
}

TEST(Pose, PositivePitchLooksUpAndNegativeLooksDown) {
  const Pose up = PoseAt({0, 0, 0}, 0, 30);
  EXPECT_NEAR(up.Forward().z(), std::sin(DegToRad(30)), 1e-12);
  const Pose down = PoseAt({0, 0, 0}, 0, -45);
  EXPECT_NEAR(down.Forward().z(), -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(down.Forward().y(), std::sqrt(0.5), 1e-12);
}

TEST(Pose, ImageXAxisStaysHorizontalAtEveryAttitude) {
  for (int heading = 0; heading < 360; heading += 15) {
    for (int pitch = -90; pitch <= 30; pitch += 5) {
      const Pose pose = PoseAt({0, 0, 0}, heading, pitch);
      EXPECT_NEAR(pose.R(0, 2), 0, 1e-15) << heading << " " << pitch;  // roll zero
      // Image down never points up.
      EXPECT_LE(pose.R(1, 2), 1e-15) << heading << " " << pitch;
    }
  }
}

TEST(Pose, RotationQuaternionMatchesMatrix) {
  const Pose pose = PoseAt({3, 4, 5}, 123, -61);
  EXPECT_LT((pose.Rotation().toRotationMatrix() - pose.R).norm(), 1e-12);
  EXPECT_NEAR(pose.Rotation().norm(), 1, 1e-12);
}

TEST(Pose, AttitudeFromPoseWrapsNegativeHeadingInput) {
  DroneAttitude in;
  in.heading_rad = DegToRad(-30);
  in.pitch_rad = DegToRad(-20);
  const DroneAttitude out = AttitudeFromPose(PoseFromAttitude(in));
  EXPECT_NEAR(out.heading_rad, DegToRad(330), 1e-12);
}

TEST(Pose, WrapTwoPiLeavesAnglesInRangeUnchanged) {
  EXPECT_EQ(WrapTwoPi(0.0), 0.0);
  EXPECT_DOUBLE_EQ(WrapTwoPi(1.0), 1.0);
  EXPECT_DOUBLE_EQ(WrapTwoPi(kPi), kPi);
  const double just_below = std::nextafter(kTwoPi, 0.0);
  EXPECT_EQ(WrapTwoPi(just_below), just_below);
}

TEST(Pose, WrapTwoPiMapsNegativeAnglesIntoRange) {
  EXPECT_NEAR(WrapTwoPi(-kPi / 2), 1.5 * kPi, 1e-15);
  EXPECT_NEAR(WrapTwoPi(-kPi), kPi, 1e-15);
  EXPECT_NEAR(WrapTwoPi(-5 * kPi / 2), 1.5 * kPi, 1e-14);
  EXPECT_NEAR(WrapTwoPi(-1.0), kTwoPi - 1.0, 1e-15);
}

TEST(Pose, WrapTwoPiMapsTwoPiAndItsMultiplesToZero) {
  EXPECT_EQ(WrapTwoPi(kTwoPi), 0.0);
  EXPECT_EQ(WrapTwoPi(2 * kTwoPi), 0.0);
  const double minus = WrapTwoPi(-kTwoPi);
  EXPECT_EQ(minus, 0.0);  // −0.0 compares equal to 0
  EXPECT_NEAR(WrapTwoPi(3 * kPi), kPi, 1e-14);
  EXPECT_NEAR(WrapTwoPi(7 * kPi / 2), 1.5 * kPi, 1e-14);
}

TEST(Pose, WrapTwoPiTinyNegativeAngleStaysBelowTwoPi) {
  // −1e−20 + 2π rounds to 2π in double; the result must still lie in [0, 2π).
  for (double tiny :
       {-1e-20, -1e-300, -std::numeric_limits<double>::denorm_min(), -1e-17, -4e-16, -1e-15}) {
    const double w = WrapTwoPi(tiny);
    EXPECT_GE(w, 0.0) << tiny;
    EXPECT_LT(w, kTwoPi) << tiny;
    EXPECT_NEAR(AngleDiff(w, tiny), 0, 1e-15) << tiny;
  }
}

TEST(Pose, WrapTwoPiResultAlwaysInHalfOpenRange) {
  for (int i = -2000; i <= 2000; ++i) {
    const double a = i * 0.0137 * kPi;
    const double w = WrapTwoPi(a);
    EXPECT_GE(w, 0.0) << a;
    EXPECT_LT(w, kTwoPi) << a;
    EXPECT_NEAR(AngleDiff(w, a), 0, 1e-12) << a;
  }
}

}  // namespace
}  // namespace aeroscan::scenes
