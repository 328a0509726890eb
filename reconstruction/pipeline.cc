#include "reconstruction/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/dense_maps.h"
#include "reconstruction/sparse_model.h"
#include "scenes/colmap_model.h"
#include "scenes/mesh_io.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

bool IsPhoto(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png" || ext == ".tif" || ext == ".tiff";
}

void WriteSummary(const fs::path& out, const ReconstructionSummary& s,
                  const std::string& failed_stage, const std::string& error) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& stage : s.stages) {
    stages.push_back(
        {{"name", stage.name}, {"seconds", stage.seconds}, {"details", stage.details}});
  }
  nlohmann::json j = {{"schema", "aeroscan.reconstruction"},
                      {"version", 1},
                      {"photos", s.photos},
                      {"registered", s.registered},
                      {"sparse_points", s.sparse_points},
                      {"reference_rms_m", s.reference_rms_m},
                      {"aligned_rms_m", s.aligned_rms_m},
                      {"depth_maps", s.depth_maps},
                      {"fused_points", s.fused_points},
                      {"mesh_faces", s.mesh_faces},
                      {"stages", stages},
                      {"frame", "local ENU metres"}};
  if (s.free_space) {
    const FreeSpaceSummary& f = *s.free_space;
    j["free_space"] = {{"path", s.free_space_path},
                       {"resolution_m", f.resolution_m},
                       {"views", f.views},
                       {"rays", f.rays},
                       {"box_min", {f.box_lo.x(), f.box_lo.y(), f.box_lo.z()}},
                       {"box_max", {f.box_hi.x(), f.box_hi.y(), f.box_hi.z()}},
                       {"free_m3", f.volumes.free_m3},
                       {"occupied_m3", f.volumes.occupied_m3},
                       {"unknown_m3", f.volumes.unknown_m3},
                       {"seconds", f.seconds}};
  }
  if (s.mesh_error) {
    const MeshErrorSummary& e = *s.mesh_error;
    j["mesh_error"] = {{"mean_m", e.mean_m},
                       {"p95_m", e.p95_m},
                       {"max_m", e.max_m},
                       {"thin_vertices", e.thin_vertices},
                       {"unsupported_vertices", e.unsupported_vertices},
                       {"point_spacing_m", e.point_spacing_m},
                       {"seconds", e.seconds}};
  }
  if (s.georeferenced) {
    const GeoreferencedSummary& g = *s.georeferenced;
    j["georeferenced"] = {
        {"epsg", g.epsg},
        {"crs", g.crs_name},
        {"las", g.las_path},
        {"model_json", g.model_json_path},
        {"points", g.points},
        {"origin_in_crs", {g.origin_projected.x(), g.origin_projected.y(), g.origin_projected.z()}},
        {"meridian_convergence_deg", g.convergence_deg}};
  }
  if (s.orthophoto)
    j["orthophoto"] = {{"path", s.orthophoto->path},
                       {"pixel_m", s.orthophoto->pixel_m},
                       {"width", s.orthophoto->width},
                       {"height", s.orthophoto->height},
                       {"covered", s.orthophoto->covered}};
  if (s.texturing) {
    const TexturingSummary& t = *s.texturing;
    j["textured"] = {{"obj", s.textured_obj_path},
                     {"glb", s.textured_glb_path},
                     {"preview_glb", s.textured_preview_path},
                     {"faces", t.faces},
                     {"photos", t.views},
                     {"charts", t.charts},
                     {"atlas_pages", t.pages},
                     {"atlas_pixels", t.atlas_pixels},
                     {"faces_without_view", t.faces_without_view},
                     {"faces_relabelled", t.faces_relabelled},
                     {"seconds", t.seconds}};
  }
  if (s.position_sigma_m)
    j["position_sigma_m"] = {s.position_sigma_m->x(), s.position_sigma_m->y(),
                             s.position_sigma_m->z()};
  if (!failed_stage.empty()) j["failed"] = {{"stage", failed_stage}, {"error", error}};
  WriteFileAtomically((out / "summary.json").string(),
                      [&](std::ostream& o) { o << j.dump(2) << "\n"; });
}

