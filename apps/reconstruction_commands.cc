// aeroscan reconstruct | coarse | fuse | mesh | evaluate: photos to a
// model, dense maps to a point cloud, a cloud to a mesh, and either against
// the ground-truth surface.
#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "apps/cli_common.h"
#include "apps/model_pictures.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/photo_import.h"
#include "reconstruction/calibrated_cameras.h"
#include "reconstruction/dense_maps.h"
#include "reconstruction/evaluation.h"
#include "reconstruction/fusion.h"
#include "reconstruction/meshing.h"
#include "reconstruction/pipeline.h"
#include "reconstruction/sparse_model.h"
#include "reconstruction/texturing.h"
#include "reconstruction/view_selection.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "scenes/projected_crs.h"
#include "scenes/synthetic_scene.h"
#include "stereo/forest.h"

namespace aeroscan::apps {
namespace {

struct EvaluateArgs {
  std::string truth;
  unsigned seed = 1;
  std::string model;
  std::string taus = "0.02,0.05,0.1,0.2";
  std::string views;  // COLMAP text model folder of the photos
  double spacing_m = 0;
  std::string output;
  std::string error_ply;
  std::string completeness_ply;
  int threads = 0;
};

void RunEvaluate(const EvaluateArgs& args) {
  reconstruction::EvaluationOptions options;
  options.taus_m = ParseNumberList(args.taus, 0, "--tau");
  options.sample_spacing_m = args.spacing_m;
  options.threads = args.threads;
  options.Check();
  const scenes::Mesh truth = scenes::LoadOrGenerateScene(args.truth, args.seed).mesh;
  const scenes::Mesh model = scenes::ReadPointCloud(args.model);
  std::vector<reconstruction::EvaluationView> views;
  if (!args.views.empty()) views = reconstruction::EvaluationViewsFromModel(args.views);
  const reconstruction::EvaluationResult result =
      reconstruction::Evaluate(truth, model, views, options);
  nlohmann::json scores = nlohmann::json::array();
  for (const auto& s : result.scores) {
    scores.push_back({{"tau_m", s.tau_m},
                      {"precision", s.precision},
                      {"recall", s.recall},
                      {"f_score", s.f_score}});
  }
  const nlohmann::json report = {{"schema", "aeroscan.evaluation"},
                                 {"version", 1},
                                 {"truth", args.truth},
                                 {"model", args.model},
                                 {"model_kind", model.triangles.empty() ? "points" : "mesh"},
                                 {"scores", scores},
                                 {"model_points", result.model_points},
                                 {"truth_samples", result.truth_samples},
                                 {"truth_samples_seen", result.truth_samples_seen},
                                 {"views", views.size()},
                                 {"sample_spacing_m", result.sample_spacing_m},
                                 {"accuracy_median_m", result.accuracy_median_m},
                                 {"accuracy_p90_m", result.accuracy_p90_m},
                                 {"completeness_median_m", result.completeness_median_m},
                                 {"completeness_p90_m", result.completeness_p90_m}};
  WriteFileAtomically(args.output, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  if (!args.error_ply.empty()) {
    scenes::WriteMesh(reconstruction::ErrorColoredPoints(result, options.taus_m.back()),
                      args.error_ply);
  }
  if (!args.completeness_ply.empty()) {
    scenes::WriteMesh(reconstruction::CompletenessColoredPoints(result, options.taus_m.back()),
                      args.completeness_ply);
  }
  std::printf("%ld model points, %ld of %ld true-surface samples seen (spacing %.3f m)\n",
              result.model_points, result.truth_samples_seen, result.truth_samples,
              result.sample_spacing_m);
  for (const auto& s : result.scores) {
    std::printf("  tau %.3f m: precision %.4f  recall %.4f  F %.4f\n", s.tau_m, s.precision,
                s.recall, s.f_score);
  }
  std::printf("  accuracy median %.4f m, completeness median %.4f m\n  %s\n",
              result.accuracy_median_m, result.completeness_median_m, args.output.c_str());
}

struct FuseArgs {
  std::string sparse;
  reconstruction::DenseMapPaths paths;
  reconstruction::FusionOptions options;
  std::string output;
};

void RunFuse(const FuseArgs& args) {
  args.options.Check();
  const reconstruction::SparseModel model = reconstruction::ReadSparseModel(args.sparse);
  std::vector<std::string> missing;
  std::vector<std::string> names;
  const auto views = reconstruction::LoadDepthViews(model, args.paths, &names, &missing);
  if (views.empty()) {
    throw BadInputError("no depth maps for the images of " + args.sparse + " in " +
                        args.paths.depth_dir + " (looked for NAME" + args.paths.depth_suffix + ")");
  }
  std::vector<std::vector<int>> neighbours;
  if (args.options.max_neighbours > 0)
    neighbours = reconstruction::CovisibleViews(
        model, names, args.options.neighbour_min_shared_points, args.options.max_neighbours);
  reconstruction::FusionSummary summary;
  const scenes::Mesh cloud =
      reconstruction::FuseDepthMaps(views, neighbours, args.options, &summary);
  scenes::WriteMesh(cloud, args.output);
  std::printf(
      "fused %zu depth maps (%zu images without one): %ld of %ld pixels became points in %.1f s\n  "
      "%s\n",
      views.size(), missing.size(), summary.points, summary.candidate_pixels, summary.seconds,
      args.output.c_str());
}

struct MeshArgs {
  std::string cloud;
  std::string method = "advancing-front";
  reconstruction::MeshingOptions options;
  std::string output;
};

void RunMesh(MeshArgs args) {
  if (args.method == "advancing-front") {
    args.options.method = reconstruction::MeshingMethod::kAdvancingFront;
  } else if (args.method == "poisson") {
    args.options.method = reconstruction::MeshingMethod::kPoisson;
  } else {
    throw BadInputError("--method " + args.method + ": use advancing-front or poisson");
  }
  const scenes::Mesh cloud = scenes::ReadPointCloud(args.cloud);
  reconstruction::MeshingSummary summary;
  const scenes::Mesh mesh = reconstruction::MeshPointCloud(cloud, args.options, &summary);
  scenes::WriteMesh(mesh, args.output);
  std::printf(
      "meshed %ld of %ld points (spacing %.3f m): %ld faces (%ld removed) in %.1f s\n  %s\n",
      summary.meshed_points, summary.input_points, summary.average_spacing_m, summary.faces,
      summary.removed_faces, summary.seconds, args.output.c_str());
}

struct ReconstructArgs {
  std::string photos;
  std::string output;
  reconstruction::ReconstructOptions options;
  std::string mesh_method = "advancing-front";
  std::string frame;          // plan.json whose georeference the model is expressed in
  std::string camera_params;  // "fx,fy,cx,cy" for photos without EXIF
  std::string camera_model = "auto";
  std::string position_accuracy = "auto";  // "auto", "off" or "H,V" metres
  std::string slants = "none";             // multi-view stereo's slant hypotheses
  std::string stereo_fusion = "sum";
  std::string forest = stereo::DefaultForestPath();
  std::string gcp;  // gcp_list.txt
  bool trust_altitudes = false;
  bool coarse = false;
};

// --gcp: the marks in the model's ENU frame (--frame's, else one at the
// marks' centroid), the outputs in the marks' CRS unless --crs names one.
void UseGroundControl(const std::string& path, const std::string& photos_dir,
                      std::optional<scenes::Georeference>* frame,
                      reconstruction::ReconstructOptions* options) {
  reconstruction::GroundControl control = reconstruction::ReadGroundControl(path);
  std::set<std::string> names;
  for (const std::string& p : reconstruction::ListPhotos(photos_dir))
    names.insert(std::filesystem::path(p).filename().string());
  for (const auto& mark : control.marks)
    for (const auto& [photo, pixel] : mark.observations)
      if (!names.count(photo))
        throw BadInputError("--gcp " + path + ": mark " + mark.name + " is picked in " + photo +
                            ", which is not a photo in " + photos_dir);
  const scenes::Heights heights = scenes::ParseHeights(options->heights);
  scenes::GeodeticPoint site;  // the CRS's own; the site does not choose it
  const scenes::ProjectedCrs crs(control.crs, site, heights);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& mark : control.marks) centroid += mark.position / control.marks.size();
  if (!*frame) *frame = scenes::Georeference(crs.ToGeodetic(centroid));
  for (auto& mark : control.marks) mark.position = (*frame)->ToEnu(crs.ToGeodetic(mark.position));
  options->ground_control = std::move(control.marks);
  options->georeference = *frame;
  if (options->crs == "auto") options->crs = control.crs;
  std::printf("ground control: %zu marks in %s from %s\n", options->ground_control.size(),
              control.crs.c_str(), path.c_str());
}

// The size of a folder's first photo (by name), which a set's one camera has.
cv::Size FirstPhotoSize(const std::string& photos_dir) {
  const std::vector<std::string> photos = reconstruction::ListPhotos(photos_dir);
  if (photos.empty())
    throw BadInputError(photos_dir +
                        " holds no photos (JPEG, PNG or TIFF) to take the image size from");
  const cv::Mat first = cv::imread(photos.front(), cv::IMREAD_UNCHANGED);
  if (first.empty()) throw BadInputError("cannot read photo " + photos.front());
  return first.size();
}

// The shared PINHOLE camera of photos whose files say nothing of it, at the
// size of the folder's first photo.
scenes::Camera CameraFromParams(const std::string& params, const std::string& photos_dir) {
  const std::vector<double> v = ParseNumberList(params, 4, "--camera-params");
  const cv::Size first = FirstPhotoSize(photos_dir);
  scenes::Camera camera;
  camera.width = first.width;
  camera.height = first.height;
  camera.fx = v[0];
  camera.fy = v[1];
  camera.cx = v[2];
  camera.cy = v[3];
  camera.Check("--camera-params at " + std::to_string(first.width) + "x" +
               std::to_string(first.height));
  return camera;
}

void RunReconstruct(ReconstructArgs args) {
  if (args.mesh_method == "poisson") {
    args.options.meshing.method = reconstruction::MeshingMethod::kPoisson;
  } else if (args.mesh_method != "advancing-front") {
    throw BadInputError("--mesh-method " + args.mesh_method + ": use advancing-front or poisson");
  }
  if (!args.camera_params.empty()) {
    if (!args.options.known_poses_dir.empty())
      throw BadInputError(
          "--camera-params and --known-poses: the known model has its own camera; give one");
    args.options.colmap.known_camera = CameraFromParams(args.camera_params, args.photos);
  }
  const bool camera_given = args.options.colmap.known_camera.has_value();
  args.options.mvs.sgm.slant_hypotheses = ParseSlants(args.slants, "--slants");
  SetStereoFusion(args.stereo_fusion, args.forest, "--stereo-fusion", &args.options.mvs.sgm);
  if (args.position_accuracy != "auto" && args.position_accuracy != "off") {
    const std::vector<double> v = ParseNumberList(args.position_accuracy, 2, "--position-accuracy");
    if (!(v[0] > 0) || !(v[1] > 0))
      throw BadInputError("--position-accuracy " + args.position_accuracy +
                          ": both standard deviations must be > 0 m");
    args.options.position_sigma_m = Eigen::Vector3d(v[0], v[0], v[1]);
  }
  reconstruction::CheckResume(args.photos, args.output, args.options);
  std::optional<scenes::Georeference> frame;
  if (!args.frame.empty()) {
    frame = scenes::ReadFlightPlan(args.frame).georeference;
    args.options.georeference = frame;  // fused.las: the model is in this frame
  }
  args.options.trust_altitudes = args.trust_altitudes;
  if (!args.gcp.empty()) {
    if (!args.options.known_poses_dir.empty() || !args.options.reference_positions.empty())
      throw BadInputError(
          "--gcp georegisters the mapper's model: leave out --known-poses and "
          "--reference");
    UseGroundControl(args.gcp, args.photos, &frame, &args.options);
  }
  if (args.options.known_poses_dir.empty()) {
    const std::string note = UsePhotoPriors(args.photos, args.output, frame, &args.options,
                                            args.position_accuracy != "off", args.trust_altitudes);
    if (!note.empty()) std::printf("%s\n", note.c_str());
    if (!args.gcp.empty() && !args.options.reference_positions.empty()) {
      // The marks georegister the model; the photos' GPS only picks pairs.
      args.options.reference_positions.clear();
      args.options.position_sigma_m.reset();
      std::printf("the photos' GPS is not used for georegistration: the ground control is\n");
    }
  }
  if (args.camera_model != "auto") {
    args.options.colmap.camera_model = args.camera_model;
  } else if (args.options.known_poses_dir.empty() && !camera_given &&
             args.options.colmap.known_camera) {
    const scenes::Camera& exif = *args.options.colmap.known_camera;
    if (exif.HasDistortion()) {
      // A factory lens calibration (DJI DewarpData) is held fixed: refining
      // it on a two-strip nadir block did not converge.
      args.options.colmap.camera_model = scenes::ColmapModelName(exif);
      std::printf("camera: %s from the photos' lens calibration, held fixed\n",
                  args.options.colmap.camera_model.c_str());
    } else {
      // EXIF gives a nominal focal length and no distortion; left out, the
      // distortion of a real lens bends a nadir block into a dome (seen: 1.3 m
      // RMS against RTK positions on the Turin flight, 0.34 m with RADIAL).
      args.options.colmap.camera_model = "RADIAL";
      args.options.colmap.refine_intrinsics = true;
      std::printf(
          "camera: RADIAL, focal length and distortion refined by the mapper (--camera-model "
          "PINHOLE keeps EXIF's)\n");
    }
  }
  const auto summary = reconstruction::Reconstruct(args.photos, args.output, args.options,
                                                   ProgressBar(), StagePrinter());
  if (args.coarse) {
    // The planner's input: the mesh, under the name the loop expects.
    const std::string coarse = (std::filesystem::path(args.output) / "coarse.ply").string();
    scenes::WriteMesh(scenes::ReadMesh(summary.mesh_path), coarse);
    std::printf("coarse mesh (ENU metres): %s\n", coarse.c_str());
    if (summary.free_space) {
      const auto& v = summary.free_space->volumes;
      const double box = v.free_m3 + v.occupied_m3 + v.unknown_m3;
      std::printf(
          "free space (OctoMap, %.2f m voxels): %s\n  in the site's box: %.0f %% free, %.1f %% "
          "occupied, %.0f %% unknown\n",
          summary.free_space->resolution_m, summary.free_space_path.c_str(), 100 * v.free_m3 / box,
          100 * v.occupied_m3 / box, 100 * v.unknown_m3 / box);
    }
  } else {
    std::printf("model: %s\n       %s\n", summary.fused_path.c_str(), summary.mesh_path.c_str());
  }
  if (summary.georeferenced)
    std::printf("georeferenced: %s (EPSG:%d, %s; heights WGS84 ellipsoidal), frames in %s\n",
                summary.georeferenced->las_path.c_str(), summary.georeferenced->epsg,
                summary.georeferenced->crs_name.c_str(),
                summary.georeferenced->model_json_path.c_str());
  else
    std::printf(
        "not georeferenced (no GPS in the photos, no --gcp and no --frame): the model is in "
        "COLMAP's own frame and scale; fused.las not written\n");
}

void AddReconstructOptions(CLI::App* cmd, ReconstructArgs& args) {
  cmd->add_option("--photos", args.photos, "folder of photos")->required();
  cmd->add_option("-o,--output", args.output, "output folder")->required();
  cmd->add_option(
      "--known-poses", args.options.known_poses_dir,
      "COLMAP model of known poses (a simulated flight's true/sparse, RTK): triangulate with them");
  cmd->add_option("--reference", args.options.reference_positions,
                  "camera centres 'NAME E N U' (ENU metres) to georegister the mapper's model to");
  cmd->add_option("--gcp", args.gcp,
                  "ground control points (OpenDroneMap's gcp_list.txt: a CRS line, then X Y Z "
                  "PIXEL_X PIXEL_Y PHOTO [NAME] per observation) that georegister the mapper's "
                  "model, for photos without GPS");
  cmd->add_flag("--trust-gps-altitudes", args.trust_altitudes,
                "use the photos' GPS altitudes even when they look wrong as a set (below sea "
                "level, jumping between photos)");
  cmd->add_option("--frame", args.frame,
                  "plan.json whose georeference (ENU origin) the model is expressed in; default: "
                  "the take-off point");
  cmd->add_option("--crs", args.options.crs,
                  "CRS of OUT/fused.las: auto (the site's UTM zone) or EPSG:N (a projected CRS)")
      ->capture_default_str();
  cmd->add_option("--heights", args.options.heights,
                  "heights of fused.las, dsm.tif and the orthophoto's CRS: ellipsoidal (WGS84) or "
                  "egm96 (geoid, EPSG:5773)")
      ->capture_default_str();
  cmd->add_option("--alignment-max-error", args.options.alignment_max_error_m,
                  "georegistration: largest camera-centre error (reference units, metres) an "
                  "inlier may have, and the "
                  "RMS above which the model is refused")
      ->capture_default_str();
  cmd->add_option(
         "--position-accuracy", args.position_accuracy,
         "H,V: standard deviations (metres) of the reference positions, held as priors in a bundle "
         "adjustment after the alignment; auto: the photos' RTK accuracy when every one has a "
         "fixed "
         "solution, else alignment only; off: alignment only")
      ->capture_default_str();
  cmd->add_option("--camera-params", args.camera_params,
                  "fx,fy,cx,cy in pixels (PINHOLE, COLMAP's pixel convention) for photos without "
                  "EXIF intrinsics");
  cmd->add_option("--prior-mesh", args.options.prior_mesh,
                  "mesh of the scene in the model's frame (a first flight's coarse.ply): its "
                  "slopes guide SGM (SGM-P)");
  cmd->add_option("--camera-model", args.camera_model,
                  "auto, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV or FULL_OPENCV. auto: the photos' "
                  "lens calibration "
                  "(DJI DewarpData) held fixed; without one, RADIAL with the mapper refining focal "
                  "length and "
                  "distortion from EXIF's focal length (real lenses distort); PINHOLE held fixed "
                  "for --camera-params")
      ->capture_default_str();
  cmd->add_flag(
      "--refine-intrinsics", args.options.colmap.refine_intrinsics,
      "with an explicit --camera-model: let the mapper refine focal length and distortion");
  cmd->add_option("--max-image-size", args.options.max_image_size,
                  "downscale photos to this longer side (0 = full)")
      ->capture_default_str();
  cmd->add_option("--max-features", args.options.colmap.max_num_features, "SIFT features per photo")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--sift-first-octave",
         [&args](const std::string& v) {
           if (v == "auto")
             args.options.colmap.sift_first_octave.reset();
           else if (v == "-1" || v == "0")
             args.options.colmap.sift_first_octave = std::stoi(v);
           else
             throw CLI::ValidationError("--sift-first-octave", "use auto, -1 or 0, not " + v);
         },
         "-1: SIFT on each photo doubled first (finest features); 0: at its own size, about a "
         "quarter of the extraction time; auto: -1 below 1000 px on the longer side, else 0")
      ->default_str("auto");
  cmd->add_option("--global-ba-growth", args.options.colmap.global_ba_growth,
                  "the mapper adjusts the whole model each time it grows by this factor (COLMAP's "
                  "own default: 1.1)")
      ->capture_default_str();
  cmd->add_option_function<std::string>(
         "--ba-refinements",
         [&args](const std::string& v) {
           const std::vector<double> n = ParseNumberList(v, 2, "--ba-refinements");
           if (n[0] < 1 || n[1] < 1 || n[0] != std::floor(n[0]) || n[1] != std::floor(n[1]))
             throw BadInputError("--ba-refinements " + v + ": two whole numbers >= 1");
           args.options.colmap.local_ba_refinements = static_cast<int>(n[0]);
           args.options.colmap.global_ba_refinements = static_cast<int>(n[1]);
         },
         "LOCAL,GLOBAL: how often the mapper's local and global bundle adjustments run again "
         "after dropping far-off observations (COLMAP's own default: 2,5)")
      ->default_str("1,2");
  cmd->add_flag_function(
      "--colmap-matching", [&args](std::int64_t) { args.options.colmap.match_descriptors = false; },
      "COLMAP's own descriptor matcher for the chosen pairs (about 10 times slower on the "
      "CPU) rather than aeroscan's exact one");
  cmd->add_option("--known-pose-neighbors", args.options.colmap.known_pose_neighbors,
                  "with --known-poses: match each photo with this many of the nearest photos "
                  "that look the same way")
      ->capture_default_str();
  cmd->add_option("--scale", args.options.mvs.scale, "stereo resolution relative to the photos")
      ->capture_default_str();
  cmd->add_option("--stereo-fusion", args.stereo_fusion,
                  "sum (SGM) or forest (SGM-Forest: a trained forest chooses among the scanline "
                  "proposals; the paths run twice)")
      ->capture_default_str();
  cmd->add_option("--forest", args.forest, "the forest for --stereo-fusion forest")
      ->capture_default_str();
  cmd->add_option("--slants", args.slants,
                  "SGM slant hypotheses, disparity px per row, comma-separated, or none: one SGM "
                  "run each per "
                  "pair, for ground and walls seen obliquely; -0.9,-0.45,0,0.45,0.9 recovers more "
                  "of the surface "
                  "at about 8x the SGM time")
      ->capture_default_str();
  cmd->add_option("--min-views", args.options.fusion.min_views, "fusion: views that must agree")
      ->capture_default_str();
  cmd->add_option("--mesh-method", args.mesh_method, "advancing-front or poisson")
      ->capture_default_str();
  cmd->add_option("--mesh-max-points", args.options.meshing.max_points,
                  "thin the fused cloud to at most this many points before meshing (0 = all)")
      ->capture_default_str();
  cmd->add_option("--target-faces", args.options.meshing.target_faces,
                  "simplify the mesh to at most this many faces (0 = no)")
      ->capture_default_str();
  cmd->add_option("--threads", args.options.colmap.threads, "threads (0 = all cores)")
      ->capture_default_str();
  cmd->add_flag("!--no-texture", args.options.texture,
                "leave out the textured mesh (OUT/textured) and the orthophoto");
  cmd->add_flag("--resume", args.options.resume,
                "keep the stages an earlier run into -o finished (OUT/records) where their "
                "inputs and settings are unchanged, and redo the rest");
  cmd->add_option("--from", args.options.from_stage,
                  "redo this stage and the later ones, keeping the earlier ones as --resume "
                  "does: photos, sparse, stereo, fusion, georeference, free-space, meshing, "
                  "mesh-error, texture");
}

struct ImportCamerasArgs {
  std::string camera_file;
  std::string photos;  // default: the camera file's folder
  std::string output;
};

void RunImportCameras(const ImportCamerasArgs& args) {
  namespace fs = std::filesystem;
  const std::string photos_dir =
      args.photos.empty() ? fs::path(args.camera_file).parent_path().string() : args.photos;
  const cv::Size first = FirstPhotoSize(photos_dir.empty() ? "." : photos_dir);
  const reconstruction::CalibratedImages cameras =
      reconstruction::ReadMiddleburyCameras(args.camera_file, first.width, first.height);
  for (const scenes::ColmapImage& image : cameras.images) {
    if (!fs::exists(fs::path(photos_dir) / image.name))
      throw BadInputError(args.camera_file + " lists " + image.name + " but " + photos_dir +
                          " has no such photo");
  }
  scenes::WriteColmapTextModel(args.output, cameras.camera, cameras.images);
  const std::string references = (fs::path(args.output) / "reference_positions.txt").string();
  reconstruction::WriteReferencePositions(cameras.images, references);
  const scenes::Camera& c = cameras.camera;
  std::printf(
      "%zu calibrated photos, one PINHOLE camera %dx%d fx %.2f fy %.2f cx %.2f cy %.2f\n"
      "  known poses (--known-poses): %s\n  camera centres (--reference): %s\n"
      "  intrinsics (--camera-params): %.6g,%.6g,%.6g,%.6g\n",
      cameras.images.size(), c.width, c.height, c.fx, c.fy, c.cx, c.cy, args.output.c_str(),
      references.c_str(), c.fx, c.fy, c.cx, c.cy);
}

struct SnapshotArgs {
  std::string model;
  std::string output;
  std::string view = "oblique";  // top | oblique | a photo's name in --sparse
  std::string sparse;
  std::string photos;
  int width = 1000;
  int threads = 0;
};

void RunSnapshot(const SnapshotArgs& args) {
  const scenes::Mesh model = scenes::ReadPointCloud(args.model);  // faces kept when it has them
  if (model.vertices.empty()) throw BadInputError(args.model + " holds no points");
  if (args.width < 64 || args.width > 8192)
    throw BadInputError("--width " + std::to_string(args.width) + ": use 64 to 8192");
  View view;
  cv::Mat photo;
  if (args.view == "top" || args.view == "oblique") {
    if (!args.sparse.empty())
      throw BadInputError("--sparse is for --view PHOTO_NAME; top and oblique need no model");
    const Views views = FrameViews(model.BoundsMin(), model.BoundsMax(), args.width);
    view = args.view == "top" ? views.top : views.oblique;
  } else {
    if (args.sparse.empty())
      throw BadInputError("--view " + args.view +
                          ": give --sparse MODEL_DIR holding that photo, or use top or oblique");
    const reconstruction::SparseModel sparse = reconstruction::ReadSparseModel(args.sparse);
    const reconstruction::SparseImage* found = sparse.FindImage(args.view);
    if (!found) throw BadInputError(args.sparse + " has no photo named " + args.view + " (--view)");
    view.camera = sparse.cameras.at(found->camera_id);
    view.pose = found->pose;
    if (!args.photos.empty()) {
      const std::string path = (std::filesystem::path(args.photos) / args.view).string();
      photo = cv::imread(path, cv::IMREAD_COLOR);
      if (photo.empty()) throw BadInputError("cannot read photo " + path + " (--photos)");
      if (photo.cols != view.camera.width || photo.rows != view.camera.height)
        cv::resize(photo, photo, cv::Size(view.camera.width, view.camera.height), 0, 0,
                   cv::INTER_AREA);
    }
  }
  cv::Mat picture;
  if (!model.triangles.empty()) {
    picture = RenderVertexColors(model, view, args.threads);
  } else {
    SurfaceBackdrop empty;
    empty.bgr = cv::Mat(view.camera.height, view.camera.width, CV_8UC3, kBackgroundBgr);
    empty.depth.assign(static_cast<size_t>(view.camera.width) * view.camera.height,
                       std::numeric_limits<float>::infinity());
    picture = SplatPoints(model, view, empty);
  }
  if (!photo.empty())
    cv::hconcat(photo, picture, picture);  // the photo beside what the model shows from it
  WritePng(picture, args.output);
  std::printf("%s: %zu %s seen from %s, %dx%d\n", args.output.c_str(),
              model.triangles.empty() ? model.vertices.size() : model.triangles.size(),
              model.triangles.empty() ? "points" : "faces", args.view.c_str(), picture.cols,
              picture.rows);
}

}  // namespace

