#include "scenes/flight_plan.h"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan::scenes {
namespace {

// Insertion order keeps the file in the order a reader expects.
using Json = nlohmann::ordered_json;

constexpr const char* kSchemaName = "aeroscan.plan";
constexpr const char* kAltitudeReference = "takeoff";

// Typed access to one object's fields; every failure names the file and the
// field's path, e.g. "plan.json: waypoints[12].heading_deg is missing".
class Fields {
 public:
  Fields(const Json& object, std::string where, const std::string& source)
      : object_(object), where_(std::move(where)), source_(source) {}

  bool Has(const std::string& key) const { return object_.contains(key); }

  const Json& Get(const std::string& key) const {
    if (!object_.contains(key)) Fail(key, "is missing");
    return object_.at(key);
  }
  double Number(const std::string& key) const {
    const Json& v = Get(key);
    if (!v.is_number()) Fail(key, "must be a number, not " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) Fail(key, "must be finite");
    return d;
  }
  double Number(const std::string& key, double fallback) const {
    return Has(key) ? Number(key) : fallback;
  }
  int Integer(const std::string& key) const {
    const Json& v = Get(key);
    if (!v.is_number_integer()) Fail(key, "must be an integer, not " + Describe(v));
    const auto i = v.get<long long>();
    if (i < INT32_MIN || i > INT32_MAX) Fail(key, "is out of range");
    return static_cast<int>(i);
  }
  int Integer(const std::string& key, int fallback) const {
    return Has(key) ? Integer(key) : fallback;
  }
  std::string String(const std::string& key) const {
    const Json& v = Get(key);
    if (!v.is_string()) Fail(key, "must be a string, not " + std::string(v.type_name()));
    return v.get<std::string>();
  }
  std::string String(const std::string& key, const std::string& fallback) const {
    return Has(key) ? String(key) : fallback;
  }
  bool Bool(const std::string& key) const {
    const Json& v = Get(key);
    if (!v.is_boolean()) Fail(key, "must be true or false, not " + std::string(v.type_name()));
    return v.get<bool>();
  }
  Fields Object(const std::string& key) const {
    const Json& v = Get(key);
    if (!v.is_object()) Fail(key, "must be an object, not " + std::string(v.type_name()));
    return Fields(v, Path(key), source_);
  }

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw BadInputError(source_ + ": " + Path(key) + " " + what);
  }

 private:
  static std::string Describe(const Json& v) {
    return v.is_number() ? "a fractional number" : std::string(v.type_name());
  }
  std::string Path(const std::string& key) const {
    return where_.empty() ? key : where_ + "." + key;
  }

  const Json& object_;
  std::string where_;
  const std::string& source_;
};

double Leg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (b - a).norm(); }

}  // namespace

int FlightPlan::CaptureCount() const {
  int count = 0;
  for (const Waypoint& w : waypoints) count += w.capture ? 1 : 0;
  return count;
}

double FlightPlan::PathLength() const {
  double length = 0;
  Eigen::Vector3d at = home;
  for (const Waypoint& w : waypoints) {
    length += Leg(at, w.position);
    at = w.position;
  }
  return length + Leg(at, home);
}

double FlightPlan::Duration() const {
  // The leg into a waypoint flies at that waypoint's speed; the return leg
  // home has no waypoint of its own and flies at cruise speed.
  auto leg_time = [&](double length, double speed) {
    if (length == 0) return 0.0;
    return length / (speed > 0 ? speed : budget.cruise_speed_mps);
  };
  double time = 0;
  Eigen::Vector3d at = home;
  for (const Waypoint& w : waypoints) {
    time += leg_time(Leg(at, w.position), w.speed_mps);
    at = w.position;
  }
  time += leg_time(Leg(at, home), 0);
  return time + budget.hover_time_s * CaptureCount();
}

void FlightPlan::UpdateSummary() {
  summary.length_m = PathLength();
  summary.duration_s = Duration();
  summary.photo_count = CaptureCount();
}