// The photos' ground sampling distance: the median over the depth maps of
// their median depth over the focal length, metres per pixel.
double MedianGroundSampling(const std::vector<DepthView>& views) {
  std::vector<double> per_view;
  for (const DepthView& v : views) {
    std::vector<float> d;
    for (float z : v.depth)
      if (z > 0 && std::isfinite(z)) d.push_back(z);
    if (d.empty() || !(v.camera.fx > 0)) continue;
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    per_view.push_back(d[d.size() / 2] / v.camera.fx);
  }
  if (per_view.empty()) throw Error("no depth map holds a depth: no ground sampling distance");
  std::nth_element(per_view.begin(), per_view.begin() + per_view.size() / 2, per_view.end());
  return per_view[per_view.size() / 2];
}

// Pairs of photo names to match: each photo with its `neighbors` nearest
// photos (camera centres), among those whose optical axes lie within 75
// degrees of its own when axes are known; each pair once.
struct PhotoPosition {
  std::string name;
  Eigen::Vector3d centre;
  std::optional<Eigen::Vector3d> axis;
};
std::vector<std::pair<std::string, std::string>> NearbyPairs(
    const std::vector<PhotoPosition>& photos, int neighbors) {
  const double min_cos = std::cos(75.0 * M_PI / 180.0);
  std::set<std::pair<std::string, std::string>> pairs;
  for (size_t i = 0; i < photos.size(); ++i) {
    std::vector<std::pair<double, size_t>> near;
    for (size_t j = 0; j < photos.size(); ++j) {
      if (j == i) continue;
      if (photos[i].axis && photos[j].axis && photos[i].axis->dot(*photos[j].axis) < min_cos)
        continue;
      near.push_back({(photos[i].centre - photos[j].centre).norm(), j});
    }
    const size_t keep = std::min(near.size(), static_cast<size_t>(neighbors));
    std::partial_sort(near.begin(), near.begin() + keep, near.end());
    for (size_t k = 0; k < keep; ++k) {
      const std::string& a = photos[i].name;
      const std::string& b = photos[near[k].second].name;
      pairs.insert(a < b ? std::make_pair(a, b) : std::make_pair(b, a));
    }
  }
  return {pairs.begin(), pairs.end()};
}

std::vector<PhotoPosition> PositionsFromPoses(const SparseModel& model) {
  std::vector<PhotoPosition> photos;
  for (const auto& [id, image] : model.images) {
    photos.push_back(
        {image.name, image.pose.Center(), Eigen::Vector3d(image.pose.R.row(2).transpose())});
  }
  return photos;
}

std::vector<PhotoPosition> PositionsFromReferences(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path + ": cannot read the reference positions");
  std::vector<PhotoPosition> photos;
  std::string name;
  double e, n, u;
  while (in >> name >> e >> n >> u)
    photos.push_back({name, Eigen::Vector3d(e, n, u), std::nullopt});
  return photos;
}

// The model's camera centres against the reference centres, RMS.
double ReferenceResidualRms(const SparseModel& model, const std::vector<PhotoPosition>& references,
                            int* matched) {
  std::map<std::string, Eigen::Vector3d> centres;
  for (const PhotoPosition& p : references) centres[p.name] = p.centre;
  return CentreRms(model, centres, matched);
}

}  // namespace