std::string UsePhotoPriors(const std::string& photos_dir, const std::string& output_dir,
                           const std::optional<scenes::Georeference>& frame,
                           reconstruction::ReconstructOptions* options, bool rtk_priors,
                           bool trust_altitudes) {
  drone_io::PhotoImportOptions import_options;
  import_options.georeference = frame;
  import_options.trust_altitudes = trust_altitudes;
  drone_io::PhotoSet set;
  try {
    set = drone_io::ImportPhotos(photos_dir, import_options);
  } catch (const BadInputError& e) {
    // The priors are optional: the reconstruction names what is wrong with
    // the folder itself.
    return std::string("no EXIF priors: ") + e.what();
  }
  std::string note;
  if (!options->colmap.known_camera && set.camera.width > 0) {
    options->colmap.known_camera = set.camera;
    char line[200];
    std::snprintf(line, sizeof line, "intrinsics from EXIF: fx %.1f px at %dx%d (%s)",
                  set.camera.fx, set.camera.width, set.camera.height, set.camera_source.c_str());
    note = line;
    // The folder's other cameras keep their own intrinsics, one COLMAP
    // camera each.
    for (size_t i = 1; i < set.cameras.size(); ++i) {
      const drone_io::PhotoCamera& other = set.cameras[i];
      if (other.camera.width <= 0) continue;
      for (const std::string& name : other.photos)
        options->colmap.photo_cameras[name] = other.camera;
      note += fmt::format("\nintrinsics from EXIF for {} ({} photos): fx {:.1f} px ({})",
                          other.label, other.photos.size(), other.camera.fx, other.source);
    }
  }
  if (options->reference_positions.empty() && set.UsableCount() >= 3) {
    MakeDirectories(output_dir);
    const std::string path =
        (std::filesystem::path(output_dir) / "reference_positions.txt").string();
    drone_io::WriteColmapReferencePositions(set, path);
    options->reference_positions = path;
    if (!options->georeference) options->georeference = set.georeference;
    const scenes::GeodeticPoint& o = set.georeference.origin();
    char line[240];
    std::snprintf(line, sizeof line,
                  "%sgeoregistered to the GPS of %d photos, ENU origin %.7f, %.7f (%s)",
                  note.empty() ? "" : "\n", set.UsableCount(), o.latitude_deg, o.longitude_deg,
                  set.origin_source.c_str());
    note += line;
    if (!set.altitude_note.empty()) note += "\n" + set.altitude_note;
    if (!set.altitude_problem.empty()) {
      options->horizontal_georegistration = true;
      options->altitude_problem = set.altitude_problem;
      note += "\nGPS altitudes not used (" + set.altitude_problem +
              "): georegistered east and north, levelled by the model, heights from its ground";
    } else if (rtk_priors && set.rtk_sigma_m && !options->position_sigma_m) {
      options->position_sigma_m = set.rtk_sigma_m;
      std::snprintf(line, sizeof line,
                    "\nRTK fixed on every photo: positions held in bundle adjustment to sigma "
                    "%.3f, %.3f, %.3f m "
                    "(E, N, U; --position-accuracy off aligns only)",
                    set.rtk_sigma_m->x(), set.rtk_sigma_m->y(), set.rtk_sigma_m->z());
      note += line;
    }
  }
  return note;
}

