// KML (Google Earth) and GeoJSON (QGIS): the flown path and one point per
// waypoint with its heading, gimbal pitch, speed and capture flag. KML
// altitudes are absolute (AMSL, EGM96); GeoJSON heights are above the WGS84
// ellipsoid as RFC 7946 says, with AMSL and relative heights as properties.
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/number_parsing.h"
#include "drone_io/internal/mission_formats.h"
#include "drone_io/xml_tree.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io::internal {
namespace {

double Amsl(const scenes::GeodeticPoint& p) {
  return scenes::EllipsoidalToAmsl(p.latitude_deg, p.longitude_deg, p.ellipsoidal_height_m);
}

std::string KmlCoordinate(const scenes::GeodeticPoint& p) {
  return Fixed(p.longitude_deg, 9) + "," + Fixed(p.latitude_deg, 9) + "," + Fixed(Amsl(p), 4);
}

void Data(std::ostream& out, const char* name, const std::string& value) {
  out << "<Data name=\"" << name << "\"><value>" << value << "</value></Data>";
}

// Heading of the leg a -> b, degrees clockwise from north.
double Bearing(const scenes::GeodeticPoint& a, const scenes::GeodeticPoint& b) {
  const double dy = b.latitude_deg - a.latitude_deg;
  const double dx = (b.longitude_deg - a.longitude_deg) * std::cos(a.latitude_deg * M_PI / 180);
  return (dx == 0 && dy == 0) ? 0 : WrapDeg360(std::atan2(dx, dy) * 180 / M_PI);
}

// Waypoints from a bare path (another tool's KML/GeoJSON line): no photos,
// heading along the path, camera level.
void WaypointsFromPath(const std::vector<scenes::GeodeticPoint>& path, GeoMission& m) {
  for (size_t i = 0; i < path.size(); ++i) {
    GeoWaypoint w;
    w.point = path[i];
    w.heading_deg = i + 1 < path.size() ? Bearing(path[i], path[i + 1])
                                        : (i > 0 ? Bearing(path[i - 1], path[i]) : 0);
    m.waypoints.push_back(w);
  }
  m.notes.push_back("no waypoint points: the " + std::to_string(path.size()) +
                    " path vertices became waypoints without photos, heading along the path, "
                    "gimbal level");
}

}  // namespace

// ------------------------------------------------------------------- KML

std::string WriteKml(const GeoMission& m) {
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n"
         "<name>aeroscan mission</name>\n"
         "<description>Altitudes absolute (AMSL, EGM96). Heading in degrees clockwise from "
         "north; gimbal pitch 0 horizontal, -90 down.</description>\n";
  out << "<Folder><name>home</name>\n<Placemark><name>home</name><ExtendedData>";
  Data(out, "role", "home");
  Data(out, "ellipsoidal_height_m", Fixed(m.home.ellipsoidal_height_m, 4));
  out << "</ExtendedData><Point><altitudeMode>absolute</altitudeMode><coordinates>"
      << KmlCoordinate(m.home) << "</coordinates></Point></Placemark>\n</Folder>\n";
  out << "<Folder><name>path</name>\n<Placemark><name>path</name><LineString><tessellate>0</"
         "tessellate>"
         "<altitudeMode>absolute</altitudeMode><coordinates>";
  for (const GeoWaypoint& w : m.waypoints) out << KmlCoordinate(w.point) << ' ';
  out << "</coordinates></LineString></Placemark>\n</Folder>\n";
  for (const bool photos : {true, false}) {
    bool any = false;
    for (const GeoWaypoint& w : m.waypoints) any = any || w.capture == photos;
    if (!any) continue;
    out << "<Folder><name>" << (photos ? "photos" : "transit") << "</name>\n";
    for (size_t i = 0; i < m.waypoints.size(); ++i) {
      const GeoWaypoint& w = m.waypoints[i];
      if (w.capture != photos) continue;
      out << "<Placemark><name>" << (photos ? "photo " : "waypoint ") << i
          << "</name><ExtendedData>";
      Data(out, "role", "waypoint");
      Data(out, "index", std::to_string(i));
      Data(out, "capture", photos ? "1" : "0");
      Data(out, "heading_deg", Fixed(WrapDeg360(w.heading_deg), 4));
      Data(out, "gimbal_pitch_deg", Fixed(w.pitch_deg, 4));
      Data(out, "speed_mps", Fixed(w.speed_mps, 4));
      Data(out, "relative_altitude_m", Fixed(m.Relative(w), 4));
      out << "</ExtendedData><Point><altitudeMode>absolute</altitudeMode><coordinates>"
          << KmlCoordinate(w.point) << "</coordinates></Point></Placemark>\n";
    }
    out << "</Folder>\n";
  }
  out << "</Document>\n</kml>\n";
  return out.str();
}

