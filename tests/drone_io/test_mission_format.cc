#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "base/error.h"
#include "drone_io/internal/mission_formats.h"
#include "drone_io/mission_format.h"
#include "tests/test_support.h"

namespace aeroscan::drone_io {
namespace {

namespace fs = std::filesystem;
using aeroscan::testing::ErrorMessage;
using aeroscan::testing::TempDir;
using aeroscan::testing::WriteText;

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

using aeroscan::testing::Capture;

double AngleDiffDeg(double a_rad, double b_rad) {
  double d = std::fmod(std::abs(scenes::RadToDeg(a_rad - b_rad)), 360.0);
  return std::min(d, 360.0 - d);
}

// A plan that exercises every field: headings across north, pitches from
// nadir to up, explicit and default speeds, transit waypoints, altitudes up
// to 150 m, spread over 600 m (curvature matters at the centimetre).
scenes::FlightPlan TestPlan(int count = 14) {
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4pro");
  plan.georeference = scenes::Georeference(scenes::Georeference::DefaultOrigin());
  plan.budget.cruise_speed_mps = 6;
  const double headings[] = {0, 359.95, 0.05, 90, 180, 270.5, 45.123, 312.7};
  const double pitches[] = {-90, -45.5, 0, 20, -30.25, -89.9, -10};
  for (int i = 0; i < count; ++i) {
    scenes::Waypoint w;
    const double a = 0.45 * i;
    w.position = {300 * std::cos(a) + 0.37 * i, 250 * std::sin(a) - 0.11 * i, 15 + 9.7 * (i % 15)};
    w.heading_rad = scenes::DegToRad(headings[i % 8]);
    w.gimbal_pitch_rad = scenes::DegToRad(pitches[i % 7]);
    w.speed_mps = i % 4 == 1 ? 3.5 : 0;
    w.capture = i % 3 != 2;
    plan.waypoints.push_back(w);
  }
  plan.UpdateSummary();
  return plan;
}

void ExpectSamePlan(const scenes::FlightPlan& a, const scenes::FlightPlan& b,
                    const std::string& what) {
  ASSERT_EQ(a.waypoints.size(), b.waypoints.size()) << what;
  double worst_m = 0, worst_deg = 0, worst_angle = 0;
  for (size_t i = 0; i < a.waypoints.size(); ++i) {
    const scenes::Waypoint& x = a.waypoints[i];
    const scenes::Waypoint& y = b.waypoints[i];
    const scenes::GeodeticPoint gx = a.georeference.ToGeodetic(x.position);
    const scenes::GeodeticPoint gy = b.georeference.ToGeodetic(y.position);
    worst_deg = std::max({worst_deg, std::abs(gx.latitude_deg - gy.latitude_deg),
                          std::abs(gx.longitude_deg - gy.longitude_deg)});
    worst_m = std::max({worst_m, std::abs(gx.ellipsoidal_height_m - gy.ellipsoidal_height_m),
                        (x.position - y.position).norm()});
    worst_angle = std::max({worst_angle, AngleDiffDeg(x.heading_rad, y.heading_rad),
                            AngleDiffDeg(x.gimbal_pitch_rad, y.gimbal_pitch_rad)});
    EXPECT_EQ(x.capture, y.capture) << what << " waypoint " << i;
    EXPECT_NEAR(x.speed_mps, y.speed_mps, 0.01) << what << " waypoint " << i;
  }
  EXPECT_LT(worst_deg, 1e-7) << what;
  EXPECT_LT(worst_m, 0.01) << what;
  EXPECT_LT(worst_angle, 0.1) << what;
  EXPECT_LT((a.georeference.ToGeodetic(a.home).ellipsoidal_height_m -
             b.georeference.ToGeodetic(b.home).ellipsoidal_height_m),
            0.01)
      << what;
  std::printf("[ round trip %-8s] worst %.2e deg, %.2e m, %.2e deg angle\n", what.c_str(),
              worst_deg, worst_m, worst_angle);
}

TEST(MissionFormat, EveryFormatRoundTripsWithinTolerance) {
  TempDir dir;
  const scenes::FlightPlan plan = TestPlan();
  for (MissionFormat format : AllMissionFormats()) {
    const std::string name = MissionFormatName(format);
    const auto files = ExportMission(plan, format, dir.File(name));
    ASSERT_EQ(files.size(), 1u) << name;
    ImportOptions options;
    options.georeference = plan.georeference;
    const ImportedMission back = ImportMission(files[0], options);
    EXPECT_EQ(back.format, format);
    ExpectSamePlan(plan, back.plan, name);
  }
}

TEST(MissionFormat, DjiWgs84HeightsRoundTrip) {
  TempDir dir;
  const scenes::FlightPlan plan = TestPlan();
  ExportOptions options;
  options.dji_height_mode = "WGS84";
  const auto files = ExportMission(plan, MissionFormat::kDjiKmz, dir.path().string(), options);
  ImportOptions import;
  import.georeference = plan.georeference;
  ExpectSamePlan(plan, ImportMission(files[0], import).plan, "dji-wgs84");
}

TEST(MissionFormat, FormatsWithHomeNeedNoGeoreference) {
  // The take-off point is in the file: the imported plan's origin is there,
  // and every waypoint lands at the same WGS84 position.
  TempDir dir;
  scenes::FlightPlan plan = TestPlan();
  for (MissionFormat format : {MissionFormat::kQgc, MissionFormat::kWpl, MissionFormat::kDjiKmz,
                               MissionFormat::kKml, MissionFormat::kGeoJson}) {
    const auto files = ExportMission(plan, format, dir.path().string());
    const ImportedMission back = ImportMission(files[0]);
    EXPECT_NEAR(back.plan.home.norm(), 0, 1e-6);
    EXPECT_NEAR(back.plan.georeference.origin().ellipsoidal_height_m,
                plan.georeference.origin().ellipsoidal_height_m, 0.01);
    ExpectSamePlan(plan, back.plan, MissionFormatName(format) + "-own");
  }
}

TEST(MissionFormat, LitchiTakesTheGivenTakeOffPoint) {
  // Litchi stores no take-off point: the one the caller names is used, so
  // the legs from and back to it can be checked.
  TempDir dir;
  scenes::FlightPlan plan = TestPlan();
  plan.home = {40, -25, 0};
  const auto files = ExportMission(plan, MissionFormat::kLitchi, dir.path().string());
  ImportOptions options;
  options.georeference = plan.georeference;
  EXPECT_NEAR(ImportMission(files[0], options).plan.home.norm(), 0, 1e-6);
  options.takeoff_enu = plan.home;
  const ImportedMission back = ImportMission(files[0], options);
  EXPECT_NEAR((back.plan.home - plan.home).norm(), 0, 1e-3);
  ExpectSamePlan(plan, back.plan, "litchi-takeoff");
}

TEST(MissionFormat, LitchiSplitsLongMissionsIntoPartsFlownOneAfterTheOther) {
  TempDir dir;
  scenes::FlightPlan plan = TestPlan(0);
  for (int i = 0; i < 250; ++i) {
    scenes::Waypoint w;
    w.position = {30 + 2.0 * i, 10.0 * (i % 2), 40.0 + (i % 5)};  // 30 m east of home onwards
    w.capture = true;
    w.gimbal_pitch_rad = scenes::DegToRad(-90);
    plan.waypoints.push_back(w);
  }
  const auto files = ExportMission(plan, MissionFormat::kLitchi, dir.path().string());
  ASSERT_EQ(files.size(), 3u);  // 99 + 98 + 53 waypoints of the plan's 250
  ImportOptions options;
  options.georeference = plan.georeference;
  options.takeoff_enu = plan.home;
  int captures = 0;
  std::vector<Eigen::Vector3d> flown;
  for (size_t f = 0; f < files.size(); ++f) {
    const scenes::FlightPlan part = ImportMission(files[f], options).plan;
    ASSERT_LE(part.waypoints.size(), 99u) << files[f];
    if (f > 0) {
      // Starts where the last part ended, without taking that photo again.
      EXPECT_LT((part.waypoints.front().position - flown.back()).norm(), 0.05) << files[f];
      EXPECT_FALSE(part.waypoints.front().capture) << files[f];
    }
    for (size_t k = f > 0 ? 1 : 0; k < part.waypoints.size(); ++k)
      flown.push_back(part.waypoints[k].position);
    captures += part.CaptureCount();
  }
  // Joined, the parts are the plan: the same waypoints, no leg added.
  ASSERT_EQ(flown.size(), plan.waypoints.size());
  for (size_t k = 0; k < flown.size(); ++k)
    EXPECT_LT((flown[k] - plan.waypoints[k].position).norm(), 0.05) << k;
  EXPECT_EQ(captures, 250);
}

TEST(MissionFormat, RefusesWhatTheFormatCannotFly) {
  TempDir dir;
  scenes::FlightPlan plan = TestPlan(4);
  plan.waypoints[2].position = plan.waypoints[1].position + Eigen::Vector3d(0.2, 0, 0);
  EXPECT_NE(ErrorMessage([&] {
              ExportMission(plan, MissionFormat::kLitchi, dir.path().string());
            }).find("waypoints[2] is 0.20 m from the previous waypoint; Litchi needs at least 0.5"),
            std::string::npos);
  plan = TestPlan(4);
  plan.waypoints[3].position.z() = 1600;
  EXPECT_NE(ErrorMessage([&] {
              ExportMission(plan, MissionFormat::kDjiKmz, dir.path().string());
            }).find("waypoints[3] is 1600.0 m above take-off; DJI WPML accepts -200 to 1500 m"),
            std::string::npos);
  EXPECT_TRUE(fs::is_empty(dir.path()) || !fs::exists(dir.File("mission.csv")));
}

TEST(MissionFormat, BadInputNamesFileAndPlace) {
  TempDir dir;
  const scenes::FlightPlan plan = TestPlan(5);
  const std::string qgc = ExportMission(plan, MissionFormat::kQgc, dir.path().string())[0];
  const std::string text = ReadFile(qgc);
  WriteText(dir.File("truncated.plan"), text.substr(0, text.size() / 2));
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("truncated.plan"));
            }).find("truncated.plan: not valid JSON"),
            std::string::npos);
  WriteText(dir.File("params.plan"),
            std::regex_replace(text, std::regex("\"params\": \\[\\s*[-0-9.e]+,"), "\"params\": [",
                               std::regex_constants::format_first_only));
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("params.plan"));
            }).find("mission.items[0].params must be an array of exactly 7"),
            std::string::npos);

  WriteText(
      dir.File("cols.waypoints"),
      "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t45\t7\t300\t1\n1\t0\t3\t16\t0\t0\t0\t45\t7\t30\t1\n");
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("cols.waypoints"));
            }).find("cols.waypoints: line 3: 11 columns, expected 12"),
            std::string::npos);
  WriteText(
      dir.File("nan.waypoints"),
      "QGC WPL "
      "110\n0\t1\t0\t16\t0\t0\t0\t0\t45\t7\t300\t1\n1\t0\t3\t16\t0\t0\t0\t0\tabc\t7\t30\t1\n");
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("nan.waypoints"));
            }).find("nan.waypoints: line 3: column 9 \"abc\" is not a number"),
            std::string::npos);

  const std::string csv =
      ReadFile(ExportMission(plan, MissionFormat::kLitchi, dir.path().string())[0]);
  std::string bad_csv = csv;
  bad_csv.replace(bad_csv.find('\n') + 1, 2, "4x");
  WriteText(dir.File("bad.csv"), bad_csv);
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("bad.csv"));
            }).find("bad.csv: line 2: latitude \"4x"),
            std::string::npos);
  WriteText(dir.File("short.csv"), csv.substr(0, csv.find('\n', csv.find('\n') + 1) - 5) + "\n");
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("short.csv"));
            }).find("short.csv: line 2: 45 columns, the header has 46"),
            std::string::npos);

  WriteText(dir.File("empty.kmz"), "PK\x05\x06" + std::string(18, '\0'));  // an empty zip
  EXPECT_NE(
      ErrorMessage([&] { ImportMission(dir.File("empty.kmz")); }).find("no wpmz/waylines.wpml"),
      std::string::npos);
  WriteText(dir.File("junk.kmz"), "this is not a zip file at all");
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("junk.kmz"));
            }).find("junk.kmz: not a KMZ (zip) file"),
            std::string::npos);
  WriteText(dir.File("broken.kml"), "<kml><Document><Placemark>\n<Point>\n</kml>");
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("broken.kml"));
            }).find("broken.kml: line 2: not well-formed XML: <Point> is not closed"),
            std::string::npos);
  EXPECT_NE(ErrorMessage([&] {
              ImportMission(dir.File("missing.plan"));
            }).find("missing.plan: no such file"),
            std::string::npos);
}

