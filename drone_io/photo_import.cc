#include "drone_io/photo_import.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;

bool IsImageExtension(const std::string& ext_in) {
  std::string ext = ext_in;
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" || ext == ".png" ||
         ext == ".dng";
}

std::string Num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  std::string s = b;
  // No "-0.0000" for a value that rounds to zero.
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

double Wrap360(double deg) {
  double d = std::fmod(deg, 360.0);
  if (d < 0) d += 360.0;
  return d >= 360.0 ? 0.0 : d;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Intrinsics of one photo's stored pixels from its metadata: DJI's lens
// calibration when the photo carries one, else a pinhole guess. Returns the
// source, "" if none.
std::string GuessStoredCamera(const PhotoMetadata& m, scenes::Camera& camera) {
  if (m.width <= 0 || m.height <= 0) return "";
  camera = scenes::Camera();
  camera.width = m.width;
  camera.height = m.height;
  camera.make = m.make;
  camera.model = m.model;
  std::string source;
  double f = 0;
  if (m.calibrated_focal_length_px && *m.calibrated_focal_length_px > 0) {
    f = *m.calibrated_focal_length_px;
    source = "DJI XMP CalibratedFocalLength";
  } else if (m.focal_length_35mm > 0) {
    // The 35 mm equivalent is defined on the diagonal (43.27 mm).
    f = m.focal_length_35mm * std::hypot(m.width, m.height) / std::hypot(36.0, 24.0);
    source = "EXIF FocalLengthIn35mmFilm";
  } else {
    f = 1.2 * std::max(m.width, m.height);  // COLMAP's own default guess
    source = "no focal length in EXIF: 1.2 x the larger image side (COLMAP's default)";
  }
  camera.fx = camera.fy = f;
  const bool has_centre =
      m.calibrated_optical_center_x_px && m.calibrated_optical_center_y_px &&
      *m.calibrated_optical_center_x_px > 0 &&
      *m.calibrated_optical_center_x_px<m.width&& * m.calibrated_optical_center_y_px> 0 &&
      *m.calibrated_optical_center_y_px < m.height;
  camera.cx = has_centre ? *m.calibrated_optical_center_x_px : 0.5 * m.width;
  camera.cy = has_centre ? *m.calibrated_optical_center_y_px : 0.5 * m.height;
  if (has_centre) source += " and CalibratedOpticalCenterX/Y";
  if (m.focal_length_mm > 0 && f > 0) {
    camera.sensor_width_mm = m.focal_length_mm * m.width / f;
    camera.sensor_height_mm = m.focal_length_mm * m.height / f;
  }
  // DJI's factory calibration replaces the nominal pinhole, unless the
  // camera has already undistorted the photo (DewarpFlag 1).
  if (m.dewarp_data && m.dewarp_flag.value_or(0) != 1) {
    const DewarpData& d = *m.dewarp_data;
    const scenes::Camera calibrated = CameraFromDewarpData(d, camera);
    try {
      calibrated.Check("DewarpData");
      camera = calibrated;
      source = "DJI XMP DewarpData (" + d.date + "), principal point offset from " +
               (has_centre ? std::string("CalibratedOpticalCenterX/Y")
                           : std::string("the image centre"));
    } catch (const BadInputError& e) {
      source += "; DewarpData ignored: " + std::string(e.what());
    }
  }
  return source;
}

// The same, turned as the photo is shown (its EXIF orientation).
std::string GuessCamera(const PhotoMetadata& m, scenes::Camera& camera) {
  const std::string source = GuessStoredCamera(m, camera);
  if (source.empty() || m.orientation == 1) return source;
  camera = camera.Oriented(m.orientation);
  return source + ", turned by EXIF Orientation " + std::to_string(m.orientation);
}

}  // namespace

void PhotoImportOptions::Check() const {
  const OptionCheck check("PhotoImportOptions");
  check.Require(min_altitude_amsl_m < max_altitude_amsl_m, "min_altitude_amsl_m",
                min_altitude_amsl_m,
                fmt::format("must be below max_altitude_amsl_m ({})",
                            FormatOptionValue(max_altitude_amsl_m)));
  check.Require(min_relative_altitude_m < max_relative_altitude_m, "min_relative_altitude_m",
                min_relative_altitude_m,
                fmt::format("must be below max_relative_altitude_m ({})",
                            FormatOptionValue(max_relative_altitude_m)));
  check.Require(max_takeoff_disagreement_m > 0, "max_takeoff_disagreement_m",
                max_takeoff_disagreement_m, "must be > 0 metres");
  check.Require(max_altitude_source_disagreement_m > 0, "max_altitude_source_disagreement_m",
                max_altitude_source_disagreement_m, "must be > 0 metres");
}