FlightPlan FlightPlanFromJson(const std::string& json_text, const std::string& source) {
  Json root;
  try {
    root = Json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw BadInputError(source + ": not valid JSON (" + e.what() + "); fix or regenerate the plan");
  }
  if (!root.is_object()) throw BadInputError(source + ": a plan must be a JSON object");
  const Fields top(root, "", source);
  if (top.String("schema") != kSchemaName) {
    top.Fail("schema",
             "must be \"" + std::string(kSchemaName) + "\"; this is not an aeroscan plan");
  }
  const int version = top.Integer("version");
  if (version != FlightPlan::kSchemaVersion) {
    top.Fail("version", "= " + std::to_string(version) +
                            " is not supported; this build reads "
                            "version " +
                            std::to_string(FlightPlan::kSchemaVersion) + " only");
  }
  if (top.String("altitude_reference", kAltitudeReference) != kAltitudeReference) {
    top.Fail("altitude_reference", "must be \"takeoff\" (up_m relative to the take-off point)");
  }

  FlightPlan plan;
  const Fields geo = top.Object("georeference");
  try {
    plan.georeference =
        Georeference(GeodeticPoint{geo.Number("latitude_deg"), geo.Number("longitude_deg"),
                                   geo.Number("ellipsoidal_height_m")});
  } catch (const BadInputError& e) {
    const std::string message = e.what();
    // Our own field errors already name the file.
    if (message.rfind(source + ":", 0) == 0) throw;
    throw BadInputError(source + ": " + message);
  }

  const Fields cam = top.Object("camera");
  Camera& c = plan.camera;
  c.width = cam.Integer("width");
  c.height = cam.Integer("height");
  c.fx = cam.Number("fx");
  c.fy = cam.Number("fy");
  c.cx = cam.Number("cx");
  c.cy = cam.Number("cy");
  // Distortion and the physical description are optional: unknown is zero.
  c.k1 = cam.Number("k1", 0);
  c.k2 = cam.Number("k2", 0);
  c.p1 = cam.Number("p1", 0);
  c.p2 = cam.Number("p2", 0);
  c.k3 = cam.Number("k3", 0);
  c.k4 = cam.Number("k4", 0);
  c.k5 = cam.Number("k5", 0);
  c.k6 = cam.Number("k6", 0);
  c.sensor_width_mm = cam.Number("sensor_width_mm", 0);
  c.sensor_height_mm = cam.Number("sensor_height_mm", 0);
  c.make = cam.String("make", "");
  c.model = cam.String("model", "");
  c.Check(source + ": camera");

  const Fields home = top.Object("home");
  plan.home = {home.Number("east_m"), home.Number("north_m"), home.Number("up_m")};

  if (top.Has("budget")) {
    const Fields b = top.Object("budget");
    plan.budget.max_time_s = b.Number("max_time_s", 0);
    plan.budget.max_length_m = b.Number("max_length_m", 0);
    plan.budget.cruise_speed_mps = b.Number("cruise_speed_mps", plan.budget.cruise_speed_mps);
    plan.budget.hover_time_s = b.Number("hover_time_s", plan.budget.hover_time_s);
    if (plan.budget.max_time_s < 0) b.Fail("max_time_s", "must be zero (unset) or positive");
    if (plan.budget.max_length_m < 0) b.Fail("max_length_m", "must be zero (unset) or positive");
    if (plan.budget.cruise_speed_mps <= 0) b.Fail("cruise_speed_mps", "must be positive");
    if (plan.budget.hover_time_s < 0) b.Fail("hover_time_s", "must not be negative");
  }

  const Json& list = top.Get("waypoints");
  if (!list.is_array()) top.Fail("waypoints", "must be an array");
  plan.waypoints.reserve(list.size());
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "waypoints[" + std::to_string(i) + "]";
    if (!list[i].is_object()) throw BadInputError(source + ": " + where + " must be an object");
    const Fields w(list[i], where, source);
    Waypoint wp;
    wp.position = {w.Number("east_m"), w.Number("north_m"), w.Number("up_m")};
    wp.heading_rad = WrapTwoPi(DegToRad(w.Number("heading_deg")));
    const double pitch_deg = w.Number("gimbal_pitch_deg");
    if (pitch_deg < -90 || pitch_deg > 30) {
      w.Fail("gimbal_pitch_deg", "= " + std::to_string(pitch_deg) +
                                     " is outside [-90, 30] (0 horizontal, -90 straight down)");
    }
    wp.gimbal_pitch_rad = DegToRad(pitch_deg);
    wp.speed_mps = w.Number("speed_mps");
    if (wp.speed_mps < 0) w.Fail("speed_mps", "must be zero (plan default) or positive");
    wp.capture = w.Bool("capture");
    plan.waypoints.push_back(wp);
  }

  // The summary is derived; a hand-written plan without one gets it computed.
  if (top.Has("summary")) {
    const Fields s = top.Object("summary");
    plan.summary.strategy = s.String("strategy");
    plan.summary.length_m = s.Number("length_m");
    plan.summary.duration_s = s.Number("duration_s");
    plan.summary.photo_count = s.Integer("photo_count");
    if (s.Has("coverage")) plan.summary.coverage = s.Number("coverage");
  } else {
    plan.summary.strategy = "imported";
    plan.UpdateSummary();
  }
  return plan;
}