void ReconstructOptions::Check() const {
  colmap.Check();
  mvs.Check();
  fusion.Check();
  meshing.Check();
  if (mesh_error) mesh_error_options.Check();
  if (texture) texturing.Check();
  const OptionCheck check("ReconstructOptions");
  check.Require(max_image_size == 0 || max_image_size >= 100, "max_image_size", max_image_size,
                "must be 0 (full size) or at least 100 pixels");
  if (!known_poses_dir.empty() && !reference_positions.empty()) {
    throw BadInputError(
        "give known poses or reference positions, not both: known poses are already in the scene "
        "frame");
  }
  check.Require(alignment_max_error_m > 0, "alignment_max_error_m", alignment_max_error_m,
                "must be > 0");
  scenes::ParseHeights(heights);
  check.Require(preview_faces == 0 || preview_faces >= 4, "preview_faces", preview_faces,
                "must be 0 (no preview) or at least 4");
  check.Require(preview_atlas_pixels >= 65536, "preview_atlas_pixels", preview_atlas_pixels,
                "must be at least 65536 (256 x 256)");
  if (position_sigma_m) {
    check.Require(position_sigma_m->minCoeff() > 0 && position_sigma_m->allFinite(),
                  "position_sigma_m",
                  fmt::format("({}, {}, {})", (*position_sigma_m)[0], (*position_sigma_m)[1],
                              (*position_sigma_m)[2]),
                  "every standard deviation must be > 0 metres");
    if (reference_positions.empty())
      throw BadInputError(
          "a position accuracy needs reference positions (--reference, or photos with GPS) to "
          "apply to");
    position_prior_ba.Check();
  }
}

void CheckPriorMeshFrame(const scenes::Mesh& mesh, const SparseModel& model,
                         const std::string& path) {
  const Eigen::Vector3d lo = mesh.BoundsMin(), hi = mesh.BoundsMax();
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(0.05 * (hi - lo).norm());
  long inside = 0;
  for (const auto& [id, point] : model.points) {
    inside += (point.xyz.array() >= (lo - pad).array()).all() &&
              (point.xyz.array() <= (hi + pad).array()).all();
  }
  const double share = model.points.empty() ? 0 : static_cast<double>(inside) / model.points.size();
  if (share < 0.5) {
    char line[160];
    std::snprintf(line, sizeof line, "only %.0f %% of the sparse points lie within its bounds",
                  100 * share);
    throw BadInputError(
        "prior mesh " + path + ": " + line +
        "; give a mesh in the model's frame (ENU metres of --frame, as `coarse` writes)");
  }
}

std::vector<std::string> ListPhotos(const std::string& photos_dir) {
  if (!fs::is_directory(photos_dir))
    throw BadInputError("photo folder " + photos_dir + " does not exist");
  std::vector<std::string> photos;
  for (const auto& e : fs::directory_iterator(photos_dir)) {
    if (e.is_regular_file() && IsPhoto(e.path())) photos.push_back(e.path().string());
  }
  std::sort(photos.begin(), photos.end());
  return photos;
}

