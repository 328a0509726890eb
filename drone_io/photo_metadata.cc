#include "drone_io/photo_metadata.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <exiv2/exiv2.hpp>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include "base/error.h"
#include "base/number_parsing.h"

namespace aeroscan::drone_io {
namespace {

constexpr char kDjiNamespace[] = "http://www.dji.com/drone-dji/1.0/";
constexpr char kDjiPrefix[] = "drone-dji";

// Exiv2's XMP toolkit must be initialised, and DJI's namespace registered,
// before any Xmp.drone-dji key is built; both touch global state, so once.
void InitExiv2() {
  static std::once_flag once;
  std::call_once(once, [] {
    // Library code never prints: exiv2 otherwise warns on stderr about
    // makernotes it cannot parse; failures still reach us as exceptions.
    Exiv2::LogMsg::setLevel(Exiv2::LogMsg::mute);
    static std::recursive_mutex xmp_mutex;
    Exiv2::XmpParser::initialize(
        [](void* data, bool lock) {
          auto* m = static_cast<std::recursive_mutex*>(data);
          lock ? m->lock() : m->unlock();
        },
        &xmp_mutex);
    Exiv2::XmpProperties::registerNs(kDjiNamespace, kDjiPrefix);
  });
}

// Locale-independent fixed-point formatting; DJI writes signed values with
// an explicit '+' ("+44.47") for altitudes and angles.
std::string Fixed(double value, int decimals, bool explicit_plus) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, decimals);
  std::string s(buf, res.ptr);
  if (explicit_plus && s[0] != '-') s.insert(s.begin(), '+');
  return s;
}

// A metadata string without the blanks and NULs cameras pad it with, so
// DJI's number strings ("+44.47", "-90.00", "45.03159568") parse whole.
std::string Trim(std::string s) {
  const std::string pad(" \t\0", 3);
  const auto last = s.find_last_not_of(pad);
  s.erase(last == std::string::npos ? 0 : last + 1);
  s.erase(0, std::min(s.size(), s.find_first_not_of(pad)));
  return s;
}

double RationalToDouble(const Exiv2::Rational& r) {
  return r.second == 0 ? 0.0 : static_cast<double>(r.first) / r.second;
}

Exiv2::URational ToURational(double value, uint32_t denominator) {
  return {static_cast<uint32_t>(std::llround(value * denominator)), denominator};
}

// Degrees -> deg/1, min/1, sec*10000/10000 as DJI does; a step of 1e-4
// arcsec (3e-9 deg) keeps round trips far below 1e-7 deg.
Exiv2::URationalValue DegreesToDms(double abs_deg) {
  constexpr int64_t kPerSec = 10000, kPerMin = 60 * kPerSec, kPerDeg = 60 * kPerMin;
  const int64_t total = std::llround(abs_deg * kPerDeg);  // carries 59.99995" up
  Exiv2::URationalValue v;
  v.value_.push_back({static_cast<uint32_t>(total / kPerDeg), 1});
  v.value_.push_back({static_cast<uint32_t>(total % kPerDeg / kPerMin), 1});
  v.value_.push_back({static_cast<uint32_t>(total % kPerMin), kPerSec});
  return v;
}

void SetByte(Exiv2::ExifData& exif, const char* key, const std::string& bytes) {
  Exiv2::Value::AutoPtr v = Exiv2::Value::create(Exiv2::unsignedByte);
  v->read(bytes);
  exif[key].setValue(v.get());
}

// Reads an EXIF GPS coordinate: 3 rationals deg/min/sec and a ref letter
// (S or W negates).
std::optional<double> ReadDms(const Exiv2::ExifData& exif, const char* key, const char* ref_key,
                              char negative_ref) {
  const auto it = exif.findKey(Exiv2::ExifKey(key));
  if (it == exif.end() || it->count() < 3) return std::nullopt;
  double deg = RationalToDouble(it->toRational(0)) + RationalToDouble(it->toRational(1)) / 60.0 +
               RationalToDouble(it->toRational(2)) / 3600.0;
  const auto ref = exif.findKey(Exiv2::ExifKey(ref_key));
  if (ref != exif.end() && !ref->toString().empty() &&
      std::toupper(static_cast<unsigned char>(ref->toString()[0])) == negative_ref) {
    deg = -deg;
  }
  return deg;
}

