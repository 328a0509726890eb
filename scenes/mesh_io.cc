#include "scenes/mesh_io.h"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::scenes {
namespace {

namespace fs = std::filesystem;

std::string LowerExtension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool HostIsLittleEndian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

// ---------------------------------------------------------------- PLY reading

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

int PlyTypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUInt8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool PlyTypeIsFloat(PlyType type) { return type == PlyType::kFloat32 || type == PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct PlyElement {
  std::string name;
  long long count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { kAscii, kBinaryLittle, kBinaryBig };

// Reads scalars from the body of a PLY file held in memory, in whichever of
// the three encodings the header declared.
class PlyBody {
 public:
  PlyBody(const std::string& path, const std::string& data, size_t offset, PlyFormat format)
      : path_(path),
        data_(data),
        pos_(offset),
        format_(format),
        swap_(format != PlyFormat::kAscii &&
              (format == PlyFormat::kBinaryLittle) != HostIsLittleEndian()) {}

  double Read(PlyType type) {
    if (format_ == PlyFormat::kAscii) return ReadAscii();
    const int size = PlyTypeSize(type);
    if (pos_ + size > data_.size()) Truncated();
    unsigned char bytes[8];
    std::memcpy(bytes, data_.data() + pos_, size);
    pos_ += size;
    if (swap_) std::reverse(bytes, bytes + size);
    switch (type) {
      case PlyType::kInt8: {
        std::int8_t v;
        std::memcpy(&v, bytes, 1);
        return v;
      }
      case PlyType::kUInt8:
        return bytes[0];
      case PlyType::kInt16: {
        std::int16_t v;
        std::memcpy(&v, bytes, 2);
        return v;
      }
      case PlyType::kUInt16: {
        std::uint16_t v;
        std::memcpy(&v, bytes, 2);
        return v;
      }
      case PlyType::kInt32: {
        std::int32_t v;
        std::memcpy(&v, bytes, 4);
        return v;
      }
      case PlyType::kUInt32: {
        std::uint32_t v;
        std::memcpy(&v, bytes, 4);
        return v;
      }
      case PlyType::kFloat32: {
        float v;
        std::memcpy(&v, bytes, 4);
        return v;
      }
      case PlyType::kFloat64: {
        double v;
        std::memcpy(&v, bytes, 8);
        return v;
      }
    }
    return 0;
  }

 private:
  double ReadAscii() {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) Truncated();
    // data_ is a std::string, so the buffer is NUL-terminated for strtod.
    const char* begin = data_.c_str() + pos_;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) {
      throw BadInputError("cannot read mesh " + path_ + ": unexpected text '" +
                          std::string(begin, std::min<size_t>(16, data_.size() - pos_)) +
                          "' in the ASCII PLY body; re-export the mesh");
    }
    pos_ += end - begin;
    return v;
  }

  [[noreturn]] void Truncated() const {
    throw BadInputError("cannot read mesh " + path_ +
                        ": the PLY file ends before all elements the header declares; "
                        "the file is truncated, re-export it");
  }

  const std::string& path_;
  const std::string& data_;
  size_t pos_;
  PlyFormat format_;
  bool swap_;
};

PlyType ParsePlyType(const std::string& name, const std::string& path) {
  if (name == "char" || name == "int8") return PlyType::kInt8;
  if (name == "uchar" || name == "uint8") return PlyType::kUInt8;
  if (name == "short" || name == "int16") return PlyType::kInt16;
  if (name == "ushort" || name == "uint16") return PlyType::kUInt16;
  if (name == "int" || name == "int32") return PlyType::kInt32;
  if (name == "uint" || name == "uint32") return PlyType::kUInt32;
  if (name == "float" || name == "float32") return PlyType::kFloat32;
  if (name == "double" || name == "float64") return PlyType::kFloat64;
  throw BadInputError("cannot read mesh " + path + ": unknown PLY property type '" + name +
                      "'; re-export the mesh as standard PLY");
}

// Colour channels may be stored as integers (full scale = type maximum) or
// as floats already in [0, 1].
float ColorValue(double v, PlyType type) {
  switch (type) {
    case PlyType::kUInt8:
      return static_cast<float>(v / 255.0);
    case PlyType::kUInt16:
      return static_cast<float>(v / 65535.0);
    default:
      return static_cast<float>(v);
  }
}

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;  // the first byte after "end_header"
};

[[noreturn]] void BadPly(const std::string& path, const std::string& what) {
  throw BadInputError("cannot read mesh " + path + ": " + what);
}

