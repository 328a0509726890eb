// Camera pose, world→camera as in COLMAP's images.txt: x_cam = R x_world + t,
// centre C = -Rᵀ t. World is local ENU (x east, y north, z up).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace aeroscan::scenes {

struct Pose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d Center() const { return -R.transpose() * t; }
  Eigen::Vector3d ToCamera(const Eigen::Vector3d& world) const { return R * world + t; }
  Eigen::Vector3d ToWorld(const Eigen::Vector3d& camera) const {
    return R.transpose() * (camera - t);
  }
  // Viewing direction (camera +z) in world coordinates.
  Eigen::Vector3d Forward() const { return R.row(2).transpose(); }
  Eigen::Quaterniond Rotation() const { return Eigen::Quaterniond(R); }
};

// Drone attitude at the boundaries: heading clockwise from north, gimbal pitch
// from the horizontal (negative down, −π/2 straight down), roll zero.
// Radians here; files and the command line use degrees.
struct DroneAttitude {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // ENU metres
  double heading_rad = 0;
  double pitch_rad = 0;
};

// The one mapping between attitude and pose, both ways. The image's x axis is
// horizontal (roll zero), so heading is defined at every pitch, nadir included.
Pose PoseFromAttitude(const DroneAttitude& attitude);
DroneAttitude AttitudeFromPose(const Pose& pose);

// Wraps an angle in radians to [0, 2π).
double WrapTwoPi(double angle_rad);

constexpr double kPi = 3.14159265358979323846;
inline double DegToRad(double deg) { return deg * kPi / 180.0; }
inline double RadToDeg(double rad) { return rad * 180.0 / kPi; }

}  // namespace aeroscan::scenes
