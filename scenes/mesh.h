// Triangle mesh: the surface every module shares (ground truth, coarse mesh,
// reconstructed mesh). Coordinates are local ENU metres. A point cloud is a
// Mesh without triangles (usually with normals and colours).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace aeroscan::scenes {

// Procedural surface albedo families. The renderer evaluates them at the hit
// point, so texture stays sharp at any viewing distance; mesh files carry the
// id as a per-face property and a mean colour per vertex.
enum class Material : std::uint8_t {
  kDefault = 0,  // vertex colour modulated by multi-scale noise
  kGrass,
  kAsphalt,  // with lane markings and kerbs
  kPaving,   // square slabs
  kBrick,
  kPlaster,   // stained render with noise at several scales
  kPanels,    // curtain wall: glass panels and mullions
  kConcrete,  // formwork panels with tie holes
  kRoofTiles,
  kRoofGravel,  // flat roof: gravel with stains and equipment marks
  kMarking,     // road paint (lane dashes, zebra crossings), worn
  kCount
};

const char* MaterialName(Material material);

struct Mesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  // Optional: empty, or one linear-RGB colour in [0, 1] per vertex.
  std::vector<Eigen::Vector3f> vertex_colors;
  // Optional: empty, or one unit normal per vertex (point clouds carry them).
  std::vector<Eigen::Vector3f> vertex_normals;
  // Optional: empty, or one procedural material per triangle.
  std::vector<Material> face_materials;
  // Optional: empty, or per vertex how far the true surface may lie from
  // this one, metres >= 0 (a reconstruction's estimate of its own error; PLY
  // property error_m). The planner pads its margin by it.
  std::vector<float> vertex_errors;

  bool HasColors() const { return !vertex_colors.empty(); }
  bool HasNormals() const { return !vertex_normals.empty(); }
  bool HasMaterials() const { return !face_materials.empty(); }
  bool HasErrors() const { return !vertex_errors.empty(); }

  // Appends another mesh (indices shifted). Optional attributes are kept only
  // when both meshes have them or this one is empty.
  void Append(const Mesh& other);

  // Axis-aligned bounds; both zero for an empty mesh.
  Eigen::Vector3d BoundsMin() const;
  Eigen::Vector3d BoundsMax() const;

  // Unnormalised face normal (length = twice the area).
  Eigen::Vector3d FaceNormal(int triangle) const;
  double SurfaceArea() const;
};

// Throws BadInputError naming `source` when the mesh is unusable: no
// vertices or triangles, NaN/inf coordinates, indices out of range, attribute
// arrays of the wrong length. Degenerate (zero-area) triangles are removed and
// counted rather than refused, since real meshes carry a few; the count is
// returned. A mesh whose triangles are all degenerate is refused.
int ValidateMesh(Mesh& mesh, const std::string& source);

}  // namespace aeroscan::scenes
