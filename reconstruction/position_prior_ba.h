// Bundle adjustment of a georeferenced sparse model with camera-position
// priors: the photos' GNSS/RTK positions enter the adjustment as
// observations with their accuracy, as survey-grade photogrammetry does,
// instead of only fixing a similarity afterwards. A nadir block flown in
// few strips cannot tell a bend of its own shape (the "dome" of an
// imperfect lens model) from the terrain; RTK positions can.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

#include "reconstruction/sparse_model.h"

namespace aeroscan::reconstruction {

struct PositionPrior {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // model frame (ENU metres)
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Ones();   // standard deviation per axis
};

struct PositionPriorBaOptions {
  // Reprojection residuals beyond this many pixels count linearly (Huber).
  double huber_px = 1.0;
  // Refine the cameras' distortion terms. Focal length and principal point
  // stay: on a nadir block the focal length trades with the depth of the
  // ground (refined under RTK priors on Turin, it grew 23 % and sank the
  // ground 12 m) and the principal point with the photos' tilt.
  bool refine_distortion = true;
  int max_iterations = 100;
  int threads = 0;  // 0 = all cores
  void Check() const;
};

struct PositionPriorBaReport {
  int images = 0, points = 0, observations = 0, priors = 0;
  double initial_reprojection_rms_px = 0, final_reprojection_rms_px = 0;
  // Camera centres against the priors, metres RMS.
  double initial_centre_rms_m = 0, final_centre_rms_m = 0;
  int iterations = 0;
  bool converged = false;
  std::string Summary() const;  // one line
};

// Adjusts `model` in place: every image's pose, every point, and (with
// refine_intrinsics) its cameras. Images without a prior are adjusted too.
// Throws BadInputError when fewer than 3 registered images have a prior or
// an option is out of range.
PositionPriorBaReport AdjustWithPositionPriors(SparseModel& model,
                                               const std::map<std::string, PositionPrior>& priors,
                                               const PositionPriorBaOptions& options = {});

}  // namespace aeroscan::reconstruction