namespace {

// KML and GeoJSON may lack a take-off point: assume one under the first
// waypoint, at the lowest waypoint's height, and say so.
void AssumeHomeUnderFirstWaypoint(GeoMission& m) {
  m.home = m.waypoints.front().point;
  double lowest = m.home.ellipsoidal_height_m;
  for (const GeoWaypoint& w : m.waypoints) lowest = std::min(lowest, w.point.ellipsoidal_height_m);
  m.home.ellipsoidal_height_m = lowest;
  m.notes.push_back(
      "no home point: take-off assumed under the first waypoint at the lowest waypoint's height");
}

}  // namespace

GeoMission ReadKml(const std::string& text, const std::string& source) {
  const std::unique_ptr<xml::Element> root = xml::Parse(text, source);
  if (root->LocalName() != "kml") {
    throw BadInputError(source + ": the root element is <" + root->name + ">, expected <kml>");
  }
  auto fail = [&](const xml::Element* e, const std::string& what) -> void {
    throw BadInputError(source + ": line " + std::to_string(e->line) + ": " + what);
  };
  // KML's default altitudeMode is clampToGround; without a terrain model,
  // relativeToGround and clampToGround heights are taken as above take-off.
  bool relative_seen = false;
  auto coordinates = [&](const xml::Element* geometry, const xml::Element* c) {
    const xml::Element* mode_element = geometry->Child("altitudeMode");
    const std::string mode = mode_element ? mode_element->Trimmed() : "clampToGround";
    const bool relative = mode != "absolute";
    relative_seen = relative_seen || relative;
    std::vector<scenes::GeodeticPoint> out;
    std::istringstream in(c->text);
    std::string tuple;
    while (in >> tuple) {
      std::vector<double> v;
      std::istringstream parts(tuple);
      std::string item;
      while (std::getline(parts, item, ',')) {
        const std::optional<double> d = ParseNumber(item);
        if (!d) fail(c, "coordinate \"" + tuple.substr(0, 40) + "\" is not lon,lat[,alt]");
        v.push_back(*d);
      }
      if (v.size() < 2 || v.size() > 3 || std::abs(v[1]) > 90 || std::abs(v[0]) > 180) {
        fail(c, "coordinate \"" + tuple.substr(0, 40) + "\" is not lon,lat[,alt] in degrees");
      }
      // The raw height: AMSL or above take-off, converted once all is read.
      out.push_back({v[1], v[0], v.size() == 3 && mode != "clampToGround" ? v[2] : 0});
    }
    return out;
  };
  std::vector<const xml::Element*> placemarks;
  root->Find("Placemark", placemarks);
  GeoMission m;
  bool have_home = false;
  std::map<long, GeoWaypoint> indexed;
  std::vector<scenes::GeodeticPoint> path;
  for (const xml::Element* pm : placemarks) {
    std::map<std::string, std::string> data;
    std::vector<const xml::Element*> items;
    pm->Find("Data", items);
    for (const xml::Element* d : items) {
      std::string name;
      for (const auto& [k, v] : d->attributes) {
        if (k == "name") name = v;
      }
      const xml::Element* value = d->Child("value");
      data[name] = value ? value->Trimmed() : "";
    }
    auto number = [&](const std::string& key, double fallback) {
      const auto it = data.find(key);
      if (it == data.end()) return fallback;
      const std::optional<double> v = ParseNumber(it->second);
      if (!v)
        fail(pm, "ExtendedData " + key + " \"" + it->second.substr(0, 20) + "\" is not a number");
      return *v;
    };
    std::vector<const xml::Element*> points, lines;
    pm->Find("Point", points);
    pm->Find("LineString", lines);
    if (!lines.empty()) {
      const xml::Element* c = lines.front()->Child("coordinates");
      if (c && path.empty()) path = coordinates(lines.front(), c);
      continue;
    }
    if (points.empty()) continue;
    const xml::Element* c = points.front()->Child("coordinates");
    if (c == nullptr) fail(pm, "<Point> has no <coordinates>");
    const std::vector<scenes::GeodeticPoint> p = coordinates(points.front(), c);
    if (p.size() != 1) fail(c, "a <Point> needs exactly one coordinate");
    if (data["role"] == "home") {
      m.home = p[0];
      have_home = true;
      continue;
    }
    if (data["role"] != "waypoint") continue;
    GeoWaypoint w;
    w.point = p[0];
    w.capture = number("capture", 0) != 0;
    w.heading_deg = WrapDeg360(number("heading_deg", 0));
    w.pitch_deg = number("gimbal_pitch_deg", 0);
    if (w.pitch_deg < -90.0001 || w.pitch_deg > 30.0001)
      fail(pm, "gimbal_pitch_deg is outside [-90, 30]");
    w.speed_mps = std::max(0.0, number("speed_mps", 0));
    const double index = number("index", static_cast<double>(indexed.size()));
    if (index < 0 || index > 1e9 || index != std::floor(index))
      fail(pm, "ExtendedData index must be a whole number");
    if (!indexed.emplace(static_cast<long>(index), w).second)
      fail(pm, "waypoint index " + Fixed(index, 0) + " appears twice");
  }
  for (const auto& [i, w] : indexed) m.waypoints.push_back(w);
  if (m.waypoints.empty() && !path.empty()) WaypointsFromPath(path, m);
  if (m.waypoints.empty())
    throw BadInputError(source + ": no waypoints (no Point with role waypoint, no LineString)");
  if (relative_seen) {
    // Heights above take-off: the caller places the take-off point.
    m.has_home = false;
    if (!have_home) m.home = m.waypoints.front().point;
    m.home.ellipsoidal_height_m = 0;
    m.notes.push_back(
        "altitudeMode relativeToGround/clampToGround: heights taken as above "
        "take-off (no terrain model)");
    return m;
  }
  auto to_ellipsoidal = [](scenes::GeodeticPoint& p) {
    p.ellipsoidal_height_m =
        scenes::AmslToEllipsoidal(p.latitude_deg, p.longitude_deg, p.ellipsoidal_height_m);
  };
  if (have_home) to_ellipsoidal(m.home);
  for (GeoWaypoint& w : m.waypoints) to_ellipsoidal(w.point);
  if (!have_home) AssumeHomeUnderFirstWaypoint(m);
  return m;
}