namespace {

void AddReconstructCommand(CLI::App& app) {
  auto reconstruct = std::make_shared<ReconstructArgs>();
  CLI::App* reconstruct_cmd = app.add_subcommand(
      "reconstruct",
      "Photos to a model: COLMAP poses, SGM multi-view stereo, fusion, mesh (OUT/summary.json)");
  AddReconstructOptions(reconstruct_cmd, *reconstruct);
  reconstruct_cmd->callback([reconstruct] { RunReconstruct(*reconstruct); });
}

struct TextureArgs {
  std::string mesh, sparse, photos, output;
  int psnr_views = 0;
  long preview_faces = reconstruction::ReconstructOptions().preview_faces;
  reconstruction::TexturingOptions options;
};

// A surface seen from `count` evenly spaced photos, against each (`psnr`
// renders one view); prints each and returns the mean PSNR (dB) over those
// it covers.
template <typename Psnr>
double PrintPsnr(const std::vector<reconstruction::TextureView>& views, int count, const char* what,
                 Psnr psnr_of) {
  double sum = 0;
  int n = 0;
  count = std::min<int>(count, static_cast<int>(views.size()));
  for (int k = 0; k < count; ++k) {
    const auto& view = views[static_cast<size_t>(k) * views.size() / count];
    long covered = 0;
    const double psnr = psnr_of(view, &covered);
    std::printf("  %s, %s: PSNR %.2f dB over %ld pixels\n", what,
                std::filesystem::path(view.image_path).filename().c_str(), psnr, covered);
    if (covered > 0) {
      sum += psnr;
      ++n;
    }
  }
  const double mean = n ? sum / n : 0.0;
  std::printf("%s: mean PSNR %.2f dB over %d photos\n", what, mean, n);
  return mean;
}

void RunTexture(const TextureArgs& a) {
  const scenes::Mesh mesh = scenes::ReadMesh(a.mesh);
  const reconstruction::SparseModel model = reconstruction::ReadSparseModel(a.sparse);
  const std::vector<reconstruction::TextureView> views =
      reconstruction::TextureViewsOf(model, a.photos);
  if (views.empty()) throw BadInputError(a.sparse + ": the model has no registered photo");
  reconstruction::TexturingSummary s;
  const reconstruction::TexturedMesh textured =
      reconstruction::TextureMesh(mesh, views, a.options, &s);
  reconstruction::WriteTexturedObj(textured, a.output, "model");
  reconstruction::WriteTexturedGlb(textured,
                                   (std::filesystem::path(a.output) / "model.glb").string());
  std::printf(
      "%s/model.obj, model.mtl, %d atlas page(s), model.glb: %ld faces from %d photos in %d "
      "charts; %ld faces seen by no photo (%.1f s)\n",
      a.output.c_str(), s.pages, s.faces, s.views, s.charts, s.faces_without_view, s.seconds);
  auto texture_psnr = [](const reconstruction::TexturedMesh& t) {
    return [&t](const reconstruction::TextureView& view, long* covered) {
      return reconstruction::TexturePsnr(t, view, 2, covered);
    };
  };
  if (a.psnr_views > 0) {
    PrintPsnr(views, a.psnr_views, "model.glb", texture_psnr(textured));
    // The texture-less alternative beside it: the mesh's own vertex colours.
    if (mesh.HasColors())
      PrintPsnr(views, a.psnr_views, "vertex colours",
                [&](const reconstruction::TextureView& view, long* covered) {
                  return reconstruction::VertexColorPsnr(mesh, view, 2, covered);
                });
  }
  if (a.preview_faces > 0) {
    const reconstruction::TexturedMesh preview =
        reconstruction::TexturePreview(mesh, views, a.options, a.preview_faces,
                                       reconstruction::ReconstructOptions().preview_atlas_pixels);
    const std::string path = (std::filesystem::path(a.output) / "preview.glb").string();
    reconstruction::WriteTexturedGlb(preview, path, /*jpeg_quality=*/85);
    std::printf("%s: %zu faces, %.1f MB\n", path.c_str(), preview.mesh.triangles.size(),
                std::filesystem::file_size(path) / 1e6);
    if (a.psnr_views > 0) PrintPsnr(views, a.psnr_views, "preview.glb", texture_psnr(preview));
  }
}

void AddTextureCommand(CLI::App& app) {
  auto args = std::make_shared<TextureArgs>();
  CLI::App* cmd = app.add_subcommand(
      "texture", "Texture a mesh from the photos of its sparse model: OUT/model.obj and model.glb");
  cmd->add_option("--mesh", args->mesh, "mesh in the model's frame (mesh.ply)")->required();
  cmd->add_option("--sparse", args->sparse, "COLMAP model of the photos (OUT/sparse)")->required();
  cmd->add_option("--photos", args->photos, "folder of the model's photos (OUT/images)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output folder")->required();
  cmd->add_option("--max-atlas-size", args->options.max_atlas_size,
                  "largest atlas page side, pixels")
      ->capture_default_str();
  cmd->add_option("--smoothness", args->options.smoothness,
                  "cost of a photo change between neighbouring faces (0: each face its best photo)")
      ->capture_default_str();
  cmd->add_flag(
      "--no-seam-levelling", [args](std::int64_t) { args->options.level_seams = false; },
      "copy each chart's photo as it is, without the per-chart gains");
  cmd->add_option("--preview-faces", args->preview_faces,
                  "also write OUT/preview.glb: the mesh simplified to this many faces, textured "
                  "again, atlas shrunk, JPEG (0: none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--psnr", args->psnr_views,
                  "also render the textured mesh from this many of the photos and print its PSNR "
                  "against each");
  cmd->callback([args] { RunTexture(*args); });
}

void AddCoarseCommand(CLI::App& app) {
  auto coarse = std::make_shared<ReconstructArgs>();
  coarse->coarse = true;
  coarse->options.max_image_size = 1000;  // fast: the planner needs shape, not detail
  coarse->options.fusion.pixel_step = 2;
  coarse->options.meshing.target_faces = 100000;
  coarse->options.free_space_map = true;  // OUT/free_space.bt: where the planner may fly
  coarse->options.mesh_error = true;      // mesh.ply's error_m: what the planner adds to its margin
  coarse->options.texture = false;        // the planner needs shape only
  CLI::App* coarse_cmd = app.add_subcommand(
      "coarse",
      "A fast, downscaled reconstruction of a first flight: OUT/coarse.ply for the planner");
  AddReconstructOptions(coarse_cmd, *coarse);
  coarse_cmd
      ->add_option(
          "--free-space-resolution", coarse->options.free_space.resolution_m,
          "voxel edge of OUT/free_space.bt, metres (0 = the site's longest side / 400, 0.25–1 m)")
      ->capture_default_str();
  coarse_cmd->callback([coarse] { RunReconstruct(*coarse); });
}

void AddImportCamerasCommand(CLI::App& app) {
  auto import_cameras = std::make_shared<ImportCamerasArgs>();
  CLI::App* import_cameras_cmd =
      app.add_subcommand("import-cameras",
                         "Read a calibrated photo set's camera file (Middlebury multi-view "
                         "_par.txt) into a COLMAP text model "
                         "and camera centres");
  import_cameras_cmd
      ->add_option("camera_file", import_cameras->camera_file,
                   "the camera file (NAME K R t per line)")
      ->required();
  import_cameras_cmd->add_option(
      "--photos", import_cameras->photos,
      "folder of the photos it lists (default: the camera file's folder)");
  import_cameras_cmd->add_option("-o,--output", import_cameras->output, "output model folder")
      ->required();
  import_cameras_cmd->callback([import_cameras] { RunImportCameras(*import_cameras); });
}

void AddSnapshotCommand(CLI::App& app) {
  auto snapshot = std::make_shared<SnapshotArgs>();
  CLI::App* snapshot_cmd = app.add_subcommand("snapshot",
                                              "A PNG of a mesh or point cloud: from above, "
                                              "obliquely, or from a registered photo beside it");
  snapshot_cmd->add_option("model", snapshot->model, "mesh or point cloud (PLY, OBJ)")->required();
  snapshot_cmd->add_option("-o,--output", snapshot->output, "PNG to write")->required();
  snapshot_cmd
      ->add_option("--view", snapshot->view,
                   "top, oblique (Z-up models), or the name of a photo in --sparse to look from")
      ->capture_default_str();
  snapshot_cmd->add_option("--sparse", snapshot->sparse,
                           "COLMAP model holding the --view photo's camera and pose");
  snapshot_cmd->add_option("--photos", snapshot->photos,
                           "folder of that photo, to show it beside the model");
  snapshot_cmd->add_option("--width", snapshot->width, "image width for top and oblique")
      ->capture_default_str();
  snapshot_cmd->add_option("--threads", snapshot->threads, "threads (0 = all cores)")
      ->capture_default_str();
  snapshot_cmd->callback([snapshot] { RunSnapshot(*snapshot); });
}

void AddFuseCommand(CLI::App& app) {
  auto fuse = std::make_shared<FuseArgs>();
  CLI::App* fuse_cmd =
      app.add_subcommand("fuse", "Fuse depth maps (COLMAP dense layout) into a point cloud");
  fuse_cmd->add_option("--sparse", fuse->sparse, "COLMAP model folder with the photos' poses")
      ->required();
  fuse_cmd->add_option("--depth-dir", fuse->paths.depth_dir, "folder of depth maps NAME<suffix>")
      ->required();
  fuse_cmd->add_option("--depth-suffix", fuse->paths.depth_suffix, "depth map file suffix")
      ->capture_default_str();
  fuse_cmd->add_option("--normal-dir", fuse->paths.normal_dir, "folder of normal maps (optional)");
  fuse_cmd->add_option("--images", fuse->paths.image_dir, "photos, for point colours (optional)");
  fuse_cmd
      ->add_option("--min-views", fuse->options.min_views,
                   "views that must agree, reference included")
      ->capture_default_str();
  fuse_cmd
      ->add_option("--max-depth-error", fuse->options.max_relative_depth_error,
                   "relative depth tolerance")
      ->capture_default_str();
  fuse_cmd
      ->add_option("--max-reprojection-error", fuse->options.max_reprojection_error_px, "pixels")
      ->capture_default_str();
  fuse_cmd->add_option("--max-normal-error", fuse->options.max_normal_error_deg, "degrees")
      ->capture_default_str();
  fuse_cmd->add_option("--step", fuse->options.pixel_step, "use every n-th pixel")
      ->capture_default_str();
  fuse_cmd
      ->add_option("--max-neighbours", fuse->options.max_neighbours,
                   "check each view against at most this many views that share sparse points "
                   "with it, most shared first (0: against every view)")
      ->capture_default_str();
  fuse_cmd->add_option("-o,--output", fuse->output, "fused.ply to write")->required();
  fuse_cmd->callback([fuse] { RunFuse(*fuse); });
}

void AddMeshCommand(CLI::App& app) {
  auto mesh = std::make_shared<MeshArgs>();
  CLI::App* mesh_cmd =
      app.add_subcommand("mesh", "Mesh a point cloud (advancing front or trimmed Poisson)");
  mesh_cmd->add_option("--cloud", mesh->cloud, "point cloud PLY (normals needed for Poisson)")
      ->required();
  mesh_cmd->add_option("--method", mesh->method, "advancing-front or poisson")
      ->capture_default_str();
  mesh_cmd
      ->add_option("--max-points", mesh->options.max_points,
                   "thin the cloud to at most this many points (0 = all)")
      ->capture_default_str();
  mesh_cmd
      ->add_option("--max-edge", mesh->options.max_edge_spacings,
                   "advancing front: drop edges longer than this many point spacings")
      ->capture_default_str();
  mesh_cmd
      ->add_option("--trim", mesh->options.poisson_trim_spacings,
                   "Poisson: drop faces farther than this many spacings from the points")
      ->capture_default_str();
  mesh_cmd
      ->add_option("--target-faces", mesh->options.target_faces,
                   "simplify to at most this many faces (0 = no)")
      ->capture_default_str();
  mesh_cmd->add_option("-o,--output", mesh->output, "mesh file to write (.ply or .obj)")
      ->required();
  mesh_cmd->callback([mesh] { RunMesh(*mesh); });
}

void AddEvaluateCommand(CLI::App& app) {
  auto args = std::make_shared<EvaluateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate",
      "Precision, recall and F-score of a point cloud or mesh against the true surface");
  cmd->add_option("--gt", args->truth, "ground-truth mesh file or scene preset")->required();
  cmd->add_option("--seed", args->seed, "seed of a preset scene")->capture_default_str();
  cmd->add_option("--model", args->model, "reconstructed point cloud or mesh (PLY, OBJ, ...)")
      ->required();
  cmd->add_option("--tau", args->taus, "tolerances in metres, comma-separated, ascending")
      ->capture_default_str();
  cmd->add_option("--views", args->views,
                  "COLMAP text model of the photos: recall counts only surface they could see");
  cmd->add_option("--spacing", args->spacing_m,
                  "surface sample spacing, m (0 = a fifth of the smallest tau)")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "threads (0 = all cores)")->capture_default_str();
  cmd->add_option("-o,--output", args->output, "eval.json to write")->required();
  cmd->add_option("--error-ply", args->error_ply,
                  "model points coloured by error (blue 0 .. red >= largest tau)");
  cmd->add_option("--completeness-ply", args->completeness_ply,
                  "seen true-surface samples coloured by distance to the model (red: missing)");
  cmd->callback([args] { RunEvaluate(*args); });
}

}  // namespace

void AddReconstructionCommands(CLI::App& app) {
  AddReconstructCommand(app);
  AddCoarseCommand(app);
  AddTextureCommand(app);
  AddImportCamerasCommand(app);
  AddSnapshotCommand(app);
  AddFuseCommand(app);
  AddMeshCommand(app);
  AddEvaluateCommand(app);
}

}  // namespace aeroscan::apps
