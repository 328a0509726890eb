// DJI WPML 1.0.2 KMZ, as DJI Pilot 2 and FlightHub 2 load it: a zip with
// wpmz/template.kml (the editable template) and wpmz/waylines.wpml (what
// the aircraft executes). Each waypoint has a heading, and an action group
// at arrival with gimbalRotate (absolute pitch) and, for a capture,
// takePhoto. Heights are relative to the take-off point
// (relativeToStartPoint) or WGS84 ellipsoidal, as the options choose.
#include <zip.h>

#include <cmath>
#include <memory>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/number_parsing.h"
#include "drone_io/internal/mission_formats.h"
#include "drone_io/xml_tree.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io::internal {
namespace {

constexpr char kTemplatePath[] = "wpmz/template.kml";
constexpr char kWaylinesPath[] = "wpmz/waylines.wpml";
constexpr zip_uint64_t kMaxEntryBytes = 64u << 20;

// Matrice 3E / its wide camera: the enums DJI documents for WPML.
constexpr int kDroneEnum = 77, kDroneSubEnum = 0, kPayloadEnum = 66;

bool Wgs84(const ExportOptions& o) { return o.dji_height_mode == "WGS84"; }

double Height(const GeoMission& m, const GeoWaypoint& w, const ExportOptions& o) {
  return Wgs84(o) ? w.point.ellipsoidal_height_m : m.Relative(w);
}

void MissionConfig(std::ostream& out, const GeoMission& m, bool with_takeoff) {
  out << "    <wpml:missionConfig>\n"
         "      <wpml:flyToWaylineMode>safely</wpml:flyToWaylineMode>\n"
         "      <wpml:finishAction>goHome</wpml:finishAction>\n"
         "      <wpml:exitOnRCLost>executeLostAction</wpml:exitOnRCLost>\n"
         "      <wpml:executeRCLostAction>goBack</wpml:executeRCLostAction>\n"
         "      <wpml:takeOffSecurityHeight>20</wpml:takeOffSecurityHeight>\n";
  if (with_takeoff) {
    out << "      <wpml:takeOffRefPoint>" << Fixed(m.home.latitude_deg, 9) << ','
        << Fixed(m.home.longitude_deg, 9) << ',' << Fixed(m.home.ellipsoidal_height_m, 4)
        << "</wpml:takeOffRefPoint>\n"
           "      <wpml:takeOffRefPointAGLHeight>0</wpml:takeOffRefPointAGLHeight>\n";
  }
  out << "      <wpml:globalTransitionalSpeed>" << Fixed(m.cruise_speed_mps, 4)
      << "</wpml:globalTransitionalSpeed>\n"
         "      <wpml:droneInfo><wpml:droneEnumValue>"
      << kDroneEnum << "</wpml:droneEnumValue><wpml:droneSubEnumValue>" << kDroneSubEnum
      << "</wpml:droneSubEnumValue></wpml:droneInfo>\n"
         "      <wpml:payloadInfo><wpml:payloadEnumValue>"
      << kPayloadEnum
      << "</wpml:payloadEnumValue><wpml:payloadPositionIndex>0</wpml:payloadPositionIndex>"
         "</wpml:payloadInfo>\n"
         "    </wpml:missionConfig>\n";
}

void Actions(std::ostream& out, const GeoWaypoint& w, int index, int& group_id) {
  out << "        <wpml:actionGroup>\n"
         "          <wpml:actionGroupId>"
      << group_id++
      << "</wpml:actionGroupId>\n"
         "          <wpml:actionGroupStartIndex>"
      << index
      << "</wpml:actionGroupStartIndex>\n"
         "          <wpml:actionGroupEndIndex>"
      << index
      << "</wpml:actionGroupEndIndex>\n"
         "          <wpml:actionGroupMode>sequence</wpml:actionGroupMode>\n"
         "          "
         "<wpml:actionTrigger><wpml:actionTriggerType>reachPoint</wpml:actionTriggerType></"
         "wpml:actionTrigger>\n"
         "          <wpml:action>\n"
         "            <wpml:actionId>0</wpml:actionId>\n"
         "            <wpml:actionActuatorFunc>gimbalRotate</wpml:actionActuatorFunc>\n"
         "            <wpml:actionActuatorFuncParam>\n"
         "              <wpml:gimbalHeadingYawBase>north</wpml:gimbalHeadingYawBase>\n"
         "              <wpml:gimbalRotateMode>absoluteAngle</wpml:gimbalRotateMode>\n"
         "              <wpml:gimbalPitchRotateEnable>1</wpml:gimbalPitchRotateEnable>\n"
         "              <wpml:gimbalPitchRotateAngle>"
      << Fixed(w.pitch_deg, 4)
      << "</wpml:gimbalPitchRotateAngle>\n"
         "              <wpml:gimbalRollRotateEnable>0</wpml:gimbalRollRotateEnable>\n"
         "              <wpml:gimbalRollRotateAngle>0</wpml:gimbalRollRotateAngle>\n"
         "              <wpml:gimbalYawRotateEnable>0</wpml:gimbalYawRotateEnable>\n"
         "              <wpml:gimbalYawRotateAngle>0</wpml:gimbalYawRotateAngle>\n"
         "              <wpml:gimbalRotateTimeEnable>0</wpml:gimbalRotateTimeEnable>\n"
         "              <wpml:gimbalRotateTime>0</wpml:gimbalRotateTime>\n"
         "              <wpml:payloadPositionIndex>0</wpml:payloadPositionIndex>\n"
         "            </wpml:actionActuatorFuncParam>\n"
         "          </wpml:action>\n";
  if (w.capture) {
    out << "          <wpml:action>\n"
           "            <wpml:actionId>1</wpml:actionId>\n"
           "            <wpml:actionActuatorFunc>takePhoto</wpml:actionActuatorFunc>\n"
           "            <wpml:actionActuatorFuncParam>\n"
           "              <wpml:fileSuffix>wp"
        << index
        << "</wpml:fileSuffix>\n"
           "              <wpml:payloadPositionIndex>0</wpml:payloadPositionIndex>\n"
           "            </wpml:actionActuatorFuncParam>\n"
           "          </wpml:action>\n";
  }
  out << "        </wpml:actionGroup>\n";
}

void HeadingParam(std::ostream& out, const GeoWaypoint& w) {
  out << "        <wpml:waypointHeadingParam>\n"
         "          <wpml:waypointHeadingMode>smoothTransition</wpml:waypointHeadingMode>\n"
         "          <wpml:waypointHeadingAngle>"
      << Fixed(WrapDeg180(w.heading_deg), 4)
      << "</wpml:waypointHeadingAngle>\n"
         "          <wpml:waypointPoiPoint>0.000000,0.000000,0.000000</wpml:waypointPoiPoint>\n"
         "          <wpml:waypointHeadingAngleEnable>1</wpml:waypointHeadingAngleEnable>\n"
         "          <wpml:waypointHeadingPathMode>followBadArc</wpml:waypointHeadingPathMode>\n"
         "        </wpml:waypointHeadingParam>\n"
         "        <wpml:waypointTurnParam>\n"
         "          "
         "<wpml:waypointTurnMode>toPointAndStopWithDiscontinuityCurvature</wpml:waypointTurnMode>\n"
         "          <wpml:waypointTurnDampingDist>0</wpml:waypointTurnDampingDist>\n"
         "        </wpml:waypointTurnParam>\n";
}

const char kHeader[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    "<kml xmlns=\"http://www.opengis.net/kml/2.2\" xmlns:wpml=\"http://www.dji.com/wpmz/1.0.2\">\n"
    "  <Document>\n";

// Reads a whole entry, refusing sizes beyond kMaxEntryBytes.
std::string ReadEntry(zip_t* za, zip_int64_t index, const std::string& source, const char* name) {
  zip_file_t* f = zip_fopen_index(za, static_cast<zip_uint64_t>(index), 0);
  if (f == nullptr) {
    throw BadInputError(source + ": cannot read " + name + " in the KMZ (" + zip_strerror(za) +
                        ")");
  }
  std::string data;
  char buffer[65536];
  while (true) {
    const zip_int64_t n = zip_fread(f, buffer, sizeof buffer);
    if (n < 0) {
      const std::string why = zip_file_strerror(f);
      zip_fclose(f);
      throw BadInputError(source + ": " + name + " in the KMZ is corrupt (" + why + ")");
    }
    if (n == 0) break;
    data.append(buffer, static_cast<size_t>(n));
    if (data.size() > kMaxEntryBytes) {
      zip_fclose(f);
      throw BadInputError(source + ": " + name + " is larger than 64 MiB; not a mission");
    }
  }
  zip_fclose(f);
  return data;
}

double Number(const xml::Element* parent, const char* local, const std::string& source,
              double fallback, bool required = false) {
  const xml::Element* e = parent ? parent->Child(local) : nullptr;
  if (e == nullptr) {
    if (required) {
      throw BadInputError(source + ": line " + std::to_string(parent ? parent->line : 0) + ": <" +
                          (parent ? parent->name : "") + "> has no <wpml:" + local + ">");
    }
    return fallback;
  }
  const std::optional<double> v = ParseNumber(e->Trimmed());
  if (!v) {
    throw BadInputError(source + ": line " + std::to_string(e->line) + ": <" + e->name + "> \"" +
                        e->Trimmed().substr(0, 20) + "\" is not a number");
  }
  return *v;
}

std::string Text(const xml::Element* parent, const char* local) {
  const xml::Element* e = parent ? parent->Child(local) : nullptr;
  return e ? e->Trimmed() : "";
}

std::vector<double> NumberList(const std::string& text, const xml::Element* e,
                               const std::string& source) {
  std::vector<double> out;
  std::istringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const size_t a = item.find_first_not_of(" \t\r\n");
    const size_t b = item.find_last_not_of(" \t\r\n");
    const std::optional<double> v = a == std::string::npos
                                        ? std::nullopt
                                        : ParseNumber(std::string_view(item).substr(a, b - a + 1));
    if (!v) {
      throw BadInputError(source + ": line " + std::to_string(e->line) + ": <" + e->name + "> \"" +
                          text.substr(0, 40) + "\" is not a comma-separated number list");
    }
    out.push_back(*v);
  }
  return out;
}

// Parses template.kml or waylines.wpml. `takeoff` comes from the template's
// takeOffRefPoint when known.
GeoMission ParseWpml(const std::string& xml_text, const std::string& source,
                     const std::optional<scenes::GeodeticPoint>& takeoff_in) {
  const std::unique_ptr<xml::Element> root = xml::Parse(xml_text, source);
  if (root->LocalName() != "kml") {
    throw BadInputError(source + ": the root element is <" + root->name + ">, expected <kml>");
  }
  const xml::Element* doc = root->Child("Document");
  if (doc == nullptr) throw BadInputError(source + ": <kml> has no <Document>");
  std::optional<scenes::GeodeticPoint> takeoff = takeoff_in;
  const xml::Element* config = doc->Child("missionConfig");
  if (!takeoff && config && config->Child("takeOffRefPoint")) {
    const xml::Element* ref = config->Child("takeOffRefPoint");
    const std::vector<double> v = NumberList(ref->Trimmed(), ref, source);
    if (v.size() != 3 || std::abs(v[0]) > 90 || std::abs(v[1]) > 180) {
      throw BadInputError(source + ": line " + std::to_string(ref->line) +
                          ": takeOffRefPoint must be latitude,longitude,ellipsoidal height");
    }
    takeoff = scenes::GeodeticPoint{v[0], v[1], v[2]};
  }
  GeoMission m;
  if (config) m.cruise_speed_mps = Number(config, "globalTransitionalSpeed", source, 5);
  const std::vector<const xml::Element*> folders = doc->Children("Folder");
  if (folders.empty()) throw BadInputError(source + ": <Document> has no <Folder> (no wayline)");
  if (folders.size() > 1)
    m.notes.push_back("the KMZ has several waylines; they were joined in order");
  bool any_relative = false;
  for (const xml::Element* folder : folders) {
    // waylines.wpml: executeHeightMode; template.kml: waylineCoordinateSysParam/heightMode.
    std::string mode = Text(folder, "executeHeightMode");
    const bool is_template = mode.empty();
    if (is_template) mode = Text(folder->Child("waylineCoordinateSysParam"), "heightMode");
    if (mode.empty()) mode = "relativeToStartPoint";
    if (mode != "relativeToStartPoint" && mode != "WGS84" && mode != "EGM96") {
      throw BadInputError(source + ": line " + std::to_string(folder->line) + ": height mode \"" +
                          mode + "\" needs a terrain model; use relativeToStartPoint or WGS84");
    }
    const double speed = Number(folder, "autoFlightSpeed", source, m.cruise_speed_mps);
    if (speed > 0) m.cruise_speed_mps = speed;
    for (const xml::Element* pm : folder->Children("Placemark")) {
      const std::string where = source + ": line " + std::to_string(pm->line);
      const xml::Element* coords =
          pm->Child("Point") ? pm->Child("Point")->Child("coordinates") : nullptr;
      if (coords == nullptr)
        throw BadInputError(where + ": <Placemark> has no <Point><coordinates>");
      const std::vector<double> lonlat = NumberList(coords->Trimmed(), coords, source);
      if (lonlat.size() < 2 || std::abs(lonlat[1]) > 90 || std::abs(lonlat[0]) > 180) {
        throw BadInputError(where + ": coordinates must be longitude,latitude in degrees");
      }
      GeoWaypoint w;
      w.point.latitude_deg = lonlat[1];
      w.point.longitude_deg = lonlat[0];
      double height = 0;
      if (!is_template) {
        height = Number(pm, "executeHeight", source, 0, true);
      } else if (mode == "relativeToStartPoint" || !pm->Child("ellipsoidHeight")) {
        height = Number(pm, "height", source, 0, true);
      } else {
        height = Number(pm, "ellipsoidHeight", source, 0, true);
        mode = "WGS84";
      }
      if (mode == "EGM96") {
        height = scenes::AmslToEllipsoidal(w.point.latitude_deg, w.point.longitude_deg, height);
        mode = "WGS84";
      }
      if (mode == "relativeToStartPoint") {
        any_relative = true;
        w.point.ellipsoidal_height_m = height + (takeoff ? takeoff->ellipsoidal_height_m : 0);
      } else {
        w.point.ellipsoidal_height_m = height;
      }
      w.speed_mps = Number(pm, "waypointSpeed", source, 0);
      if (w.speed_mps == m.cruise_speed_mps) w.speed_mps = 0;
      const xml::Element* heading = pm->Child("waypointHeadingParam");
      if (heading && heading->Child("waypointHeadingAngle")) {
        w.heading_deg = WrapDeg360(Number(heading, "waypointHeadingAngle", source, 0));
      } else if (!m.waypoints.empty()) {
        w.heading_deg = m.waypoints.back().heading_deg;
      }
      w.pitch_deg = m.waypoints.empty() ? 0 : m.waypoints.back().pitch_deg;
      std::vector<const xml::Element*> actions;
      for (const xml::Element* group : pm->Children("actionGroup")) group->Find("action", actions);
      for (const xml::Element* action : actions) {
        const std::string func = Text(action, "actionActuatorFunc");
        const xml::Element* param = action->Child("actionActuatorFuncParam");
        if (func == "takePhoto") w.capture = true;
        if (func == "gimbalRotate" && param && Text(param, "gimbalPitchRotateEnable") != "0") {
          const double pitch = Number(param, "gimbalPitchRotateAngle", source, w.pitch_deg);
          if (pitch < -90.0001 || pitch > 30.0001) {
            throw BadInputError(source + ": line " + std::to_string(action->line) +
                                ": gimbal pitch " + Fixed(pitch, 2) + " is outside [-90, 30]");
          }
          w.pitch_deg = pitch;
        }
      }
      m.waypoints.push_back(w);
    }
  }
  if (m.waypoints.empty())
    throw BadInputError(source + ": the wayline has no <Placemark> waypoints");
  if (takeoff) {
    m.home = *takeoff;
  } else if (any_relative) {
    // Heights relative to an unknown start point: the caller places it.
    m.home = {m.waypoints.front().point.latitude_deg, m.waypoints.front().point.longitude_deg, 0};
    m.has_home = false;
  } else {
    double lowest = m.waypoints.front().point.ellipsoidal_height_m;
    for (const GeoWaypoint& w : m.waypoints)
      lowest = std::min(lowest, w.point.ellipsoidal_height_m);
    m.home = {m.waypoints.front().point.latitude_deg, m.waypoints.front().point.longitude_deg,
              lowest};
    m.notes.push_back(
        "no takeOffRefPoint: take-off assumed under the first waypoint, at the "
        "height of the lowest waypoint");
  }
  return m;
}

}  // namespace

