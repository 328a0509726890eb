#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "base/error.h"
#include "scenes/mesh_io.h"
#include "tests/test_support.h"

namespace aeroscan::scenes {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::DataDir;
using aeroscan::testing::ErrorMessage;
using aeroscan::testing::TempDir;
using aeroscan::testing::WriteText;

// Two triangles forming a quad; every value is exact in float and colours
// are multiples of 1/255, so a PLY round trip must be bit-exact.
Mesh QuadMesh() {
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1000.125, 0, 1.5}, {1000.125, -250.25, 1.5}, {0, -250.25, 0}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.vertex_colors = {{0, 0, 0},
                        {1, 1, 1},
                        {10 / 255.0f, 128 / 255.0f, 200 / 255.0f},
                        {255 / 255.0f, 3 / 255.0f, 77 / 255.0f}};
  mesh.face_materials = {Material::kBrick, Material::kRoofTiles};
  return mesh;
}

TEST(MeshIo, RoundTripsBinaryPlyWithColoursAndMaterialsExactly) {
  TempDir dir;
  const Mesh mesh = QuadMesh();
  WriteMesh(mesh, dir.File("quad.ply"));
  const Mesh read = ReadMesh(dir.File("quad.ply"));
  ASSERT_EQ(read.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(read.triangles.size(), mesh.triangles.size());
  ASSERT_TRUE(read.HasColors());
  ASSERT_TRUE(read.HasMaterials());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    EXPECT_EQ(read.vertices[i], mesh.vertices[i]) << i;
    EXPECT_EQ(read.vertex_colors[i], mesh.vertex_colors[i]) << i;
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    EXPECT_EQ(read.triangles[i], mesh.triangles[i]) << i;
    EXPECT_EQ(read.face_materials[i], mesh.face_materials[i]) << i;
  }
}

// A reconstruction's own error per vertex travels as PLY property error_m;
// a negative one is refused when the mesh is checked.
TEST(MeshIo, RoundTripsVertexErrorsAsPlyPropertyErrorM) {
  TempDir dir;
  Mesh mesh = QuadMesh();
  for (size_t i = 0; i < mesh.vertices.size(); ++i) mesh.vertex_errors.push_back(0.125f * i);
  WriteMesh(mesh, dir.File("err.ply"));
  std::ifstream in(dir.File("err.ply"), std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("property float error_m"), std::string::npos);
  Mesh read = ReadMesh(dir.File("err.ply"));
  ASSERT_TRUE(read.HasErrors());
  EXPECT_EQ(read.vertex_errors, mesh.vertex_errors);
  EXPECT_TRUE(read.HasColors());
  read.vertex_errors[1] = -0.5f;
  EXPECT_THROW(ValidateMesh(read, "err.ply"), BadInputError);
  read.vertex_errors.pop_back();
  EXPECT_THROW(WriteMesh(read, dir.File("bad.ply")), BadInputError);
}

TEST(MeshIo, WritesPlyWithoutOptionalAttributesWhenAbsent) {
  TempDir dir;
  Mesh mesh = QuadMesh();
  mesh.vertex_colors.clear();
  mesh.face_materials.clear();
  WriteMesh(mesh, dir.File("plain.ply"));
  const Mesh read = ReadMesh(dir.File("plain.ply"));
  EXPECT_FALSE(read.HasColors());
  EXPECT_FALSE(read.HasMaterials());
  EXPECT_EQ(read.triangles.size(), 2u);
}

