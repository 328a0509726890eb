// Georegistration when the photos' GPS altitudes cannot be trusted (below
// sea level, a height above take-off written as the altitude, or altitudes
// that jump between photos) but their horizontal positions can: the model
// says where up is, the GPS places it east and north, and heights are
// measured from the site's ground rather than from the GPS.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>

#include "reconstruction/sparse_model.h"

namespace aeroscan::reconstruction {

struct LevelledAlignment {
  int matched = 0;              // photos with a reference position
  double horizontal_rms_m = 0;  // of their centres from it, east and north
  std::string up_from;          // what told up: the cameras' plane, or their mean view
};

// Up in the model: the normal of the camera centres' plane when they lie
// near one (a grid or a ring at one height), else the opposite of their
// mean viewing direction (an orbit looks in from all sides, down); pointing
// from the sparse points toward the cameras either way. Then the one
// similarity about that axis that takes the centres onto the references'
// east and north, and the ground (the densest 0.2 m layer of the lower
// half of the points) to height 0. Throws Error with fewer than 3 matched photos.
LevelledAlignment AlignHorizontally(SparseModel& model,
                                    const std::map<std::string, Eigen::Vector3d>& references);

// The centres' distance from the references split into east-north and up,
// metres RMS; -1 without matches.
struct ResidualSplit {
  int matched = 0;
  double horizontal_rms_m = -1, vertical_rms_m = -1;
};
ResidualSplit SplitResiduals(const SparseModel& model,
                             const std::map<std::string, Eigen::Vector3d>& references);

}  // namespace aeroscan::reconstruction