std::string FlightPlanToJson(const FlightPlan& plan) {
  Json root;
  root["schema"] = kSchemaName;
  root["version"] = FlightPlan::kSchemaVersion;
  root["altitude_reference"] = kAltitudeReference;
  const GeodeticPoint& o = plan.georeference.origin();
  root["georeference"] = {{"latitude_deg", o.latitude_deg},
                          {"longitude_deg", o.longitude_deg},
                          {"ellipsoidal_height_m", o.ellipsoidal_height_m}};
  const Camera& c = plan.camera;
  root["camera"] = {{"width", c.width},
                    {"height", c.height},
                    {"fx", c.fx},
                    {"fy", c.fy},
                    {"cx", c.cx},
                    {"cy", c.cy},
                    {"k1", c.k1},
                    {"k2", c.k2},
                    {"p1", c.p1},
                    {"p2", c.p2},
                    {"k3", c.k3},
                    {"k4", c.k4},
                    {"k5", c.k5},
                    {"k6", c.k6},
                    {"sensor_width_mm", c.sensor_width_mm},
                    {"sensor_height_mm", c.sensor_height_mm},
                    {"make", c.make},
                    {"model", c.model}};
  root["home"] = {{"east_m", plan.home.x()}, {"north_m", plan.home.y()}, {"up_m", plan.home.z()}};
  const FlightBudget& b = plan.budget;
  root["budget"] = {{"max_time_s", b.max_time_s},
                    {"max_length_m", b.max_length_m},
                    {"cruise_speed_mps", b.cruise_speed_mps},
                    {"hover_time_s", b.hover_time_s}};
  const PlanSummary& s = plan.summary;
  root["summary"] = {{"strategy", s.strategy},
                     {"length_m", s.length_m},
                     {"duration_s", s.duration_s},
                     {"photo_count", s.photo_count}};
  if (s.coverage) root["summary"]["coverage"] = *s.coverage;
  Json list = Json::array();
  for (const Waypoint& w : plan.waypoints) {
    double heading_deg = RadToDeg(WrapTwoPi(w.heading_rad));
    if (heading_deg >= 360) heading_deg = 0;  // 2π - ε can round up to 360
    list.push_back({{"east_m", w.position.x()},
                    {"north_m", w.position.y()},
                    {"up_m", w.position.z()},
                    {"heading_deg", heading_deg},
                    {"gimbal_pitch_deg", RadToDeg(w.gimbal_pitch_rad)},
                    {"speed_mps", w.speed_mps},
                    {"capture", w.capture}});
  }
  root["waypoints"] = std::move(list);
  // nlohmann writes doubles with the shortest text that reads back exactly.
  return root.dump(2) + "\n";
}

FlightPlan ReadFlightPlan(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw BadInputError("cannot read flight plan " + path + ": no such file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open flight plan " + path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw IoError("reading flight plan " + path + " failed");
  return FlightPlanFromJson(text, path);
}

void WriteFlightPlan(const FlightPlan& plan, const std::string& path) {
  const std::string text = FlightPlanToJson(plan);
  WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

}  // namespace aeroscan::scenes