namespace {

// One camera per set: every photo must decode, at one size. JPEGs decode at
// 1/8 scale here, which is cheap and enough to compare sizes.
void CheckOneCamera(const std::vector<fs::path>& photos) {
  cv::Size first_size;
  for (const fs::path& p : photos) {
    const cv::Mat probe = cv::imread(p.string(), cv::IMREAD_REDUCED_GRAYSCALE_8);
    if (probe.empty())
      throw BadInputError("photo " + p.string() + " cannot be read (corrupt, or not an image)");
    if (p == photos.front()) {
      first_size = probe.size();
    } else if (probe.size() != first_size) {
      const cv::Mat a = cv::imread(photos.front().string(), cv::IMREAD_GRAYSCALE);
      const cv::Mat b = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
      throw BadInputError("photo " + p.string() + " is " + std::to_string(b.cols) + "x" +
                          std::to_string(b.rows) + " but " + photos.front().filename().string() +
                          " is " + std::to_string(a.cols) + "x" + std::to_string(a.rows) +
                          "; one camera per set: put each size in its own folder");
    }
  }
}

// The photos as links (or downscaled copies) in `images`; returns the scale
// applied (1 when they are linked).
double StagePhotos(const std::vector<fs::path>& photos, const fs::path& images,
                   int max_image_size) {
  fs::remove_all(images);
  MakeDirectories(images.string());
  CheckOneCamera(photos);
  double downscale = 1.0;
  for (const fs::path& p : photos) {
    if (max_image_size > 0) {
      cv::Mat image = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (image.empty()) throw BadInputError("cannot read photo " + p.string());
      const int longer = std::max(image.cols, image.rows);
      if (longer > max_image_size) {
        downscale = static_cast<double>(max_image_size) / longer;
        cv::resize(image, image, cv::Size(), downscale, downscale, cv::INTER_AREA);
      }
      if (!cv::imwrite((images / p.filename()).string(), image))
        throw IoError("cannot write " + (images / p.filename()).string());
    } else {
      fs::create_symlink(fs::absolute(p), images / p.filename());
    }
  }
  return downscale;
}

// COLMAP's options with the known camera (from known poses, or given) at the
// size of the staged photos.
ColmapOptions ColmapOptionsFor(const ReconstructOptions& options, double downscale) {
  ColmapOptions colmap = options.colmap;
  if (!options.known_poses_dir.empty()) {
    const SparseModel known = ReadSparseModel(options.known_poses_dir);
    if (known.cameras.size() != 1)
      throw BadInputError(options.known_poses_dir + ": known poses must share one camera");
    scenes::Camera camera = known.cameras.begin()->second;
    if (downscale < 1)
      camera = camera.Scaled(static_cast<int>(std::lround(camera.width * downscale)));
    colmap.known_camera = camera;
  } else if (colmap.known_camera && downscale < 1) {
    // Intrinsics given at the photos' size follow them into OUT/images.
    colmap.known_camera = colmap.known_camera->Scaled(
        static_cast<int>(std::lround(colmap.known_camera->width * downscale)));
  }
  return colmap;
}

MatcherKind MatchPhotos(ColmapDriver& driver, const std::string& database,
                        const ReconstructOptions& options, const ColmapOptions& colmap,
                        int photos) {
  if (!options.known_poses_dir.empty() && colmap.matcher == MatcherKind::kAuto) {
    // Known poses say which photos can overlap: match only those pairs.
    driver.MatchPairs(database,
                      NearbyPairs(PositionsFromPoses(ReadSparseModel(options.known_poses_dir)),
                                  colmap.known_pose_neighbors));
    return MatcherKind::kListedPairs;
  }
  if (!options.reference_positions.empty() && colmap.matcher == MatcherKind::kAuto &&
      photos > colmap.spatial_max_neighbors + 1) {
    // Spatial matching from the reference positions rather than COLMAP's
    // spatial_matcher, which needs the EXIF GPS that downscaling drops.
    driver.MatchPairs(database, NearbyPairs(PositionsFromReferences(options.reference_positions),
                                            colmap.spatial_max_neighbors));
    return MatcherKind::kListedPairs;
  }
  return driver.Match(database, photos, !options.reference_positions.empty());
}

// Poses into `posed`: the known ones triangulated (rewritten at the staged
// photos' resolution first), or the mapper's model, aligned to the
// reference positions when there are any.
void PosePhotos(ColmapDriver& driver, const std::string& database, const fs::path& images,
                const fs::path& out, const ReconstructOptions& options, const ColmapOptions& colmap,
                double downscale, const fs::path& posed) {
  if (!options.known_poses_dir.empty()) {
    std::string known_dir = options.known_poses_dir;
    if (downscale < 1) {
      const SparseModel known = ReadSparseModel(options.known_poses_dir);
      std::vector<scenes::ColmapImage> list;
      for (const auto& [id, image] : known.images) list.push_back({id, 1, image.name, image.pose});
      known_dir = (out / "colmap" / "known_scaled").string();
      scenes::WriteColmapTextModel(known_dir, *colmap.known_camera, list);
    }
    driver.TriangulateKnownPoses(database, images.string(), known_dir, posed.string());
    return;
  }
  const std::string mapped =
      driver.Map(database, images.string(), (out / "colmap" / "mapper").string());
  if (!options.reference_positions.empty()) {
    driver.AlignToReference(mapped, options.reference_positions, posed.string(),
                            options.alignment_max_error_m);
  } else {
    fs::copy(mapped, posed, fs::copy_options::recursive);
  }
}

// The georegistered model's fit to its reference positions, refused above
// the limit; with position priors, the adjustment that corrects its shape,
// written as the final sparse model. Returns the stage's words on it.
std::string CheckAndAdjustGeoregistration(SparseModel& model, const ReconstructOptions& options,
                                          const fs::path& sparse, ReconstructionSummary* summary) {
  const std::vector<PhotoPosition> references =
      PositionsFromReferences(options.reference_positions);
  // model_aligner reports success on a model that its references do not
  // fit (a mapper gone wrong on too little overlap); the residual tells.
  int matched = 0;
  summary->reference_rms_m = ReferenceResidualRms(model, references, &matched);
  std::string alignment = fmt::format(", aligned to {} reference positions (RMS {:.3f} m)", matched,
                                      summary->reference_rms_m);
  summary->aligned_rms_m = summary->reference_rms_m;
  if (summary->reference_rms_m > options.alignment_max_error_m) {
    throw Error("the model does not fit the photos' reference positions: camera centres " +
                std::to_string(summary->reference_rms_m) + " m RMS from them (limit " +
                std::to_string(options.alignment_max_error_m) +
                " m); fly more photos with more overlap, or check the GPS");
  }
  if (options.position_sigma_m) {
    // The alignment fixed a similarity; the priors now correct the shape.
    std::map<std::string, PositionPrior> priors;
    for (const PhotoPosition& p : references)
      priors[p.name] = {p.centre, *options.position_sigma_m};
    const PositionPriorBaReport report =
        AdjustWithPositionPriors(model, priors, options.position_prior_ba);
    WriteSparseModelText(model, sparse.string());
    summary->reference_rms_m = report.final_centre_rms_m;
    summary->position_sigma_m = options.position_sigma_m;
    alignment += "; " + report.Summary();
  }
  return alignment;
}

// Stage "sparse": COLMAP features and matches, then poses (and the
// georegistration's check). Fills the summary's sparse fields and returns
// the model with the stage's one line.
SparseModel SparseStage(const fs::path& images, const fs::path& out,
                        const ReconstructOptions& options, double downscale,
                        ReconstructionSummary* summary, std::string* details) {
  const ColmapOptions colmap = ColmapOptionsFor(options, downscale);
  ColmapDriver driver(colmap, (out / "colmap").string());
  const std::string database = (out / "colmap" / "database.db").string();
  fs::remove(database);
  driver.ExtractFeatures(images.string(), database);
  const MatcherKind matcher = MatchPhotos(driver, database, options, colmap, summary->photos);
  const fs::path sparse = out / "sparse";
  fs::remove_all(sparse);
  // With position priors the aligned model is kept apart, the adjusted one
  // becomes sparse/.
  const bool adjust = options.known_poses_dir.empty() && options.position_sigma_m.has_value();
  const fs::path aligned = adjust ? out / "colmap" / "aligned" : sparse;
  if (adjust) fs::remove_all(aligned);
  PosePhotos(driver, database, images, out, options, colmap, downscale, aligned);
  SparseModel model = ReadSparseModel(aligned.string());
  summary->registered = static_cast<int>(model.images.size());
  summary->sparse_points = static_cast<long>(model.points.size());
  summary->sparse_dir = sparse.string();
  const bool georegistered =
      options.known_poses_dir.empty() && !options.reference_positions.empty();
  const std::string alignment =
      georegistered ? CheckAndAdjustGeoregistration(model, options, sparse, summary) : "";
  *details = std::to_string(summary->registered) + " of " + std::to_string(summary->photos) +
             " registered, " + std::to_string(summary->sparse_points) + " points, " +
             MatcherName(matcher) + " matching" + alignment;
  return model;
}

// Stage "stereo": SGM depth maps into OUT/dense, with SGM-P priors from the
// prior mesh when there is one. Returns the stage's one line.
std::string StereoStage(const SparseModel& model, const fs::path& images, const fs::path& out,
                        const ReconstructOptions& options, const ProgressCallback& progress,
                        ReconstructionSummary* summary) {
  std::optional<scenes::Mesh> prior;
  if (!options.prior_mesh.empty()) {
    prior = scenes::ReadMesh(options.prior_mesh);
    CheckPriorMeshFrame(*prior, model, options.prior_mesh);
  }
  const MvsSummary mvs = ComputeDepthMaps(model, images.string(), (out / "dense").string(),
                                          options.mvs, progress, prior ? &*prior : nullptr);
  summary->depth_maps = mvs.images;
  if (mvs.images == 0)
    throw Error("no depth map could be computed (too few source views or sparse points)");
  return std::to_string(mvs.images) + " depth maps from " + std::to_string(mvs.pairs) +
         " SGM pairs (" + std::to_string(static_cast<int>(mvs.sgm_seconds)) + " s in SGM" +
         (mvs.reduced_pairs ? "; " + std::to_string(mvs.reduced_pairs) +
                                  " at a lower resolution to fit their depth range"
                            : std::string()) +
         "), " + std::to_string(static_cast<int>(100 * mvs.valid_fraction)) + " % of pixels valid" +
         (prior ? ", SGM-P priors from the prior mesh on " +
                      std::to_string(static_cast<int>(100 * mvs.prior_coverage)) + " % of pixels"
                : std::string());
}

// Stage "free space": the occupancy map over the site's box (the fused
// surface and the cameras that saw it), written as OUT/free_space.bt.
std::string FreeSpaceStage(const std::vector<DepthView>& depth_views, const scenes::Mesh& cloud,
                           const fs::path& out, const ReconstructOptions& options,
                           ReconstructionSummary* summary) {
  Eigen::Vector3d lo = cloud.BoundsMin(), hi = cloud.BoundsMax();
  for (const DepthView& v : depth_views) {
    lo = lo.cwiseMin(v.pose.Center());
    hi = hi.cwiseMax(v.pose.Center());
  }
  FreeSpaceSummary fs_summary;
  const scenes::FreeSpaceMap map =
      BuildFreeSpaceMap(depth_views, lo, hi, options.free_space, &fs_summary);
  summary->free_space_path = (out / "free_space.bt").string();
  map.Write(summary->free_space_path);
  summary->free_space = fs_summary;
  return fmt::format(
      "{:.2f} m voxels from {} rays of {} views; in the site's box {:.0f} m3 free, {:.0f} "
      "occupied, {:.0f} unknown",
      fs_summary.resolution_m, fs_summary.rays, fs_summary.views, fs_summary.volumes.free_m3,
      fs_summary.volumes.occupied_m3, fs_summary.volumes.unknown_m3);
}

// Stage "texture": OUT/textured/model.obj (+ .mtl and atlases) and
// OUT/textured/model.glb from the registered photos (texturing.h).
std::string TextureStage(const scenes::Mesh& mesh, const SparseModel& model, const fs::path& images,
                         const fs::path& out, const ReconstructOptions& options,
                         const std::optional<scenes::ProjectedCrs>& crs,
                         ReconstructionSummary* summary) {
  const std::vector<TextureView> views = TextureViewsOf(model, images.string());
  TexturingOptions texturing = options.texturing;
  if (texturing.threads <= 0) texturing.threads = options.mvs.threads;
  TexturingSummary s;
  const TexturedMesh textured = TextureMesh(mesh, views, texturing, &s);
  const fs::path dir = out / "textured";
  if (crs && options.georeference) {
    // Users' tools place the model by the CRS; model.json gives the offset.
    const Eigen::Vector3d offset = MeshOffsetInCrs(*options.georeference, *crs);
    const TexturedMesh in_crs = TexturedMeshInCrs(textured, *options.georeference, *crs, offset);
    WriteTexturedObj(in_crs, dir.string(), "model");
    WriteTexturedGlb(in_crs, (dir / "model.glb").string(), 0,
                     fmt::format("{} less ({:.0f}, {:.0f}, {:.0f})", crs->name(), offset.x(),
                                 offset.y(), offset.z()));
  } else {
    WriteTexturedObj(textured, dir.string(), "model");
    WriteTexturedGlb(textured, (dir / "model.glb").string());
  }
  summary->textured_obj_path = (dir / "model.obj").string();
  summary->textured_glb_path = (dir / "model.glb").string();
  summary->texturing = s;
  std::string preview;
  if (options.preview_faces > 0) {
    const TexturedMesh light =
        TexturePreview(mesh, views, texturing, options.preview_faces, options.preview_atlas_pixels);
    summary->textured_preview_path = (dir / "preview.glb").string();
    WriteTexturedGlb(light, summary->textured_preview_path, /*jpeg_quality=*/85);
    preview = fmt::format("; preview.glb: {} faces, {:.1f} MB", light.mesh.triangles.size(),
                          fs::file_size(summary->textured_preview_path) / 1e6);
  }
  std::string ortho;
  if (crs && summary->georeferenced) {
    summary->orthophoto =
        WriteOrthophoto(textured, *options.georeference, *crs, summary->georeferenced->gsd_m,
                        (out / "orthophoto.tif").string());
    ortho = fmt::format("; orthophoto.tif: {} x {} pixels of {} m, {:.0f} % covered",
                        summary->orthophoto->width, summary->orthophoto->height,
                        summary->orthophoto->pixel_m, 100 * summary->orthophoto->covered);
  }
  return fmt::format(
             "{} faces from {} photos in {} charts on {} atlas pages ({:.1f} Mpx); {} faces seen "
             "by no photo; seam gains {:.2f}-{:.2f}",
             s.faces, s.views, s.charts, s.pages, s.atlas_pixels / 1e6, s.faces_without_view,
             s.gain_min, s.gain_max) +
         preview + ortho;
}

}  // namespace

