// Mission files that flight software loads, written from and read back into
// a FlightPlan:
//   qgc      QGroundControl .plan (JSON, mission version 2)
//   wpl      MAVLink "QGC WPL 110" text (.waypoints; Mission Planner, QGC)
//   litchi   Litchi CSV (46 columns; split into missions of <= 99 waypoints)
//   dji      DJI WPML 1.0.2 KMZ (wpmz/template.kml + wpmz/waylines.wpml;
//            DJI Pilot 2, FlightHub 2)
//   kml      KML for Google Earth (absolute altitudes, AMSL via EGM96)
//   geojson  GeoJSON for QGIS (RFC 7946: heights above the WGS84 ellipsoid)
//
// Every altitude written states its reference. Relative altitudes are the
// difference of ellipsoidal heights between the waypoint and the take-off
// point (plan.home), which is what a barometer reads; AMSL goes through
// drone_io/geoid.h (EGM96). Each format's limits (altitude range, gimbal
// range, waypoint count, minimum spacing, speed) are checked on export: the
// mission is split where the format allows it (Litchi), refused otherwise
// with an error that names the waypoint and the limit.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "scenes/flight_plan.h"
#include "scenes/georeference.h"

namespace aeroscan::drone_io {

enum class MissionFormat { kQgc, kWpl, kLitchi, kDjiKmz, kKml, kGeoJson };

std::vector<MissionFormat> AllMissionFormats();
std::string MissionFormatName(MissionFormat format);       // "qgc", "wpl", ...
std::string MissionFormatExtension(MissionFormat format);  // ".plan", ".waypoints", ...
// Throws BadInputError listing the names for an unknown one.
MissionFormat ParseMissionFormat(const std::string& name);
// From the file name's extension, else from the content's first bytes.
// Throws BadInputError naming the file when neither tells.
MissionFormat DetectMissionFormat(const std::string& path, const std::string& content);

struct ExportOptions {
  // File name without extension, inside the output folder.
  std::string name = "mission";
  // MAVLink autopilot for the .plan: "px4" (firmwareType 12) or "ardupilot" (3).
  std::string firmware = "px4";
  // Litchi: waypoints per mission file, 5 to 99 (Litchi's limit).
  int litchi_max_waypoints = 99;
  // A longer mission is split into parts flown one after the other without
  // landing: each part after the first starts, without its photo, at the
  // waypoint where the last one ended, so the parts fly the plan's legs and
  // no others.
  // DJI WPML heights: "relativeToStartPoint" or "WGS84" (ellipsoidal).
  std::string dji_height_mode = "relativeToStartPoint";

  // Throws BadInputError naming the field and the rule it broke.
  void Check() const;
};

// Checks, without writing anything, that ExportMission would succeed: the
// options, and every limit of the format (splitting included). Throws what
// ExportMission would throw.
void CheckExport(const scenes::FlightPlan& plan, MissionFormat format,
                 const ExportOptions& options = {});

// Writes the plan in one format into output_dir (created if needed); returns
// the files written (Litchi may write several: NAME_part1.csv, ...). Every
// file is written atomically. Throws BadInputError when the plan breaks a
// limit of the format that splitting cannot fix.
std::vector<std::string> ExportMission(const scenes::FlightPlan& plan, MissionFormat format,
                                       const std::string& output_dir,
                                       const ExportOptions& options = {});

struct ImportOptions {
  // Express the plan in this frame (e.g. the scene's). Without it the
  // origin is the file's take-off point (home) at its height.
  std::optional<scenes::Georeference> georeference;
  // Where the drone takes off, ENU metres in `georeference`, for files that
  // do not store it (Litchi; KML/GeoJSON without a home); ignored without a
  // georeference or when the file has its own.
  std::optional<Eigen::Vector3d> takeoff_enu;
  // The formats carry no intrinsics: the imported plan gets this camera.
  scenes::Camera camera = scenes::CameraPreset("p4pro");
};

struct ImportedMission {
  scenes::FlightPlan plan;
  MissionFormat format = MissionFormat::kQgc;
  // What the file lacked and what was assumed instead (e.g. Litchi has no
  // take-off point), for the user to read.
  std::vector<std::string> notes;
};

// Reads a mission file of any of the formats (detected). Throws
// BadInputError naming the file and the line or field at fault.
ImportedMission ImportMission(const std::string& path, const ImportOptions& options = {});
// The same from bytes in memory; `source` names them in errors.
ImportedMission ImportMissionFromBytes(const std::string& bytes, MissionFormat format,
                                       const std::string& source,
                                       const ImportOptions& options = {});

}  // namespace aeroscan::drone_io
