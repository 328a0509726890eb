// Ground control points: surveyed marks, each picked in some photos, that
// georegister a model made from photos without GPS (or with GPS too poor
// to trust). The file is the gcp_list.txt that OpenDroneMap reads and
// WebODM's GCP editor and survey software write:
//   first line   the marks' CRS: EPSG:N, "WGS84 UTM 32N", or a PROJ
//                string "+proj=utm +zone=32 [+south] +datum=WGS84 ..."
//   then         X Y Z PIXEL_X PIXEL_Y PHOTO [NAME]
// one line per observation of a mark in a photo (pixels in the photo as
// the user has it, origin at its top-left corner); the lines of one mark
// share its NAME, or its X Y Z when names are left out. Z is a height as
// --heights says (WGS84 ellipsoidal, or EGM96). Lines starting with # are
// comments.
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "reconstruction/sparse_model.h"
#include "scenes/georeference.h"

namespace aeroscan::reconstruction {

struct GroundMark {
  std::string name;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // in the file's CRS, then the ENU frame
  std::vector<std::pair<std::string, Eigen::Vector2d>> observations;  // photo, pixel
};

struct GroundControl {
  std::string crs;  // "EPSG:N"
  std::vector<GroundMark> marks;
};

// Throws BadInputError naming the file and line: an unknown CRS, a line
// that is not X Y Z PIXEL_X PIXEL_Y PHOTO [NAME], fewer than 3 marks.
GroundControl ReadGroundControl(const std::string& path);

struct GroundControlFit {
  int marks = 0;                    // triangulated from two or more registered photos and used
  double rms_m = 0;                 // of the used marks from their surveyed positions
  double largest_m = 0;             // the worst of them
  std::string worst_mark;           // its name
  std::vector<std::string> unused;  // marks seen in fewer than two registered photos
};

// Moves `model` by the similarity that takes each mark, triangulated from
// its observations (a photo's pixels scaled by its `photo_scale`, 1 when
// it has none, to the model's photos),
// to its position in the model's ENU frame. Throws Error when fewer than 3
// marks triangulate, and BadInputError when the fit leaves a mark farther
// than `max_error_m` from its position (a mark picked in the wrong place or
// the wrong photo), naming it.
GroundControlFit AlignToGroundControl(SparseModel& model, const std::vector<GroundMark>& marks,
                                      const std::map<std::string, double>& photo_scale,
                                      double max_error_m);

}  // namespace aeroscan::reconstruction
