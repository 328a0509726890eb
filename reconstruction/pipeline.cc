#include "reconstruction/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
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
#include "reconstruction/descriptor_matching.h"
#include "reconstruction/internal/resume.h"
#include "reconstruction/levelled_alignment.h"
#include "reconstruction/sparse_model.h"
#include "reconstruction/view_selection.h"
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

nlohmann::json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d Vector(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

nlohmann::json SummaryJson(const ReconstructionSummary& s) {
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedPhoto& p : s.skipped_photos)
    skipped.push_back({{"name", p.name}, {"reason", p.reason}});
  nlohmann::json cameras = nlohmann::json::array();
  for (const CameraGroup& c : s.cameras)
    cameras.push_back({{"label", c.label},
                       {"width", c.width},
                       {"height", c.height},
                       {"scale", c.scale},
                       {"photos", c.photos}});
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& stage : s.stages) {
    stages.push_back({{"name", stage.name},
                      {"seconds", stage.seconds},
                      {"details", stage.details},
                      {"resumed", stage.resumed}});
  }
  nlohmann::json j = {
      {"schema", "aeroscan.reconstruction"},
      {"version", 1},
      {"photos", s.photos},
      {"skipped_photos", skipped},
      {"downscale", s.downscale},
      {"cameras", cameras},
      {"turned_photos", s.turned_photos},
      {"registered", s.registered},
      {"sparse_points", s.sparse_points},
      {"reference_rms_m", s.reference_rms_m},
      {"aligned_rms_m", s.aligned_rms_m},
      {"ground_control_rms_m", s.ground_control_rms_m},
      {"ground_control_marks", s.ground_control_marks},
      {"gps_altitudes_not_used", s.altitude_problem},
      {"depth_maps", s.depth_maps},
      {"fused_points", s.fused_points},
      {"mesh_faces", s.mesh_faces},
      {"stages", stages},
      {"colmap_logs", s.sparse_dir.empty()
                          ? std::string()
                          : (fs::path(s.sparse_dir).parent_path() / "colmap" / "logs").string()},
      {"frame", "local ENU metres"}};
  if (s.free_space) {
    const FreeSpaceSummary& f = *s.free_space;
    j["free_space"] = {{"path", s.free_space_path},
                       {"resolution_m", f.resolution_m},
                       {"views", f.views},
                       {"rays", f.rays},
                       {"box_min", Vector(f.box_lo)},
                       {"box_max", Vector(f.box_hi)},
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
    j["georeferenced"] = {{"epsg", g.epsg},
                          {"crs", g.crs_name},
                          {"las", g.las_path},
                          {"dsm", g.dsm_path},
                          {"model_json", g.model_json_path},
                          {"points", g.points},
                          {"gsd_m", g.gsd_m},
                          {"dsm_cell_m", g.dsm_cell_m},
                          {"dsm_width", g.dsm_width},
                          {"dsm_height", g.dsm_height},
                          {"dsm_filled", g.dsm_filled},
                          {"origin_in_crs", Vector(g.origin_projected)},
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
                     {"gain_min", t.gain_min},
                     {"gain_max", t.gain_max},
                     {"seconds", t.seconds}};
  }
  if (s.position_sigma_m) j["position_sigma_m"] = Vector(*s.position_sigma_m);
  return j;
}

// The keys of summary.json each stage fills: what its record keeps, and
// what a resumed run takes from it.
const std::map<std::string, std::vector<std::string>>& StageSummaryKeys() {
  static const std::map<std::string, std::vector<std::string>> keys = {
      {"photos", {"photos", "skipped_photos", "downscale", "cameras", "turned_photos"}},
      {"sparse",
       {"registered", "sparse_points", "reference_rms_m", "aligned_rms_m", "position_sigma_m",
        "ground_control_rms_m", "ground_control_marks", "gps_altitudes_not_used"}},
      {"stereo", {"depth_maps"}},
      {"fusion", {"fused_points"}},
      {"georeference", {"georeferenced"}},
      {"free space", {"free_space"}},
      {"meshing", {"mesh_faces"}},
      {"mesh error", {"mesh_error"}},
      {"texture", {"textured", "orthophoto"}}};
  return keys;
}

nlohmann::json StageSummaryPart(const std::string& stage, const ReconstructionSummary& s) {
  const nlohmann::json all = SummaryJson(s);
  nlohmann::json part = nlohmann::json::object();
  for (const std::string& key : StageSummaryKeys().at(stage))
    if (all.contains(key)) part[key] = all[key];
  return part;
}

