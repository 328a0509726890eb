// Procedural scenes with exact ground truth: buildings on textured ground,
// generated from a preset name and a seed. The same name and seed give the
// same mesh, bit for bit.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "scenes/georeference.h"
#include "scenes/mesh.h"

namespace aeroscan::scenes {

struct SceneOptions {
  // "block": 6-12 buildings (flat, gable and hip roofs, an L, a courtyard
  //          block, an overhang) on 150 x 150 m of streets, paving and grass.
  // "tower": one 60-80 m tower with setbacks and a cantilevered top floor,
  //          with a few low buildings; its facades need oblique views.
  std::string preset = "block";
  std::uint32_t seed = 1;
  // Ground cell size in metres: the ground is a grid so that vertex colours
  // and later meshing have resolution. Range (0.5, 50].
  double ground_cell_m = 2.5;

  void Check() const;
};

struct Scene {
  std::string name;
  Mesh mesh;
  Georeference georeference;
  // Half extent of the generated ground square, metres (ground spans
  // [-half, half] in x and y around the origin).
  double ground_half_extent_m = 0;
  // Tallest point of the structures, metres above ground.
  double max_height_m = 0;
  // Buildings generated (0 for scenes read from a file).
  int building_count = 0;
};

std::vector<std::string> ScenePresetNames();
Scene GenerateScene(const SceneOptions& options);

// Scene sidecar (scene.geo.json next to scene.ply): georeference and figures,
// so a mesh file plus sidecar is a complete scene. Writing is atomic.
void WriteSceneInfo(const Scene& scene, const std::string& path);
// Reads a mesh file as a scene; uses the sidecar <stem>.geo.json when present,
// else the default georeference.
Scene LoadScene(const std::string& mesh_path);
// A preset name or a mesh file path.
Scene LoadOrGenerateScene(const std::string& preset_or_path, std::uint32_t seed);
std::string SceneInfoPathFor(const std::string& mesh_path);

}  // namespace aeroscan::scenes