// --------------------------------------------------------------- GeoJSON

std::string WriteGeoJson(const GeoMission& m) {
  using Json = nlohmann::ordered_json;
  auto position = [](const scenes::GeodeticPoint& p) {
    return Json::array({std::round(p.longitude_deg * 1e9) / 1e9,
                        std::round(p.latitude_deg * 1e9) / 1e9,
                        std::round(p.ellipsoidal_height_m * 1e4) / 1e4});
  };
  Json features = Json::array();
  features.push_back(
      {{"type", "Feature"},
       {"geometry", {{"type", "Point"}, {"coordinates", position(m.home)}}},
       {"properties",
        {{"role", "home"}, {"altitude_amsl_m", std::round(Amsl(m.home) * 1e4) / 1e4}}}});
  Json line = Json::array();
  for (const GeoWaypoint& w : m.waypoints) line.push_back(position(w.point));
  features.push_back({{"type", "Feature"},
                      {"geometry", {{"type", "LineString"}, {"coordinates", line}}},
                      {"properties", {{"role", "path"}}}});
  for (size_t i = 0; i < m.waypoints.size(); ++i) {
    const GeoWaypoint& w = m.waypoints[i];
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "Point"}, {"coordinates", position(w.point)}}},
                        {"properties",
                         {{"role", "waypoint"},
                          {"index", i},
                          {"capture", w.capture},
                          {"heading_deg", std::round(WrapDeg360(w.heading_deg) * 1e4) / 1e4},
                          {"gimbal_pitch_deg", std::round(w.pitch_deg * 1e4) / 1e4},
                          {"speed_mps", std::round(w.speed_mps * 1e4) / 1e4},
                          {"relative_altitude_m", std::round(m.Relative(w) * 1e4) / 1e4},
                          {"altitude_amsl_m", std::round(Amsl(w.point) * 1e4) / 1e4}}}});
  }
  Json root = {{"type", "FeatureCollection"},
               {"name", "aeroscan mission"},
               {"height_reference", "WGS84 ellipsoid (RFC 7946); altitude_amsl_m is EGM96"},
               {"features", features}};
  return root.dump(1) + "\n";
}