int PhotoSet::UsableCount() const {
  int n = 0;
  for (const ImportedPhoto& p : photos) n += p.usable ? 1 : 0;
  return n;
}

namespace {

// The folder's photos, sorted by name, each with its metadata; other files
// and photos whose metadata cannot be read are listed as skipped.
PhotoSet ReadPhotoFolder(const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw BadInputError("cannot import photos from " + folder + ": not a folder");
  }
  PhotoSet set;
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(folder, ec)) files.push_back(entry.path());
  if (ec) throw IoError("cannot list " + folder + ": " + ec.message());
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    const std::string name = file.filename().string();
    if (!fs::is_regular_file(file, ec)) continue;  // sub-folders
    if (!IsImageExtension(file.extension().string())) {
      set.skipped.push_back({name, "not an image (extension '" + file.extension().string() + "')"});
      continue;
    }
    ImportedPhoto photo;
    photo.name = name;
    photo.path = file.string();
    try {
      photo.metadata = ReadPhotoMetadata(photo.path);
    } catch (const BadInputError& e) {
      // One unreadable file in a flight's folder does not spoil the rest.
      set.skipped.push_back({name, e.what()});
      continue;
    }
    set.photos.push_back(std::move(photo));
  }
  if (set.photos.empty()) {
    throw BadInputError(folder + ": no readable photos (JPEG, TIFF, PNG or DNG) in the folder" +
                        (set.skipped.empty() ? std::string()
                                             : " (" + set.skipped.front().name + ": " +
                                                   set.skipped.front().reason + ")"));
  }
  return set;
}

// The gimbal's attitude as a prior, when DJI's XMP gives a plausible one.
void ReadAttitude(ImportedPhoto& p) {
  const PhotoMetadata& m = p.metadata;
  if (!m.gimbal_pitch_deg) {
    p.warnings.push_back("no DJI GimbalPitchDegree: no attitude prior");
    return;
  }
  p.has_attitude = true;
  p.pitch_deg = *m.gimbal_pitch_deg;
  const std::optional<double>& yaw = m.gimbal_yaw_deg ? m.gimbal_yaw_deg : m.flight_yaw_deg;
  if (yaw) {
    p.heading_deg = Wrap360(*yaw);
  } else {
    p.has_attitude = false;
    p.warnings.push_back("no GimbalYawDegree or FlightYawDegree: no attitude prior");
  }
  if (p.pitch_deg < -90.5 || p.pitch_deg > 30.5) {
    p.warnings.push_back("gimbal pitch " + Num(p.pitch_deg, 1) +
                         " is outside [-90, 30]: no attitude prior");
    p.has_attitude = false;
  }
}

// EXIF GPSAltitude this close to XMP RelativeAltitude, and far from XMP
// AbsoluteAltitude, is the height above take-off, metres.
constexpr double kRelativeAsAltitudeM = 0.5;
constexpr const char* kRelativeAsAltitudeSource =
    "DJI XMP AbsoluteAltitude (AMSL; EXIF GPSAltitude holds the height above take-off)";