std::string ExifString(const Exiv2::ExifData& exif, const char* key) {
  const auto it = exif.findKey(Exiv2::ExifKey(key));
  return it == exif.end() ? std::string() : Trim(it->toString());
}

std::string XmpString(const Exiv2::XmpData& xmp, const std::string& key) {
  const auto it = xmp.findKey(Exiv2::XmpKey(key));
  return it == xmp.end() ? std::string() : Trim(it->toString());
}

// The exiv2 key of a drone-dji XMP property.
std::string DjiKey(const std::string& name) {
  return std::string("Xmp.") + kDjiPrefix + "." + name;
}

std::optional<double> DjiNumber(const Exiv2::XmpData& xmp, const std::string& name) {
  const std::string text = XmpString(xmp, DjiKey(name));
  return text.empty() ? std::nullopt : ParseNumber(text);
}

void SetDji(Exiv2::XmpData& xmp, const std::string& name, const std::optional<double>& value,
            int decimals, bool explicit_plus) {
  if (value) {
    xmp[DjiKey(name)] = Fixed(*value, decimals, explicit_plus);
  }
}

// exiv2 0.27's XMP toolkit is not safe under concurrent parse/serialise even
// after initialize(): with 8 threads, a few runs in a hundred read back no
// XMP at all. Photo I/O is cheap next to rendering, so serialise all of it.
std::mutex& Exiv2Mutex() {
  static std::mutex mutex;
  return mutex;
}

}  // namespace

