#include "drone_io/mission_format.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "drone_io/internal/mission_formats.h"

namespace aeroscan::drone_io {
namespace internal {

std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "0";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  std::string s = buffer;
  if (s == "-0" || s.find_first_not_of("-0.") == std::string::npos) {
    if (s[0] == '-') s.erase(0, 1);  // no "-0.0000"
  }
  return s;
}

double WrapDeg360(double deg) {
  if (!std::isfinite(deg)) return 0;
  double d = std::fmod(deg, 360.0);
  if (d < 0) d += 360.0;
  return d >= 360.0 ? 0.0 : d;
}

double WrapDeg180(double deg) {
  const double d = WrapDeg360(deg);
  return d > 180.0 ? d - 360.0 : d;
}

}  // namespace internal

namespace {

using internal::GeoMission;
using internal::GeoWaypoint;
namespace fs = std::filesystem;

// What a format accepts. Relative altitudes are metres above take-off.
struct FormatLimits {
  double min_altitude_m, max_altitude_m;
  double min_pitch_deg, max_pitch_deg;
  int max_waypoints;     // per file
  double min_spacing_m;  // between consecutive waypoints
  double max_spacing_m;  // 0 = none
  double max_speed_mps;
  const char* who;  // whose rule it is, for the message
};

FormatLimits LimitsOf(MissionFormat format) {
  switch (format) {
    case MissionFormat::kQgc:
    case MissionFormat::kWpl:
      // MAVLink mission sequence numbers are uint16 (up to 4 items a waypoint).
      return {-1000, 10000, -90, 30, 16000, 0, 0, 100, "MAVLink"};
    case MissionFormat::kLitchi:
      // Litchi (DJI mobile SDK waypoint rules): 99 waypoints, 0.5 m to 2 km
      // apart, altitude -200..500 m, 15 m/s.
      return {-200, 500, -90, 30, 99, 0.5, 2000, 15, "Litchi"};
    case MissionFormat::kDjiKmz:
      return {-200, 1500, -90, 30, 65535, 0.5, 0, 15, "DJI WPML"};
    case MissionFormat::kKml:
    case MissionFormat::kGeoJson:
      break;
  }
  return {-1e6, 1e6, -90, 30, 1 << 30, 0, 0, 1e6, "KML/GeoJSON"};
}

GeoMission ToGeo(const scenes::FlightPlan& plan) {
  GeoMission m;
  m.home = plan.georeference.ToGeodetic(plan.home);
  m.cruise_speed_mps = plan.budget.cruise_speed_mps;
  m.hover_speed_mps = plan.budget.cruise_speed_mps;
  for (const scenes::Waypoint& w : plan.waypoints) {
    GeoWaypoint g;
    g.point = plan.georeference.ToGeodetic(w.position);
    g.heading_deg = internal::WrapDeg360(scenes::RadToDeg(w.heading_rad));
    g.pitch_deg = scenes::RadToDeg(w.gimbal_pitch_rad);
    g.speed_mps = w.speed_mps;
    g.capture = w.capture;
    m.waypoints.push_back(g);
  }
  return m;
}

ImportedMission FromGeo(GeoMission m, MissionFormat format, const std::string& source,
                        const ImportOptions& options) {
  ImportedMission out;
  out.format = format;
  out.notes = m.notes;
  if (!m.has_home) {
    // Heights are relative to an unknown take-off point.
    if (options.georeference && options.takeoff_enu) {
      m.home = options.georeference->ToGeodetic(*options.takeoff_enu);
      out.notes.push_back(source + " has no take-off point: the given take-off point was used");
    } else if (options.georeference) {
      m.home = options.georeference->origin();
      out.notes.push_back(source +
                          " has no take-off point: the georeference origin was taken as take-off");
    } else {
      out.notes.push_back(source +
                          " has no take-off point: take-off assumed under the first "
                          "waypoint at ellipsoidal height 0; pass the scene's georeference "
                          "for true heights");
    }
    for (GeoWaypoint& w : m.waypoints) w.point.ellipsoidal_height_m += m.home.ellipsoidal_height_m;
  }
  // Numbers a parser accepts can still be nonsense for a flight.
  auto check_height = [&](const scenes::GeodeticPoint& p, const std::string& what) {
    if (!(std::abs(p.ellipsoidal_height_m) <= 100000)) {
      throw BadInputError(source + ": " + what + " is at " +
                          internal::Fixed(p.ellipsoidal_height_m, 1) +
                          " m ellipsoidal height; not a flight altitude");
    }
  };
  check_height(m.home, "the take-off point");
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const GeoWaypoint& w = m.waypoints[i];
    check_height(w.point, "waypoint " + std::to_string(i + 1));
    if (!(w.speed_mps >= 0 && w.speed_mps <= 1000)) {
      throw BadInputError(source + ": waypoint " + std::to_string(i + 1) + " speed " +
                          internal::Fixed(w.speed_mps, 1) + " m/s is not a flight speed");
    }
  }
  if (!(m.cruise_speed_mps > 0 && m.cruise_speed_mps <= 1000)) m.cruise_speed_mps = 5.0;
  scenes::FlightPlan& plan = out.plan;
  try {
    plan.georeference = options.georeference ? *options.georeference : scenes::Georeference(m.home);
  } catch (const BadInputError& e) {
    throw BadInputError(source + ": take-off point: " + e.what());
  }
  plan.camera = options.camera;
  plan.home = plan.georeference.ToEnu(m.home);
  plan.budget.cruise_speed_mps = m.cruise_speed_mps > 0 ? m.cruise_speed_mps : 5.0;
  for (const GeoWaypoint& g : m.waypoints) {
    scenes::Waypoint w;
    w.position = plan.georeference.ToEnu(g.point);
    w.heading_rad = scenes::WrapTwoPi(scenes::DegToRad(g.heading_deg));
    w.gimbal_pitch_rad = scenes::DegToRad(std::clamp(g.pitch_deg, -90.0, 30.0));
    w.speed_mps = g.speed_mps;
    w.capture = g.capture;
    plan.waypoints.push_back(w);
  }
  plan.summary.strategy = "imported";
  plan.UpdateSummary();
  return out;
}

