// A COLMAP sparse model in aeroscan's types: cameras, registered images with
// their poses and 2D observations, and the triangulated 3D points with
// their tracks. Read from COLMAP's binary (cameras.bin, images.bin,
// points3D.bin) or text layout, whichever the folder holds.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "scenes/camera.h"
#include "scenes/pose.h"

namespace aeroscan::reconstruction {

struct SparseImage {
  int image_id = 0;
  int camera_id = 0;
  std::string name;
  scenes::Pose pose;
  std::vector<Eigen::Vector2d> points2d;  // COLMAP pixel convention
  std::vector<std::int64_t> point3d_ids;  // -1 = not triangulated
};

struct SparsePoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3f color = Eigen::Vector3f::Zero();  // [0, 1]
  double error_px = 0;
  std::vector<std::pair<int, int>> track;  // (image_id, point2D index)
};

struct SparseModel {
  std::map<int, scenes::Camera> cameras;
  std::map<int, SparseImage> images;
  std::map<std::int64_t, SparsePoint> points;

  const SparseImage* FindImage(const std::string& name) const;
};

// Root mean square distance of the model's camera centres from `centres`
// (by photo name) over the photos both hold; `matched` gets their number.
// -1 when none match.
double CentreRms(const SparseModel& model, const std::map<std::string, Eigen::Vector3d>& centres,
                 int* matched);

// Moves the model by x -> scale * rotation * x + shift: its points and its
// cameras (centres moved, orientations turned; intrinsics unchanged).
void TransformSparseModel(SparseModel& model, double scale, const Eigen::Matrix3d& rotation,
                          const Eigen::Vector3d& shift);

// Reads a model folder (binary preferred when both layouts are present).
// The pinhole, radial and OpenCV camera models are supported; fisheye ones
// are refused. Throws
// BadInputError naming the file and what is wrong.
SparseModel ReadSparseModel(const std::string& folder);

// Writes `model` into `folder` (created) in COLMAP's text layout, each file
// atomically, and removes a binary model there, which readers would prefer.
void WriteSparseModelText(const SparseModel& model, const std::string& folder);

}  // namespace aeroscan::reconstruction
