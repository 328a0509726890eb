#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "base/error.h"
#include "scenes/flight_plan.h"
#include "tests/test_support.h"

namespace aeroscan::scenes {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::ErrorMessage;

FlightPlan SquarePlan() {
  FlightPlan plan;
  plan.camera.width = 4000;
  plan.camera.height = 3000;
  plan.camera.fx = 2950.123456789;
  plan.camera.fy = 2951.5;
  plan.camera.cx = 2001.25;
  plan.camera.cy = 1499.75;
  plan.camera.k1 = -0.0123;
  plan.camera.k2 = 0.00456;
  plan.camera.sensor_width_mm = 17.3;
  plan.camera.sensor_height_mm = 13.0;
  plan.camera.make = "DJI";
  plan.camera.model = "FC6310";
  plan.georeference = Georeference({45.0703123456789, 7.6868987654321, 281.123});
  plan.home = {1.5, -2.25, 0};
  plan.budget = {900, 5000, 8, 1.5};
  // A 30 m square 40 m above take-off.
  const double corners[4][2] = {{0, 0}, {30, 0}, {30, 30}, {0, 30}};
  for (int i = 0; i < 4; ++i) {
    Waypoint w;
    w.position = {corners[i][0], corners[i][1], 40};
    w.heading_rad = DegToRad(90.0 * i + 0.123456789);
    w.gimbal_pitch_rad = DegToRad(-45.5 - i);
    w.speed_mps = i == 2 ? 0 : 4;  // the third leg flies at cruise speed
    w.capture = i != 1;
    plan.waypoints.push_back(w);
  }
  plan.summary.strategy = "grid";
  plan.summary.coverage = 0.8125;
  plan.UpdateSummary();
  return plan;
}

TEST(FlightPlan, ComputesLengthAndDurationOfSquare) {
  FlightPlan plan = SquarePlan();
  plan.home = Eigen::Vector3d::Zero();
  // Up 40 m, three 30 m sides, then back: the fourth corner (0, 30, 40) to
  // home is sqrt(30² + 40²) = 50 m.
  EXPECT_NEAR(plan.PathLength(), 40 + 3 * 30 + 50, 1e-12);
  EXPECT_EQ(plan.CaptureCount(), 3);
  // Legs at 4, 4, cruise 8, 4, and cruise 8 home; 1.5 s hover per photo.
  const double expected = 40 / 4.0 + 30 / 4.0 + 30 / 8.0 + 30 / 4.0 + 50 / 8.0 + 3 * 1.5;
  EXPECT_NEAR(plan.Duration(), expected, 1e-12);
  plan.UpdateSummary();
  EXPECT_NEAR(plan.summary.length_m, 180, 1e-12);
  EXPECT_NEAR(plan.summary.duration_s, expected, 1e-12);
  EXPECT_EQ(plan.summary.photo_count, 3);
}

TEST(FlightPlan, EmptyPlanHasZeroLength) {
  FlightPlan plan;
  EXPECT_EQ(plan.PathLength(), 0);
  EXPECT_EQ(plan.Duration(), 0);
}

TEST(FlightPlan, RoundTripsThroughFileExactly) {
  const FlightPlan plan = SquarePlan();
  const fs::path path =
      fs::temp_directory_path() / ("aeroscan_plan_" + std::to_string(::getpid())) / "plan.json";
  WriteFlightPlan(plan, path.string());
  const FlightPlan read = ReadFlightPlan(path.string());
  fs::remove_all(path.parent_path());

  const Camera& a = plan.camera;
  const Camera& b = read.camera;
  EXPECT_EQ(b.width, a.width);
  EXPECT_EQ(b.height, a.height);
  EXPECT_EQ(b.fx, a.fx);
  EXPECT_EQ(b.fy, a.fy);
  EXPECT_EQ(b.cx, a.cx);
  EXPECT_EQ(b.cy, a.cy);
  EXPECT_EQ(b.k1, a.k1);
  EXPECT_EQ(b.k2, a.k2);
  EXPECT_EQ(b.sensor_width_mm, a.sensor_width_mm);
  EXPECT_EQ(b.sensor_height_mm, a.sensor_height_mm);
  EXPECT_EQ(b.make, a.make);
  EXPECT_EQ(b.model, a.model);
  EXPECT_NEAR(read.georeference.origin().latitude_deg, plan.georeference.origin().latitude_deg,
              1e-12);
  EXPECT_NEAR(read.georeference.origin().longitude_deg, plan.georeference.origin().longitude_deg,
              1e-12);
  EXPECT_EQ(read.georeference.origin().ellipsoidal_height_m,
            plan.georeference.origin().ellipsoidal_height_m);
  EXPECT_EQ(read.home, plan.home);
  EXPECT_EQ(read.budget.max_time_s, plan.budget.max_time_s);
  EXPECT_EQ(read.budget.max_length_m, plan.budget.max_length_m);
  EXPECT_EQ(read.budget.cruise_speed_mps, plan.budget.cruise_speed_mps);
  EXPECT_EQ(read.budget.hover_time_s, plan.budget.hover_time_s);
  EXPECT_EQ(read.summary.strategy, "grid");
  EXPECT_EQ(read.summary.length_m, plan.summary.length_m);
  EXPECT_EQ(read.summary.duration_s, plan.summary.duration_s);
  EXPECT_EQ(read.summary.photo_count, 3);
  ASSERT_TRUE(read.summary.coverage.has_value());
  EXPECT_EQ(*read.summary.coverage, 0.8125);
  ASSERT_EQ(read.waypoints.size(), plan.waypoints.size());
  for (size_t i = 0; i < plan.waypoints.size(); ++i) {
    const Waypoint& p = plan.waypoints[i];
    const Waypoint& r = read.waypoints[i];
    EXPECT_EQ(r.position, p.position) << i;
    EXPECT_NEAR(r.heading_rad, p.heading_rad, 1e-9) << i;
    EXPECT_NEAR(r.gimbal_pitch_rad, p.gimbal_pitch_rad, 1e-9) << i;
    EXPECT_EQ(r.speed_mps, p.speed_mps) << i;
    EXPECT_EQ(r.capture, p.capture) << i;
  }
}

TEST(FlightPlan, StatesAltitudeReferenceAndDegrees) {
  const nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  EXPECT_EQ(j.at("schema"), "aeroscan.plan");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("altitude_reference"), "takeoff");
  EXPECT_NEAR(j.at("waypoints")[1].at("heading_deg").get<double>(), 90.123456789, 1e-9);
  EXPECT_NEAR(j.at("waypoints")[0].at("gimbal_pitch_deg").get<double>(), -45.5, 1e-9);
}