// Checks every limit but the waypoint count (split or refused by the caller).
void CheckLimits(const scenes::FlightPlan& plan, const GeoMission& m, MissionFormat format) {
  const FormatLimits limits = LimitsOf(format);
  const std::string name = MissionFormatName(format);
  auto fail = [&](size_t i, const std::string& what) {
    throw BadInputError("cannot export to " + name + ": waypoints[" + std::to_string(i) + "] " +
                        what);
  };
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const GeoWaypoint& w = m.waypoints[i];
    const double alt = m.Relative(w);
    if (alt < limits.min_altitude_m || alt > limits.max_altitude_m) {
      fail(i, "is " + internal::Fixed(alt, 1) + " m above take-off; " + limits.who + " accepts " +
                  internal::Fixed(limits.min_altitude_m, 0) + " to " +
                  internal::Fixed(limits.max_altitude_m, 0) + " m");
    }
    if (w.pitch_deg < limits.min_pitch_deg || w.pitch_deg > limits.max_pitch_deg) {
      fail(i, "gimbal pitch " + internal::Fixed(w.pitch_deg, 1) + " is outside " + limits.who +
                  "'s range");
    }
    if (w.speed_mps > limits.max_speed_mps) {
      fail(i, "speed " + internal::Fixed(w.speed_mps, 1) + " m/s exceeds " + limits.who + "'s " +
                  internal::Fixed(limits.max_speed_mps, 0) + " m/s");
    }
    if (i > 0) {
      const double d = (plan.waypoints[i].position - plan.waypoints[i - 1].position).norm();
      if (d < limits.min_spacing_m) {
        fail(i, "is " + internal::Fixed(d, 2) + " m from the previous waypoint; " + limits.who +
                    " needs at least " + internal::Fixed(limits.min_spacing_m, 1) +
                    " m (merge the two, e.g. one waypoint per photo position)");
      }
      if (limits.max_spacing_m > 0 && d > limits.max_spacing_m) {
        fail(i, "is " + internal::Fixed(d, 0) + " m from the previous waypoint; " + limits.who +
                    " allows at most " + internal::Fixed(limits.max_spacing_m, 0) +
                    " m (insert a waypoint between)");
      }
    }
  }
  if (plan.budget.cruise_speed_mps > limits.max_speed_mps) {
    throw BadInputError("cannot export to " + name + ": cruise speed " +
                        internal::Fixed(plan.budget.cruise_speed_mps, 1) + " m/s exceeds " +
                        limits.who + "'s " + internal::Fixed(limits.max_speed_mps, 0) + " m/s");
  }
}