// The photo's altitude above mean sea level from the best source it has;
// false (with the reason) when it has none.
bool ReadAltitudeAmsl(ImportedPhoto& p, const PhotoImportOptions& options) {
  const PhotoMetadata& m = p.metadata;
  const bool disagree = m.gps_altitude_m && m.absolute_altitude_m &&
                        std::abs(*m.absolute_altitude_m - *m.gps_altitude_m) >
                            options.max_altitude_source_disagreement_m;
  if (disagree && m.relative_altitude_m &&
      std::abs(*m.relative_altitude_m - *m.gps_altitude_m) <= kRelativeAsAltitudeM) {
    // The height above take-off written as the altitude: the XMP's AMSL
    // altitude is the one.
    p.altitude_amsl_m = *m.absolute_altitude_m;
    p.altitude_source = std::string(kRelativeAsAltitudeSource);
  } else if (m.gps_altitude_m) {
    p.altitude_amsl_m = *m.gps_altitude_m;  // signed: GPSAltitudeRef 1 is below sea level
    p.altitude_source = "EXIF GPSAltitude (AMSL)";
    if (disagree) {
      p.warnings.push_back("EXIF GPSAltitude " + Num(*m.gps_altitude_m, 2) +
                           " m and XMP AbsoluteAltitude " + Num(*m.absolute_altitude_m, 2) +
                           " m disagree; GPSAltitude used");
    }
  } else if (m.absolute_altitude_m) {
    p.altitude_amsl_m = *m.absolute_altitude_m;
    p.altitude_source = "DJI XMP AbsoluteAltitude (AMSL)";
  } else if (m.relative_altitude_m && options.georeference) {
    const scenes::GeodeticPoint& o = options.georeference->origin();
    p.altitude_amsl_m =
        scenes::EllipsoidalToAmsl(o.latitude_deg, o.longitude_deg, o.ellipsoidal_height_m) +
        *m.relative_altitude_m;
    p.altitude_source = "DJI XMP RelativeAltitude above the georeference origin";
  } else {
    p.usable = false;
    p.reason = "no altitude (neither EXIF GPSAltitude nor DJI AbsoluteAltitude)";
    return false;
  }
  return true;
}

// Pass 1: the photo's position in AMSL and its plausibility alone. A usable
// photo with a RelativeAltitude adds its take-off height to `takeoff_amsl`.
void LocatePhoto(ImportedPhoto& p, const PhotoImportOptions& options,
                 std::vector<double>* takeoff_amsl) {
  const PhotoMetadata& m = p.metadata;
  auto flag = [&](const std::string& why) {
    p.usable = false;
    p.reason = why;
  };
  if (!m.latitude_deg || !m.longitude_deg)
    return flag("no GPS position (EXIF GPSLatitude/GPSLongitude absent)");
  if (std::abs(*m.latitude_deg) > 90 || std::abs(*m.longitude_deg) > 180) {
    return flag("GPS position " + Num(*m.latitude_deg, 6) + ", " + Num(*m.longitude_deg, 6) +
                " is not a WGS84 position");
  }
  if (*m.latitude_deg == 0 && *m.longitude_deg == 0)
    return flag("GPS position 0, 0 (the receiver had no fix)");
  if (!ReadAltitudeAmsl(p, options)) return;
  if (p.altitude_amsl_m < options.min_altitude_amsl_m ||
      p.altitude_amsl_m > options.max_altitude_amsl_m) {
    return flag("implausible altitude " + Num(p.altitude_amsl_m, 1) + " m AMSL (outside " +
                Num(options.min_altitude_amsl_m, 0) + " to " + Num(options.max_altitude_amsl_m, 0) +
                " m)");
  }
  if (m.relative_altitude_m) {
    if (*m.relative_altitude_m < options.min_relative_altitude_m ||
        *m.relative_altitude_m > options.max_relative_altitude_m) {
      return flag("implausible RelativeAltitude " + Num(*m.relative_altitude_m, 1) +
                  " m above take-off");
    }
    takeoff_amsl->push_back(p.altitude_amsl_m - *m.relative_altitude_m);
  }
  p.geodetic = {*m.latitude_deg, *m.longitude_deg,
                scenes::AmslToEllipsoidal(*m.latitude_deg, *m.longitude_deg, p.altitude_amsl_m)};
}

// Pass 2: photos whose own take-off height disagrees with the flight's.
void FlagTakeoffOutliers(PhotoSet& set, const std::optional<double>& takeoff,
                         const PhotoImportOptions& options) {
  for (ImportedPhoto& p : set.photos) {
    if (!p.usable || !takeoff || !p.metadata.relative_altitude_m) continue;
    const double own = p.altitude_amsl_m - *p.metadata.relative_altitude_m;
    if (std::abs(own - *takeoff) > options.max_takeoff_disagreement_m) {
      p.usable = false;
      p.reason = "altitude inconsistent with the flight: AMSL " + Num(p.altitude_amsl_m, 2) +
                 " m − RelativeAltitude " + Num(*p.metadata.relative_altitude_m, 2) +
                 " m puts take-off at " + Num(own, 2) + " m, the flight's median is " +
                 Num(*takeoff, 2) + " m";
    }
  }
}