// The header: lines up to "end_header".
PlyHeader ReadPlyHeader(const std::string& path, const std::string& data) {
  if (data.compare(0, 3, "ply") != 0) BadPly(path, "not a PLY file (no 'ply' magic line)");
  PlyHeader header;
  bool have_format = false;
  size_t pos = 0;
  bool ended = false;
  while (pos < data.size()) {
    size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) break;
    std::string line = data.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "end_header") {
      ended = true;
      break;
    }
    if (keyword == "format") {
      std::string name;
      words >> name;
      if (name == "ascii")
        header.format = PlyFormat::kAscii;
      else if (name == "binary_little_endian")
        header.format = PlyFormat::kBinaryLittle;
      else if (name == "binary_big_endian")
        header.format = PlyFormat::kBinaryBig;
      else
        BadPly(path, "unknown PLY format '" + name + "'");
      have_format = true;
    } else if (keyword == "element") {
      PlyElement element;
      if (!(words >> element.name >> element.count) || element.count < 0) {
        BadPly(path, "malformed PLY header line '" + line + "'");
      }
      header.elements.push_back(element);
    } else if (keyword == "property") {
      if (header.elements.empty()) BadPly(path, "PLY property before any element: '" + line + "'");
      PlyProperty property;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type;
        property.is_list = true;
        property.count_type = ParsePlyType(count_type, path);
        property.type = ParsePlyType(item_type, path);
      } else {
        property.type = ParsePlyType(type, path);
      }
      if (!(words >> property.name)) BadPly(path, "malformed PLY header line '" + line + "'");
      header.elements.back().properties.push_back(property);
    }
    // "ply", "comment", "obj_info" and blank lines carry nothing we need.
  }
  if (!ended) BadPly(path, "PLY header has no end_header line");
  if (!have_format) BadPly(path, "PLY header has no format line");
  header.body_offset = pos;
  return header;
}

// Which property of an element feeds which mesh field; -1 for none.
struct PlyFields {
  int xyz[3] = {-1, -1, -1}, rgb[3] = {-1, -1, -1}, nxyz[3] = {-1, -1, -1};
  int indices = -1, material = -1, error = -1;
};

PlyFields FieldsOf(const PlyElement& element) {
  const bool is_vertex = element.name == "vertex";
  const bool is_face = element.name == "face";
  PlyFields f;
  for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
    const PlyProperty& prop = element.properties[p];
    const std::string& n = prop.name;
    if (is_vertex && !prop.is_list) {
      if (n == "x") f.xyz[0] = p;
      if (n == "y") f.xyz[1] = p;
      if (n == "z") f.xyz[2] = p;
      if (n == "red" || n == "diffuse_red") f.rgb[0] = p;
      if (n == "green" || n == "diffuse_green") f.rgb[1] = p;
      if (n == "blue" || n == "diffuse_blue") f.rgb[2] = p;
      if (n == "nx") f.nxyz[0] = p;
      if (n == "ny") f.nxyz[1] = p;
      if (n == "nz") f.nxyz[2] = p;
      if (n == "error_m") f.error = p;
    }
    if (is_face && prop.is_list && (n == "vertex_indices" || n == "vertex_index")) f.indices = p;
    if (is_face && !prop.is_list && n == "material") f.material = p;
  }
  return f;
}

// One element's rows from the body into the mesh: vertices (with colours
// and normals when the element has all three channels) and faces
// (fan-triangulated, with their materials); other elements are read past.
void ReadPlyElement(const std::string& path, const PlyElement& element, PlyBody& body, Mesh* mesh) {
  const bool is_vertex = element.name == "vertex";
  const PlyFields f = FieldsOf(element);
  if (is_vertex) {
    if (f.xyz[0] < 0 || f.xyz[1] < 0 || f.xyz[2] < 0) {
      BadPly(path, "PLY vertex element lacks an x, y or z property");
    }
    mesh->vertices.resize(element.count);
  }
  const bool colored = is_vertex && f.rgb[0] >= 0 && f.rgb[1] >= 0 && f.rgb[2] >= 0;
  if (colored) mesh->vertex_colors.resize(element.count);
  const bool with_normals = is_vertex && f.nxyz[0] >= 0 && f.nxyz[1] >= 0 && f.nxyz[2] >= 0;
  if (with_normals) mesh->vertex_normals.resize(element.count);
  if (is_vertex && f.error >= 0) mesh->vertex_errors.resize(element.count);
  std::vector<int> polygon;
  for (long long i = 0; i < element.count; ++i) {
    polygon.clear();
    int face_material = 0;
    for (int p = 0; p < static_cast<int>(element.properties.size()); ++p) {
      const PlyProperty& prop = element.properties[p];
      if (prop.is_list) {
        const double count = body.Read(prop.count_type);
        if (count < 0) BadPly(path, "PLY list with negative length in element " + element.name);
        for (long long k = 0; k < static_cast<long long>(count); ++k) {
          const double v = body.Read(prop.type);
          if (p != f.indices) continue;
          // Out-of-range indices are reported by ValidateMesh; map ones that
          // do not fit an int to -1 so they are caught there.
          polygon.push_back(v >= 0 && v <= INT_MAX ? static_cast<int>(v) : -1);
        }
        continue;
      }
      const double v = body.Read(prop.type);
      if (is_vertex) {
        for (int a = 0; a < 3; ++a) {
          if (p == f.xyz[a]) mesh->vertices[i][a] = v;
          if (colored && p == f.rgb[a]) mesh->vertex_colors[i][a] = ColorValue(v, prop.type);
          if (with_normals && p == f.nxyz[a]) mesh->vertex_normals[i][a] = static_cast<float>(v);
        }
        if (p == f.error) mesh->vertex_errors[i] = static_cast<float>(v);
      }
      if (p == f.material) {
        if (PlyTypeIsFloat(prop.type) || v < 0 || v >= static_cast<int>(Material::kCount)) {
          throw BadInputError("cannot read mesh " + path + ": face " + std::to_string(i) +
                              " has material " + std::to_string(v) + "; valid ids are 0 to " +
                              std::to_string(static_cast<int>(Material::kCount) - 1));
        }
        face_material = static_cast<int>(v);
      }
    }
    // Fan triangulation; faces with fewer than three corners carry no surface.
    for (size_t k = 2; k < polygon.size(); ++k) {
      mesh->triangles.emplace_back(polygon[0], polygon[k - 1], polygon[k]);
      if (f.material >= 0) mesh->face_materials.push_back(static_cast<Material>(face_material));
    }
  }
}