TEST(MeshIo, RoundTripsObjWithVertexColours) {
  TempDir dir;
  Mesh mesh = QuadMesh();
  mesh.vertices[1] = {0.1, 1.0 / 3.0, 12345.678};  // not exact in float
  WriteMesh(mesh, dir.File("quad.obj"));
  const Mesh read = ReadMesh(dir.File("quad.obj"));
  ASSERT_EQ(read.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(read.triangles.size(), mesh.triangles.size());
  ASSERT_TRUE(read.HasColors());
  EXPECT_FALSE(read.HasMaterials());
  // Assimp may renumber vertices; compare the corners of each triangle.
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.triangles[t][k], b = read.triangles[t][k];
      // OBJ goes through Assimp's float; %.9g keeps float precision.
      EXPECT_LT((read.vertices[b] - mesh.vertices[a]).norm(),
                1e-6 * std::max(1.0, mesh.vertices[a].norm()))
          << t << "," << k;
      EXPECT_LT((read.vertex_colors[b] - mesh.vertex_colors[a]).norm(), 1e-6f) << t << "," << k;
    }
  }
}

TEST(MeshIo, ParsesAsciiPlyWithPolygonsAndUnknownProperties) {
  TempDir dir;
  WriteText(dir.File("ascii.ply"),
            "ply\r\n"
            "format ascii 1.0\r\n"
            "comment made by hand\r\n"
            "element vertex 5\r\n"
            "property float x\r\nproperty float y\r\nproperty float z\r\n"
            "property float nx\r\n"
            "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
            "property uchar alpha\r\n"
            "element face 2\r\n"
            "property list uchar float texcoord\r\n"
            "property list int int vertex_index\r\n"
            "property int flags\r\n"
            "element edge 1\r\n"
            "property int vertex1\r\nproperty int vertex2\r\n"
            "end_header\r\n"
            "0 0 0 0.5 255 0 0 255\r\n"
            "1 0 0 0.5 0 255 0 255\r\n"
            "1 1 0 0.5 0 0 255 255\r\n"
            "0 1 0 0.5 51 102 153 255\r\n"
            "0.5 0.5 1 0.5 0 0 0 255\r\n"
            "2 0.25 0.75 4 0 1 2 3 7\r\n"
            "0 3 2 3 4 9\r\n"
            "0 1\r\n");
  const Mesh mesh = ReadMesh(dir.File("ascii.ply"));
  ASSERT_EQ(mesh.vertices.size(), 5u);
  ASSERT_EQ(mesh.triangles.size(), 3u);  // the quad fans into two
  EXPECT_EQ(mesh.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(2, 3, 4));
  EXPECT_EQ(mesh.vertices[4], Eigen::Vector3d(0.5, 0.5, 1));
  ASSERT_TRUE(mesh.HasColors());
  EXPECT_EQ(mesh.vertex_colors[0], Eigen::Vector3f(1, 0, 0));
  EXPECT_FLOAT_EQ(mesh.vertex_colors[3].y(), 0.4f);
  EXPECT_FALSE(mesh.HasMaterials());
}

// Big-endian binary PLY with double coordinates, uint indices and int counts.
TEST(MeshIo, ReadsBigEndianBinaryPly) {
  TempDir dir;
  std::string body;
  auto put = [&](const void* p, int n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (int i = n - 1; i >= 0; --i) body.push_back(static_cast<char>(b[i]));  // host is LE
  };
  const double xyz[4][3] = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.2, 0}, {0, 0, 0.3}};
  for (const auto& v : xyz) {
    for (double c : v) put(&c, 8);
    const std::uint16_t extra = 7;
    put(&extra, 2);
  }
  const std::int32_t faces[2][3] = {{0, 1, 2}, {0, 1, 3}};
  for (const auto& f : faces) {
    const std::int32_t count = 3;
    put(&count, 4);
    for (std::uint32_t i : f) put(&i, 4);
    const unsigned char material = 4;
    body.push_back(static_cast<char>(material));
  }
  WriteText(dir.File("be.ply"),
            "ply\nformat binary_big_endian 1.0\nelement vertex 4\n"
            "property double x\nproperty double y\nproperty double z\nproperty ushort extra\n"
            "element face 2\nproperty list int uint vertex_index\nproperty uchar material\n"
            "end_header\n" +
                body);
  const Mesh mesh = ReadMesh(dir.File("be.ply"));
  ASSERT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.vertices[1], Eigen::Vector3d(0.1, 0, 0));
  EXPECT_EQ(mesh.vertices[3], Eigen::Vector3d(0, 0, 0.3));
  ASSERT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 1, 3));
  ASSERT_TRUE(mesh.HasMaterials());
  EXPECT_EQ(mesh.face_materials[0], Material::kBrick);
}

