#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "base/error.h"
#include "scenes/mesh_io.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::scenes {
namespace {

Scene Make(const std::string& preset, std::uint32_t seed) {
  SceneOptions options;
  options.preset = preset;
  options.seed = seed;
  return GenerateScene(options);
}

// Area of faces whose unit normal z lies in [lo, hi], above `min_z` metres.
double AreaWithNormalZ(const Mesh& mesh, double lo, double hi, double min_z = -1e9) {
  double area = 0;
  for (int i = 0; i < static_cast<int>(mesh.triangles.size()); ++i) {
    const Eigen::Vector3d n = mesh.FaceNormal(i);
    const double nz = n.z() / n.norm();
    const Eigen::Vector3i& f = mesh.triangles[i];
    const double z =
        (mesh.vertices[f[0]].z() + mesh.vertices[f[1]].z() + mesh.vertices[f[2]].z()) / 3;
    if (nz >= lo && nz <= hi && z > min_z) area += 0.5 * n.norm();
  }
  return area;
}

TEST(SyntheticScene, SameSeedGivesTheSameMeshBitForBit) {
  const Scene a = Make("block", 7), b = Make("block", 7);
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles.size(), b.mesh.triangles.size());
  for (size_t i = 0; i < a.mesh.vertices.size(); ++i)
    EXPECT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]);
  for (size_t i = 0; i < a.mesh.triangles.size(); ++i)
    EXPECT_EQ(a.mesh.triangles[i], b.mesh.triangles[i]);
  const Scene c = Make("block", 8);
  EXPECT_NE(a.mesh.vertices.size() == c.mesh.vertices.size() &&
                std::equal(a.mesh.vertices.begin(), a.mesh.vertices.end(), c.mesh.vertices.begin()),
            true);
}

TEST(SyntheticScene, BlockHasSixToTwelveBuildingsFiveToFortyMetresTall) {
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const Scene s = Make("block", seed);
    EXPECT_GE(s.building_count, 6) << "seed " << seed;
    EXPECT_LE(s.building_count, 12) << "seed " << seed;
    const Eigen::Vector3d lo = s.mesh.BoundsMin(), hi = s.mesh.BoundsMax();
    EXPECT_NEAR(hi.x() - lo.x(), 150, 1e-9);
    EXPECT_NEAR(hi.y() - lo.y(), 150, 1e-9);
    EXPECT_NEAR(lo.z(), 0, 1e-9) << "nothing below ground";
    EXPECT_LE(hi.z(), 40.0 + 1e-9) << "seed " << seed;
    EXPECT_GE(hi.z(), 30.0) << "seed " << seed << ": the tall building is missing";
    EXPECT_EQ(s.mesh.face_materials.size(), s.mesh.triangles.size());
  }
}

TEST(SyntheticScene, BlockHasSurfacesSeenOnlyObliquely) {
  const Scene s = Make("block", 1);
  // Soffits: faces looking down, above the ground (overhangs, eaves).
  EXPECT_GT(AreaWithNormalZ(s.mesh, -1.0, -0.9, 2.0), 50.0);
  // Pitched roofs and flat roofs both present.
  EXPECT_GT(AreaWithNormalZ(s.mesh, 0.5, 0.95), 100.0);
  EXPECT_GT(AreaWithNormalZ(s.mesh, 0.999, 1.0, 4.0), 300.0);
  // Facades.
  EXPECT_GT(AreaWithNormalZ(s.mesh, -0.05, 0.05), 3000.0);
}

TEST(SyntheticScene, TowerFacadesDominateAndRiseAboveSixtyMetres) {
  const Scene s = Make("tower", 1);
  EXPECT_GE(s.max_height_m, 60.0);
  EXPECT_LE(s.max_height_m, 80.0);
  EXPECT_NEAR(s.mesh.BoundsMax().z(), s.max_height_m, 1e-9);
  // Tower facades (above the podium) outweigh its roofs by far: a nadir flight
  // misses most of the structure.
  const double facades = AreaWithNormalZ(s.mesh, -0.05, 0.05, 10.0);
  const double roofs = AreaWithNormalZ(s.mesh, 0.95, 1.0, 10.0);
  EXPECT_GT(facades, 4 * roofs);
}