Mesh ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open mesh " + path + ": " + std::strerror(errno));
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("reading mesh " + path + " failed: " + std::strerror(errno));
  const PlyHeader header = ReadPlyHeader(path, data);
  Mesh mesh;
  bool have_vertices = false;
  PlyBody body(path, data, header.body_offset, header.format);
  for (const PlyElement& element : header.elements) {
    ReadPlyElement(path, element, body, &mesh);
    have_vertices = have_vertices || element.name == "vertex";
  }
  if (!have_vertices) BadPly(path, "PLY file has no vertex element");
  return mesh;
}

// ------------------------------------------------------------- Assimp reading

Mesh ReadWithAssimp(const std::string& path) {
  Assimp::Importer importer;
  // Drop the per-corner attributes we do not keep (STL's face normals, UV
  // seams) first, so that JoinIdenticalVertices welds corners by position
  // and the surface comes out connected.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS |
                                                          aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_TEXCOORDS);
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_RemoveComponent | aiProcess_Triangulate |
                                  aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
  if (scene == nullptr) {
    throw BadInputError("cannot read mesh " + path + ": " + importer.GetErrorString() +
                        "; convert it to PLY or OBJ");
  }
  Mesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* in = scene->mMeshes[m];
    Mesh part;
    part.vertices.reserve(in->mNumVertices);
    for (unsigned v = 0; v < in->mNumVertices; ++v) {
      const aiVector3D& p = in->mVertices[v];
      part.vertices.emplace_back(p.x, p.y, p.z);
    }
    if (in->HasVertexColors(0)) {
      for (unsigned v = 0; v < in->mNumVertices; ++v) {
        const aiColor4D& c = in->mColors[0][v];
        part.vertex_colors.emplace_back(c.r, c.g, c.b);
      }
    }
    for (unsigned f = 0; f < in->mNumFaces; ++f) {
      const aiFace& face = in->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines have no surface
      part.triangles.emplace_back(face.mIndices[0], face.mIndices[1], face.mIndices[2]);
    }
    // Append keeps colours only if every part has them.
    mesh.Append(part);
  }
  return mesh;
}

// ------------------------------------------------------------------- Writing

void PutLittleEndian(std::string& out, const void* value, int size) {
  unsigned char bytes[8];
  std::memcpy(bytes, value, size);
  if (!HostIsLittleEndian()) std::reverse(bytes, bytes + size);
  out.append(reinterpret_cast<const char*>(bytes), size);
}

unsigned char ColorByte(float c) {
  const float clamped = std::clamp(std::isfinite(c) ? c : 0.0f, 0.0f, 1.0f);
  return static_cast<unsigned char>(std::lround(clamped * 255.0f));
}

