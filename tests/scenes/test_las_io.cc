#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "scenes/las_io.h"

namespace aeroscan::scenes {
namespace {

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("aeroscan_las_" + name)).string();
}

LasCloud SmallCloud() {
  LasCloud c;
  c.points = {{396123.4567, 4990456.789, 287.125},
              {396200.0, 4990500.5, 310.0},
              {396050.25, 4990400.0, 286.0}};
  c.colors = {{255, 0, 10}, {1, 128, 254}, {0, 0, 0}};
  c.wkt = "PROJCS[\"WGS 84 / UTM zone 32N\",AUTHORITY[\"EPSG\",\"32632\"]]";
  return c;
}

TEST(LasIo, HeaderFieldsScaleAndOffsetRoundTrip) {
  const std::string path = TempPath("roundtrip.las");
  const LasCloud c = SmallCloud();
  WriteLas(c, path);
  // 375-byte header, one 54-byte VLR with the WKT and its NUL, 36 bytes a point.
  EXPECT_EQ(std::filesystem::file_size(path), 375 + 54 + c.wkt.size() + 1 + 3 * 36);
  LasHeader h;
  const LasCloud r = ReadLas(path, &h);
  EXPECT_EQ(h.version_major, 1);
  EXPECT_EQ(h.version_minor, 4);
  EXPECT_EQ(h.point_format, 7);
  EXPECT_EQ(h.point_record_length, 36);
  EXPECT_EQ(h.point_count, 3u);
  EXPECT_EQ(h.global_encoding & 16, 16);  // WKT
  EXPECT_EQ(h.scale, Eigen::Vector3d::Constant(0.001));
  EXPECT_EQ(h.offset, Eigen::Vector3d(396050, 4990400, 286));
  EXPECT_NEAR(h.min.x(), 396050.25, 1e-9);
  EXPECT_NEAR(h.max.y(), 4990500.5, 1e-9);
  EXPECT_NEAR(h.max.z(), 310.0, 1e-9);
  EXPECT_EQ(h.generating_software, "aeroscan");
  EXPECT_EQ(r.wkt, c.wkt);
  ASSERT_EQ(r.points.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_LE((r.points[i] - c.points[i]).cwiseAbs().maxCoeff(), 0.0005 + 1e-9);
    EXPECT_EQ(r.colors[i], c.colors[i]);
  }
  std::filesystem::remove(path);
}

TEST(LasIo, RefusesWhatItCannotWriteOrRead) {
  const std::string path = TempPath("bad.las");
  LasCloud c = SmallCloud();
  c.colors.pop_back();
  EXPECT_THROW(WriteLas(c, path), BadInputError);
  c = SmallCloud();
  c.points[1].x() = NAN;
  EXPECT_THROW(WriteLas(c, path), BadInputError);
  c = SmallCloud();
  c.points[1].x() += 3e6;  // 3000 km at 1 mm: beyond int32
  EXPECT_THROW(WriteLas(c, path), BadInputError);
  EXPECT_FALSE(std::filesystem::exists(path));
  std::ofstream(path) << "not a las file";
  EXPECT_THROW(ReadLas(path), BadInputError);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace aeroscan::scenes
