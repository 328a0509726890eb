// The whole reconstruction from a folder of photos: COLMAP for poses (or
// triangulation with known poses), SGM multi-view stereo, fusion, meshing.
// Each stage writes its files into the output folder before the next one
// starts, so a failure keeps what finished and says which stage stopped:
//   OUT/images/          links to the photos (COLMAP reads every file there);
//                        upright copies of photos an EXIF orientation turns,
//                        downscaled copies with max_image_size
//   OUT/sparse/          COLMAP model in ENU metres (known poses or aligned)
//   OUT/dense/stereo/{depth_maps,normal_maps}/NAME.geometric.bin
//   OUT/fused.ply        point cloud with normals and colours
//   OUT/mesh.ply         surface mesh
//   OUT/free_space.bt    free/occupied/unknown space (OctoMap), on request
//                        (and the mesh's own error per vertex, on request)
//   OUT/summary.json     per-stage timings and counts
//   OUT/records/         what each finished stage read and wrote (--resume)
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "base/progress.h"
#include "reconstruction/colmap_driver.h"
#include "reconstruction/free_space_mapping.h"
#include "reconstruction/fusion.h"
#include "reconstruction/georeferenced_outputs.h"
#include "reconstruction/ground_control.h"
#include "reconstruction/mesh_error.h"
#include "reconstruction/meshing.h"
#include "reconstruction/mvs.h"
#include "reconstruction/position_prior_ba.h"
#include "reconstruction/sparse_model.h"
#include "reconstruction/texturing.h"
#include "scenes/mesh.h"

namespace aeroscan::reconstruction {

struct ReconstructOptions {
  ColmapOptions colmap;
  // COLMAP text or binary model of the true/known poses (simulated flight,
  // RTK survey): features are triangulated with those poses held fixed.
  std::string known_poses_dir;
  // Reference camera centres ("NAME E N U" per line, ENU metres) that a
  // model from the mapper is aligned to; empty = no georegistration.
  std::string reference_positions;
  double alignment_max_error_m = 5.0;
  // The photos' GPS altitudes are wrong (`altitude_problem` says how): the
  // mapper's model is georegistered to the reference positions east and
  // north only, levelled by its own cameras, heights from its ground
  // (levelled_alignment.h). Position priors are not used then.
  bool horizontal_georegistration = false;
  std::string altitude_problem;
  // Otherwise altitudes the aligned model disagrees with far more than with
  // the positions (vertical RMS above 1 m and 3 times the horizontal) are
  // found wrong the same way; this keeps them (a site truly so).
  bool trust_altitudes = false;
  // Ground control marks in the ENU frame (ground_control.h): a model from
  // the mapper is georegistered to them instead of to reference positions.
  std::vector<GroundMark> ground_control;
  // Accuracy (E, N, U standard deviations, metres) of the reference
  // positions. When set, the aligned model is bundle-adjusted with them as
  // position priors (RTK-grade positions); unset, it is only aligned.
  std::optional<Eigen::Vector3d> position_sigma_m;
  PositionPriorBaOptions position_prior_ba;
  // Photos larger than this (longer side, pixels) are downscaled into
  // OUT/images first; 0 keeps them. The coarse mesh for planning uses this.
  int max_image_size = 0;
  // A mesh of the scene in the model's frame (the coarse mesh of a first
  // flight) whose surface slopes become SGM-P priors; empty = none.
  std::string prior_mesh;
  MvsOptions mvs;
  FusionOptions fusion;
  MeshingOptions meshing;
  // Also write OUT/free_space.bt, the free space the photos' depths saw
  // (free_space_mapping.h); `coarse` turns it on for the planner.
  bool free_space_map = false;
  FreeSpaceOptions free_space;
  // Also estimate the mesh's own error per vertex from the fused points
  // (mesh_error.h), written into OUT/mesh.ply as property error_m; `coarse`
  // turns it on, and the planner pads its margin by it.
  bool mesh_error = false;
  MeshErrorOptions mesh_error_options;
  // The ENU frame's tie to WGS84 (the photos' GPS, or the plan's frame).
  // When set, fusion also writes OUT/fused.las in `crs` and OUT/model.json
  // (georeferenced_outputs.h).
  std::optional<scenes::Georeference> georeference;
  std::string crs = "auto";  // "auto": the site's UTM zone; or "EPSG:N"
  // Heights of the georeferenced outputs: "ellipsoidal" (WGS84) or "egm96".
  std::string heights = "ellipsoidal";
  // Also write OUT/textured/model.obj and model.glb (texturing.h); `coarse`
  // turns it off.
  bool texture = true;
  TexturingOptions texturing;
  // And OUT/textured/preview.glb for viewers that download it (the demo
  // report's): the mesh simplified to at most this many faces, textured
  // again from the same photos (long faces split again), its atlas shrunk
  // to preview_atlas_pixels and stored as JPEG. 0: no preview.
  long preview_faces = 60000;
  long preview_atlas_pixels = 4'000'000;
  // Keep the stages an earlier run into the same folder finished, as long
  // as what they read is unchanged (OUT/records, internal/resume.h); redo
  // the rest. Refused on a folder made from other photos.
  bool resume = false;
  // Redo this stage and the ones after it, keeping the earlier ones as
  // `resume` does ("photos", "sparse", ..., "texture"; "" = none).
  std::string from_stage;