// The inverse of StageSummaryPart, with the paths made from `out` (the
// record may come from a run given OUT by another relative path).
void RestoreStageSummary(const std::string& stage, const nlohmann::json& j, const fs::path& out,
                         ReconstructionSummary* s) {
  const auto get = [&](const char* key, auto* value) {
    if (j.contains(key)) *value = j.at(key).get<std::decay_t<decltype(*value)>>();
  };
  if (stage == "photos") {
    get("photos", &s->photos);
    get("downscale", &s->downscale);
    get("turned_photos", &s->turned_photos);
    s->cameras.clear();
    for (const auto& c : j.value("cameras", nlohmann::json::array()))
      s->cameras.push_back({c.at("label").get<std::string>(), c.at("width").get<int>(),
                            c.at("height").get<int>(), c.at("scale").get<double>(),
                            c.at("photos").get<std::vector<std::string>>()});
    s->skipped_photos.clear();
    for (const auto& p : j.value("skipped_photos", nlohmann::json::array()))
      s->skipped_photos.push_back(
          {p.at("name").get<std::string>(), p.at("reason").get<std::string>()});
  } else if (stage == "sparse") {
    get("registered", &s->registered);
    get("sparse_points", &s->sparse_points);
    get("reference_rms_m", &s->reference_rms_m);
    get("aligned_rms_m", &s->aligned_rms_m);
    get("ground_control_rms_m", &s->ground_control_rms_m);
    get("ground_control_marks", &s->ground_control_marks);
    get("gps_altitudes_not_used", &s->altitude_problem);
    if (j.contains("position_sigma_m")) s->position_sigma_m = Vector(j.at("position_sigma_m"));
  } else if (stage == "stereo") {
    get("depth_maps", &s->depth_maps);
  } else if (stage == "fusion") {
    get("fused_points", &s->fused_points);
  } else if (stage == "meshing") {
    get("mesh_faces", &s->mesh_faces);
  } else if (stage == "georeference" && j.contains("georeferenced")) {
    const nlohmann::json& g = j.at("georeferenced");
    GeoreferencedSummary r;
    r.epsg = g.at("epsg").get<int>();
    r.crs_name = g.at("crs").get<std::string>();
    r.las_path = (out / "fused.las").string();
    r.dsm_path = (out / "dsm.tif").string();
    r.model_json_path = (out / "model.json").string();
    r.points = g.at("points").get<long>();
    r.gsd_m = g.at("gsd_m").get<double>();
    r.dsm_cell_m = g.at("dsm_cell_m").get<double>();
    r.dsm_width = g.at("dsm_width").get<int>();
    r.dsm_height = g.at("dsm_height").get<int>();
    r.dsm_filled = g.at("dsm_filled").get<double>();
    r.origin_projected = Vector(g.at("origin_in_crs"));
    r.convergence_deg = g.at("meridian_convergence_deg").get<double>();
    s->georeferenced = r;
  } else if (stage == "free space" && j.contains("free_space")) {
    const nlohmann::json& f = j.at("free_space");
    FreeSpaceSummary r;
    r.resolution_m = f.at("resolution_m").get<double>();
    r.views = f.at("views").get<int>();
    r.rays = f.at("rays").get<long>();
    r.box_lo = Vector(f.at("box_min"));
    r.box_hi = Vector(f.at("box_max"));
    r.volumes.free_m3 = f.at("free_m3").get<double>();
    r.volumes.occupied_m3 = f.at("occupied_m3").get<double>();
    r.volumes.unknown_m3 = f.at("unknown_m3").get<double>();
    r.seconds = f.at("seconds").get<double>();
    s->free_space = r;
    s->free_space_path = (out / "free_space.bt").string();
  } else if (stage == "mesh error" && j.contains("mesh_error")) {
    const nlohmann::json& e = j.at("mesh_error");
    MeshErrorSummary r;
    r.mean_m = e.at("mean_m").get<double>();
    r.p95_m = e.at("p95_m").get<double>();
    r.max_m = e.at("max_m").get<double>();
    r.thin_vertices = e.at("thin_vertices").get<long>();
    r.unsupported_vertices = e.at("unsupported_vertices").get<long>();
    r.point_spacing_m = e.at("point_spacing_m").get<double>();
    r.seconds = e.at("seconds").get<double>();
    s->mesh_error = r;
  } else if (stage == "texture" && j.contains("textured")) {
    const nlohmann::json& t = j.at("textured");
    TexturingSummary r;
    r.faces = t.at("faces").get<long>();
    r.views = t.at("photos").get<int>();
    r.charts = t.at("charts").get<int>();
    r.pages = t.at("atlas_pages").get<int>();
    r.atlas_pixels = t.at("atlas_pixels").get<long>();
    r.faces_without_view = t.at("faces_without_view").get<long>();
    r.faces_relabelled = t.at("faces_relabelled").get<long>();
    r.gain_min = t.at("gain_min").get<double>();
    r.gain_max = t.at("gain_max").get<double>();
    r.seconds = t.at("seconds").get<double>();
    s->texturing = r;
    s->textured_obj_path = (out / "textured" / "model.obj").string();
    s->textured_glb_path = (out / "textured" / "model.glb").string();
    if (!t.at("preview_glb").get<std::string>().empty())
      s->textured_preview_path = (out / "textured" / "preview.glb").string();
    if (j.contains("orthophoto")) {
      const nlohmann::json& o = j.at("orthophoto");
      OrthophotoSummary p;
      p.path = (out / "orthophoto.tif").string();
      p.pixel_m = o.at("pixel_m").get<double>();
      p.width = o.at("width").get<int>();
      p.height = o.at("height").get<int>();
      p.covered = o.at("covered").get<double>();
      s->orthophoto = p;
    }
  }
}