TEST(FlightPlan, WrapsHeadingIntoFullCircle) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["waypoints"][0]["heading_deg"] = -90;
  j["waypoints"][1]["heading_deg"] = 720 + 45;
  const FlightPlan plan = FlightPlanFromJson(j.dump(), "plan.json");
  EXPECT_NEAR(plan.waypoints[0].heading_rad, DegToRad(270), 1e-12);
  EXPECT_NEAR(plan.waypoints[1].heading_rad, DegToRad(45), 1e-12);
}

TEST(FlightPlan, NamesMissingWaypointFieldWithIndex) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["waypoints"][2].erase("heading_deg");
  EXPECT_EQ(ErrorMessage([&] { FlightPlanFromJson(j.dump(), "plan.json"); }),
            "plan.json: waypoints[2].heading_deg is missing");
}

TEST(FlightPlan, NamesWrongTypeAndRange) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["waypoints"][1]["capture"] = "yes";
  EXPECT_NE(ErrorMessage([&] {
              FlightPlanFromJson(j.dump(), "p.json");
            }).find("p.json: waypoints[1].capture must be true or false"),
            std::string::npos);
  j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["waypoints"][3]["gimbal_pitch_deg"] = -95;
  EXPECT_NE(ErrorMessage([&] {
              FlightPlanFromJson(j.dump(), "p.json");
            }).find("waypoints[3].gimbal_pitch_deg"),
            std::string::npos);
  j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["waypoints"][0]["speed_mps"] = -1;
  EXPECT_NE(
      ErrorMessage([&] { FlightPlanFromJson(j.dump(), "p.json"); }).find("waypoints[0].speed_mps"),
      std::string::npos);
  j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["camera"]["width"] = 4000.5;
  EXPECT_NE(ErrorMessage([&] { FlightPlanFromJson(j.dump(), "p.json"); }).find("camera.width"),
            std::string::npos);
}

TEST(FlightPlan, RefusesUnsupportedVersion) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["version"] = 2;
  const std::string message = ErrorMessage([&] { FlightPlanFromJson(j.dump(), "plan.json"); });
  EXPECT_NE(message.find("version"), std::string::npos) << message;
  EXPECT_NE(message.find("reads version 1"), std::string::npos) << message;
}

TEST(FlightPlan, RefusesOtherSchemaAndBadJson) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["schema"] = "something.else";
  EXPECT_THROW(FlightPlanFromJson(j.dump(), "plan.json"), BadInputError);
  EXPECT_THROW(FlightPlanFromJson("{\"schema\": ", "plan.json"), BadInputError);
}

TEST(FlightPlan, ChecksCameraAndGeoreference) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["camera"]["fx"] = 0;
  std::string message = ErrorMessage([&] { FlightPlanFromJson(j.dump(), "plan.json"); });
  EXPECT_NE(message.find("plan.json"), std::string::npos) << message;
  EXPECT_NE(message.find("fx"), std::string::npos) << message;
  j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j["georeference"]["latitude_deg"] = 91;
  message = ErrorMessage([&] { FlightPlanFromJson(j.dump(), "plan.json"); });
  EXPECT_NE(message.find("plan.json"), std::string::npos) << message;
  EXPECT_NE(message.find("latitude"), std::string::npos) << message;
}

TEST(FlightPlan, ComputesSummaryWhenAbsent) {
  nlohmann::json j = nlohmann::json::parse(FlightPlanToJson(SquarePlan()));
  j.erase("summary");
  const FlightPlan plan = FlightPlanFromJson(j.dump(), "plan.json");
  EXPECT_EQ(plan.summary.photo_count, 3);
  EXPECT_NEAR(plan.summary.length_m, plan.PathLength(), 1e-12);
}

TEST(FlightPlan, RefusesMissingFile) {
  EXPECT_THROW(ReadFlightPlan("/nonexistent/plan.json"), BadInputError);
}

}  // namespace
}  // namespace aeroscan::scenes