void WritePhotoMetadata(const std::string& image_path, const PhotoMetadata& m) {
  InitExiv2();
  std::lock_guard<std::mutex> lock(Exiv2Mutex());
  try {
    Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(image_path);
    // Read first so fields we do not set (thumbnail, makernote, ...) survive.
    image->readMetadata();
    Exiv2::ExifData& exif = image->exifData();
    Exiv2::XmpData& xmp = image->xmpData();

    if (!m.make.empty()) {
      exif["Exif.Image.Make"] = m.make;
      xmp["Xmp.tiff.Make"] = m.make;
    }
    if (!m.model.empty()) {
      exif["Exif.Image.Model"] = m.model;
      xmp["Xmp.tiff.Model"] = m.model;
    }
    // DJI writes /100; /1000 keeps a simulated camera's focal length to 1 µm.
    if (m.focal_length_mm > 0) {
      exif["Exif.Photo.FocalLength"] = ToURational(m.focal_length_mm, 1000);
    }
    if (m.focal_length_35mm > 0) {
      exif["Exif.Photo.FocalLengthIn35mmFilm"] = static_cast<uint16_t>(m.focal_length_35mm);
    }
    if (m.width > 0) exif["Exif.Photo.PixelXDimension"] = static_cast<uint32_t>(m.width);
    if (m.height > 0) exif["Exif.Photo.PixelYDimension"] = static_cast<uint32_t>(m.height);
    if (m.orientation != 1) exif["Exif.Image.Orientation"] = static_cast<uint16_t>(m.orientation);
    if (!m.datetime.empty()) {
      exif["Exif.Image.DateTime"] = m.datetime;
      exif["Exif.Photo.DateTimeOriginal"] = m.datetime;
      exif["Exif.Photo.DateTimeDigitized"] = m.datetime;
    }

    if (m.latitude_deg || m.longitude_deg || m.gps_altitude_m) {
      SetByte(exif, "Exif.GPSInfo.GPSVersionID", "2 3 0 0");
    }
    if (m.latitude_deg) {
      exif["Exif.GPSInfo.GPSLatitudeRef"] = std::string(*m.latitude_deg < 0 ? "S" : "N");
      const auto dms = DegreesToDms(std::abs(*m.latitude_deg));
      exif["Exif.GPSInfo.GPSLatitude"].setValue(&dms);
    }
    if (m.longitude_deg) {
      exif["Exif.GPSInfo.GPSLongitudeRef"] = std::string(*m.longitude_deg < 0 ? "W" : "E");
      const auto dms = DegreesToDms(std::abs(*m.longitude_deg));
      exif["Exif.GPSInfo.GPSLongitude"].setValue(&dms);
    }
    if (m.gps_altitude_m) {
      // EXIF altitude is unsigned: the sign lives in GPSAltitudeRef.
      SetByte(exif, "Exif.GPSInfo.GPSAltitudeRef", *m.gps_altitude_m < 0 ? "1" : "0");
      exif["Exif.GPSInfo.GPSAltitude"] = ToURational(std::abs(*m.gps_altitude_m), 1000);
    }

    // drone-dji XMP, in DJI's order and number formats.
    SetDji(xmp, "AbsoluteAltitude", m.absolute_altitude_m, 2, true);
    SetDji(xmp, "RelativeAltitude", m.relative_altitude_m, 2, true);
    SetDji(xmp, "GpsLatitude", m.latitude_deg, 8, false);
    SetDji(xmp, "GpsLongitude", m.longitude_deg, 8, false);
    SetDji(xmp, "GimbalRollDegree", m.gimbal_roll_deg, 2, true);
    SetDji(xmp, "GimbalYawDegree", m.gimbal_yaw_deg, 2, true);
    SetDji(xmp, "GimbalPitchDegree", m.gimbal_pitch_deg, 2, true);
    SetDji(xmp, "FlightRollDegree", m.flight_roll_deg, 2, true);
    SetDji(xmp, "FlightYawDegree", m.flight_yaw_deg, 2, true);
    SetDji(xmp, "FlightPitchDegree", m.flight_pitch_deg, 2, true);
    SetDji(xmp, "CalibratedFocalLength", m.calibrated_focal_length_px, 6, false);
    SetDji(xmp, "CalibratedOpticalCenterX", m.calibrated_optical_center_x_px, 6, false);
    SetDji(xmp, "CalibratedOpticalCenterY", m.calibrated_optical_center_y_px, 6, false);
    if (m.dewarp_data) xmp[DjiKey("DewarpData")] = FormatDewarpData(*m.dewarp_data);
    if (m.dewarp_flag) xmp[DjiKey("DewarpFlag")] = std::to_string(*m.dewarp_flag);
    if (m.rtk_flag) xmp[DjiKey("RtkFlag")] = std::to_string(*m.rtk_flag);
    SetDji(xmp, "RtkStdLon", m.rtk_std_lon_m, 5, false);
    SetDji(xmp, "RtkStdLat", m.rtk_std_lat_m, 5, false);
    SetDji(xmp, "RtkStdHgt", m.rtk_std_hgt_m, 5, false);

    image->writeMetadata();
  } catch (const Exiv2::AnyError& e) {
    throw IoError("WritePhotoMetadata: cannot write EXIF/XMP into '" + image_path +
                  "': " + e.what() + ". Check that it is an existing, writable JPEG.");
  }
}

