// Embree's device and scene over a mesh's triangles (float copies of its
// vertices): the one BVH build behind the ray caster and the mesh distance.
// Embree stays inside scenes/.
#pragma once

#include <embree3/rtcore.h>

#include "scenes/mesh.h"

namespace aeroscan::scenes::internal {

struct EmbreeScene {
  // Builds and commits the scene; `robust` sets RTC_SCENE_FLAG_ROBUST (exact
  // hits on edges, for rays). The mesh must have triangles. Throws Error
  // when Embree fails.
  EmbreeScene(const Mesh& mesh, RTCBuildQuality quality, bool robust);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
};

}  // namespace aeroscan::scenes::internal