void WritePly(const Mesh& mesh, std::ostream& out) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment aeroscan\n"
         << "element vertex " << mesh.vertices.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  if (mesh.HasNormals()) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (mesh.HasColors()) header << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (mesh.HasErrors()) header << "property float error_m\n";
  header << "element face " << mesh.triangles.size() << "\n"
         << "property list uchar int vertex_indices\n";
  if (mesh.HasMaterials()) header << "property uchar material\n";
  header << "end_header\n";
  out << header.str();

  std::string body;
  body.reserve(mesh.vertices.size() * 27 + mesh.triangles.size() * 14);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      const float v = static_cast<float>(mesh.vertices[i][a]);
      PutLittleEndian(body, &v, 4);
    }
    if (mesh.HasNormals()) {
      for (int a = 0; a < 3; ++a) PutLittleEndian(body, &mesh.vertex_normals[i][a], 4);
    }
    if (mesh.HasColors()) {
      for (int a = 0; a < 3; ++a)
        body.push_back(static_cast<char>(ColorByte(mesh.vertex_colors[i][a])));
    }
    if (mesh.HasErrors()) PutLittleEndian(body, &mesh.vertex_errors[i], 4);
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    body.push_back(3);
    for (int a = 0; a < 3; ++a) {
      const std::int32_t index = mesh.triangles[i][a];
      PutLittleEndian(body, &index, 4);
    }
    if (mesh.HasMaterials()) body.push_back(static_cast<char>(mesh.face_materials[i]));
  }
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
}

void WriteObj(const Mesh& mesh, std::ostream& out) {
  // %.9g round-trips float32 exactly, which is what OBJ readers (Assimp)
  // store; more digits would only grow the file.
  std::string text = "# aeroscan\n";
  char line[160];
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    int n;
    if (mesh.HasColors()) {
      const Eigen::Vector3f& c = mesh.vertex_colors[i];
      n = std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g %.9g %.9g %.9g\n", v.x(), v.y(),
                        v.z(), c.x(), c.y(), c.z());
    } else {
      n = std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    }
    text.append(line, n);
  }
  for (const Eigen::Vector3i& f : mesh.triangles) {
    const int n = std::snprintf(line, sizeof(line), "f %d %d %d\n", f[0] + 1, f[1] + 1, f[2] + 1);
    text.append(line, n);
  }
  out << text;
}

}  // namespace

Mesh ReadMesh(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw BadInputError("cannot read mesh " + path + ": no such file");
  if (fs::is_directory(path, ec)) {
    throw BadInputError("cannot read mesh " + path + ": it is a folder; give a mesh file");
  }
  Mesh mesh = LowerExtension(path) == ".ply" ? ReadPly(path) : ReadWithAssimp(path);
  ValidateMesh(mesh, path);
  return mesh;
}

Mesh ReadPointCloud(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw BadInputError("cannot read point cloud " + path + ": no such file");
  Mesh cloud = LowerExtension(path) == ".ply" ? ReadPly(path) : ReadWithAssimp(path);
  if (cloud.vertices.empty()) {
    throw BadInputError("cannot read point cloud " + path + ": it has no points");
  }
  for (size_t i = 0; i < cloud.vertices.size(); ++i) {
    if (!cloud.vertices[i].allFinite()) {
      throw BadInputError("cannot read point cloud " + path + ": point " + std::to_string(i) +
                          " has a NaN or infinite coordinate");
    }
  }
  // Faces, if any, are kept only when they make a valid mesh.
  if (!cloud.triangles.empty()) ValidateMesh(cloud, path);
  return cloud;
}

void WriteMesh(const Mesh& mesh, const std::string& path) {
  const std::string ext = LowerExtension(path);
  // Attribute arrays of the wrong length would be read out of bounds below.
  if (mesh.HasColors() && mesh.vertex_colors.size() != mesh.vertices.size()) {
    throw BadInputError("cannot write mesh " + path + ": " +
                        std::to_string(mesh.vertex_colors.size()) + " vertex colours for " +
                        std::to_string(mesh.vertices.size()) + " vertices");
  }
  if (mesh.HasNormals() && mesh.vertex_normals.size() != mesh.vertices.size()) {
    throw BadInputError("cannot write mesh " + path + ": " +
                        std::to_string(mesh.vertex_normals.size()) + " vertex normals for " +
                        std::to_string(mesh.vertices.size()) + " vertices");
  }
  if (mesh.HasErrors() && mesh.vertex_errors.size() != mesh.vertices.size()) {
    throw BadInputError("cannot write mesh " + path + ": " +
                        std::to_string(mesh.vertex_errors.size()) + " vertex errors for " +
                        std::to_string(mesh.vertices.size()) + " vertices");
  }
  if (mesh.HasMaterials() && mesh.face_materials.size() != mesh.triangles.size()) {
    throw BadInputError("cannot write mesh " + path + ": " +
                        std::to_string(mesh.face_materials.size()) + " face materials for " +
                        std::to_string(mesh.triangles.size()) + " triangles");
  }
  if (ext == ".ply") {
    WriteFileAtomically(path, [&](std::ostream& out) { WritePly(mesh, out); });
  } else if (ext == ".obj") {
    WriteFileAtomically(path, [&](std::ostream& out) { WriteObj(mesh, out); });
  } else {
    throw BadInputError("cannot write mesh " + path + ": unsupported extension '" + ext +
                        "'; use .ply or .obj");
  }
}

}  // namespace aeroscan::scenes