PhotoMetadata ReadPhotoMetadata(const std::string& image_path) {
  InitExiv2();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(image_path, ec)) {
    throw BadInputError("ReadPhotoMetadata: '" + image_path +
                        "' does not exist or is not a file; pass the path of a photo.");
  }
  PhotoMetadata m;
  std::lock_guard<std::mutex> lock(Exiv2Mutex());
  try {
    Exiv2::Image::AutoPtr image = Exiv2::ImageFactory::open(image_path);
    image->readMetadata();
    const Exiv2::ExifData& exif = image->exifData();
    const Exiv2::XmpData& xmp = image->xmpData();

    m.make = ExifString(exif, "Exif.Image.Make");
    if (m.make.empty()) m.make = XmpString(xmp, "Xmp.tiff.Make");
    m.model = ExifString(exif, "Exif.Image.Model");
    if (m.model.empty()) m.model = XmpString(xmp, "Xmp.tiff.Model");

    if (auto it = exif.findKey(Exiv2::ExifKey("Exif.Photo.FocalLength")); it != exif.end()) {
      m.focal_length_mm = RationalToDouble(it->toRational(0));
    }
    if (auto it = exif.findKey(Exiv2::ExifKey("Exif.Photo.FocalLengthIn35mmFilm"));
        it != exif.end()) {
      m.focal_length_35mm = static_cast<int>(it->toLong(0));
    }
    // EXIF sizes first (what the camera recorded), else the JPEG's own.
    const auto w = exif.findKey(Exiv2::ExifKey("Exif.Photo.PixelXDimension"));
    const auto h = exif.findKey(Exiv2::ExifKey("Exif.Photo.PixelYDimension"));
    m.width = w != exif.end() ? static_cast<int>(w->toLong(0)) : image->pixelWidth();
    m.height = h != exif.end() ? static_cast<int>(h->toLong(0)) : image->pixelHeight();
    if (auto it = exif.findKey(Exiv2::ExifKey("Exif.Image.Orientation")); it != exif.end()) {
      const long orientation = it->toLong(0);
      if (orientation >= 1 && orientation <= 8) m.orientation = static_cast<int>(orientation);
    }
    m.datetime = ExifString(exif, "Exif.Photo.DateTimeOriginal");
    if (m.datetime.empty()) m.datetime = ExifString(exif, "Exif.Image.DateTime");

    m.latitude_deg = ReadDms(exif, "Exif.GPSInfo.GPSLatitude", "Exif.GPSInfo.GPSLatitudeRef", 'S');
    m.longitude_deg =
        ReadDms(exif, "Exif.GPSInfo.GPSLongitude", "Exif.GPSInfo.GPSLongitudeRef", 'W');
    // Photos without EXIF GPS may still carry DJI's; older firmware spells
    // the longitude "GpsLongtitude".
    if (!m.latitude_deg) m.latitude_deg = DjiNumber(xmp, "GpsLatitude");
    if (!m.longitude_deg) m.longitude_deg = DjiNumber(xmp, "GpsLongitude");
    if (!m.longitude_deg) m.longitude_deg = DjiNumber(xmp, "GpsLongtitude");
    if (auto it = exif.findKey(Exiv2::ExifKey("Exif.GPSInfo.GPSAltitude")); it != exif.end()) {
      double alt = RationalToDouble(it->toRational(0));
      const auto ref = exif.findKey(Exiv2::ExifKey("Exif.GPSInfo.GPSAltitudeRef"));
      if (ref != exif.end() && ref->toLong(0) == 1) alt = -alt;  // 1: below sea level
      m.gps_altitude_m = alt;
    }

    m.relative_altitude_m = DjiNumber(xmp, "RelativeAltitude");
    m.absolute_altitude_m = DjiNumber(xmp, "AbsoluteAltitude");
    m.gimbal_pitch_deg = DjiNumber(xmp, "GimbalPitchDegree");
    m.gimbal_yaw_deg = DjiNumber(xmp, "GimbalYawDegree");
    m.gimbal_roll_deg = DjiNumber(xmp, "GimbalRollDegree");
    m.flight_yaw_deg = DjiNumber(xmp, "FlightYawDegree");
    m.flight_pitch_deg = DjiNumber(xmp, "FlightPitchDegree");
    m.flight_roll_deg = DjiNumber(xmp, "FlightRollDegree");
    m.calibrated_focal_length_px = DjiNumber(xmp, "CalibratedFocalLength");
    m.calibrated_optical_center_x_px = DjiNumber(xmp, "CalibratedOpticalCenterX");
    m.calibrated_optical_center_y_px = DjiNumber(xmp, "CalibratedOpticalCenterY");
    m.dewarp_data = ParseDewarpData(XmpString(xmp, DjiKey("DewarpData")));
    if (const auto flag = DjiNumber(xmp, "DewarpFlag")) m.dewarp_flag = static_cast<int>(*flag);
    if (const auto flag = DjiNumber(xmp, "RtkFlag")) m.rtk_flag = static_cast<int>(*flag);
    m.rtk_std_lon_m = DjiNumber(xmp, "RtkStdLon");
    m.rtk_std_lat_m = DjiNumber(xmp, "RtkStdLat");
    m.rtk_std_hgt_m = DjiNumber(xmp, "RtkStdHgt");
  } catch (const Exiv2::AnyError& e) {
    throw BadInputError("ReadPhotoMetadata: '" + image_path + "' is not a readable image (" +
                        e.what() + "); pass a JPEG with EXIF/XMP metadata.");
  } catch (const std::exception& e) {
    // exiv2 0.27 throws std::out_of_range from toLong(0)/toRational(0) on a
    // tag with no values (found by bench/fuzz/run_fuzzers.sh).
    throw BadInputError("ReadPhotoMetadata: '" + image_path + "' has corrupt metadata (" +
                        e.what() + "); pass a JPEG with valid EXIF/XMP metadata.");
  }
  return m;
}