TEST(MissionFormat, ReadsAnotherToolsMavlinkMission) {
  // As Mission Planner writes it: AMSL frame 0 waypoint, relative ones,
  // a loiter it does not model, DO_DIGICAM_CONTROL for the photo.
  TempDir dir;
  WriteText(dir.File("mp.waypoints"),
            "QGC WPL 110\r\n"
            "0\t1\t0\t16\t0\t0\t0\t0\t45.0500000\t7.6800000\t240.000000\t1\r\n"
            "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t30\t1\r\n"
            "2\t0\t3\t16\t0\t0\t0\t90\t45.0510000\t7.6800000\t30\t1\r\n"
            "3\t0\t0\t205\t-60\t0\t0\t0\t0\t0\t2\t1\r\n"
            "4\t0\t0\t203\t0\t0\t0\t0\t1\t0\t0\t1\r\n"
            "5\t0\t3\t17\t0\t0\t20\t0\t45.0520000\t7.6800000\t30\t1\r\n"
            "6\t0\t0\t16\t0\t0\t0\t0\t45.0520000\t7.6810000\t290\t1\r\n"
            "7\t0\t0\t20\t0\t0\t0\t0\t0\t0\t0\t1\r\n");
  const ImportedMission m = ImportMission(dir.File("mp.waypoints"));
  ASSERT_EQ(m.plan.waypoints.size(), 2u);
  EXPECT_TRUE(m.plan.waypoints[0].capture);
  EXPECT_NEAR(scenes::RadToDeg(m.plan.waypoints[0].gimbal_pitch_rad), -60, 1e-9);
  EXPECT_NEAR(scenes::RadToDeg(m.plan.waypoints[0].heading_rad), 90, 1e-9);
  EXPECT_NEAR(m.plan.waypoints[0].position.z(), 30, 0.01);
  EXPECT_NEAR(m.plan.waypoints[1].position.z(), 50, 0.02);  // 290 AMSL - 240 AMSL home
  EXPECT_EQ(m.notes.size(), 1u);                            // the loiter
}