ReconstructionSummary Reconstruct(const std::string& photos_dir, const std::string& output_dir,
                                  const ReconstructOptions& options,
                                  const ProgressCallback& progress) {
  options.Check();
  const fs::path out(output_dir);
  std::vector<fs::path> photos;
  for (const std::string& p : ListPhotos(photos_dir)) photos.emplace_back(p);
  if (!options.prior_mesh.empty() && !fs::is_regular_file(options.prior_mesh))
    throw BadInputError("prior mesh " + options.prior_mesh + " does not exist");
  if (photos.size() < 3) {
    throw BadInputError(photos_dir + " holds " + std::to_string(photos.size()) +
                        " photos (JPEG, PNG or TIFF); reconstruction needs at least 3");
  }
  // A CRS PROJ does not know is refused before any work.
  std::optional<scenes::ProjectedCrs> crs;
  if (options.georeference)
    crs.emplace(options.crs, options.georeference->origin(), scenes::ParseHeights(options.heights));
  ReconstructionSummary summary;
  summary.photos = static_cast<int>(photos.size());
  std::string stage = "photos";
  auto clock = std::chrono::steady_clock::now();
  auto finish = [&](const std::string& details) {
    const auto now = std::chrono::steady_clock::now();
    summary.stages.push_back({stage, std::chrono::duration<double>(now - clock).count(), details});
    clock = now;
    WriteSummary(out, summary, "", "");
  };
  try {
    MakeDirectories(output_dir);
    const fs::path images = out / "images";
    const double downscale = StagePhotos(photos, images, options.max_image_size);
    finish(std::to_string(photos.size()) + " photos" +
           (downscale < 1 ? ", downscaled by " + std::to_string(downscale) : std::string()));

    stage = "sparse";
    std::string details;
    const SparseModel model = SparseStage(images, out, options, downscale, &summary, &details);
    finish(details);

    stage = "stereo";
    finish(StereoStage(model, images, out, options, progress, &summary));

    stage = "fusion";
    DenseMapPaths paths;
    paths.depth_dir = (out / "dense" / "stereo" / "depth_maps").string();
    paths.normal_dir = (out / "dense" / "stereo" / "normal_maps").string();
    paths.image_dir = images.string();
    FusionSummary fusion;
    const std::vector<DepthView> depth_views = LoadDepthViews(model, paths);
    const scenes::Mesh cloud = FuseDepthMaps(depth_views, {}, options.fusion, &fusion);
    if (cloud.vertices.size() < 3)
      throw Error("fusion kept " + std::to_string(cloud.vertices.size()) + " points");
    summary.fused_path = (out / "fused.ply").string();
    scenes::WriteMesh(cloud, summary.fused_path);
    summary.fused_points = fusion.points;
    finish(std::to_string(fusion.points) + " points from " +
           std::to_string(fusion.candidate_pixels) + " pixels");

    if (crs) {
      stage = "georeference";
      summary.georeferenced = WriteGeoreferencedOutputs(
          cloud, *options.georeference, *crs, MedianGroundSampling(depth_views), output_dir);
      const GeoreferencedSummary& g = *summary.georeferenced;
      finish(fmt::format(
          "fused.las: {} points in EPSG:{} ({}); dsm.tif: {} x {} cells of {} m, {:.0f} % with a "
          "height",
          g.points, g.epsg, g.crs_name, g.dsm_width, g.dsm_height, g.dsm_cell_m,
          100 * g.dsm_filled));
    }

    if (options.free_space_map) {
      stage = "free space";
      finish(FreeSpaceStage(depth_views, cloud, out, options, &summary));
    }

    stage = "meshing";
    MeshingSummary meshing;
    scenes::Mesh mesh = MeshPointCloud(cloud, options.meshing, &meshing);
    summary.mesh_path = (out / "mesh.ply").string();
    scenes::WriteMesh(mesh, summary.mesh_path);
    summary.mesh_faces = meshing.faces;
    finish(std::to_string(meshing.faces) + " faces from " + std::to_string(meshing.meshed_points) +
           " points");

    if (options.mesh_error) {
      stage = "mesh error";
      MeshErrorOptions error_options = options.mesh_error_options;
      if (error_options.threads <= 0) error_options.threads = options.mvs.threads;
      MeshErrorSummary error;
      mesh.vertex_errors = EstimateMeshError(mesh, cloud, error_options, &error);
      scenes::WriteMesh(mesh, summary.mesh_path);
      summary.mesh_error = error;
      finish(fmt::format("per vertex: mean {:.3f} m, 95 % within {:.3f} m, largest {:.3f} m",
                         error.mean_m, error.p95_m, error.max_m));
    }

    if (options.texture) {
      stage = "texture";
      finish(TextureStage(mesh, model, images, out, options, crs, &summary));
    }
  } catch (const std::exception& e) {
    WriteSummary(out, summary, stage, e.what());
    const std::string message = "reconstruction stopped at stage '" + stage + "': " + e.what();
    if (dynamic_cast<const BadInputError*>(&e)) throw BadInputError(message);
    if (dynamic_cast<const ExternalToolError*>(&e)) throw ExternalToolError(message);
    throw Error(message);
  }
  return summary;
}

}  // namespace aeroscan::reconstruction