std::optional<DewarpData> ParseDewarpData(const std::string& text) {
  const size_t semicolon = text.find(';');
  if (semicolon == std::string::npos) return std::nullopt;
  DewarpData d;
  d.date = text.substr(0, semicolon);
  double* const fields[] = {&d.fx, &d.fy, &d.cx_offset, &d.cy_offset, &d.k1,
                            &d.k2, &d.p1, &d.p2,        &d.k3};
  std::istringstream in(text.substr(semicolon + 1));
  std::string item;
  size_t n = 0;
  while (std::getline(in, item, ',')) {
    if (n == 9) return std::nullopt;
    const std::optional<double> value = ParseNumber(Trim(item));
    if (!value || !std::isfinite(*value)) return std::nullopt;
    *fields[n++] = *value;
  }
  if (n != 9 || !(d.fx > 0) || !(d.fy > 0)) return std::nullopt;
  return d;
}

std::string FormatDewarpData(const DewarpData& d) {
  std::ostringstream out;
  out << d.date << ";" << Fixed(d.fx, 7, false);
  for (double v : {d.fy, d.cx_offset, d.cy_offset, d.k1, d.k2, d.p1, d.p2, d.k3})
    out << "," << Fixed(v, 7, false);
  return out.str();
}

scenes::Camera CameraFromDewarpData(const DewarpData& d, const scenes::Camera& nominal) {
  scenes::Camera c = nominal;
  c.fx = d.fx;
  c.fy = d.fy;
  c.cx = nominal.cx + d.cx_offset;
  c.cy = nominal.cy + d.cy_offset;
  c.k1 = d.k1;
  c.k2 = d.k2;
  c.p1 = d.p1;
  c.p2 = d.p2;
  c.k3 = d.k3;
  c.k4 = c.k5 = c.k6 = 0;
  return c;
}

DewarpData DewarpDataOfCamera(const scenes::Camera& c, double centre_x, double centre_y,
                              const std::string& date) {
  DewarpData d;
  d.date = date;
  d.fx = c.fx;
  d.fy = c.fy;
  d.cx_offset = c.cx - centre_x;
  d.cy_offset = c.cy - centre_y;
  d.k1 = c.k1;
  d.k2 = c.k2;
  d.p1 = c.p1;
  d.p2 = c.p2;
  d.k3 = c.k3;
  return d;
}

double HeadingToDjiYawDeg(double heading_deg) {
  double yaw = std::fmod(heading_deg, 360.0);  // (-360, 360)
  if (yaw > 180.0) yaw -= 360.0;
  if (yaw <= -180.0) yaw += 360.0;
  return yaw;
}

}  // namespace aeroscan::drone_io