std::string DataFile(const std::string& relative) {
  const fs::path path = DataDir() / relative;
  return fs::exists(path) ? path.string() : "";
}

TEST(MeshIo, ReadsRealGazeboSchoolPly) {
  const std::string path = DataFile("meshes/gazebo_school.ply");
  if (path.empty()) GTEST_SKIP() << "meshes/gazebo_school.ply not found under AEROSCAN_DATA_DIR";
  const Mesh mesh = ReadMesh(path);
  EXPECT_EQ(mesh.vertices.size(), 3230u);
  // README: 5,128 faces, all triangles with area (none dropped as degenerate).
  EXPECT_EQ(mesh.triangles.size(), 5128u);
  const Eigen::Vector3d extent = mesh.BoundsMax() - mesh.BoundsMin();
  EXPECT_NEAR(extent.x(), 33.0, 0.1);
  EXPECT_NEAR(extent.y(), 17.5, 0.1);
  EXPECT_NEAR(extent.z(), 14.2, 0.1);
}

TEST(MeshIo, ReadsRealDelftObjThroughAssimp) {
  const std::string path = DataFile("meshes/delft_lod1_buildings_terrain.obj");
  if (path.empty()) {
    GTEST_SKIP() << "meshes/delft_lod1_buildings_terrain.obj not found under AEROSCAN_DATA_DIR";
  }
  const Mesh mesh = ReadMesh(path);
  EXPECT_EQ(mesh.vertices.size(), 18262u);
  EXPECT_EQ(mesh.triangles.size(), 36269u);
  const Eigen::Vector3d extent = mesh.BoundsMax() - mesh.BoundsMin();
  EXPECT_NEAR(extent.x(), 524, 1);
  EXPECT_NEAR(extent.y(), 328, 1);
  EXPECT_NEAR(extent.z(), 17.3, 0.1);
}

TEST(MeshIo, ReadsAsciiStlThroughAssimp) {
  TempDir dir;
  WriteText(dir.File("tet.stl"),
            "solid tet\n"
            " facet normal 0 0 -1\n  outer loop\n"
            "   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n  endloop\n endfacet\n"
            " facet normal 0 -1 0\n  outer loop\n"
            "   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 0 1\n  endloop\n endfacet\n"
            "endsolid tet\n");
  const Mesh mesh = ReadMesh(dir.File("tet.stl"));
  EXPECT_EQ(mesh.triangles.size(), 2u);
  EXPECT_EQ(mesh.vertices.size(), 4u);  // shared corners joined
  EXPECT_NEAR(mesh.SurfaceArea(), 1.0, 1e-12);
}

TEST(MeshIo, RefusesNanVertex) {
  TempDir dir;
  WriteText(dir.File("nan.ply"),
            "ply\nformat ascii 1.0\nelement vertex 3\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0\nnan 1 0\n1 0 0\n3 0 1 2\n");
  const std::string message = ErrorMessage([&] { ReadMesh(dir.File("nan.ply")); });
  EXPECT_NE(message.find("nan.ply"), std::string::npos) << message;
  EXPECT_NE(message.find("NaN"), std::string::npos) << message;
}

TEST(MeshIo, RefusesOutOfRangeIndex) {
  TempDir dir;
  Mesh mesh = QuadMesh();
  mesh.triangles[1] = {0, 2, 4};
  WriteMesh(mesh, dir.File("bad.ply"));
  const std::string message = ErrorMessage([&] { ReadMesh(dir.File("bad.ply")); });
  EXPECT_NE(message.find("vertex 4"), std::string::npos) << message;
}

