#include "reconstruction/position_prior_ba.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "base/error.h"
#include "base/option_check.h"
#include "scenes/camera.h"

namespace aeroscan::reconstruction {
namespace {

// Intrinsics as one block: fx, fy, cx, cy, then the distortion in the order
// scenes::DistortNormalised takes it (k1, k2, p1, p2, k3, k4, k5, k6).
using Intrinsics = std::array<double, 12>;

Intrinsics ToIntrinsics(const scenes::Camera& c) {
  const auto k = c.DistortionCoefficients();
  return {c.fx, c.fy, c.cx, c.cy, k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7]};
}

void FromIntrinsics(const Intrinsics& p, scenes::Camera* c) {
  c->fx = p[0], c->fy = p[1], c->cx = p[2], c->cy = p[3];
  c->k1 = p[4], c->k2 = p[5], c->p1 = p[6], c->p2 = p[7];
  c->k3 = p[8], c->k4 = p[9], c->k5 = p[10], c->k6 = p[11];
}

// Pixel residual of one observation; the pose is the rotation world ->
// camera (quaternion w, x, y, z) and the camera centre in the world, so that
// a position prior acts on a parameter block of its own.
struct ReprojectionResidual {
  explicit ReprojectionResidual(const Eigen::Vector2d& observed)
      : u(observed.x()), v(observed.y()) {}

  template <typename T>
  bool operator()(const T* rotation, const T* centre, const T* point, const T* intrinsics,
                  T* residual) const {
    const T offset[3] = {point[0] - centre[0], point[1] - centre[1], point[2] - centre[2]};
    T p[3];
    ceres::QuaternionRotatePoint(rotation, offset, p);
    T xd, yd;
    scenes::DistortNormalised(intrinsics + 4, p[0] / p[2], p[1] / p[2], &xd, &yd);
    residual[0] = intrinsics[0] * xd + intrinsics[2] - T(u);
    residual[1] = intrinsics[1] * yd + intrinsics[3] - T(v);
    return true;
  }

  double u, v;
};

struct PositionResidual {
  explicit PositionResidual(const PositionPrior& prior) : prior(prior) {}

  template <typename T>
  bool operator()(const T* centre, T* residual) const {
    for (int a = 0; a < 3; ++a)
      residual[a] = (centre[a] - T(prior.position[a])) / T(prior.sigma_m[a]);
    return true;
  }

  PositionPrior prior;
};

struct ImageBlock {
  std::array<double, 4> rotation;  // w, x, y, z
  std::array<double, 3> centre;
};

// The adjustment's parameter blocks (poses, intrinsics, points) copied out of
// the model, its observations, and the writing back.
class PriorAdjustment {
 public:
  PriorAdjustment(const SparseModel& model, const std::map<std::string, PositionPrior>& priors)
      : model_(model), priors_(priors) {
    for (const auto& [id, camera] : model.cameras) intrinsics_[id] = ToIntrinsics(camera);
    for (const auto& [id, image] : model.images) {
      const Eigen::Quaterniond q(image.pose.R);
      const Eigen::Vector3d c = image.pose.Center();
      poses_[id] = {{q.w(), q.x(), q.y(), q.z()}, {c.x(), c.y(), c.z()}};
      if (priors.count(image.name)) ++with_priors_;
    }
  }

  int with_priors() const { return with_priors_; }
  int images() const { return static_cast<int>(poses_.size()); }
  int points() const { return static_cast<int>(points_.size()); }
  int observations() const { return static_cast<int>(observations_.size()); }

  // Every observation of a point seen at least twice, in front of its camera.
  void GatherObservations() {
    for (const auto& [point_id, point] : model_.points) {
      if (point.track.size() < 2) continue;
      auto& xyz = points_[point_id] = {point.xyz.x(), point.xyz.y(), point.xyz.z()};
      for (const auto& [image_id, index] : point.track) {
        const auto image = model_.images.find(image_id);
        if (image == model_.images.end() || index < 0 ||
            index >= static_cast<int>(image->second.points2d.size()))
          continue;
        // A point behind a camera has no pixel to be pulled towards.
        if (image->second.pose.ToCamera(point.xyz).z() <= 0) continue;
        observations_.push_back({ReprojectionResidual(image->second.points2d[index]), image_id,
                                 image->second.camera_id, xyz.data()});
      }
    }
  }

  double ReprojectionRms() {
    double sum = 0;
    for (const Observation& o : observations_) {
      double r[2];
      o.residual(poses_[o.image_id].rotation.data(), poses_[o.image_id].centre.data(), o.point,
                 intrinsics_[o.camera_id].data(), r);
      sum += r[0] * r[0] + r[1] * r[1];
    }
    return observations_.empty() ? 0.0 : std::sqrt(sum / observations_.size());
  }

  double CentreRms() {
    double sum = 0;
    for (const auto& [id, image] : model_.images) {
      const auto prior = priors_.find(image.name);
      if (prior == priors_.end()) continue;
      sum += (Eigen::Map<const Eigen::Vector3d>(poses_[id].centre.data()) - prior->second.position)
                 .squaredNorm();
    }
    return std::sqrt(sum / with_priors_);
  }