std::string DjiTemplateKml(const GeoMission& m, const ExportOptions& o) {
  std::ostringstream out;
  out << kHeader << "    <wpml:author>aeroscan</wpml:author>\n";
  MissionConfig(out, m, true);
  out << "    <Folder>\n"
         "      <wpml:templateType>waypoint</wpml:templateType>\n"
         "      <wpml:templateId>0</wpml:templateId>\n"
         "      <wpml:waylineCoordinateSysParam>\n"
         "        <wpml:coordinateMode>WGS84</wpml:coordinateMode>\n"
         "        <wpml:heightMode>"
      << (Wgs84(o) ? "EGM96" : "relativeToStartPoint")
      << "</wpml:heightMode>\n"
         "      </wpml:waylineCoordinateSysParam>\n"
         "      <wpml:autoFlightSpeed>"
      << Fixed(m.cruise_speed_mps, 4)
      << "</wpml:autoFlightSpeed>\n"
         "      <wpml:gimbalPitchMode>usePointSetting</wpml:gimbalPitchMode>\n"
         "      "
         "<wpml:globalWaypointHeadingParam><wpml:waypointHeadingMode>smoothTransition</"
         "wpml:waypointHeadingMode></wpml:globalWaypointHeadingParam>\n"
         "      "
         "<wpml:globalWaypointTurnMode>toPointAndStopWithDiscontinuityCurvature</"
         "wpml:globalWaypointTurnMode>\n"
         "      <wpml:globalUseStraightLine>1</wpml:globalUseStraightLine>\n";
  int group = 0;
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const GeoWaypoint& w = m.waypoints[i];
    const double amsl = scenes::EllipsoidalToAmsl(w.point.latitude_deg, w.point.longitude_deg,
                                                  w.point.ellipsoidal_height_m);
    out << "      <Placemark>\n"
           "        <Point><coordinates>"
        << Fixed(w.point.longitude_deg, 9) << ',' << Fixed(w.point.latitude_deg, 9)
        << "</coordinates></Point>\n"
           "        <wpml:index>"
        << i
        << "</wpml:index>\n"
           "        <wpml:height>"
        << Fixed(Wgs84(o) ? amsl : m.Relative(w), 4)
        << "</wpml:height>\n"
           "        <wpml:ellipsoidHeight>"
        << Fixed(w.point.ellipsoidal_height_m, 4)
        << "</wpml:ellipsoidHeight>\n"
           "        <wpml:useGlobalHeight>0</wpml:useGlobalHeight>\n"
           "        <wpml:useGlobalSpeed>"
        << (w.speed_mps > 0 ? 0 : 1)
        << "</wpml:useGlobalSpeed>\n"
           "        <wpml:waypointSpeed>"
        << Fixed(w.speed_mps > 0 ? w.speed_mps : m.cruise_speed_mps, 4)
        << "</wpml:waypointSpeed>\n"
           "        <wpml:useGlobalHeadingParam>0</wpml:useGlobalHeadingParam>\n";
    HeadingParam(out, w);
    out << "        <wpml:useStraightLine>1</wpml:useStraightLine>\n";
    Actions(out, w, static_cast<int>(i), group);
    out << "      </Placemark>\n";
  }
  out << "    </Folder>\n  </Document>\n</kml>\n";
  return out.str();
}