// The local frame's origin: the given georeference, else under the first
// usable photo at the take-off height (or the lowest photo's).
void ChooseOrigin(PhotoSet& set, const std::optional<double>& takeoff,
                  const PhotoImportOptions& options) {
  const ImportedPhoto* first = nullptr;
  for (const ImportedPhoto& p : set.photos) {
    if (p.usable) {
      first = &p;
      break;
    }
  }
  if (options.georeference) {
    set.georeference = *options.georeference;
    set.origin_source = "given georeference";
  } else if (first) {
    scenes::GeodeticPoint origin = first->geodetic;
    if (takeoff) {
      origin.ellipsoidal_height_m =
          scenes::AmslToEllipsoidal(origin.latitude_deg, origin.longitude_deg, *takeoff);
      set.origin_source = "under " + first->name + " at the take-off height " + Num(*takeoff, 2) +
                          " m AMSL (median of AbsoluteAltitude − RelativeAltitude)";
    } else {
      for (const ImportedPhoto& p : set.photos) {
        if (p.usable)
          origin.ellipsoidal_height_m =
              std::min(origin.ellipsoidal_height_m, p.geodetic.ellipsoidal_height_m);
      }
      set.origin_source =
          "under " + first->name + " at the lowest photo's height (no RelativeAltitude)";
    }
    set.georeference = scenes::Georeference(origin);
  } else {
    set.origin_source = "no usable photo: default origin";
  }
}

// A photo whose altitude stands above or below both neighbours' (by name,
// the capture order) by more than this plus a quarter of the distance to
// each, a 14° climb, is a spike no flight path makes (metres). A change of
// ring or strip height is a step, not a spike.
constexpr double kAltitudeSpikeM = 5;

// What is wrong with the usable photos' altitudes as a set, or "".
std::string AltitudeProblem(const PhotoSet& set) {
  std::vector<const ImportedPhoto*> located;
  for (const ImportedPhoto& p : set.photos)
    if (p.usable) located.push_back(&p);
  if (located.size() < 3) return "";
  std::vector<double> altitudes;
  for (const ImportedPhoto* p : located) altitudes.push_back(p->altitude_amsl_m);
  const double median = Median(altitudes);
  if (median < 0)
    return "below sea level, median " + Num(median, 1) +
           " m AMSL (--trust-gps-altitudes for a "
           "site that is)";
  const scenes::Georeference local(located.front()->geodetic);
  std::vector<Eigen::Vector3d> at;
  for (const ImportedPhoto* p : located) at.push_back(local.ToEnu(p->geodetic));
  int spikes = 0;
  for (size_t i = 1; i + 1 < at.size(); ++i) {
    const auto rise = [&](size_t j) {
      const double d = at[i].z() - at[j].z();
      return std::abs(d) > kAltitudeSpikeM + 0.25 * (at[i] - at[j]).head<2>().norm() ? d : 0.0;
    };
    const double before = rise(i - 1), after = rise(i + 1);
    spikes += before * after > 0;  // both above, or both below
  }
  const int interior = static_cast<int>(at.size()) - 2;
  if (spikes >= std::max(2, interior / 5))
    return "they jump between photos: " + std::to_string(spikes) + " of " +
           std::to_string(interior) + " stand above or below both neighbours by more than " +
           Num(kAltitudeSpikeM, 0) + " m plus a quarter of the distance flown";
  return "";
}

// RTK accuracy only when every usable photo has a fixed solution: one float
// or standalone fix among them and the set is GNSS-grade.
std::optional<Eigen::Vector3d> RtkSigma(const PhotoSet& set) {
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();
  if (set.UsableCount() == 0) return std::nullopt;
  for (const ImportedPhoto& p : set.photos) {
    if (!p.usable) continue;
    const PhotoMetadata& m = p.metadata;
    if (m.rtk_flag.value_or(0) != 50 || !m.rtk_std_lon_m || !m.rtk_std_lat_m || !m.rtk_std_hgt_m ||
        !(*m.rtk_std_lon_m > 0) || !(*m.rtk_std_lat_m > 0) || !(*m.rtk_std_hgt_m > 0)) {
      return std::nullopt;
    }
    sigma = sigma.cwiseMax(Eigen::Vector3d(*m.rtk_std_lon_m, *m.rtk_std_lat_m, *m.rtk_std_hgt_m));
  }
  return sigma;
}

