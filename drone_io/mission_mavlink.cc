// MAVLink missions: QGroundControl .plan (JSON) and QGC WPL 110 (text).
// Both carry the same items: NAV_TAKEOFF, then per waypoint DO_CHANGE_SPEED
// (when the speed changes), NAV_WAYPOINT with yaw, DO_MOUNT_CONTROL for the
// gimbal pitch and IMAGE_START_CAPTURE for one photo, then
// NAV_RETURN_TO_LAUNCH. Positions use MAV_FRAME_GLOBAL_RELATIVE_ALT (3):
// altitude above the home position, which the files carry as AMSL.
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "base/error.h"
#include "base/number_parsing.h"
#include "drone_io/internal/mission_formats.h"
#include "scenes/geoid.h"

namespace aeroscan::drone_io::internal {
namespace {

using Json = nlohmann::ordered_json;

constexpr int kFrameGlobal = 0;       // MAV_FRAME_GLOBAL: AMSL
constexpr int kFrameMission = 2;      // MAV_FRAME_MISSION: no position
constexpr int kFrameRelative = 3;     // MAV_FRAME_GLOBAL_RELATIVE_ALT
constexpr int kFrameGlobalInt = 5;    // MAV_FRAME_GLOBAL_INT
constexpr int kFrameRelativeInt = 6;  // MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
constexpr int kFrameTerrain = 10;     // MAV_FRAME_GLOBAL_TERRAIN_ALT
constexpr int kFrameTerrainInt = 11;

constexpr int kCmdWaypoint = 16;
constexpr int kCmdReturnToLaunch = 20;
constexpr int kCmdLand = 21;
constexpr int kCmdTakeoff = 22;
constexpr int kCmdChangeSpeed = 178;
constexpr int kCmdDigicamControl = 203;
constexpr int kCmdMountControl = 205;
constexpr int kCmdGimbalPitchYaw = 1000;
constexpr int kCmdImageStartCapture = 2000;

constexpr int kMountModeMavlinkTargeting = 2;

struct MavItem {
  int command = 0;
  int frame = kFrameMission;
  double p[7] = {0, 0, 0, 0, 0, 0, 0};
  std::string where;  // "line 7" or "mission.items[3]", for errors
};

MavItem Item(int command, int frame, std::initializer_list<double> params) {
  MavItem item;
  item.command = command;
  item.frame = frame;
  int k = 0;
  for (double p : params) item.p[k++] = p;
  return item;
}

// The item list of a mission; home is written separately by each format.
std::vector<MavItem> MissionItems(const GeoMission& m) {
  if (m.waypoints.empty()) throw BadInputError("the plan has no waypoints: nothing to fly");
  std::vector<MavItem> items;
  const GeoWaypoint& first = m.waypoints.front();
  items.push_back(Item(kCmdTakeoff, kFrameRelative,
                       {0, 0, 0, first.heading_deg, m.home.latitude_deg, m.home.longitude_deg,
                        std::max(m.Relative(first), 2.0)}));
  // The cruise speed as the first command: WPL has no other place for it.
  double speed = m.cruise_speed_mps;
  items.push_back(Item(kCmdChangeSpeed, kFrameMission, {1, speed, -1, 0, 0, 0, 0}));
  for (const GeoWaypoint& w : m.waypoints) {
    const double want = w.speed_mps > 0 ? w.speed_mps : m.cruise_speed_mps;
    if (want != speed) {
      // param1 1 = ground speed, param3 -1 = throttle unchanged.
      items.push_back(Item(kCmdChangeSpeed, kFrameMission, {1, want, -1, 0, 0, 0, 0}));
      speed = want;
    }
    items.push_back(
        Item(kCmdWaypoint, kFrameRelative,
             {0, 0, 0, w.heading_deg, w.point.latitude_deg, w.point.longitude_deg, m.Relative(w)}));
    items.push_back(Item(kCmdMountControl, kFrameMission,
                         {w.pitch_deg, 0, 0, 0, 0, 0, kMountModeMavlinkTargeting}));
    if (w.capture) {
      // id 0, interval 0, one photo, sequence 0.
      items.push_back(Item(kCmdImageStartCapture, kFrameMission, {0, 0, 1, 0, 0, 0, 0}));
    }
  }
  items.push_back(Item(kCmdReturnToLaunch, kFrameMission, {0, 0, 0, 0, 0, 0, 0}));
  return items;
}

// Reads waypoints back from the items; commands that carry no waypoint
// information (loiter, ROI, ...) are skipped with a note.
// `cruise_known`: the file states the cruise speed (QGC); otherwise a speed
// change before the first waypoint is taken as the cruise speed (WPL).
void ItemsToMission(const std::vector<MavItem>& items, const std::string& source, bool cruise_known,
                    GeoMission& m) {
  double speed = m.cruise_speed_mps;  // for the next waypoint
  double pitch = 0;                   // gimbal state carries over to later waypoints
  double heading = 0;
  int skipped = 0;
  auto fail = [&](const MavItem& item, const std::string& what) {
    throw BadInputError(source + ": " + item.where + ": " + what);
  };
  auto finite_position = [&](const MavItem& item) {
    for (int k = 4; k < 7; ++k) {
      if (!std::isfinite(item.p[k]))
        fail(item, "param" + std::to_string(k + 1) + " (position) is not a number");
    }
    if (std::abs(item.p[4]) > 90 || std::abs(item.p[5]) > 180) {
      fail(item, "latitude " + Fixed(item.p[4], 7) + " / longitude " + Fixed(item.p[5], 7) +
                     " is not a WGS84 position");
    }
  };
  for (const MavItem& item : items) {
    switch (item.command) {
      case kCmdWaypoint: {
        finite_position(item);
        GeoWaypoint w;
        w.point.latitude_deg = item.p[4];
        w.point.longitude_deg = item.p[5];
        switch (item.frame) {
          case kFrameRelative:
          case kFrameRelativeInt:
            w.point.ellipsoidal_height_m = m.home.ellipsoidal_height_m + item.p[6];
            break;
          case kFrameGlobal:
          case kFrameGlobalInt:
            w.point.ellipsoidal_height_m =
                scenes::AmslToEllipsoidal(item.p[4], item.p[5], item.p[6]);
            break;
          case kFrameTerrain:
          case kFrameTerrainInt:
            fail(item, "frame " + std::to_string(item.frame) +
                           " (altitude above terrain) needs a terrain model; re-plan with "
                           "relative (3) or AMSL (0) altitudes");
            break;
          default:
            fail(item, "frame " + std::to_string(item.frame) +
                           " is not a global frame (use 0 AMSL or 3 relative to home)");
        }
        if (std::isfinite(item.p[3])) heading = WrapDeg360(item.p[3]);
        w.heading_deg = heading;
        w.pitch_deg = pitch;
        w.speed_mps = speed == m.cruise_speed_mps ? 0 : speed;
        m.waypoints.push_back(w);
        break;
      }
      case kCmdChangeSpeed:
        if (!std::isfinite(item.p[1])) fail(item, "DO_CHANGE_SPEED param2 (speed) is not a number");
        if (item.p[1] > 0) speed = item.p[1];
        if (!cruise_known && m.waypoints.empty() && item.p[1] > 0) m.cruise_speed_mps = item.p[1];
        break;
      case kCmdMountControl:
      case kCmdGimbalPitchYaw: {
        if (!std::isfinite(item.p[0])) continue;  // NaN: pitch unchanged
        if (item.p[0] < -90.0001 || item.p[0] > 30.0001) {
          fail(item, "gimbal pitch " + Fixed(item.p[0], 2) + " is outside [-90, 30] degrees");
        }
        pitch = item.p[0];
        if (!m.waypoints.empty()) m.waypoints.back().pitch_deg = pitch;
        break;
      }
      case kCmdImageStartCapture:
      case kCmdDigicamControl:
        if (m.waypoints.empty()) fail(item, "a photo before the first waypoint");
        m.waypoints.back().capture = true;
        break;
      case kCmdTakeoff:
      case kCmdReturnToLaunch:
      case kCmdLand:
        break;
      default:
        ++skipped;
    }
  }
  if (skipped > 0) {
    m.notes.push_back(std::to_string(skipped) +
                      " MAVLink commands other than takeoff, waypoint, "
                      "speed, gimbal, photo and return were skipped");
  }
  if (m.waypoints.empty())
    throw BadInputError(source + ": the mission has no NAV_WAYPOINT (16) items");
}

scenes::GeodeticPoint HomeFromAmsl(double lat, double lon, double amsl) {
  return {lat, lon, scenes::AmslToEllipsoidal(lat, lon, amsl)};
}

double HomeAmsl(const GeoMission& m) {
  return scenes::EllipsoidalToAmsl(m.home.latitude_deg, m.home.longitude_deg,
                                   m.home.ellipsoidal_height_m);
}

// Rounds for the file: lat/lon 1e-9 deg, metres and degrees 1e-4.
double Round(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

}  // namespace

// ---------------------------------------------------------------- QGC .plan

std::string WriteQgcPlan(const GeoMission& m, const ExportOptions& options) {
  Json items = Json::array();
  int jump_id = 1;
  for (const MavItem& item : MissionItems(m)) {
    Json params = Json::array();
    for (int k = 0; k < 7; ++k) params.push_back(Round(item.p[k], (k == 4 || k == 5) ? 9 : 4));
    Json j;
    j["autoContinue"] = true;
    j["command"] = item.command;
    j["doJumpId"] = jump_id++;
    j["frame"] = item.frame;
    j["params"] = params;
    j["type"] = "SimpleItem";
    if (item.frame == kFrameRelative) {
      j["Altitude"] = params[6];
      j["AltitudeMode"] = 1;  // QGC: relative to launch
      j["AMSLAltAboveTerrain"] = nullptr;
    }
    items.push_back(std::move(j));
  }
  Json root;
  root["fileType"] = "Plan";
  root["geoFence"] = {{"circles", Json::array()}, {"polygons", Json::array()}, {"version", 2}};
  root["groundStation"] = "QGroundControl";
  root["mission"] = {
      {"cruiseSpeed", m.cruise_speed_mps},
      {"firmwareType", options.firmware == "ardupilot" ? 3 : 12},
      {"globalPlanAltitudeMode", 1},
      {"hoverSpeed", m.hover_speed_mps},
      {"items", items},
      {"plannedHomePosition",
       {Round(m.home.latitude_deg, 9), Round(m.home.longitude_deg, 9), Round(HomeAmsl(m), 4)}},
      {"vehicleType", 2},  // MAV_TYPE_QUADROTOR
      {"version", 2}};
  root["rallyPoints"] = {{"points", Json::array()}, {"version", 2}};
  root["version"] = 1;
  return root.dump(4) + "\n";
}

GeoMission ReadQgcPlan(const std::string& text, const std::string& source) {
  Json root;
  try {
    root = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw BadInputError(source + ": not valid JSON (" + e.what() + "); is the .plan truncated?");
  }
  auto fail = [&](const std::string& field, const std::string& what) -> void {
    throw BadInputError(source + ": " + field + " " + what);
  };
  auto number = [&](const Json& j, const std::string& field) {
    if (!j.is_number()) fail(field, "must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(field, "must be finite");
    return v;
  };
  if (!root.is_object()) fail("(top level)", "must be a JSON object");
  if (!root.contains("fileType") || root["fileType"] != "Plan") {
    fail("fileType", "must be \"Plan\": this is not a QGroundControl plan file");
  }
  if (!root.contains("mission") || !root["mission"].is_object()) fail("mission", "is missing");
  const Json& mission = root["mission"];
  if (!mission.contains("version") || !mission["version"].is_number_integer() ||
      mission["version"].get<long long>() != 2) {
    fail("mission.version", "must be 2 (QGroundControl 3.3 and later)");
  }
  if (!mission.contains("plannedHomePosition") || !mission["plannedHomePosition"].is_array() ||
      mission["plannedHomePosition"].size() != 3) {
    fail("mission.plannedHomePosition", "must be [latitude, longitude, AMSL altitude]");
  }
  const Json& home = mission["plannedHomePosition"];
  const double lat = number(home[0], "mission.plannedHomePosition[0]");
  const double lon = number(home[1], "mission.plannedHomePosition[1]");
  const double alt = number(home[2], "mission.plannedHomePosition[2]");
  if (std::abs(lat) > 90 || std::abs(lon) > 180)
    fail("mission.plannedHomePosition", "is not a WGS84 position");
  GeoMission m;
  m.home = HomeFromAmsl(lat, lon, alt);
  if (mission.contains("cruiseSpeed")) {
    const double v = number(mission["cruiseSpeed"], "mission.cruiseSpeed");
    if (v > 0) m.cruise_speed_mps = v;
  }
  if (mission.contains("hoverSpeed")) {
    const double v = number(mission["hoverSpeed"], "mission.hoverSpeed");
    if (v > 0) m.hover_speed_mps = v;
  }
  if (!mission.contains("items") || !mission["items"].is_array())
    fail("mission.items", "must be an array");
  std::vector<MavItem> items;
  int complex = 0;
  const Json& list = mission["items"];
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "mission.items[" + std::to_string(i) + "]";
    const Json& j = list[i];
    if (!j.is_object()) fail(where, "must be an object");
    if (!j.contains("type") || !j["type"].is_string()) fail(where + ".type", "is missing");
    if (j["type"] == "ComplexItem") {
      ++complex;  // survey / structure scan: QGC generates its items on load
      continue;
    }
    if (j["type"] != "SimpleItem")
      fail(where + ".type", "must be \"SimpleItem\" or \"ComplexItem\"");
    MavItem item;
    item.where = where;
    if (!j.contains("command") || !j["command"].is_number_integer())
      fail(where + ".command", "must be an integer");
    if (!j.contains("frame") || !j["frame"].is_number_integer())
      fail(where + ".frame", "must be an integer");
    item.command =
        static_cast<int>(std::clamp<long long>(j["command"].get<long long>(), -1, 1 << 20));
    item.frame = static_cast<int>(std::clamp<long long>(j["frame"].get<long long>(), -1, 1 << 20));
    if (!j.contains("params") || !j["params"].is_array() || j["params"].size() != 7) {
      fail(where + ".params", "must be an array of exactly 7 values");
    }
    for (int k = 0; k < 7; ++k) {
      const Json& p = j["params"][k];
      if (p.is_null()) {
        item.p[k] = std::nan("");  // QGC writes NaN ("unchanged") as null
      } else {
        item.p[k] = number(p, where + ".params[" + std::to_string(k) + "]");
      }
    }
    items.push_back(item);
  }
  if (complex > 0) {
    m.notes.push_back(std::to_string(complex) +
                      " ComplexItem(s) (survey, corridor, structure scan) were skipped: open the "
                      "plan in QGroundControl and export it as .waypoints to import them");
  }
  ItemsToMission(items, source, true, m);
  return m;
}

// ------------------------------------------------------------ QGC WPL 110

std::string WriteWpl(const GeoMission& m) {
  std::ostringstream out;
  out << "QGC WPL 110\n";
  out << "0\t1\t0\t16\t0\t0\t0\t0\t" << Fixed(m.home.latitude_deg, 9) << '\t'
      << Fixed(m.home.longitude_deg, 9) << '\t' << Fixed(HomeAmsl(m), 4) << "\t1\n";
  int index = 1;
  for (const MavItem& item : MissionItems(m)) {
    out << index++ << "\t0\t" << item.frame << '\t' << item.command;
    for (int k = 0; k < 7; ++k) out << '\t' << Fixed(item.p[k], (k == 4 || k == 5) ? 9 : 4);
    out << "\t1\n";
  }
  return out.str();
}

GeoMission ReadWpl(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& what) -> void {
    throw BadInputError(source + ": line " + std::to_string(line_no) + ": " + what);
  };
  ++line_no;
  if (!std::getline(in, line)) fail("empty file; expected the header \"QGC WPL 110\"");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.rfind("QGC WPL 110", 0) != 0) {
    fail("header is \"" + line.substr(0, 40) + "\", expected \"QGC WPL 110\"");
  }
  GeoMission m;
  bool have_home = false;
  std::vector<MavItem> items;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    std::vector<std::string> cols;
    std::istringstream fields(line);
    std::string field;
    while (fields >> field) cols.push_back(field);
    if (cols.size() != 12) {
      fail(std::to_string(cols.size()) +
           " columns, expected 12 (INDEX CURRENT FRAME COMMAND "
           "P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE, tab-separated)");
    }
    double v[12];
    for (int k = 0; k < 12; ++k) {
      // QGroundControl writes an unset parameter (yaw "unchanged") as nan.
      if (k >= 4 && k <= 7 && (cols[k] == "nan" || cols[k] == "NaN" || cols[k] == "-nan")) {
        v[k] = std::nan("");
        continue;
      }
      const std::optional<double> parsed = ParseNumber(cols[k]);
      if (!parsed)
        fail("column " + std::to_string(k + 1) + " \"" + cols[k].substr(0, 20) +
             "\" is not a number");
      v[k] = *parsed;
    }
    for (int k : {0, 1, 2, 3, 11}) {
      if (v[k] != std::floor(v[k]) || std::abs(v[k]) > 1e6)
        fail("column " + std::to_string(k + 1) + " must be an integer");
    }
    if (!have_home) {
      // Row 0 is the home position, AMSL.
      if (v[0] != 0) fail("the first row must be index 0, the home position");
      if (std::abs(v[8]) > 90 || std::abs(v[9]) > 180) fail("home is not a WGS84 position");
      m.home = HomeFromAmsl(v[8], v[9], v[10]);
      have_home = true;
      continue;
    }
    MavItem item;
    item.where = "line " + std::to_string(line_no);
    item.frame = static_cast<int>(v[2]);
    item.command = static_cast<int>(v[3]);
    for (int k = 0; k < 7; ++k) item.p[k] = v[4 + k];
    items.push_back(item);
  }
  if (!have_home) fail("no home row (index 0) after the header");
  ItemsToMission(items, source, false, m);
  return m;
}

}  // namespace aeroscan::drone_io::internal
