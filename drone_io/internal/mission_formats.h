// The geodetic mission every format is written from and read into, and the
// per-format codecs. Internal to drone_io (and its tests).
#pragma once

#include <string>
#include <vector>

#include "drone_io/mission_format.h"
#include "scenes/georeference.h"

namespace aeroscan::drone_io::internal {

struct GeoWaypoint {
  scenes::GeodeticPoint point;  // ellipsoidal height
  double heading_deg = 0;       // [0, 360) clockwise from north
  double pitch_deg = 0;         // 0 horizontal, -90 down
  double speed_mps = 0;         // 0 = mission default
  bool capture = false;
};

struct GeoMission {
  scenes::GeodeticPoint home;  // take-off point, ellipsoidal height
  bool has_home = true;        // false: the file had none (Litchi)
  double cruise_speed_mps = 5;
  double hover_speed_mps = 5;
  std::vector<GeoWaypoint> waypoints;
  std::vector<std::string> notes;

  // Height above take-off of a waypoint (ellipsoidal difference).
  double Relative(const GeoWaypoint& w) const {
    return w.point.ellipsoidal_height_m - home.ellipsoidal_height_m;
  }
};

// Number formatting that round-trips far below the tolerances.
std::string Fixed(double value, int decimals);
// Heading in [0, 360).
double WrapDeg360(double deg);
// Heading in (-180, 180].
double WrapDeg180(double deg);

std::string WriteQgcPlan(const GeoMission& m, const ExportOptions& options);
GeoMission ReadQgcPlan(const std::string& text, const std::string& source);
std::string WriteWpl(const GeoMission& m);
GeoMission ReadWpl(const std::string& text, const std::string& source);
std::string WriteLitchiCsv(const GeoMission& m);
GeoMission ReadLitchiCsv(const std::string& text, const std::string& source);
// KMZ as zip bytes; writing goes to a file (libzip).
void WriteDjiKmz(const GeoMission& m, const ExportOptions& options, const std::string& path);
std::string DjiTemplateKml(const GeoMission& m, const ExportOptions& options);
std::string DjiWaylinesWpml(const GeoMission& m, const ExportOptions& options);
GeoMission ReadDjiKmz(const std::string& bytes, const std::string& source);
GeoMission ReadDjiWpml(const std::string& xml_text, const std::string& source);
std::string WriteKml(const GeoMission& m);
GeoMission ReadKml(const std::string& text, const std::string& source);
std::string WriteGeoJson(const GeoMission& m);
GeoMission ReadGeoJson(const std::string& text, const std::string& source);

}  // namespace aeroscan::drone_io::internal