// GDAL's KML and LIBKML drivers, which we did not write, open our files.
int OgrFeatureCount(const std::string& source) {
  int status = -1;
  const std::string out = Capture("ogrinfo -ro -al -so '" + source + "' 2>&1", &status);
  if (status != 0) {
    ADD_FAILURE() << "ogrinfo failed on " << source << ":\n" << out;
    return -1;
  }
  int total = 0;
  std::smatch match;
  std::string rest = out;
  while (std::regex_search(rest, match, std::regex("Feature Count: (\\d+)"))) {
    total += std::stoi(match[1]);
    rest = match.suffix();
  }
  return total;
}

TEST(MissionFormat, GdalOpensKmlAndKmzWithTheRightFeatureCounts) {
  if (std::system("command -v ogrinfo >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "ogrinfo (gdal-bin) is not installed; scripts/install_deps.sh installs it";
  }
  TempDir dir;
  const scenes::FlightPlan plan = TestPlan();
  const std::string kml = ExportMission(plan, MissionFormat::kKml, dir.path().string())[0];
  const std::string kmz = ExportMission(plan, MissionFormat::kDjiKmz, dir.path().string())[0];
  const int n = static_cast<int>(plan.waypoints.size());
  const int kml_count = OgrFeatureCount(kml);
  EXPECT_EQ(kml_count, n + 2);  // home, path, one point per waypoint
  const int kmz_count = OgrFeatureCount("/vsizip/" + kmz + "/wpmz/template.kml");
  EXPECT_EQ(kmz_count, n);
  // waylines.wpml is KML too; GDAL picks drivers by extension, so read it as .kml.
  if (std::system("command -v unzip >/dev/null 2>&1") == 0) {
    const std::string waylines = dir.File("waylines.kml");
    ASSERT_EQ(
        std::system(("unzip -p '" + kmz + "' wpmz/waylines.wpml > '" + waylines + "'").c_str()), 0);
    EXPECT_EQ(OgrFeatureCount(waylines), n);
  }
  const std::string layers = Capture("ogrinfo -ro -q '" + kml + "' 2>&1");
  EXPECT_NE(layers.find("photos"), std::string::npos) << layers;
  EXPECT_NE(layers.find("path"), std::string::npos) << layers;
  std::printf("[ ogrinfo ] KML %d features (expected %d), KMZ template.kml %d (expected %d)\n",
              kml_count, n + 2, kmz_count, n);
}

TEST(MissionFormat, QgcPlanPassesSchemaFromQgcLoaderRules) {
  const std::string python = "/usr/bin/python3";
  if (std::system((python + " -c 'import jsonschema' >/dev/null 2>&1").c_str()) != 0) {
    GTEST_SKIP() << "Debian's python3-jsonschema is not installed";
  }
  TempDir dir;
  const std::string schema = std::string(AEROSCAN_TEST_SOURCE_DIR) + "/qgc_plan.schema.json";
  const std::string plan = ExportMission(TestPlan(), MissionFormat::kQgc, dir.path().string())[0];
  const std::string check =
      python +
      " -c 'import jsonschema,json,sys; "
      "jsonschema.validate(json.load(open(sys.argv[2])), json.load(open(sys.argv[1]))); "
      "print(\"valid\")' '" +
      schema + "' ";
  int status = -1;
  const std::string out = Capture(check + "'" + plan + "' 2>&1", &status);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("valid"), std::string::npos) << out;
  // The schema has teeth: a six-parameter item and a missing geoFence fail.
  std::string text = ReadFile(plan);
  WriteText(dir.File("nofence.plan"),
            std::regex_replace(text, std::regex("\"geoFence\""), "\"geoFenceX\""));
  Capture(check + "'" + dir.File("nofence.plan") + "' 2>&1", &status);
  EXPECT_NE(status, 0);
  WriteText(dir.File("six.plan"),
            std::regex_replace(text, std::regex("\"params\": \\[\\s*[-0-9.e]+,"), "\"params\": [",
                               std::regex_constants::format_first_only));
  Capture(check + "'" + dir.File("six.plan") + "' 2>&1", &status);
  EXPECT_NE(status, 0);
}

