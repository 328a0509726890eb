#include "scenes/las_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <limits>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::scenes {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "LAS is little-endian; so is this host");

constexpr int kHeaderSize = 375;  // LAS 1.4
constexpr int kVlrHeaderSize = 54;
constexpr int kRecordLength7 = 36;
constexpr std::uint16_t kWktRecordId = 2112;
constexpr std::uint16_t kWktEncodingBit = 1u << 4;

template <typename T>
void Put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

// A fixed-size text field, NUL-padded (and cut to leave one NUL).
void PutText(std::string& out, const std::string& text, size_t size) {
  std::string field = text.substr(0, size - 1);
  field.resize(size, '\0');
  out += field;
}

template <typename T>
T Get(const std::string& in, size_t at) {
  T value;
  std::memcpy(&value, in.data() + at, sizeof(T));
  return value;
}

std::string GetText(const std::string& in, size_t at, size_t size) {
  const std::string field = in.substr(at, size);
  return field.substr(0, field.find('\0'));
}

}  // namespace

void WriteLas(const LasCloud& cloud, const std::string& path) {
  const size_t n = cloud.points.size();
  if (!cloud.colors.empty() && cloud.colors.size() != n)
    throw BadInputError(fmt::format("{}: {} colours for {} points", path, cloud.colors.size(), n));
  if (!(cloud.scale_m > 0) || !std::isfinite(cloud.scale_m))
    throw BadInputError(fmt::format("{}: LAS scale {} m must be > 0", path, cloud.scale_m));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3d& p : cloud.points) {
    if (!p.allFinite()) throw BadInputError(path + ": a point is not finite");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (n == 0) lo = hi = Eigen::Vector3d::Zero();
  // Whole metres below the smallest coordinate: every stored integer >= 0.
  const Eigen::Vector3d offset = lo.array().floor();
  const double steps = ((hi - offset) / cloud.scale_m).maxCoeff();
  if (steps > std::numeric_limits<std::int32_t>::max())
    throw BadInputError(fmt::format(
        "{}: the cloud spans {:.0f} m, more than 2^31 steps of {} m: use a coarser scale", path,
        (hi - lo).maxCoeff(), cloud.scale_m));
  std::vector<Eigen::Matrix<std::int32_t, 3, 1>> stored(n);
  Eigen::Vector3d qlo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d qhi = -qlo;
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k)
      stored[i][k] =
          static_cast<std::int32_t>(std::llround((cloud.points[i][k] - offset[k]) / cloud.scale_m));
    const Eigen::Vector3d q = offset + stored[i].cast<double>() * cloud.scale_m;
    qlo = qlo.cwiseMin(q);
    qhi = qhi.cwiseMax(q);
  }
  if (n == 0) qlo = qhi = Eigen::Vector3d::Zero();

  if (cloud.wkt.size() + 1 > std::numeric_limits<std::uint16_t>::max())
    throw BadInputError(path + ": the CRS's WKT is too long for a LAS record");
  const bool has_wkt = !cloud.wkt.empty();
  const std::uint32_t vlr_bytes =
      has_wkt ? kVlrHeaderSize + static_cast<std::uint32_t>(cloud.wkt.size() + 1) : 0;
  std::string out;
  out.reserve(kHeaderSize + vlr_bytes + n * kRecordLength7);
  out += "LASF";
  Put<std::uint16_t>(out, 0);                              // file source ID
  Put<std::uint16_t>(out, has_wkt ? kWktEncodingBit : 0);  // GPS week time; WKT CRS
  out.append(16, '\0');                                    // project GUID
  Put<std::uint8_t>(out, 1);
  Put<std::uint8_t>(out, 4);
  PutText(out, cloud.system_identifier, 32);
  PutText(out, cloud.generating_software, 32);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  Put<std::uint16_t>(out, static_cast<std::uint16_t>(utc.tm_yday + 1));
  Put<std::uint16_t>(out, static_cast<std::uint16_t>(utc.tm_year + 1900));
  Put<std::uint16_t>(out, kHeaderSize);
  Put<std::uint32_t>(out, kHeaderSize + vlr_bytes);  // offset to point data
  Put<std::uint32_t>(out, has_wkt ? 1 : 0);          // VLRs
  Put<std::uint8_t>(out, 7);
  Put<std::uint16_t>(out, kRecordLength7);
  Put<std::uint32_t>(out, 0);  // legacy point count: 0 for formats 6-10
  for (int r = 0; r < 5; ++r) Put<std::uint32_t>(out, 0);
  for (int k = 0; k < 3; ++k) Put<double>(out, cloud.scale_m);
  for (int k = 0; k < 3; ++k) Put<double>(out, offset[k]);
  for (int k = 0; k < 3; ++k) {
    Put<double>(out, qhi[k]);
    Put<double>(out, qlo[k]);
  }
  Put<std::uint64_t>(out, 0);  // waveform data
  Put<std::uint64_t>(out, 0);  // first EVLR
  Put<std::uint32_t>(out, 0);  // EVLRs
  Put<std::uint64_t>(out, n);
  Put<std::uint64_t>(out, n);  // all first returns
  for (int r = 1; r < 15; ++r) Put<std::uint64_t>(out, 0);
  if (out.size() != static_cast<size_t>(kHeaderSize)) throw Error("LAS header size mismatch");
  if (has_wkt) {
    Put<std::uint16_t>(out, 0);
    PutText(out, "LASF_Projection", 16);
    Put<std::uint16_t>(out, kWktRecordId);
    Put<std::uint16_t>(out, static_cast<std::uint16_t>(cloud.wkt.size() + 1));
    PutText(out, "OGC coordinate system WKT", 32);
    out += cloud.wkt;
    out += '\0';
  }
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) Put<std::int32_t>(out, stored[i][k]);
    Put<std::uint16_t>(out, 0);    // intensity
    Put<std::uint8_t>(out, 0x11);  // return 1 of 1
    Put<std::uint8_t>(out, 0);     // classification flags, channel, scan direction, edge
    Put<std::uint8_t>(out, 0);     // class 0: created, never classified
    Put<std::uint8_t>(out, 0);     // user data
    Put<std::int16_t>(out, 0);     // scan angle
    Put<std::uint16_t>(out, 0);    // point source ID
    Put<double>(out, 0.0);         // GPS time
    for (int c = 0; c < 3; ++c)
      Put<std::uint16_t>(out, cloud.colors.empty() ? 0 : cloud.colors[i][c] * 257);
  }
  WriteFileAtomically(path, [&](std::ostream& s) { s.write(out.data(), out.size()); });
}

