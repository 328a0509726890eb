// Runs COLMAP's command line (never linked) for the sparse stages: feature
// extraction, matching, mapping, georegistration and triangulation with
// known poses. Every call has a timeout, its exit code checked and its log
// kept in the workspace; a failure throws ExternalToolError with the stage,
// the log path and the log's last lines.
//
// Headless CPU use needs --SiftExtraction.use_gpu 0 and
// --SiftMatching.use_gpu 0 (without them COLMAP looks for a display and
// aborts); the driver always passes them.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "scenes/camera.h"

namespace aeroscan::reconstruction {

// kListedPairs: image pairs chosen by the caller (from known poses), run
// through COLMAP's matches_importer.
enum class MatcherKind { kAuto, kExhaustive, kSequential, kSpatial, kListedPairs };

struct ColmapOptions {
  std::string executable = "colmap";
  int threads = 0;          // <= 0: all cores
  double timeout_s = 3600;  // per COLMAP call, > 0
  // Camera model COLMAP estimates (SIMPLE_RADIAL, RADIAL, PINHOLE, OPENCV).
  std::string camera_model = "PINHOLE";
  // Known intrinsics at the photos' resolution (from photo import or a
  // simulated flight): passed as ImageReader.camera_params to the photos of
  // its size; else COLMAP guesses from EXIF.
  std::optional<scenes::Camera> known_camera;
  // Intrinsics of single photos by file name, over known_camera: the other
  // cameras of a folder with several (photo import), at each photo's own
  // size as shown. Photos of one size and intrinsics share a COLMAP camera.
  std::map<std::string, scenes::Camera> photo_cameras;
  int max_image_size = 3200;  // SiftExtraction.max_image_size, pixels, >= 100
  // SiftExtraction.max_num_features, >= 100. CPU matching grows with its
  // square: on 60 photos of 1280 px, 4096 against 8192 took the sparse stage
  // from 570 s to 390 s and kept every photo registered (F 0.927 vs 0.921).
  int max_num_features = 4096;
  // SiftExtraction.first_octave, -1 or 0. COLMAP's -1 doubles each photo
  // before the pyramid, which finds the finest features; 0 starts at the
  // photo's own size, at about a quarter of the extraction time (60 photos
  // of 1280 px: 22 s against 73-90 s, the cameras 0.024 m RMS from the
  // truth against 0.022 m and F at 3 × GSD 0.928 either way). Unset: -1 for
  // photos under sift_doubling_below_px on their longer side, whose finest
  // features the doubling finds, else 0 (with max_num_features found at the
  // photo's own size anyway).
  std::optional<int> sift_first_octave;
  int sift_doubling_below_px = 1000;
  // kAuto: exhaustive up to exhaustive_max_images photos, else spatial when
  // the photos carry GPS, else sequential (flight order). The pipeline
  // matches listed pairs of overlapping views when poses are known, and
  // pairs of reference-position neighbours (spatial_max_neighbors each)
  // whenever there are more photos than that: CPU matching costs about a
  // second per pair at 8192 features, so all pairs of even 30 photos take
  // minutes.
  MatcherKind matcher = MatcherKind::kAuto;
  int exhaustive_max_images = 60;
  int sequential_overlap = 10;          // photos each one is matched with, >= 1
  double spatial_max_distance_m = 150;  // SpatialMatching.max_distance
  int spatial_max_neighbors = 15;
  // With known poses and kAuto, each photo is matched with this many of the
  // nearest photos that look the same way (optical axes within 75 degrees).
  int known_pose_neighbors = 12;
  // With kAuto, the putative matches of the chosen pairs come from
  // aeroscan's exact descriptor matcher (descriptor_matching.h) and COLMAP
  // only verifies them: on the 60-photo block set's 484 pairs at 4096
  // features, 15 s and 2.6 s of verification against 165 s for COLMAP's CPU
  // matcher. false: COLMAP's matcher.
  bool match_descriptors = true;
  // The mapper runs a global bundle adjustment each time the model has
  // grown by this factor in images or points (COLMAP's ba_global_images_ratio
  // and ba_global_points_ratio, 1.1 by default), > 1. On the 60-photo block
  // set, 1.4 took the mapper from 134 s (27 global adjustments) to 76 s (12)
  // with the cameras as close to the truth (0.022 m RMS either way): the
  // last adjustment runs on the whole model regardless. 2.0 with the
  // refinements below: see there.
  double global_ba_growth = 2.0;
  // How often a local and a global bundle adjustment run again after
  // dropping the observations they left far off (COLMAP's
  // ba_local_max_refinements and ba_global_max_refinements, 2 and 5 by
  // default), >= 1. With 2.0 above, 1 and 2 took the mapper on 168 oblique
  // photos of 800 px from 356 s to 186 s and on the 60-photo block set from
  // 76 s to 67 s, the cameras as close to the truth (0.013 and 0.016 m RMS
  // east-north, aligned to the GPS, before and after).
  int local_ba_refinements = 1;
  int global_ba_refinements = 2;
  // The mapper refines focal length and principal point only when asked;
  // with known intrinsics they stay fixed.
  bool refine_intrinsics = false;