// Litchi parts of at most `max` waypoints, flown one after the other
// without landing: part k + 1 starts at the waypoint where part k ended (its
// photo already taken), so the parts fly exactly the plan's legs and no
// others. A way home between parts would add legs no one has checked
// against the structure (the exporter has no mesh).
std::vector<GeoMission> SplitForLitchi(const GeoMission& m, const ExportOptions& o) {
  const size_t max = static_cast<size_t>(o.litchi_max_waypoints), n = m.waypoints.size();
  if (n <= max) return {m};
  std::vector<GeoMission> parts;
  for (size_t start = 0; start + 1 < n;) {
    const size_t end = std::min(start + max - 1, n - 1);  // the part's last waypoint
    GeoMission part = m;
    part.waypoints.assign(m.waypoints.begin() + start, m.waypoints.begin() + end + 1);
    if (start > 0) part.waypoints.front().capture = false;  // shot by the part before
    parts.push_back(std::move(part));
    start = end;
  }
  return parts;
}

void WriteText(const std::string& path, const std::string& text) {
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

std::string ReadBytes(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw BadInputError("cannot read mission " + path + ": no such file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw IoError("cannot read mission " + path + ": " + ec.message());
  if (size > (256u << 20)) throw BadInputError(path + ": larger than 256 MiB; not a mission file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open mission " + path);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("reading mission " + path + " failed");
  return bytes;
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::vector<MissionFormat> AllMissionFormats() {
  return {MissionFormat::kQgc,    MissionFormat::kWpl, MissionFormat::kLitchi,
          MissionFormat::kDjiKmz, MissionFormat::kKml, MissionFormat::kGeoJson};
}

std::string MissionFormatName(MissionFormat format) {
  switch (format) {
    case MissionFormat::kQgc:
      return "qgc";
    case MissionFormat::kWpl:
      return "wpl";
    case MissionFormat::kLitchi:
      return "litchi";
    case MissionFormat::kDjiKmz:
      return "dji";
    case MissionFormat::kKml:
      return "kml";
    case MissionFormat::kGeoJson:
      return "geojson";
  }
  return "?";
}

std::string MissionFormatExtension(MissionFormat format) {
  switch (format) {
    case MissionFormat::kQgc:
      return ".plan";
    case MissionFormat::kWpl:
      return ".waypoints";
    case MissionFormat::kLitchi:
      return ".csv";
    case MissionFormat::kDjiKmz:
      return ".kmz";
    case MissionFormat::kKml:
      return ".kml";
    case MissionFormat::kGeoJson:
      return ".geojson";
  }
  return "";
}

MissionFormat ParseMissionFormat(const std::string& name) {
  for (MissionFormat f : AllMissionFormats()) {
    if (MissionFormatName(f) == Lower(name)) return f;
  }
  throw BadInputError("unknown mission format '" + name +
                      "': use qgc, wpl, litchi, dji, kml or geojson");
}

MissionFormat DetectMissionFormat(const std::string& path, const std::string& content) {
  const std::string ext = Lower(fs::path(path).extension().string());
  const std::string head = content.substr(0, 4096);
  if (ext == ".plan") return MissionFormat::kQgc;
  if (ext == ".waypoints" || ext == ".mission") return MissionFormat::kWpl;
  if (ext == ".csv") return MissionFormat::kLitchi;
  if (ext == ".kmz") return MissionFormat::kDjiKmz;
  if (ext == ".kml" || ext == ".wpml") return MissionFormat::kKml;
  if (ext == ".geojson") return MissionFormat::kGeoJson;
  // Unknown extension (.txt, .json, none): the content decides.
  if (head.compare(0, 4, "PK\x03\x04") == 0) return MissionFormat::kDjiKmz;
  if (head.find("QGC WPL") != std::string::npos) return MissionFormat::kWpl;
  if (head.find("\"fileType\"") != std::string::npos) return MissionFormat::kQgc;
  if (head.find("FeatureCollection") != std::string::npos) return MissionFormat::kGeoJson;
  if (head.find("<kml") != std::string::npos) return MissionFormat::kKml;
  if (head.find("latitude,longitude") != std::string::npos) return MissionFormat::kLitchi;
  throw BadInputError(path +
                      ": cannot tell the mission format from the name or the content; "
                      "expected .plan, .waypoints, .csv (Litchi), .kmz, .kml or .geojson");
}

void ExportOptions::Check() const {
  const OptionCheck check("ExportOptions");
  check.Require(!name.empty() && name.find('/') == std::string::npos, "name", name,
                "must be a file name without folders");
  check.Require(firmware == "px4" || firmware == "ardupilot", "firmware", firmware,
                "use px4 or ardupilot");
  check.Require(litchi_max_waypoints >= 5 && litchi_max_waypoints <= 99, "litchi_max_waypoints",
                litchi_max_waypoints, "must be in [5, 99] (Litchi's limit is 99)");
  check.Require(dji_height_mode == "relativeToStartPoint" || dji_height_mode == "WGS84",
                "dji_height_mode", dji_height_mode, "use relativeToStartPoint or WGS84");
}

void CheckExport(const scenes::FlightPlan& plan, MissionFormat format,
                 const ExportOptions& options) {
  options.Check();
  if (plan.waypoints.empty()) throw BadInputError("cannot export: the plan has no waypoints");
  const GeoMission m = ToGeo(plan);
  CheckLimits(plan, m, format);
  const FormatLimits limits = LimitsOf(format);
  if (format == MissionFormat::kLitchi) {
    SplitForLitchi(m, options);
  } else if (static_cast<int>(m.waypoints.size()) > limits.max_waypoints) {
    throw BadInputError("cannot export to " + MissionFormatName(format) + ": " +
                        std::to_string(m.waypoints.size()) + " waypoints, " + limits.who +
                        " takes at most " + std::to_string(limits.max_waypoints) +
                        " and the format cannot be split; split the plan");
  }
}

std::vector<std::string> ExportMission(const scenes::FlightPlan& plan, MissionFormat format,
                                       const std::string& output_dir,
                                       const ExportOptions& options) {
  CheckExport(plan, format, options);
  const GeoMission m = ToGeo(plan);
  MakeDirectories(output_dir);
  const fs::path base = fs::path(output_dir) / options.name;
  std::vector<std::string> files;
  const std::string path = base.string() + MissionFormatExtension(format);
  switch (format) {
    case MissionFormat::kQgc:
      WriteText(path, internal::WriteQgcPlan(m, options));
      files.push_back(path);
      break;
    case MissionFormat::kWpl:
      WriteText(path, internal::WriteWpl(m));
      files.push_back(path);
      break;
    case MissionFormat::kLitchi: {
      const std::vector<GeoMission> parts = SplitForLitchi(m, options);
      for (size_t i = 0; i < parts.size(); ++i) {
        const std::string part_path =
            parts.size() == 1 ? path : base.string() + "_part" + std::to_string(i + 1) + ".csv";
        WriteText(part_path, internal::WriteLitchiCsv(parts[i]));
        files.push_back(part_path);
      }
      break;
    }
    case MissionFormat::kDjiKmz:
      internal::WriteDjiKmz(m, options, path);
      files.push_back(path);
      break;
    case MissionFormat::kKml:
      WriteText(path, internal::WriteKml(m));
      files.push_back(path);
      break;
    case MissionFormat::kGeoJson:
      WriteText(path, internal::WriteGeoJson(m));
      files.push_back(path);
      break;
  }
  return files;
}

ImportedMission ImportMissionFromBytes(const std::string& bytes, MissionFormat format,
                                       const std::string& source, const ImportOptions& options) {
  GeoMission m;
  switch (format) {
    case MissionFormat::kQgc:
      m = internal::ReadQgcPlan(bytes, source);
      break;
    case MissionFormat::kWpl:
      m = internal::ReadWpl(bytes, source);
      break;
    case MissionFormat::kLitchi:
      m = internal::ReadLitchiCsv(bytes, source);
      break;
    case MissionFormat::kDjiKmz:
      m = internal::ReadDjiKmz(bytes, source);
      break;
    case MissionFormat::kKml:
      // A DJI template.kml or waylines.wpml taken out of its KMZ.
      m = bytes.find("dji.com/wpmz") != std::string::npos ? internal::ReadDjiWpml(bytes, source)
                                                          : internal::ReadKml(bytes, source);
      break;
    case MissionFormat::kGeoJson:
      m = internal::ReadGeoJson(bytes, source);
      break;
  }
  return FromGeo(std::move(m), format, source, options);
}

ImportedMission ImportMission(const std::string& path, const ImportOptions& options) {
  const std::string bytes = ReadBytes(path);
  return ImportMissionFromBytes(bytes, DetectMissionFormat(path, bytes), path, options);
}

}  // namespace aeroscan::drone_io
