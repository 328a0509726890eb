// Mesh files. Reading takes PLY (ours, with per-face materials, and any other
// ASCII or binary PLY) directly and every other format through Assimp (OBJ,
// STL, glTF, DAE, FBX, 3DS, ...). Writing makes binary PLY or OBJ, chosen by
// extension, atomically.
#pragma once

#include <string>

#include "scenes/mesh.h"

namespace aeroscan::scenes {

// Reads and validates (ValidateMesh). Throws BadInputError naming the file
// when it is missing, unreadable, or its content is unusable.
Mesh ReadMesh(const std::string& path);

// Reads a point cloud: any PLY's vertices (with nx ny nz normals and colours
// when present), or the vertices of anything Assimp reads. Faces, if the
// file has them, are kept and validated. Throws BadInputError naming the file.
Mesh ReadPointCloud(const std::string& path);

// Writes .ply (binary little-endian: vertices, optional float normals,
// optional uchar colours, faces (none for a point cloud),
// optional uchar "material" per face) or .obj (vertex colours as the common
// "v x y z r g b" extension). Throws BadInputError for another extension.
void WriteMesh(const Mesh& mesh, const std::string& path);

}  // namespace aeroscan::scenes
