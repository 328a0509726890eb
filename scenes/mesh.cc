#include "scenes/mesh.h"

#include <Eigen/Geometry>
#include <cmath>

#include "base/error.h"

namespace aeroscan::scenes {

const char* MaterialName(Material material) {
  switch (material) {
    case Material::kDefault:
      return "default";
    case Material::kGrass:
      return "grass";
    case Material::kAsphalt:
      return "asphalt";
    case Material::kPaving:
      return "paving";
    case Material::kBrick:
      return "brick";
    case Material::kPlaster:
      return "plaster";
    case Material::kPanels:
      return "panels";
    case Material::kConcrete:
      return "concrete";
    case Material::kRoofTiles:
      return "roof_tiles";
    case Material::kRoofGravel:
      return "roof_gravel";
    case Material::kMarking:
      return "marking";
    case Material::kCount:
      break;
  }
  return "unknown";
}

void Mesh::Append(const Mesh& other) {
  if (other.vertices.empty()) return;  // nothing to add, attributes stay as they are
  const bool was_empty = vertices.empty();
  const int offset = static_cast<int>(vertices.size());
  const bool keep_colors = (was_empty || HasColors()) && other.HasColors();
  const bool keep_materials = (was_empty || HasMaterials()) && other.HasMaterials();
  const bool keep_normals = (was_empty || HasNormals()) && other.HasNormals();
  const bool keep_errors = (was_empty || HasErrors()) && other.HasErrors();
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& tri : other.triangles)
    triangles.push_back(tri + Eigen::Vector3i::Constant(offset));
  if (keep_colors) {
    vertex_colors.insert(vertex_colors.end(), other.vertex_colors.begin(),
                         other.vertex_colors.end());
  } else {
    vertex_colors.clear();
  }
  if (keep_normals) {
    vertex_normals.insert(vertex_normals.end(), other.vertex_normals.begin(),
                          other.vertex_normals.end());
  } else {
    vertex_normals.clear();
  }
  if (keep_errors) {
    vertex_errors.insert(vertex_errors.end(), other.vertex_errors.begin(),
                         other.vertex_errors.end());
  } else {
    vertex_errors.clear();
  }
  if (keep_materials) {
    face_materials.insert(face_materials.end(), other.face_materials.begin(),
                          other.face_materials.end());
  } else {
    face_materials.clear();
  }
}

Eigen::Vector3d Mesh::BoundsMin() const {
  if (vertices.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = vertices.front();
  for (const auto& v : vertices) lo = lo.cwiseMin(v);
  return lo;
}

Eigen::Vector3d Mesh::BoundsMax() const {
  if (vertices.empty()) return Eigen::Vector3d::Zero();
  Eigen::Vector3d hi = vertices.front();
  for (const auto& v : vertices) hi = hi.cwiseMax(v);
  return hi;
}

Eigen::Vector3d Mesh::FaceNormal(int triangle) const {
  const Eigen::Vector3i& f = triangles[triangle];
  return (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
}

double Mesh::SurfaceArea() const {
  double area = 0;
  for (int i = 0; i < static_cast<int>(triangles.size()); ++i) area += 0.5 * FaceNormal(i).norm();
  return area;
}

int ValidateMesh(Mesh& mesh, const std::string& source) {
  if (mesh.vertices.empty() || mesh.triangles.empty()) {
    throw BadInputError(source + ": mesh has " + std::to_string(mesh.vertices.size()) +
                        " vertices and " + std::to_string(mesh.triangles.size()) +
                        " triangles; give a mesh with at least one triangle");
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw BadInputError(source + ": vertex " + std::to_string(i) +
                          " has a NaN or infinite coordinate; repair or re-export the mesh");
    }
  }
  if (mesh.HasColors() && mesh.vertex_colors.size() != mesh.vertices.size()) {
    throw BadInputError(source + ": " + std::to_string(mesh.vertex_colors.size()) +
                        " vertex colours for " + std::to_string(mesh.vertices.size()) +
                        " vertices");
  }
  if (mesh.HasNormals() && mesh.vertex_normals.size() != mesh.vertices.size()) {
    throw BadInputError(source + ": " + std::to_string(mesh.vertex_normals.size()) +
                        " vertex normals for " + std::to_string(mesh.vertices.size()) +
                        " vertices");
  }
  if (mesh.HasErrors()) {
    if (mesh.vertex_errors.size() != mesh.vertices.size()) {
      throw BadInputError(source + ": " + std::to_string(mesh.vertex_errors.size()) +
                          " vertex errors for " + std::to_string(mesh.vertices.size()) +
                          " vertices");
    }
    for (size_t i = 0; i < mesh.vertex_errors.size(); ++i) {
      if (!(mesh.vertex_errors[i] >= 0) || !std::isfinite(mesh.vertex_errors[i])) {
        throw BadInputError(
            source + ": vertex " + std::to_string(i) + " has error_m " +
            std::to_string(mesh.vertex_errors[i]) +
            "; it must be a distance >= 0 (remove the property to plan without it)");
      }
    }
  }
  if (mesh.HasMaterials() && mesh.face_materials.size() != mesh.triangles.size()) {
    throw BadInputError(source + ": " + std::to_string(mesh.face_materials.size()) +
                        " face materials for " + std::to_string(mesh.triangles.size()) +
                        " triangles");
  }
  const int n = static_cast<int>(mesh.vertices.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& f = mesh.triangles[i];
    for (int k = 0; k < 3; ++k) {
      if (f[k] < 0 || f[k] >= n) {
        throw BadInputError(source + ": triangle " + std::to_string(i) + " refers to vertex " +
                            std::to_string(f[k]) + " but the mesh has " + std::to_string(n) +
                            " vertices");
      }
    }
  }
  if (mesh.HasColors()) {
    for (size_t i = 0; i < mesh.vertex_colors.size(); ++i) {
      if (!mesh.vertex_colors[i].allFinite()) {
        throw BadInputError(source + ": colour of vertex " + std::to_string(i) + " is not finite");
      }
    }
  }
  // Drop zero-area triangles (relative to the mesh size) but keep the rest.
  const double extent = (mesh.BoundsMax() - mesh.BoundsMin()).norm();
  const double min_double_area = std::pow(extent * 1e-9, 2);
  int kept = 0, removed = 0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& f = mesh.triangles[i];
    const bool repeated = f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
    if (repeated || mesh.FaceNormal(static_cast<int>(i)).norm() <= min_double_area) {
      ++removed;
      continue;
    }
    mesh.triangles[kept] = f;
    if (mesh.HasMaterials()) mesh.face_materials[kept] = mesh.face_materials[i];
    ++kept;
  }
  if (kept == 0) {
    throw BadInputError(source + ": all " + std::to_string(removed) +
                        " triangles have zero area; the mesh has no surface");
  }
  mesh.triangles.resize(kept);
  if (mesh.HasMaterials()) mesh.face_materials.resize(kept);
  return removed;
}

}  // namespace aeroscan::scenes