LasCloud ReadLas(const std::string& path, LasHeader* header) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw BadInputError(path + ": cannot open the LAS file");
  const std::string in((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (in.size() < static_cast<size_t>(kHeaderSize) || in.compare(0, 4, "LASF") != 0)
    throw BadInputError(path + ": not a LAS file (no LASF signature or a short header)");
  LasHeader h;
  h.global_encoding = Get<std::uint16_t>(in, 6);
  h.version_major = Get<std::uint8_t>(in, 24);
  h.version_minor = Get<std::uint8_t>(in, 25);
  h.system_identifier = GetText(in, 26, 32);
  h.generating_software = GetText(in, 58, 32);
  const std::uint16_t header_size = Get<std::uint16_t>(in, 94);
  const std::uint32_t data_offset = Get<std::uint32_t>(in, 96);
  const std::uint32_t vlrs = Get<std::uint32_t>(in, 100);
  h.point_format = Get<std::uint8_t>(in, 104);
  h.point_record_length = Get<std::uint16_t>(in, 105);
  for (int k = 0; k < 3; ++k) {
    h.scale[k] = Get<double>(in, 131 + 8 * k);
    h.offset[k] = Get<double>(in, 155 + 8 * k);
    h.max[k] = Get<double>(in, 179 + 16 * k);
    h.min[k] = Get<double>(in, 187 + 16 * k);
  }
  h.point_count = Get<std::uint64_t>(in, 247);
  if (h.version_major != 1 || h.version_minor != 4 || h.point_format < 6 || h.point_format > 8)
    throw BadInputError(
        fmt::format("{}: LAS {}.{} point format {}: only LAS 1.4 formats 6-8 are read", path,
                    h.version_major, h.version_minor, h.point_format));
  LasCloud cloud;
  size_t at = header_size;
  for (std::uint32_t v = 0; v < vlrs; ++v) {
    if (at + kVlrHeaderSize > in.size()) throw BadInputError(path + ": truncated VLR");
    const std::string user = GetText(in, at + 2, 16);
    const std::uint16_t id = Get<std::uint16_t>(in, at + 18);
    const std::uint16_t length = Get<std::uint16_t>(in, at + 20);
    if (at + kVlrHeaderSize + length > in.size()) throw BadInputError(path + ": truncated VLR");
    if (user == "LASF_Projection" && id == kWktRecordId)
      cloud.wkt = GetText(in, at + kVlrHeaderSize, length);
    at += kVlrHeaderSize + length;
  }
  const size_t record = h.point_record_length;
  if (record < (h.point_format == 6 ? 30u : 36u) ||
      data_offset + h.point_count * record > in.size())
    throw BadInputError(
        fmt::format("{}: {} points of {} bytes do not fit the file", path, h.point_count, record));
  cloud.scale_m = h.scale.x();
  cloud.generating_software = h.generating_software;
  cloud.system_identifier = h.system_identifier;
  cloud.points.resize(h.point_count);
  if (h.point_format != 6) cloud.colors.resize(h.point_count);
  for (size_t i = 0; i < h.point_count; ++i) {
    const size_t p = data_offset + i * record;
    for (int k = 0; k < 3; ++k)
      cloud.points[i][k] = h.offset[k] + Get<std::int32_t>(in, p + 4 * k) * h.scale[k];
    if (h.point_format != 6)
      for (int c = 0; c < 3; ++c)
        cloud.colors[i][c] =
            static_cast<std::uint8_t>(Get<std::uint16_t>(in, p + 30 + 2 * c) / 257);
  }
  if (header) *header = h;
  return cloud;
}

}  // namespace aeroscan::scenes
