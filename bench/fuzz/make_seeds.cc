// Writes one valid mission of each format into argv[1]/<format>/ as the
// fuzzers' seed corpus, from a plan with every field set.
#include <cmath>
#include <cstdio>
#include <string>

#include "drone_io/mission_format.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  using namespace aeroscan;
  scenes::FlightPlan plan;
  plan.camera = scenes::CameraPreset("p4pro");
  for (int i = 0; i < 6; ++i) {
    scenes::Waypoint w;
    w.position = {12.0 * i, 7.0 * std::sin(i), 20.0 + 3 * i};
    w.heading_rad = scenes::DegToRad(61.0 * i);
    w.gimbal_pitch_rad = scenes::DegToRad(-15.0 * i);
    w.speed_mps = i == 2 ? 3 : 0;
    w.capture = i != 4;
    plan.waypoints.push_back(w);
  }
  for (drone_io::MissionFormat f : drone_io::AllMissionFormats()) {
    drone_io::ExportMission(plan, f, std::string(argv[1]) + "/" + drone_io::MissionFormatName(f));
  }
  return 0;
}