std::string DjiWaylinesWpml(const GeoMission& m, const ExportOptions& o) {
  std::ostringstream out;
  out << kHeader;
  MissionConfig(out, m, false);
  double length = 0, duration = 0;
  for (size_t i = 1; i < m.waypoints.size(); ++i) {
    const auto& a = m.waypoints[i - 1].point;
    const auto& b = m.waypoints[i].point;
    // Equirectangular leg length: a summary figure only.
    const double dy = (b.latitude_deg - a.latitude_deg) * 111320.0;
    const double dx =
        (b.longitude_deg - a.longitude_deg) * 111320.0 * std::cos(a.latitude_deg * M_PI / 180);
    const double leg =
        std::sqrt(dx * dx + dy * dy + std::pow(b.ellipsoidal_height_m - a.ellipsoidal_height_m, 2));
    length += leg;
    const double v = m.waypoints[i].speed_mps > 0 ? m.waypoints[i].speed_mps : m.cruise_speed_mps;
    duration += leg / v;
  }
  out << "    <Folder>\n"
         "      <wpml:templateId>0</wpml:templateId>\n"
         "      <wpml:executeHeightMode>"
      << (Wgs84(o) ? "WGS84" : "relativeToStartPoint")
      << "</wpml:executeHeightMode>\n"
         "      <wpml:waylineId>0</wpml:waylineId>\n"
         "      <wpml:distance>"
      << Fixed(length, 2)
      << "</wpml:distance>\n"
         "      <wpml:duration>"
      << Fixed(duration, 2)
      << "</wpml:duration>\n"
         "      <wpml:autoFlightSpeed>"
      << Fixed(m.cruise_speed_mps, 4) << "</wpml:autoFlightSpeed>\n";
  int group = 0;
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const GeoWaypoint& w = m.waypoints[i];
    out << "      <Placemark>\n"
           "        <Point><coordinates>"
        << Fixed(w.point.longitude_deg, 9) << ',' << Fixed(w.point.latitude_deg, 9)
        << "</coordinates></Point>\n"
           "        <wpml:index>"
        << i
        << "</wpml:index>\n"
           "        <wpml:executeHeight>"
        << Fixed(Height(m, w, o), 4)
        << "</wpml:executeHeight>\n"
           "        <wpml:waypointSpeed>"
        << Fixed(w.speed_mps > 0 ? w.speed_mps : m.cruise_speed_mps, 4)
        << "</wpml:waypointSpeed>\n";
    HeadingParam(out, w);
    out << "        <wpml:useStraightLine>1</wpml:useStraightLine>\n";
    Actions(out, w, static_cast<int>(i), group);
    out << "      </Placemark>\n";
  }
  out << "    </Folder>\n  </Document>\n</kml>\n";
  return out.str();
}

