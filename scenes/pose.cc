#include "scenes/pose.h"

#include <algorithm>
#include <cmath>

namespace aeroscan::scenes {

double WrapTwoPi(double angle_rad) {
  double a = std::fmod(angle_rad, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  if (a >= 2 * kPi) a = 0;  // fmod of values just below 0 can round up to 2π
  return a;
}

Pose PoseFromAttitude(const DroneAttitude& attitude) {
  const double sh = std::sin(attitude.heading_rad), ch = std::cos(attitude.heading_rad);
  const double sp = std::sin(attitude.pitch_rad), cp = std::cos(attitude.pitch_rad);
  const Eigen::Vector3d forward(cp * sh, cp * ch, sp);
  const Eigen::Vector3d right(ch, -sh, 0);  // horizontal: roll is zero
  const Eigen::Vector3d down = forward.cross(right);
  Pose pose;
  pose.R.row(0) = right.transpose();
  pose.R.row(1) = down.transpose();
  pose.R.row(2) = forward.transpose();
  pose.t = -pose.R * attitude.center;
  return pose;
}

DroneAttitude AttitudeFromPose(const Pose& pose) {
  DroneAttitude attitude;
  attitude.center = pose.Center();
  const Eigen::Vector3d right = pose.R.row(0).transpose();
  const Eigen::Vector3d forward = pose.R.row(2).transpose();
  // right = (cos h, −sin h, 0) at every pitch, so heading stays defined at nadir.
  attitude.heading_rad = WrapTwoPi(std::atan2(-right.y(), right.x()));
  attitude.pitch_rad = std::asin(std::clamp(forward.z(), -1.0, 1.0));
  return attitude;
}

}  // namespace aeroscan::scenes
