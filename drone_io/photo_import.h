// A folder of drone photos -> pose priors and an intrinsics guess.
//
// Per photo: EXIF GPS (latitude, longitude, GPSAltitude with GPSAltitudeRef:
// above or below sea level), DJI XMP (RelativeAltitude above take-off,
// AbsoluteAltitude AMSL, gimbal and flight yaw/pitch, calibrated focal
// length and optical centre), make/model, focal length and its 35 mm
// equivalent. AMSL becomes ellipsoidal through EGM96 (drone_io/geoid.h),
// then local ENU through the georeference.
//
// Nothing is dropped or trusted silently: a photo without GPS, with an
// altitude outside the plausible range, or whose AMSL and relative altitudes
// disagree with the rest of the flight is kept in the list, marked unusable,
// with the reason. Other files in the folder are listed as skipped.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "drone_io/photo_metadata.h"
#include "scenes/camera.h"
#include "scenes/georeference.h"

namespace aeroscan::drone_io {

struct PhotoImportOptions {
  // The frame to express positions in (e.g. the scene's or the plan's).
  // Without it the origin is the take-off point: under the first usable
  // photo, at the flight's take-off height (AbsoluteAltitude −
  // RelativeAltitude, median over the photos), else at the lowest photo.
  std::optional<scenes::Georeference> georeference;
  // Plausible AMSL altitudes of a photo, metres (Dead Sea shore to 9 km).
  double min_altitude_amsl_m = -450;
  double max_altitude_amsl_m = 9000;
  // Plausible height above take-off (DJI RelativeAltitude), metres.
  double min_relative_altitude_m = -200;
  double max_relative_altitude_m = 1500;
  // A photo whose take-off height (AMSL − relative) differs from the
  // flight's median by more than this is flagged, metres.
  double max_takeoff_disagreement_m = 20;
  // EXIF GPSAltitude and XMP AbsoluteAltitude further apart than this give
  // a warning (GPSAltitude is used), metres.
  double max_altitude_source_disagreement_m = 5;
  // Take the altitudes as they are even when they look wrong as a set (see
  // PhotoSet::altitude_problem): for flights truly below sea level.
  bool trust_altitudes = false;

  void Check() const;
};

struct ImportedPhoto {
  std::string name;  // file name inside the folder
  std::string path;
  bool usable = false;
  std::string reason;                 // why not usable; empty when usable
  std::vector<std::string> warnings;  // usable, but worth reading
  PhotoMetadata metadata;
  scenes::GeodeticPoint geodetic;  // ellipsoidal height; valid when usable
  double altitude_amsl_m = 0;
  std::string altitude_source;                         // "EXIF GPSAltitude (AMSL)", ...
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // ENU, metres
  bool has_attitude = false;
  double heading_deg = 0;  // [0, 360) clockwise from north (gimbal yaw)
  double pitch_deg = 0;    // gimbal pitch, 0 horizontal, -90 down
};

struct PhotoCamera {
  std::string label;  // "DJI FC6310 5472x3648", or the size alone
  scenes::Camera camera;
  std::string source;  // where the intrinsics came from
  std::vector<std::string> photos;
};

struct SkippedFile {
  std::string name;
  std::string reason;
};

struct PhotoSet {
  scenes::Georeference georeference;
  std::string origin_source;          // how the origin was chosen
  std::vector<ImportedPhoto> photos;  // sorted by name
  std::vector<SkippedFile> skipped;
  // Intrinsics of the most common camera (DJI DewarpData, else a pinhole
  // guess), and their source: cameras[0]'s.
  scenes::Camera camera;
  std::string camera_source;
  // Every camera in the folder, most photos first: one per make, model,
  // focal length, size as shown and EXIF orientation (the intrinsics turn
  // with the photo), each with its photos' names. A camera without an EXIF
  // image size has width 0.
  std::vector<PhotoCamera> cameras;
  // Position accuracy (E, N, U standard deviations, metres) when every
  // usable photo has a fixed RTK solution (DJI RtkFlag 50 with RtkStd*):
  // the largest of each axis. Nullopt otherwise.
  std::optional<Eigen::Vector3d> rtk_sigma_m;
  // Why the photos' altitudes, taken together, cannot be right (below sea
  // level; jumping between consecutive photos by far more than the drone
  // flew); empty when they look right. The positions still hold east and
  // north; the origin's height is then 0 m, ellipsoidal.
  std::string altitude_problem;
  // How the altitudes were read when not as EXIF says (a height above
  // take-off written as GPSAltitude, corrected from the XMP); empty else.
  std::string altitude_note;
  int UsableCount() const;
};

// Reads every JPEG/TIFF/PNG/DNG in `folder` (not recursive); files that are
// no image or cannot be read are listed in `skipped` with the reason.
// Throws BadInputError naming the folder when no readable image is left.
PhotoSet ImportPhotos(const std::string& folder, const PhotoImportOptions& options = {});

// photos.json: georeference, camera guess, and every photo with its
// position, attitude, altitude source and, when unusable, the reason.
std::string PhotoSetToJson(const PhotoSet& set);
void WritePhotoSet(const PhotoSet& set, const std::string& path);
// COLMAP model_aligner --ref_images_path: "NAME X Y Z" (ENU metres), usable
// photos only (use --ref_is_gps 0 --alignment_type custom).
void WriteColmapReferencePositions(const PhotoSet& set, const std::string& path);
// COLMAP cameras.txt with the intrinsics as one camera (PINHOLE, or OPENCV /
// FULL_OPENCV for a lens calibration).
void WriteColmapCamera(const PhotoSet& set, const std::string& path);
// The feature_extractor options that impose the intrinsics, one per line.
std::string FeatureExtractorArguments(const PhotoSet& set);

}  // namespace aeroscan::drone_io