GeoMission ReadGeoJson(const std::string& text, const std::string& source) {
  using Json = nlohmann::json;
  Json root;
  try {
    root = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw BadInputError(source + ": not valid JSON (" + e.what() + "); is the file truncated?");
  }
  auto fail = [&](const std::string& where, const std::string& what) -> void {
    throw BadInputError(source + ": " + where + " " + what);
  };
  if (!root.is_object() || root.value("type", Json()) != "FeatureCollection" ||
      !root.contains("features") || !root["features"].is_array()) {
    fail("(top level)", "must be a GeoJSON FeatureCollection with a features array");
  }
  auto position = [&](const Json& c, const std::string& where) {
    if (!c.is_array() || c.size() < 2 || c.size() > 3)
      fail(where, "must be [longitude, latitude, height]");
    double v[3] = {0, 0, 0};
    for (size_t k = 0; k < c.size(); ++k) {
      if (!c[k].is_number()) fail(where + "[" + std::to_string(k) + "]", "must be a number");
      v[k] = c[k].get<double>();
      if (!std::isfinite(v[k])) fail(where, "must be finite");
    }
    if (std::abs(v[1]) > 90 || std::abs(v[0]) > 180) fail(where, "is not a WGS84 position");
    return scenes::GeodeticPoint{v[1], v[0], v[2]};
  };
  GeoMission m;
  bool have_home = false;
  std::map<long, GeoWaypoint> indexed;
  std::vector<scenes::GeodeticPoint> path;
  const Json& features = root["features"];
  for (size_t i = 0; i < features.size(); ++i) {
    const std::string where = "features[" + std::to_string(i) + "]";
    const Json& f = features[i];
    if (!f.is_object() || !f.contains("geometry") || !f["geometry"].is_object()) continue;
    const Json& g = f["geometry"];
    const Json props =
        f.contains("properties") && f["properties"].is_object() ? f["properties"] : Json::object();
    auto number = [&](const char* key, double fallback) {
      if (!props.contains(key)) return fallback;
      if (!props[key].is_number()) fail(where + ".properties." + key, "must be a number");
      const double v = props[key].get<double>();
      if (!std::isfinite(v)) fail(where + ".properties." + key, "must be finite");
      return v;
    };
    const std::string type =
        g.contains("type") && g["type"].is_string() ? g["type"].get<std::string>() : "";
    if (!g.contains("coordinates")) continue;
    if (type == "LineString") {
      if (!g["coordinates"].is_array()) fail(where + ".geometry.coordinates", "must be an array");
      if (path.empty()) {
        for (size_t k = 0; k < g["coordinates"].size(); ++k) {
          path.push_back(position(g["coordinates"][k],
                                  where + ".geometry.coordinates[" + std::to_string(k) + "]"));
        }
      }
      continue;
    }
    if (type != "Point") continue;
    const scenes::GeodeticPoint p = position(g["coordinates"], where + ".geometry.coordinates");
    const std::string role =
        props.contains("role") && props["role"].is_string() ? props["role"].get<std::string>() : "";
    if (role == "home") {
      m.home = p;
      have_home = true;
      continue;
    }
    if (role != "waypoint") continue;
    GeoWaypoint w;
    w.point = p;
    if (props.contains("capture")) {
      if (!props["capture"].is_boolean())
        fail(where + ".properties.capture", "must be true or false");
      w.capture = props["capture"].get<bool>();
    }
    w.heading_deg = WrapDeg360(number("heading_deg", 0));
    w.pitch_deg = number("gimbal_pitch_deg", 0);
    if (w.pitch_deg < -90.0001 || w.pitch_deg > 30.0001)
      fail(where + ".properties.gimbal_pitch_deg", "is outside [-90, 30]");
    w.speed_mps = std::max(0.0, number("speed_mps", 0));
    const double index = number("index", static_cast<double>(indexed.size()));
    if (index < 0 || index > 1e9 || index != std::floor(index))
      fail(where + ".properties.index", "must be a whole number");
    if (!indexed.emplace(static_cast<long>(index), w).second)
      fail(where + ".properties.index", "appears twice");
  }
  for (const auto& [i, w] : indexed) m.waypoints.push_back(w);
  if (m.waypoints.empty() && !path.empty()) WaypointsFromPath(path, m);
  if (m.waypoints.empty())
    throw BadInputError(source +
                        ": no waypoints (no Point feature with role waypoint, no LineString)");
  if (!have_home) AssumeHomeUnderFirstWaypoint(m);
  return m;
}

}  // namespace aeroscan::drone_io::internal