TEST(MissionFormat, NamesAndDetection) {
  EXPECT_EQ(ParseMissionFormat("QGC"), MissionFormat::kQgc);
  EXPECT_NE(ErrorMessage([] {
              ParseMissionFormat("mavlink");
            }).find("use qgc, wpl, litchi, dji, kml or geojson"),
            std::string::npos);
  EXPECT_EQ(DetectMissionFormat("x.txt", "QGC WPL 110\n"), MissionFormat::kWpl);
  EXPECT_EQ(DetectMissionFormat("x.json", "{\"fileType\": \"Plan\"}"), MissionFormat::kQgc);
  EXPECT_EQ(DetectMissionFormat("x", "PK\x03\x04..."), MissionFormat::kDjiKmz);
  EXPECT_NE(ErrorMessage([] { DetectMissionFormat("x.bin", "hello"); }).find("x.bin: cannot tell"),
            std::string::npos);
}

}  // namespace
}  // namespace aeroscan::drone_io

namespace aeroscan::drone_io {
namespace {

TEST(MissionFormat, ReadsAGoogleEarthPathWithRelativeHeights) {
  aeroscan::testing::TempDir dir;
  aeroscan::testing::WriteText(
      dir.File("path.kml"),
      "<?xml version=\"1.0\"?><kml xmlns=\"http://www.opengis.net/kml/2.2\">"
      "<Document><Placemark><name>p</name><LineString>"
      "<altitudeMode>relativeToGround</altitudeMode><coordinates>\n"
      "7.68,45.05,30 7.68,45.051,30 7.681,45.051,40\n"
      "</coordinates></LineString></Placemark></Document></kml>\n");
  ImportOptions options;
  options.georeference = scenes::Georeference(scenes::GeodeticPoint{45.05, 7.68, 300});
  const ImportedMission m = ImportMission(dir.File("path.kml"), options);
  ASSERT_EQ(m.plan.waypoints.size(), 3u);
  EXPECT_NEAR(m.plan.waypoints[0].position.norm(), 30, 0.01);
  EXPECT_NEAR(m.plan.waypoints[2].position.z(), 40, 0.01);
  EXPECT_NEAR(scenes::RadToDeg(m.plan.waypoints[0].heading_rad), 0, 0.01);  // north
  EXPECT_NEAR(scenes::RadToDeg(m.plan.waypoints[1].heading_rad), 90, 0.5);  // east
  EXPECT_EQ(m.plan.CaptureCount(), 0);
  EXPECT_GE(m.notes.size(), 2u);
}

}  // namespace
}  // namespace aeroscan::drone_io