  void Check() const;
};

struct ColmapCall {
  std::string stage;    // "feature_extractor", ...
  std::string command;  // as run
  int exit_code = 0;
  double seconds = 0;
  std::string log_path;
};

class ColmapDriver {
 public:
  // Creates `workspace` and its logs/ folder. Throws BadInputError for bad
  // options, ExternalToolError when the executable cannot run.
  ColmapDriver(const ColmapOptions& options, const std::string& workspace);

  // database.db from the photos in image_dir (every file there is read, so
  // the folder must hold only photos), as one camera with known_camera's
  // intrinsics when set.
  void ExtractFeatures(const std::string& image_dir, const std::string& database);
  // Adds the photos `names` of image_dir to database.db as one more camera,
  // with `camera`'s intrinsics when known; `longer_side_px` (their size)
  // decides SIFT's first octave when the options leave it open.
  void ExtractFeatures(const std::string& image_dir, const std::string& database,
                       const std::vector<std::string>& names,
                       const std::optional<scenes::Camera>& camera, int longer_side_px);
  // Matching chosen by set size and GPS (see MatcherKind); returns the kind used.
  MatcherKind Match(const std::string& database, int image_count, bool have_gps);
  // Matches only the listed pairs of image names.
  void MatchPairs(const std::string& database,
                  const std::vector<std::pair<std::string, std::string>>& pairs);
  // Incremental mapping into output_dir/0, 1, ...; returns the folder of the
  // model with the most registered images.
  std::string Map(const std::string& database, const std::string& image_dir,
                  const std::string& output_dir);
  // Similarity transform of a model onto reference camera centres
  // ("NAME X Y Z" per line, local ENU metres) with COLMAP's model_aligner.
  void AlignToReference(const std::string& model_dir, const std::string& reference_path,
                        const std::string& output_dir, double max_error_m);
  // Triangulates matched features with poses held fixed: writes a text model
  // of the known cameras under the database's image and camera ids, then
  // runs point_triangulator into output_dir.
  void TriangulateKnownPoses(const std::string& database, const std::string& image_dir,
                             const std::string& known_model_dir, const std::string& output_dir);

  const std::vector<ColmapCall>& calls() const { return calls_; }
  // SIFT's first octave in the last extraction (-1: photos doubled first).
  int first_octave() const { return first_octave_; }
  const std::string& workspace() const { return workspace_; }

 private:
  void Run(const std::string& stage, const std::vector<std::string>& args);
  // SIFT's first octave for photos of this longer side (the option, or -1
  // below sift_doubling_below_px, else 0).
  int FirstOctave(int longer_side_px) const;
  void RunFeatureExtractor(const std::string& image_dir, const std::string& database,
                           const std::string& image_list,
                           const std::optional<scenes::Camera>& camera);

  ColmapOptions options_;
  std::string workspace_;
  std::vector<ColmapCall> calls_;
  int first_octave_ = -1;
};

// image name → image_id as COLMAP stored them in a database.
std::map<std::string, int> ReadDatabaseImageIds(const std::string& database);

const char* MatcherName(MatcherKind kind);

}  // namespace aeroscan::reconstruction