  // Robust reprojection terms, position priors on the centres, and which
  // intrinsics stay held.
  void AddTo(ceres::Problem& problem, const PositionPriorBaOptions& options) {
    for (const Observation& o : observations_) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 4, 3, 3, 12>(
              new ReprojectionResidual(o.residual)),
          new ceres::HuberLoss(options.huber_px), poses_[o.image_id].rotation.data(),
          poses_[o.image_id].centre.data(), o.point, intrinsics_[o.camera_id].data());
    }
    for (auto& [id, block] : poses_) {
      if (!problem.HasParameterBlock(block.rotation.data())) continue;
      problem.SetManifold(block.rotation.data(), new ceres::QuaternionManifold());
      const auto prior = priors_.find(model_.images.at(id).name);
      if (prior != priors_.end()) {
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PositionResidual, 3, 3>(
                                     new PositionResidual(prior->second)),
                                 nullptr, block.centre.data());
      }
    }
    for (auto& [id, p] : intrinsics_) {
      if (!problem.HasParameterBlock(p.data())) continue;
      if (!options.refine_distortion) {
        problem.SetParameterBlockConstant(p.data());
        continue;
      }
      // Held: focal lengths, principal point, and the rational terms a
      // camera without them should not grow.
      std::vector<int> held = {0, 1, 2, 3};
      for (int i = 9; i < 12; ++i) {
        if (p[i] == 0) held.push_back(i);
      }
      problem.SetManifold(p.data(), new ceres::SubsetManifold(12, held));
    }
  }

  void WriteBack(SparseModel& model) {
    for (auto& [id, image] : model.images) {
      const ImageBlock& b = poses_[id];
      const Eigen::Quaterniond q(b.rotation[0], b.rotation[1], b.rotation[2], b.rotation[3]);
      image.pose.R = q.normalized().toRotationMatrix();
      image.pose.t = -image.pose.R * Eigen::Vector3d(b.centre[0], b.centre[1], b.centre[2]);
    }
    for (auto& [id, xyz] : points_) model.points[id].xyz = {xyz[0], xyz[1], xyz[2]};
    for (auto& [id, camera] : model.cameras) {
      FromIntrinsics(intrinsics_[id], &camera);
      camera.Check("adjusted camera " + std::to_string(id));
    }
  }

 private:
  struct Observation {
    ReprojectionResidual residual;
    int image_id, camera_id;
    double* point;
  };
  const SparseModel& model_;
  const std::map<std::string, PositionPrior>& priors_;
  std::map<int, ImageBlock> poses_;
  std::map<int, Intrinsics> intrinsics_;
  std::map<std::int64_t, std::array<double, 3>> points_;
  std::vector<Observation> observations_;
  int with_priors_ = 0;
};

}  // namespace

void PositionPriorBaOptions::Check() const {
  const OptionCheck check("PositionPriorBaOptions");
  check.Require(huber_px > 0 && std::isfinite(huber_px), "huber_px", huber_px,
                "must be > 0 pixels");
  check.Require(max_iterations >= 1, "max_iterations", max_iterations, "must be at least 1");
}

std::string PositionPriorBaReport::Summary() const {
  char line[256];
  std::snprintf(line, sizeof line,
                "position-prior adjustment of %d images (%d with priors), %d points: reprojection "
                "%.3f -> %.3f px "
                "RMS, centres %.3f -> %.3f m RMS from the priors, %d iterations%s",
                images, priors, points, initial_reprojection_rms_px, final_reprojection_rms_px,
                initial_centre_rms_m, final_centre_rms_m, iterations,
                converged ? "" : " (not converged)");
  return line;
}

PositionPriorBaReport AdjustWithPositionPriors(SparseModel& model,
                                               const std::map<std::string, PositionPrior>& priors,
                                               const PositionPriorBaOptions& options) {
  options.Check();
  for (const auto& [name, prior] : priors) {
    if (!prior.position.allFinite() || !(prior.sigma_m.minCoeff() > 0) ||
        !prior.sigma_m.allFinite())
      throw BadInputError("position prior of " + name +
                          ": position must be finite and every sigma > 0 metres");
  }
  PriorAdjustment adjustment(model, priors);
  PositionPriorBaReport report;
  report.priors = adjustment.with_priors();
  if (report.priors < 3) {
    throw BadInputError("position-prior adjustment: " + std::to_string(report.priors) +
                        " registered photos have a position prior; at least 3 are needed");
  }
  adjustment.GatherObservations();
  report.initial_reprojection_rms_px = adjustment.ReprojectionRms();
  report.initial_centre_rms_m = adjustment.CentreRms();
  ceres::Problem problem;
  adjustment.AddTo(problem, options);
  report.images = adjustment.images();
  report.points = adjustment.points();
  report.observations = adjustment.observations();

  ceres::Solver::Options solver;
  solver.linear_solver_type = report.images <= 200 ? ceres::DENSE_SCHUR : ceres::ITERATIVE_SCHUR;
  solver.preconditioner_type = ceres::SCHUR_JACOBI;
  solver.max_num_iterations = options.max_iterations;
  solver.num_threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  report.iterations = static_cast<int>(summary.iterations.size());
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  if (!summary.IsSolutionUsable()) {
    throw Error("position-prior adjustment failed: " + summary.message);
  }
  report.final_reprojection_rms_px = adjustment.ReprojectionRms();
  report.final_centre_rms_m = adjustment.CentreRms();
  adjustment.WriteBack(model);
  return report;
}

}  // namespace aeroscan::reconstruction