// The cameras: photos grouped by make, model, focal length, size as shown
// and orientation, each group's intrinsics guessed from its first photo;
// the most common one is the set's camera.
void ChooseCameras(PhotoSet& set) {
  std::map<std::string, PhotoCamera> groups;
  for (const ImportedPhoto& p : set.photos) {
    const PhotoMetadata& m = p.metadata;
    const bool transposed = m.orientation >= 5;
    const std::string size = std::to_string(transposed ? m.height : m.width) + "x" +
                             std::to_string(transposed ? m.width : m.height);
    // Turned photos apart: their intrinsics turn with them (the pipeline
    // shares a camera again where they come out the same).
    const std::string key =
        fmt::format("{}|{}|{}|{}|{}|{}|{}", m.make, m.model, m.focal_length_mm, m.focal_length_35mm,
                    m.calibrated_focal_length_px.value_or(0), size, m.orientation);
    PhotoCamera& group = groups[key];
    if (group.photos.empty()) {
      const std::string name = m.make + (m.make.empty() || m.model.empty() ? "" : " ") + m.model;
      group.label = name.empty() ? size : name + " " + size;
      group.source = GuessCamera(m, group.camera);
      if (group.source.empty()) group.source = "no EXIF image size: no intrinsics guess";
    }
    group.photos.push_back(p.name);
  }
  set.cameras.clear();
  for (auto& [key, group] : groups) set.cameras.push_back(std::move(group));
  std::stable_sort(
      set.cameras.begin(), set.cameras.end(),
      [](const PhotoCamera& a, const PhotoCamera& b) { return a.photos.size() > b.photos.size(); });
  if (set.cameras.empty()) return;
  set.camera = set.cameras.front().camera;
  set.camera_source = set.cameras.front().source;
  if (set.cameras.size() > 1)
    set.camera_source +=
        " (" + std::to_string(set.cameras.size()) + " cameras in the folder; the most common one)";
}

}  // namespace

PhotoSet ImportPhotos(const std::string& folder, const PhotoImportOptions& options) {
  options.Check();
  PhotoSet set = ReadPhotoFolder(folder);
  std::vector<double> takeoff_amsl;
  for (ImportedPhoto& p : set.photos) {
    p.usable = true;
    ReadAttitude(p);
    LocatePhoto(p, options, &takeoff_amsl);
  }
  std::optional<double> takeoff;
  if (!takeoff_amsl.empty()) takeoff = Median(takeoff_amsl);
  if (!options.trust_altitudes) set.altitude_problem = AltitudeProblem(set);
  if (set.altitude_problem.empty()) FlagTakeoffOutliers(set, takeoff, options);
  ChooseOrigin(set, takeoff, options);
  if (!set.altitude_problem.empty() && !options.georeference) {
    scenes::GeodeticPoint origin = set.georeference.origin();
    origin.ellipsoidal_height_m = 0;
    set.georeference = scenes::Georeference(origin);
    set.origin_source += "; at 0 m, ellipsoidal: the GPS altitudes are wrong";
  }
  for (ImportedPhoto& p : set.photos) {
    if (p.usable) p.position = set.georeference.ToEnu(p.geodetic);
  }
  int relative = 0;
  for (const ImportedPhoto& p : set.photos)
    relative += p.altitude_source == kRelativeAsAltitudeSource;
  if (relative > 0)
    set.altitude_note = fmt::format(
        "{} of {} photos have the height above take-off as EXIF GPSAltitude (it equals XMP "
        "RelativeAltitude): their XMP AbsoluteAltitude is used",
        relative, set.photos.size());
  if (const auto sigma = RtkSigma(set)) set.rtk_sigma_m = *sigma;
  ChooseCameras(set);
  return set;
}