TEST(SyntheticScene, UsesEveryMaterialFamily) {
  const Scene s = Make("block", 3);
  std::set<Material> used(s.mesh.face_materials.begin(), s.mesh.face_materials.end());
  for (Material m : {Material::kGrass, Material::kAsphalt, Material::kPaving, Material::kRoofTiles,
                     Material::kRoofGravel, Material::kMarking, Material::kPanels}) {
    EXPECT_TRUE(used.count(m)) << MaterialName(m);
  }
}

// Texture rich enough for matching: in rendered photos from drone
// distances, almost every 16 x 16 block of the surface has visible contrast.
double TexturedBlockFraction(const RenderedImage& image) {
  int textured = 0, blocks = 0;
  for (int by = 0; by + 16 <= image.height; by += 16) {
    for (int bx = 0; bx + 16 <= image.width; bx += 16) {
      double sum = 0, sum2 = 0;
      bool sky = false;
      for (int y = by; y < by + 16; ++y) {
        for (int x = bx; x < bx + 16; ++x) {
          const size_t i = static_cast<size_t>(y) * image.width + x;
          if (!std::isfinite(image.depth[i])) sky = true;
          const double g = 0.299 * image.rgb[3 * i] + 0.587 * image.rgb[3 * i + 1] +
                           0.114 * image.rgb[3 * i + 2];
          sum += g;
          sum2 += g * g;
        }
      }
      if (sky) continue;
      ++blocks;
      const double var = sum2 / 256 - (sum / 256) * (sum / 256);
      if (std::sqrt(std::max(0.0, var)) > 3.0) ++textured;
    }
  }
  return blocks ? static_cast<double>(textured) / blocks : 0;
}

TEST(SyntheticScene, PhotosHaveNoLargeUniformAreas) {
  const Scene s = Make("block", 1);
  const Renderer renderer(s.mesh);
  RenderOptions options;
  options.noise_sigma = 0;  // judge the texture, not the sensor noise
  const Camera camera = Camera::FromFov(640, 480, DegToRad(70));
  struct View {
    Eigen::Vector3d c;
    double heading, pitch;
  };
  for (const View& v :
       {View{{0, 0, 60}, 0, -90}, View{{-80, -80, 50}, 45, -30}, View{{30, -70, 30}, 0, -15}}) {
    const RenderedImage image = renderer.Render(
        camera, PoseFromAttitude({v.c, DegToRad(v.heading), DegToRad(v.pitch)}), options);
    EXPECT_GT(TexturedBlockFraction(image), 0.95) << "view from " << v.c.transpose();
  }
}

TEST(SyntheticScene, RefusesUnknownPresetNamingTheChoices) {
  SceneOptions options;
  options.preset = "castle";
  try {
    GenerateScene(options);
    FAIL() << "expected BadInputError";
  } catch (const BadInputError& e) {
    EXPECT_NE(std::string(e.what()).find("block"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("castle"), std::string::npos);
  }
}

TEST(SyntheticScene, WrittenSceneLoadsBackWithGeoreferenceAndMaterials) {
  const Scene s = Make("tower", 2);
  const auto dir = std::filesystem::temp_directory_path() / "aeroscan_scene_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "tower.ply").string();
  WriteMesh(s.mesh, path);
  WriteSceneInfo(s, SceneInfoPathFor(path));
  const Scene loaded = LoadOrGenerateScene(path, 0);
  EXPECT_EQ(loaded.mesh.triangles.size(), s.mesh.triangles.size());
  EXPECT_EQ(loaded.mesh.face_materials, s.mesh.face_materials);
  EXPECT_NEAR(loaded.georeference.origin().latitude_deg, s.georeference.origin().latitude_deg,
              1e-12);
  EXPECT_NEAR(loaded.max_height_m, s.max_height_m, 1e-9);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace aeroscan::scenes
