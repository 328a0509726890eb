// Litchi mission CSV: one row per waypoint, the 46 columns of Litchi Mission
// Hub's export. Altitudes are relative to the take-off point
// (altitudemode 0); the file carries no take-off position of its own.
#include <sstream>

#include "base/error.h"
#include "base/number_parsing.h"
#include "drone_io/internal/mission_formats.h"

namespace aeroscan::drone_io::internal {
namespace {

constexpr int kActions = 15;
constexpr int kActionNone = -1;
constexpr int kActionTakePhoto = 1;
constexpr int kActionRotateAircraft = 4;
constexpr int kActionTiltCamera = 5;
constexpr int kGimbalInterpolate = 2;

std::vector<std::string> Columns() {
  std::vector<std::string> c = {"latitude",     "longitude",   "altitude(m)", "heading(deg)",
                                "curvesize(m)", "rotationdir", "gimbalmode",  "gimbalpitchangle"};
  for (int i = 1; i <= kActions; ++i) {
    c.push_back("actiontype" + std::to_string(i));
    c.push_back("actionparam" + std::to_string(i));
  }
  for (const char* name :
       {"altitudemode", "speed(m/s)", "poi_latitude", "poi_longitude", "poi_altitude(m)",
        "poi_altitudemode", "photo_timeinterval", "photo_distinterval"}) {
    c.push_back(name);
  }
  return c;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::string Strip(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\"");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\"");
  return s.substr(a, b - a + 1);
}

}  // namespace

std::string WriteLitchiCsv(const GeoMission& m) {
  std::ostringstream out;
  const std::vector<std::string> columns = Columns();
  for (size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << "\n";
  for (const GeoWaypoint& w : m.waypoints) {
    out << Fixed(w.point.latitude_deg, 9) << ',' << Fixed(w.point.longitude_deg, 9) << ','
        << Fixed(m.Relative(w), 4) << ',' << Fixed(WrapDeg360(w.heading_deg), 4) << ",0,0,"
        << kGimbalInterpolate << ',' << Fixed(w.pitch_deg, 4);
    for (int a = 0; a < kActions; ++a) {
      out << ',' << (a == 0 && w.capture ? kActionTakePhoto : kActionNone) << ",0";
    }
    // altitudemode 0: relative to take-off; speed 0: the mission's cruise speed.
    out << ",0," << Fixed(w.speed_mps, 4) << ",0,0,0,0,-1,-1\n";
  }
  return out.str();
}

GeoMission ReadLitchiCsv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  int line_no = 1;
  auto fail = [&](const std::string& what) -> void {
    throw BadInputError(source + ": line " + std::to_string(line_no) + ": " + what);
  };
  if (!std::getline(in, line)) fail("empty file; expected Litchi's CSV header");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);  // BOM
  const std::vector<std::string> header = SplitCsv(line);
  auto column = [&](const std::string& name) -> int {
    for (size_t i = 0; i < header.size(); ++i) {
      if (Strip(header[i]) == name) return static_cast<int>(i);
    }
    fail("the header has no column \"" + name + "\"; this is not a Litchi mission CSV");
    return -1;
  };
  const int c_lat = column("latitude"), c_lon = column("longitude"), c_alt = column("altitude(m)");
  const int c_heading = column("heading(deg)"), c_gimbal_mode = column("gimbalmode");
  const int c_pitch = column("gimbalpitchangle"), c_alt_mode = column("altitudemode");
  const int c_speed = column("speed(m/s)");
  std::vector<int> c_action_type, c_action_param;
  for (int a = 1; a <= kActions; ++a) {
    c_action_type.push_back(column("actiontype" + std::to_string(a)));
    c_action_param.push_back(column("actionparam" + std::to_string(a)));
  }

  GeoMission m;
  m.has_home = false;
  double pitch = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t,") == std::string::npos) continue;
    const std::vector<std::string> cols = SplitCsv(line);
    if (cols.size() != header.size()) {
      fail(std::to_string(cols.size()) + " columns, the header has " +
           std::to_string(header.size()));
    }
    auto number = [&](int c) {
      const std::optional<double> v = ParseNumber(Strip(cols[c]));
      if (!v) fail(Strip(header[c]) + " \"" + cols[c].substr(0, 20) + "\" is not a number");
      return *v;
    };
    GeoWaypoint w;
    w.point.latitude_deg = number(c_lat);
    w.point.longitude_deg = number(c_lon);
    if (std::abs(w.point.latitude_deg) > 90 || std::abs(w.point.longitude_deg) > 180) {
      fail("latitude/longitude is not a WGS84 position");
    }
    const double alt_mode = number(c_alt_mode);
    if (alt_mode != 0) {
      fail("altitudemode " + Strip(cols[c_alt_mode]) +
           " (above ground) needs a terrain model; set altitudes relative to take-off (0)");
    }
    w.point.ellipsoidal_height_m = number(c_alt);  // relative; home height added later
    w.heading_deg = WrapDeg360(number(c_heading));
    if (number(c_gimbal_mode) == kGimbalInterpolate) pitch = number(c_pitch);
    w.speed_mps = number(c_speed);
    if (w.speed_mps < 0) fail("speed(m/s) must not be negative");
    for (int a = 0; a < kActions; ++a) {
      const double type = number(c_action_type[a]);
      const double param = number(c_action_param[a]);
      if (type == kActionTakePhoto) w.capture = true;
      if (type == kActionTiltCamera) pitch = param;
      if (type == kActionRotateAircraft) w.heading_deg = WrapDeg360(param);
    }
    if (pitch < -90.0001 || pitch > 30.0001)
      fail("gimbal pitch " + Fixed(pitch, 2) + " is outside [-90, 30]");
    w.pitch_deg = pitch;
    m.waypoints.push_back(w);
  }
  if (m.waypoints.empty()) fail("no waypoint rows after the header");
  m.home = {m.waypoints.front().point.latitude_deg, m.waypoints.front().point.longitude_deg, 0};
  return m;
}

}  // namespace aeroscan::drone_io::internal