void WriteSummary(const fs::path& out, const ReconstructionSummary& s,
                  const std::string& failed_stage, const std::string& error) {
  nlohmann::json j = SummaryJson(s);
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
  if (!ground_control.empty() && (!known_poses_dir.empty() || !reference_positions.empty()))
    throw BadInputError(
        "ground control georegisters the mapper's model: give it without known poses and "
        "reference positions");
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

// A photo that decodes, at 1/8 of its size (cheap for JPEGs, and enough to
// tell sizes apart), and whether OpenCV turned it by its EXIF orientation
// (COLMAP reads the stored pixels, so it gets an upright copy).
struct ProbedPhoto {
  fs::path path;
  cv::Size probe;
  bool turned = false;
};

// The known intrinsics of a photo at its size as shown: its own, else the
// set's when they are of its size.
std::optional<scenes::Camera> CameraOfPhoto(const ColmapOptions& colmap, const ProbedPhoto& photo) {
  const auto own = colmap.photo_cameras.find(photo.path.filename().string());
  if (own != colmap.photo_cameras.end()) return own->second;
  const auto& k = colmap.known_camera;
  if (k && (k->width + 7) / 8 == photo.probe.width && (k->height + 7) / 8 == photo.probe.height)
    return k;
  return std::nullopt;
}

// Photos of one camera as found in the folder, before staging.
struct FoundCamera {
  std::optional<scenes::Camera> camera;  // at the photos' size
  std::vector<ProbedPhoto> photos;
};

std::string CameraKey(const ProbedPhoto& photo, const std::optional<scenes::Camera>& c) {
  std::string key = fmt::format("{}x{}", photo.probe.width, photo.probe.height);
  if (c)
    key += fmt::format("|{}|{}|{}x{}|{}|{}|{}|{}|{}|{}|{}|{}|{}", c->make, c->model, c->width,
                       c->height, c->fx, c->fy, c->cx, c->cy, c->k1, c->k2, c->p1, c->p2, c->k3);
  return key;
}

std::string SizeOf(const fs::path& photo) {
  const cv::Mat image = cv::imread(photo.string(), cv::IMREAD_GRAYSCALE);
  return std::to_string(image.cols) + "x" + std::to_string(image.rows);
}

// The photos that decode, grouped by camera (most photos first); the
// others are skipped with the reason. A camera with fewer than three
// photos cannot be calibrated, so a mix with one is refused.
std::vector<FoundCamera> FindCameras(const std::vector<fs::path>& photos,
                                     const ColmapOptions& colmap,
                                     std::vector<SkippedPhoto>* skipped) {
  std::vector<FoundCamera> cameras;
  std::map<std::string, size_t> index;
  size_t usable = 0;
  for (const fs::path& p : photos) {
    ProbedPhoto photo{p, {}, false};
    const cv::Mat shown = cv::imread(p.string(), cv::IMREAD_REDUCED_GRAYSCALE_8);
    if (shown.empty()) {
      skipped->push_back({p.filename().string(), "does not decode (corrupt, or not an image)"});
      continue;
    }
    const cv::Mat stored =
        cv::imread(p.string(), cv::IMREAD_REDUCED_GRAYSCALE_8 | cv::IMREAD_IGNORE_ORIENTATION);
    photo.probe = shown.size();
    photo.turned = stored.size() != shown.size() || cv::norm(stored, shown, cv::NORM_INF) > 0;
    const std::optional<scenes::Camera> camera = CameraOfPhoto(colmap, photo);
    const auto [it, added] = index.emplace(CameraKey(photo, camera), cameras.size());
    if (added) cameras.push_back({camera, {}});
    cameras[it->second].photos.push_back(photo);
    ++usable;
  }
  if (usable < 3) {
    throw BadInputError(
        std::to_string(usable) + " of " + std::to_string(photos.size()) + " photos decode" +
        (skipped->empty() ? std::string()
                          : " (" + skipped->front().name + " " + skipped->front().reason + ")") +
        "; reconstruction needs at least 3");
  }
  std::stable_sort(cameras.begin(), cameras.end(), [](const FoundCamera& a, const FoundCamera& b) {
    return a.photos.size() > b.photos.size();
  });
  for (const FoundCamera& c : cameras) {
    if (c.photos.size() >= 3) continue;
    const fs::path& odd = c.photos.front().path;
    const fs::path& most = cameras.front().photos.front().path;
    throw BadInputError(fmt::format(
        "photo {} is {}{} and only {} of {} photos share its camera (size and intrinsics; {} "
        "is {}): a camera needs at least 3 photos to calibrate; leave it out or add more of its "
        "photos",
        odd.string(), SizeOf(odd),
        c.camera ? " (" + c.camera->make + " " + c.camera->model + ")" : "", c.photos.size(),
        usable, most.filename().string(), SizeOf(most)));
  }
  return cameras;
}

// The photos that decode into `images`: links, or upright (and, above
// max_image_size, downscaled) copies. Returns one group per camera, with
// its photos' size and scale there; `turned` counts the upright copies.
std::vector<CameraGroup> StagePhotos(const std::vector<fs::path>& photos, const fs::path& images,
                                     const ColmapOptions& colmap, int max_image_size,
                                     std::vector<SkippedPhoto>* skipped, int* turned) {
  // Everything is checked before the folder of an earlier run is touched.
  const std::vector<FoundCamera> cameras = FindCameras(photos, colmap, skipped);
  fs::remove_all(images);
  MakeDirectories(images.string());
  std::vector<CameraGroup> groups;
  *turned = 0;
  for (const FoundCamera& found : cameras) {
    CameraGroup group;
    cv::Size original;
    if (found.camera) original = cv::Size(found.camera->width, found.camera->height);
    for (const ProbedPhoto& photo : found.photos) {
      const fs::path staged = images / photo.path.filename();
      if (!photo.turned && max_image_size <= 0) {
        fs::create_symlink(fs::absolute(photo.path), staged);
        if (original.width == 0)
          original = cv::imread(photo.path.string(), cv::IMREAD_GRAYSCALE).size();
      } else {
        cv::Mat image = cv::imread(photo.path.string(), cv::IMREAD_COLOR);
        if (image.empty()) throw BadInputError("cannot read photo " + photo.path.string());
        if (original.width == 0) original = image.size();
        const int longer = std::max(image.cols, image.rows);
        if (max_image_size > 0 && longer > max_image_size) {
          group.scale = static_cast<double>(max_image_size) / longer;
          cv::resize(image, image, cv::Size(), group.scale, group.scale, cv::INTER_AREA);
        }
        if (!cv::imwrite(staged.string(), image)) throw IoError("cannot write " + staged.string());
        if (photo.turned) ++*turned;
      }
      group.photos.push_back(photo.path.filename().string());
    }
    group.width = static_cast<int>(std::lround(original.width * group.scale));
    group.height = static_cast<int>(std::lround(original.height * group.scale));
    const std::string size = std::to_string(original.width) + "x" + std::to_string(original.height);
    const std::string name =
        found.camera ? found.camera->make +
                           (found.camera->make.empty() || found.camera->model.empty() ? "" : " ") +
                           found.camera->model
                     : "";
    group.label = name.empty() ? size : name + " " + size;
    groups.push_back(std::move(group));
  }
  return groups;
}

// COLMAP's options with the known poses' camera as the known camera, at
// the photos' own size.
ColmapOptions ColmapOptionsFor(const ReconstructOptions& options) {
  ColmapOptions colmap = options.colmap;
  if (!options.known_poses_dir.empty()) {
    const SparseModel known = ReadSparseModel(options.known_poses_dir);
    if (known.cameras.size() != 1)
      throw BadInputError(options.known_poses_dir + ": known poses must share one camera");
    colmap.known_camera = known.cameras.begin()->second;
  }
  return colmap;
}

// The known intrinsics of a staged group's photos, at their staged size.
std::optional<scenes::Camera> CameraOfGroup(const ColmapOptions& colmap, const CameraGroup& group) {
  std::optional<scenes::Camera> camera;
  const auto own = colmap.photo_cameras.find(group.photos.front());
  if (own != colmap.photo_cameras.end()) {
    camera = own->second;
  } else if (const auto& k = colmap.known_camera;
             k && std::lround(k->width * group.scale) == group.width &&
             std::lround(k->height * group.scale) == group.height) {
    camera = k;
  }
  // Intrinsics given at the photos' size follow them into OUT/images.
  if (camera && group.scale < 1) camera = camera->Scaled(group.width);
  return camera;
}

// The pairs kAuto matches: overlapping views when poses are known, the
// nearest reference positions when there are more photos than neighbours,
// else every pair up to exhaustive_max_images photos, else each photo with
// the next sequential_overlap in name (flight) order and, as COLMAP's
// sequential matcher's quadratic overlap does, with the photos 2^k after
// it for k < sequential_overlap. Empty when the options name a COLMAP
// matcher.
std::vector<std::pair<std::string, std::string>> PairsToMatch(const std::string& database,
                                                              const ReconstructOptions& options,
                                                              const ColmapOptions& colmap,
                                                              int photos, MatcherKind* kind) {
  *kind = colmap.matcher;
  if (colmap.matcher != MatcherKind::kAuto) return {};
  if (!options.known_poses_dir.empty()) {
    *kind = MatcherKind::kListedPairs;
    return NearbyPairs(PositionsFromPoses(ReadSparseModel(options.known_poses_dir)),
                       colmap.known_pose_neighbors);
  }
  if (!options.reference_positions.empty() && photos > colmap.spatial_max_neighbors + 1) {
    // From the reference positions rather than COLMAP's spatial_matcher,
    // which needs the EXIF GPS that downscaling drops.
    *kind = MatcherKind::kListedPairs;
    return NearbyPairs(PositionsFromReferences(options.reference_positions),
                       colmap.spatial_max_neighbors);
  }
  std::vector<std::string> names;
  for (const auto& [name, id] : ReadDatabaseImageIds(database)) names.push_back(name);
  std::vector<std::pair<std::string, std::string>> pairs;
  const bool exhaustive = static_cast<int>(names.size()) <= colmap.exhaustive_max_images;
  *kind = exhaustive ? MatcherKind::kExhaustive : MatcherKind::kSequential;
  for (size_t i = 0; i < names.size(); ++i) {
    const size_t last =
        exhaustive ? names.size() : std::min(names.size(), i + 1 + colmap.sequential_overlap);
    for (size_t j = i + 1; j < last; ++j) pairs.emplace_back(names[i], names[j]);
    if (exhaustive) continue;
    for (int k = 0; k < colmap.sequential_overlap && k < 30; ++k) {
      const size_t j = i + (size_t{1} << k);
      if (j >= names.size()) break;
      if (j >= last) pairs.emplace_back(names[i], names[j]);
    }
  }
  return pairs;
}

// Feature matching into the database; returns the kind used and the words
// for the stage's line.
MatcherKind MatchPhotos(ColmapDriver& driver, const std::string& database,
                        const ReconstructOptions& options, const ColmapOptions& colmap, int photos,
                        std::string* words) {
  MatcherKind kind = MatcherKind::kAuto;
  const auto pairs = PairsToMatch(database, options, colmap, photos, &kind);
  if (pairs.empty()) return driver.Match(database, photos, !options.reference_positions.empty());
  if (colmap.match_descriptors) {
    // Our exact matcher for the putative matches; COLMAP then verifies
    // each pair's geometry, as it would its own matches.
    DescriptorMatchOptions match;
    match.threads = colmap.threads;
    const DescriptorMatchSummary matched = MatchDatabasePairs(database, pairs, match);
    *words = fmt::format(" ({} pairs, {} putative matches in {:.1f} s on {})", matched.pairs,
                         matched.matches, matched.seconds, matched.kernel);
  } else {
    *words = fmt::format(" ({} pairs, COLMAP's matcher)", pairs.size());
  }
  driver.MatchPairs(database, pairs);
  return kind;
}

// Poses into `posed`: the known ones triangulated (rewritten at the staged
// photos' resolution first), or the mapper's model, aligned to the
// reference positions when there are any.
std::string PosePhotos(ColmapDriver& driver, const std::string& database, const fs::path& images,
                       const fs::path& out, const ReconstructOptions& options,
                       const CameraGroup& group, const std::optional<scenes::Camera>& camera,
                       const fs::path& posed) {
  if (!options.known_poses_dir.empty()) {
    std::string known_dir = options.known_poses_dir;
    if (group.scale < 1) {
      const SparseModel known = ReadSparseModel(options.known_poses_dir);
      std::vector<scenes::ColmapImage> list;
      for (const auto& [id, image] : known.images) list.push_back({id, 1, image.name, image.pose});
      known_dir = (out / "colmap" / "known_scaled").string();
      scenes::WriteColmapTextModel(known_dir, *camera, list);
    }
    driver.TriangulateKnownPoses(database, images.string(), known_dir, posed.string());
    return "";
  }
  // The mapper's folder holds one model per connected part; an earlier
  // run's there would compete with this run's for the largest.
  fs::remove_all(out / "colmap" / "mapper");
  const std::string mapped =
      driver.Map(database, images.string(), (out / "colmap" / "mapper").string());
  if (!options.reference_positions.empty() && !options.horizontal_georegistration) {
    driver.AlignToReference(mapped, options.reference_positions, posed.string(),
                            options.alignment_max_error_m);
  } else {
    fs::copy(mapped, posed, fs::copy_options::recursive);
  }
  return mapped;
}

std::map<std::string, Eigen::Vector3d> ReferenceCentres(const std::string& path) {
  std::map<std::string, Eigen::Vector3d> centres;
  for (const PhotoPosition& p : PositionsFromReferences(path)) centres[p.name] = p.centre;
  return centres;
}

// The mapper's model placed east and north by the reference positions,
// levelled and given heights by itself, for GPS altitudes that are wrong
// (`why`). Returns the stage's words on it.
std::string GeoregisterHorizontally(SparseModel& model, const ReconstructOptions& options,
                                    const std::string& why, const fs::path& sparse,
                                    ReconstructionSummary* summary) {
  const LevelledAlignment fit =
      AlignHorizontally(model, ReferenceCentres(options.reference_positions));
  if (fit.horizontal_rms_m > options.alignment_max_error_m)
    throw Error(fmt::format(
        "the model does not fit the photos' GPS positions: camera centres {:.2f} m RMS from them "
        "east and north (limit {:.2f} m); fly more photos with more overlap, or check the GPS",
        fit.horizontal_rms_m, options.alignment_max_error_m));
  WriteSparseModelText(model, sparse.string());
  summary->reference_rms_m = summary->aligned_rms_m = fit.horizontal_rms_m;
  summary->altitude_problem = why;
  return fmt::format(
      ", georegistered horizontally to {} GPS positions ({:.3f} m RMS east and north), up from "
      "{}, heights from the model with its ground at 0: GPS altitudes not used ({})",
      fit.matched, fit.horizontal_rms_m, fit.up_from, why);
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
                        const ReconstructOptions& options, ReconstructionSummary* summary,
                        std::string* details) {
  const ColmapOptions colmap = ColmapOptionsFor(options);
  ColmapDriver driver(colmap, (out / "colmap").string());
  const std::string database = (out / "colmap" / "database.db").string();
  fs::remove(database);
  // One COLMAP camera per group, each with its intrinsics and SIFT octave.
  std::set<int> octaves;
  std::map<std::string, double> photo_scale;
  for (const CameraGroup& group : summary->cameras) {
    driver.ExtractFeatures(images.string(), database, group.photos, CameraOfGroup(colmap, group),
                           std::max(group.width, group.height));
    octaves.insert(driver.first_octave());
    for (const std::string& name : group.photos) photo_scale[name] = group.scale;
  }
  std::string matching;
  const MatcherKind matcher =
      MatchPhotos(driver, database, options, colmap, summary->photos, &matching);
  const fs::path sparse = out / "sparse";
  fs::remove_all(sparse);
  // With position priors the aligned model is kept apart, the adjusted one
  // becomes sparse/.
  const bool adjust = options.known_poses_dir.empty() && options.position_sigma_m.has_value() &&
                      !options.horizontal_georegistration;
  const fs::path aligned = adjust ? out / "colmap" / "aligned" : sparse;
  if (adjust) fs::remove_all(aligned);
  const std::string mapped =
      PosePhotos(driver, database, images, out, options, summary->cameras.front(),
                 CameraOfGroup(colmap, summary->cameras.front()), aligned);
  SparseModel model = ReadSparseModel(aligned.string());
  summary->registered = static_cast<int>(model.images.size());
  summary->sparse_points = static_cast<long>(model.points.size());
  summary->sparse_dir = sparse.string();
  const bool georegistered =
      options.known_poses_dir.empty() && !options.reference_positions.empty();
  std::string alignment;
  if (georegistered && options.horizontal_georegistration) {
    alignment = GeoregisterHorizontally(model, options, options.altitude_problem, sparse, summary);
  } else if (georegistered) {
    // Altitudes that disagree with the model far more than the positions
    // do bend nothing in a similarity, but say the heights are not to be
    // trusted: the model's own vertical is.
    const ResidualSplit split =
        SplitResiduals(model, ReferenceCentres(options.reference_positions));
    if (!options.trust_altitudes && split.matched >= 3 &&
        split.vertical_rms_m > std::max(1.0, 3 * split.horizontal_rms_m)) {
      model = ReadSparseModel(mapped);
      alignment = GeoregisterHorizontally(
          model, options,
          fmt::format("they disagree with the model by {:.2f} m RMS against {:.2f} m east and "
                      "north",
                      split.vertical_rms_m, split.horizontal_rms_m),
          sparse, summary);
    } else {
      alignment = CheckAndAdjustGeoregistration(model, options, sparse, summary);
    }
  }
  if (options.known_poses_dir.empty() && !options.ground_control.empty()) {
    const GroundControlFit fit = AlignToGroundControl(model, options.ground_control, photo_scale,
                                                      options.alignment_max_error_m);
    WriteSparseModelText(model, sparse.string());
    summary->ground_control_rms_m = fit.rms_m;
    summary->ground_control_marks = fit.marks;
    alignment += fmt::format(
        ", georegistered to {} ground control marks ({:.3f} m RMS, {} {:.3f} m the worst{})",
        fit.marks, fit.rms_m, fit.worst_mark, fit.largest_m,
        fit.unused.empty()
            ? ""
            : fmt::format("; {} seen in fewer than two registered photos", fit.unused.size()));
  }
  const std::string sift = octaves.size() > 1     ? "on the smaller cameras' photos doubled"
                           : *octaves.begin() < 0 ? "on the photos doubled"
                                                  : "at the photos' own size";
  *details = std::to_string(summary->registered) + " of " + std::to_string(summary->photos) +
             " registered, " + std::to_string(summary->sparse_points) + " points, " +
             (summary->cameras.size() > 1 ? std::to_string(summary->cameras.size()) + " cameras, "
                                          : std::string()) +
             "SIFT " + sift + ", " + MatcherName(matcher) + " matching" + matching + alignment +
             "; COLMAP's logs in " + (out / "colmap" / "logs").string();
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
         (mvs.workers > 1 ? " over " + std::to_string(mvs.workers) + " views at once"
                          : std::string()) +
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

namespace {

// Throws BadInputError when `records` belong to photos other than those of
// fingerprint `photo_set`.
void RefuseOtherPhotos(const StageRecords& records, const std::string& photo_set,
                       const std::string& photos_dir, const std::string& output_dir) {
  const StageRecord* first = records.Find("photos");
  if (first && first->summary.value("photo_set", "") != photo_set)
    throw BadInputError(output_dir + " holds a reconstruction of other photos than " + photos_dir +
                        ": give a new output folder, or leave out --resume and --from to start " +
                        "this one over");
}

}  // namespace

void CheckResume(const std::string& photos_dir, const std::string& output_dir,
                 const ReconstructOptions& options) {
  if (!options.from_stage.empty()) StageNamed(options.from_stage);
  if (!options.resume && options.from_stage.empty()) return;
  const StageRecords records(output_dir, {"photos"});
  if (!records.Find("photos")) return;
  std::vector<fs::path> photos;
  for (const std::string& p : ListPhotos(photos_dir)) photos.emplace_back(p);
  RefuseOtherPhotos(records, PhotoSetFingerprint(photos).Hex(), photos_dir, output_dir);
}

ReconstructionSummary Reconstruct(const std::string& photos_dir, const std::string& output_dir,
                                  const ReconstructOptions& options,
                                  const ProgressCallback& progress,
                                  const StageCallback& stage_done) {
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

  // What an earlier run of this folder finished, and whether it may be kept.
  const std::string from = options.from_stage.empty() ? "" : StageNamed(options.from_stage);
  const bool reuse = options.resume || !from.empty();
  if (!from.empty()) {
    const bool runs =
        (from != "georeference" || crs) && (from != "free space" || options.free_space_map) &&
        (from != "mesh error" || options.mesh_error) && (from != "texture" || options.texture);
    if (!runs)
      throw BadInputError("--from " + options.from_stage + ": this run has no such stage (" +
                          "it is turned off, or there is no georeference)");
  }
  StageRecords records(out, ReconstructionStages());
  std::string upstream = PhotoSetFingerprint(photos).Hex();
  if (reuse) RefuseOtherPhotos(records, upstream, photos_dir, output_dir);

  ReconstructionSummary summary;
  summary.photos = static_cast<int>(photos.size());
  summary.sparse_dir = (out / "sparse").string();
  summary.fused_path = (out / "fused.ply").string();
  summary.mesh_path = (out / "mesh.ply").string();
  const fs::path images = out / "images";
  DenseMapPaths paths;
  paths.depth_dir = (out / "dense" / "stereo" / "depth_maps").string();
  paths.normal_dir = (out / "dense" / "stereo" / "normal_maps").string();
  paths.image_dir = images.string();

  // What later stages read, from the files earlier stages wrote, so that a
  // resumed run computes from exactly what an uninterrupted one does.
  std::optional<SparseModel> model;
  std::optional<std::vector<DepthView>> depth_views;
  std::optional<scenes::Mesh> cloud, mesh;
  const auto sparse_model = [&]() -> const SparseModel& {
    if (!model) model = ReadSparseModel(summary.sparse_dir);
    return *model;
  };
  std::vector<std::string> view_names;
  const auto views = [&]() -> const std::vector<DepthView>& {
    if (!depth_views) depth_views = LoadDepthViews(sparse_model(), paths, &view_names);
    return *depth_views;
  };
  const auto fused = [&]() -> const scenes::Mesh& {
    if (!cloud) cloud = scenes::ReadPointCloud(summary.fused_path);
    return *cloud;
  };
  const auto surface = [&]() -> const scenes::Mesh& {
    if (!mesh) mesh = scenes::ReadMesh(summary.mesh_path);
    return *mesh;
  };

  std::string stage = "photos";
  bool from_reached = false;
  // Runs a stage unless its record from an earlier run still holds (with
  // --resume or --from), then records it; `work` returns its one line.
  const auto run = [&](const std::string& name, const std::vector<std::string>& files,
                       const std::function<std::string()>& work) {
    stage = name;
    from_reached = from_reached || name == from;
    const std::string input = StageSettings(name, options).Add(upstream).Hex();
    std::optional<StageRecord> record;
    if (reuse && !from_reached) record = records.Finished(name, input);
    if (record) {
      RestoreStageSummary(name, record->summary, out, &summary);
      summary.stages.push_back({name, record->seconds, record->details, true});
    } else {
      records.Forget(name);
      const auto start = std::chrono::steady_clock::now();
      const std::string details = work();
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      summary.stages.push_back({name, seconds, details, false});
      StageRecord finished{name, input, {}, seconds, details, StageSummaryPart(name, summary)};
      if (name == "photos") finished.summary["photo_set"] = upstream;
      record = records.Finish(std::move(finished), files);
    }
    Fingerprint next;
    next.Add(upstream);
    for (const auto& [path, fingerprint] : record->files) next.Add(path).Add(fingerprint);
    upstream = next.Hex();
    WriteSummary(out, summary, "", "");
    if (stage_done) stage_done(summary.stages.back());
  };

  try {
    MakeDirectories(output_dir);
    run("photos", {"images"}, [&] {
      summary.skipped_photos.clear();
      summary.cameras =
          StagePhotos(photos, images, ColmapOptionsFor(options), options.max_image_size,
                      &summary.skipped_photos, &summary.turned_photos);
      if (!options.known_poses_dir.empty() && summary.cameras.size() > 1)
        throw BadInputError(fmt::format(
            "{} holds photos of {} cameras ({} and {}); known poses ({}) have one camera",
            photos_dir, summary.cameras.size(), summary.cameras[0].label, summary.cameras[1].label,
            options.known_poses_dir));
      summary.downscale = summary.cameras.front().scale;
      summary.photos = static_cast<int>(photos.size() - summary.skipped_photos.size());
      std::string words = std::to_string(summary.photos) + " photos";
      if (summary.cameras.size() > 1) {
        words += fmt::format(", {} cameras", summary.cameras.size());
        for (size_t i = 0; i < summary.cameras.size(); ++i)
          words += fmt::format("{} {} ({})", i ? "," : ":", summary.cameras[i].label,
                               summary.cameras[i].photos.size());
      }
      if (summary.turned_photos > 0)
        words +=
            fmt::format(", {} turned upright by their EXIF orientation", summary.turned_photos);
      if (summary.downscale < 1) words += ", downscaled by " + std::to_string(summary.downscale);
      for (const SkippedPhoto& p : summary.skipped_photos)
        words += "; skipped " + p.name + ": " + p.reason;
      return words;
    });

    run("sparse", {"sparse"}, [&] {
      std::string details;
      SparseStage(images, out, options, &summary, &details);
      model.reset();
      return details;
    });

    run("stereo", {"dense"}, [&] {
      fs::remove_all(out / "dense");
      depth_views.reset();
      return StereoStage(sparse_model(), images, out, options, progress, &summary);
    });

    run("fusion", {"fused.ply"}, [&] {
      FusionSummary fusion;
      std::vector<std::vector<int>> neighbours;
      if (options.fusion.max_neighbours > 0) {
        views();
        neighbours =
            CovisibleViews(sparse_model(), view_names, options.fusion.neighbour_min_shared_points,
                           options.fusion.max_neighbours);
      }
      const scenes::Mesh points = FuseDepthMaps(views(), neighbours, options.fusion, &fusion);
      if (points.vertices.size() < 3)
        throw Error("fusion kept " + std::to_string(points.vertices.size()) + " points");
      scenes::WriteMesh(points, summary.fused_path);
      cloud.reset();
      summary.fused_points = fusion.points;
      return std::to_string(fusion.points) + " points from " +
             std::to_string(fusion.candidate_pixels) + " pixels";
    });

    if (crs) {
      run("georeference", {"fused.las", "dsm.tif", "model.json"}, [&] {
        summary.georeferenced = WriteGeoreferencedOutputs(
            fused(), *options.georeference, *crs, MedianGroundSampling(views()), output_dir);
        const GeoreferencedSummary& g = *summary.georeferenced;
        return fmt::format(
            "fused.las: {} points in EPSG:{} ({}); dsm.tif: {} x {} cells of {} m, {:.0f} % with "
            "a height",
            g.points, g.epsg, g.crs_name, g.dsm_width, g.dsm_height, g.dsm_cell_m,
            100 * g.dsm_filled);
      });
    }

    if (options.free_space_map) {
      run("free space", {"free_space.bt"},
          [&] { return FreeSpaceStage(views(), fused(), out, options, &summary); });
    }

    run("meshing", {"mesh.ply"}, [&] {
      MeshingSummary meshing;
      scenes::WriteMesh(MeshPointCloud(fused(), options.meshing, &meshing), summary.mesh_path);
      mesh.reset();
      summary.mesh_faces = meshing.faces;
      return std::to_string(meshing.faces) + " faces from " +
             std::to_string(meshing.meshed_points) + " points";
    });

    if (options.mesh_error) {
      run("mesh error", {"mesh.ply"}, [&] {
        MeshErrorOptions error_options = options.mesh_error_options;
        if (error_options.threads <= 0) error_options.threads = options.mvs.threads;
        MeshErrorSummary error;
        scenes::Mesh with_errors = surface();
        with_errors.vertex_errors = EstimateMeshError(with_errors, fused(), error_options, &error);
        scenes::WriteMesh(with_errors, summary.mesh_path);
        mesh.reset();
        summary.mesh_error = error;
        return fmt::format("per vertex: mean {:.3f} m, 95 % within {:.3f} m, largest {:.3f} m",
                           error.mean_m, error.p95_m, error.max_m);
      });
    }

    if (options.texture) {
      run("texture", {"textured", "orthophoto.tif"}, [&] {
        fs::remove_all(out / "textured");
        fs::remove(out / "orthophoto.tif");
        return TextureStage(surface(), sparse_model(), images, out, options, crs, &summary);
      });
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