TEST(MeshIo, RefusesEmptyMesh) {
  TempDir dir;
  WriteMesh(Mesh(), dir.File("empty.ply"));
  EXPECT_THROW(ReadMesh(dir.File("empty.ply")), BadInputError);
}

TEST(MeshIo, RefusesUnknownMaterialId) {
  TempDir dir;
  WriteText(dir.File("mat.ply"),
            "ply\nformat ascii 1.0\nelement vertex 3\n"
            "property float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nproperty uchar material\n"
            "end_header\n0 0 0\n0 1 0\n1 0 0\n3 0 1 2 200\n");
  const std::string message = ErrorMessage([&] { ReadMesh(dir.File("mat.ply")); });
  EXPECT_NE(message.find("material"), std::string::npos) << message;
}

TEST(MeshIo, RefusesTruncatedBinaryPly) {
  TempDir dir;
  WriteMesh(QuadMesh(), dir.File("cut.ply"));
  fs::resize_file(dir.File("cut.ply"), fs::file_size(dir.File("cut.ply")) - 5);
  const std::string message = ErrorMessage([&] { ReadMesh(dir.File("cut.ply")); });
  EXPECT_NE(message.find("truncated"), std::string::npos) << message;
}

TEST(MeshIo, RefusesMissingFileNamingIt) {
  const std::string message = ErrorMessage([] { ReadMesh("/nonexistent/dir/house.ply"); });
  EXPECT_EQ(message, "cannot read mesh /nonexistent/dir/house.ply: no such file");
}

TEST(MeshIo, RefusesUnreadableFormatThroughAssimp) {
  TempDir dir;
  WriteText(dir.File("junk.xyzzy"), "not a mesh at all\n");
  const std::string message = ErrorMessage([&] { ReadMesh(dir.File("junk.xyzzy")); });
  EXPECT_NE(message.find("junk.xyzzy"), std::string::npos) << message;
}

TEST(MeshIo, RefusesUnknownExtensionOnWrite) {
  TempDir dir;
  const std::string message = ErrorMessage([&] { WriteMesh(QuadMesh(), dir.File("quad.stl")); });
  EXPECT_NE(message.find(".ply"), std::string::npos) << message;
  EXPECT_NE(message.find(".obj"), std::string::npos) << message;
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST(MeshIo, WriteLeavesOnlyTheTargetFile) {
  TempDir dir;
  WriteMesh(QuadMesh(), dir.File("a.ply"));
  WriteMesh(QuadMesh(), dir.File("a.ply"));  // overwrite
  WriteMesh(QuadMesh(), dir.File("b.obj"));
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.ply", "b.obj"}));
}

TEST(MeshIo, RoundTripsPointCloudWithNormalsAndColours) {
  TempDir dir;
  Mesh cloud;
  cloud.vertices = {{1, 2, 3}, {-4.5, 0.25, 7}};
  cloud.vertex_normals = {{0, 0, 1}, {0.6f, 0.8f, 0}};
  cloud.vertex_colors = {{1, 0, 0}, {0, 128 / 255.0f, 1}};
  WriteMesh(cloud, dir.File("cloud.ply"));
  const Mesh back = ReadPointCloud(dir.File("cloud.ply"));
  ASSERT_EQ(back.vertices.size(), 2u);
  EXPECT_TRUE(back.triangles.empty());
  EXPECT_EQ(back.vertex_normals, cloud.vertex_normals);
  EXPECT_EQ(back.vertex_colors, cloud.vertex_colors);
  EXPECT_EQ(back.vertices[1], cloud.vertices[1]);
  // A cloud is not a mesh: ReadMesh refuses it by name.
  EXPECT_NE(ErrorMessage([&] { ReadMesh(dir.File("cloud.ply")); }).find("cloud.ply"),
            std::string::npos);
  EXPECT_THROW(ReadPointCloud(dir.File("none.ply")), BadInputError);
}

}  // namespace
}  // namespace aeroscan::scenes