void WriteDjiKmz(const GeoMission& m, const ExportOptions& options, const std::string& path) {
  const std::string template_kml = DjiTemplateKml(m, options);
  const std::string waylines = DjiWaylinesWpml(m, options);
  WriteFileAtomicallyByName(path, [&](const std::string& temp) {
    int error = 0;
    zip_t* za = zip_open(temp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
    if (za == nullptr)
      throw IoError("cannot create KMZ " + path + " (libzip error " + std::to_string(error) + ")");
    for (const auto& [name, data] :
         {std::pair<const char*, const std::string*>{kTemplatePath, &template_kml},
          {kWaylinesPath, &waylines}}) {
      zip_source_t* src = zip_source_buffer(za, data->data(), data->size(), 0);
      if (src == nullptr || zip_file_add(za, name, src, ZIP_FL_OVERWRITE | ZIP_FL_ENC_UTF_8) < 0) {
        if (src) zip_source_free(src);
        const std::string why = zip_strerror(za);
        zip_discard(za);
        throw IoError("cannot add " + std::string(name) + " to KMZ " + path + " (" + why + ")");
      }
    }
    if (zip_close(za) < 0) {
      const std::string why = zip_strerror(za);
      zip_discard(za);
      throw IoError("cannot write KMZ " + path + " (" + why + ")");
    }
  });
}

GeoMission ReadDjiWpml(const std::string& xml_text, const std::string& source) {
  return ParseWpml(xml_text, source, std::nullopt);
}

GeoMission ReadDjiKmz(const std::string& bytes, const std::string& source) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* src = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &error);
  if (src == nullptr) {
    zip_error_fini(&error);
    throw BadInputError(source + ": cannot read the KMZ");
  }
  zip_t* za = zip_open_from_source(src, ZIP_RDONLY, &error);
  if (za == nullptr) {
    const std::string why = zip_error_strerror(&error);
    zip_source_free(src);
    zip_error_fini(&error);
    throw BadInputError(source + ": not a KMZ (zip) file (" + why + ")");
  }
  zip_error_fini(&error);
  std::unique_ptr<zip_t, decltype(&zip_discard)> archive(za, &zip_discard);
  const zip_int64_t waylines = zip_name_locate(za, kWaylinesPath, 0);
  const zip_int64_t tmpl = zip_name_locate(za, kTemplatePath, 0);
  if (waylines < 0 && tmpl < 0) {
    throw BadInputError(
        source +
        ": the KMZ has no wpmz/waylines.wpml or wpmz/template.kml; "
        "this is not a DJI WPML mission (export it from DJI Pilot 2 or FlightHub 2)");
  }
  std::optional<scenes::GeodeticPoint> takeoff;
  GeoMission from_template;
  if (tmpl >= 0) {
    from_template = ParseWpml(ReadEntry(za, tmpl, source, kTemplatePath),
                              source + "/" + kTemplatePath, std::nullopt);
    if (from_template.has_home) takeoff = from_template.home;
  }
  if (waylines < 0) {
    from_template.notes.push_back("no wpmz/waylines.wpml: read the waypoints of wpmz/template.kml");
    return from_template;
  }
  return ParseWpml(ReadEntry(za, waylines, source, kWaylinesPath), source + "/" + kWaylinesPath,
                   takeoff);
}

}  // namespace aeroscan::drone_io::internal