  void Check() const;
};

struct StageSummary {
  std::string name;
  double seconds = 0;
  std::string details;   // counts, one line
  bool resumed = false;  // finished by an earlier run and kept (its seconds are that run's)
};

struct SkippedPhoto {
  std::string name, reason;
};

// Photos COLMAP gives one camera: one size and one set of intrinsics (the
// photos of one make, model and lens, at one size as shown).
struct CameraGroup {
  std::string label;          // "DJI FC6310 5472x3648", or the size alone
  int width = 0, height = 0;  // as staged into OUT/images, pixels
  double scale = 1;           // staged / original size
  std::vector<std::string> photos;
};

struct ReconstructionSummary {
  int photos = 0;                            // that decode, and are reconstructed
  std::vector<SkippedPhoto> skipped_photos;  // that do not decode
  double downscale = 1;                      // of cameras[0]'s photos staged into OUT/images
  std::vector<CameraGroup> cameras;          // most photos first
  int turned_photos = 0;                     // staged upright by their EXIF orientation
  int registered = 0;
  long sparse_points = 0;
  // Camera centres against the reference positions after georegistration
  // (and position-prior adjustment, when it ran), metres RMS; -1 when there
  // was none.
  double reference_rms_m = -1;
  // The same after the similarity alignment alone, before position priors.
  double aligned_rms_m = -1;
  // With ground control: the used marks' distance from their surveyed
  // positions after the fit, metres RMS (-1 without), and how many.
  double ground_control_rms_m = -1;
  int ground_control_marks = 0;
  // Why the GPS altitudes were not used, when they were not (reference_rms_m
  // is then east and north only, and heights are from the model's ground).
  std::string altitude_problem;
  std::optional<Eigen::Vector3d> position_sigma_m;  // the priors' accuracy, when they were used
  int depth_maps = 0;
  long fused_points = 0;
  long mesh_faces = 0;
  std::optional<FreeSpaceSummary> free_space;         // when the map was built
  std::optional<MeshErrorSummary> mesh_error;         // when it was estimated
  std::optional<GeoreferencedSummary> georeferenced;  // when a georeference was given
  std::optional<TexturingSummary> texturing;          // when the mesh was textured
  std::optional<OrthophotoSummary> orthophoto;        // textured and georeferenced
  std::string textured_obj_path, textured_glb_path, textured_preview_path;
  std::vector<StageSummary> stages;
  std::string sparse_dir, fused_path, mesh_path, free_space_path;
};

// The photos (JPEG, PNG, TIFF) in a folder, sorted by name; other files are
// not photos. Throws BadInputError when the folder does not exist.
std::vector<std::string> ListPhotos(const std::string& photos_dir);

// A prior mesh in another frame would steer SGM with the slopes of
// elsewhere: throws BadInputError naming `path` when fewer than half the
// model's sparse points lie within the mesh's bounds (padded by 5 % of
// their diagonal).
void CheckPriorMeshFrame(const scenes::Mesh& mesh, const SparseModel& model,
                         const std::string& path);

// For --resume and --from, before anything is written to `output_dir`:
// throws BadInputError when the folder holds a reconstruction of other
// photos, or `from_stage` is no stage.
void CheckResume(const std::string& photos_dir, const std::string& output_dir,
                 const ReconstructOptions& options);

// Photos that do not decode are skipped, each named in the summary. Throws
// BadInputError (fewer than 3 photos that decode, photos of two sizes, bad
// options) or ExternalToolError (COLMAP), naming the stage; the summary of
// finished stages is in OUT/summary.json either way.
// `stage_done` hears of each stage as it finishes (or is kept).
using StageCallback = std::function<void(const StageSummary&)>;
ReconstructionSummary Reconstruct(const std::string& photos_dir, const std::string& output_dir,
                                  const ReconstructOptions& options,
                                  const ProgressCallback& progress = {},
                                  const StageCallback& stage_done = {});

}  // namespace aeroscan::reconstruction