std::string PhotoSetToJson(const PhotoSet& set) {
  using Json = nlohmann::ordered_json;
  Json root;
  root["schema"] = "aeroscan.photos";
  root["version"] = 1;
  const scenes::GeodeticPoint& o = set.georeference.origin();
  root["georeference"] = {{"latitude_deg", o.latitude_deg},
                          {"longitude_deg", o.longitude_deg},
                          {"ellipsoidal_height_m", o.ellipsoidal_height_m}};
  root["origin_source"] = set.origin_source;
  const scenes::Camera& c = set.camera;
  root["camera"] = {{"width", c.width}, {"height", c.height}, {"fx", c.fx},     {"fy", c.fy},
                    {"cx", c.cx},       {"cy", c.cy},         {"make", c.make}, {"model", c.model}};
  root["camera_source"] = set.camera_source;
  Json cameras = Json::array();
  for (const PhotoCamera& g : set.cameras) {
    const scenes::Camera& k = g.camera;
    cameras.push_back({{"label", g.label},
                       {"photos", g.photos.size()},
                       {"width", k.width},
                       {"height", k.height},
                       {"fx", k.fx},
                       {"fy", k.fy},
                       {"cx", k.cx},
                       {"cy", k.cy},
                       {"source", g.source}});
  }
  root["cameras"] = std::move(cameras);
  if (set.rtk_sigma_m) {
    root["rtk_sigma_m"] = {set.rtk_sigma_m->x(), set.rtk_sigma_m->y(), set.rtk_sigma_m->z()};
  }
  if (!set.altitude_problem.empty()) root["altitude_problem"] = set.altitude_problem;
  if (!set.altitude_note.empty()) root["altitude_note"] = set.altitude_note;
  root["photo_count"] = set.photos.size();
  root["usable_count"] = set.UsableCount();
  Json photos = Json::array();
  for (const ImportedPhoto& p : set.photos) {
    const PhotoMetadata& m = p.metadata;
    Json j;
    j["name"] = p.name;
    j["usable"] = p.usable;
    if (!p.usable) j["reason"] = p.reason;
    if (!p.warnings.empty()) j["warnings"] = p.warnings;
    if (p.usable) {
      j["latitude_deg"] = p.geodetic.latitude_deg;
      j["longitude_deg"] = p.geodetic.longitude_deg;
      j["ellipsoidal_height_m"] = p.geodetic.ellipsoidal_height_m;
      j["altitude_amsl_m"] = p.altitude_amsl_m;
      j["altitude_source"] = p.altitude_source;
      j["east_m"] = p.position.x();
      j["north_m"] = p.position.y();
      j["up_m"] = p.position.z();
    }
    if (m.relative_altitude_m) j["relative_altitude_m"] = *m.relative_altitude_m;
    if (p.has_attitude) {
      j["heading_deg"] = p.heading_deg;
      j["gimbal_pitch_deg"] = p.pitch_deg;
    }
    j["make"] = m.make;
    j["model"] = m.model;
    j["focal_length_mm"] = m.focal_length_mm;
    j["focal_length_35mm"] = m.focal_length_35mm;
    j["width"] = m.width;
    j["height"] = m.height;
    if (m.orientation != 1) j["orientation"] = m.orientation;
    if (!m.datetime.empty()) j["datetime"] = m.datetime;
    photos.push_back(std::move(j));
  }
  root["photos"] = std::move(photos);
  Json skipped = Json::array();
  for (const SkippedFile& s : set.skipped)
    skipped.push_back({{"name", s.name}, {"reason", s.reason}});
  root["skipped"] = std::move(skipped);
  return root.dump(2) + "\n";
}

void WritePhotoSet(const PhotoSet& set, const std::string& path) {
  const std::string text = PhotoSetToJson(set);
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

void WriteColmapReferencePositions(const PhotoSet& set, const std::string& path) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    for (const ImportedPhoto& p : set.photos) {
      if (!p.usable) continue;
      out << p.name << ' ' << Num(p.position.x(), 4) << ' ' << Num(p.position.y(), 4) << ' '
          << Num(p.position.z(), 4) << '\n';
    }
  });
}

void WriteColmapCamera(const PhotoSet& set, const std::string& path) {
  const scenes::Camera& c = set.camera;
  const std::string model = scenes::ColmapModelName(c);
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "# Camera list with one line of data per camera:\n"
           "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
           "# aeroscan intrinsics: "
        << set.camera_source << "\n1 " << model << ' ' << c.width << ' ' << c.height;
    for (double p : scenes::ColmapParams(c, model)) out << ' ' << Num(p, 7);
    out << '\n';
  });
}

std::string FeatureExtractorArguments(const PhotoSet& set) {
  const std::string model = scenes::ColmapModelName(set.camera);
  std::string params;
  for (double p : scenes::ColmapParams(set.camera, model))
    params += (params.empty() ? "" : ",") + Num(p, 7);
  return "--ImageReader.camera_model " + model +
         "\n--ImageReader.single_camera 1\n--ImageReader.camera_params " + params + "\n";
}

}  // namespace aeroscan::drone_io
