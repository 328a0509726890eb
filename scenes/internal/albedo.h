// Procedural albedo of the synthetic scenes' materials. Evaluated by the
// renderer at every shading sample, so the texture has detail from 2 mm to
// 20 m: what SIFT needs to match photos taken 20-120 m away and what stereo
// needs to find disparities, with no uniform area a real town would not have.
#pragma once

#include <Eigen/Core>

#include "scenes/mesh.h"

namespace aeroscan::scenes {

// Linear RGB albedo in [0, 1] of `material` at world point p on a face with
// unit normal n. `base` is the interpolated vertex colour (used by kDefault and
// as a tint elsewhere). `footprint` is the world size of one sample in metres:
// detail finer than it is faded out to avoid aliasing.
Eigen::Vector3f EvaluateAlbedo(Material material, const Eigen::Vector3f& p,
                               const Eigen::Vector3f& n, const Eigen::Vector3f& base,
                               float footprint);

// Representative colour of a material (vertex colours of exported meshes).
Eigen::Vector3f MeanAlbedo(Material material);

// Band-limited value noise in [0, 1], exposed for tests.
float ValueNoise3(const Eigen::Vector3f& p);

}  // namespace aeroscan::scenes
