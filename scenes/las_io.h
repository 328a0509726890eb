// LAS 1.4 point clouds (ASPRS LAS Specification 1.4 R15), point data record
// format 7: scaled integer coordinates, RGB, GPS time, one return per point,
// and the CRS as an OGC WKT record (LASF_Projection 2112, global encoding
// bit 4), as point formats 6–10 require. What GIS and point-cloud tools
// (CloudCompare, QGIS, PDAL, Potree) open. No LAS library is packaged in
// Debian, so this follows the specification; the tests check the files with
// an independent reader.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace aeroscan::scenes {

struct LasCloud {
  std::vector<Eigen::Vector3d> points;  // in the CRS (easting, northing, height), metres
  // 8-bit RGB per point (written as 16-bit, value × 257), or empty.
  std::vector<Eigen::Matrix<std::uint8_t, 3, 1>> colors;
  std::string wkt;  // the CRS, OGC WKT; empty = none stated
  // Resolution of the stored coordinates, metres (1 mm by default). The
  // offset is chosen from the points so every coordinate fits an int32.
  double scale_m = 0.001;
  std::string generating_software = "aeroscan";
  std::string system_identifier = "aeroscan multi-view stereo";
};

// The header fields a reader needs, as written.
struct LasHeader {
  int version_major = 1, version_minor = 4;
  int point_format = 7, point_record_length = 36;
  std::uint64_t point_count = 0;
  std::uint16_t global_encoding = 0;
  Eigen::Vector3d scale = Eigen::Vector3d::Zero(), offset = Eigen::Vector3d::Zero();
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
  std::string generating_software, system_identifier;
};

// Writes atomically. Throws BadInputError when a point is not finite, the
// colours do not match the points, or the cloud spans more than an int32
// of scale steps.
void WriteLas(const LasCloud& cloud, const std::string& path);
// Reads what WriteLas writes (point formats 6–8, uncompressed). Throws
// BadInputError naming the file when it is not such a LAS file.
LasCloud ReadLas(const std::string& path, LasHeader* header = nullptr);

}  // namespace aeroscan::scenes
