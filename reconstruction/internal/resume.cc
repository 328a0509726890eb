#include "reconstruction/internal/resume.h"

#include <fstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "reconstruction/pipeline.h"
#include "stereo/forest.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

std::string RecordFileName(const std::string& stage) {
  std::string name = stage;
  for (char& c : name) c = c == ' ' ? '_' : c;
  return name + ".json";
}

void AddCamera(Fingerprint& f, const scenes::Camera& c) {
  f.Add(c.width).Add(c.height).Add(c.fx).Add(c.fy).Add(c.cx).Add(c.cy);
  for (double k : c.DistortionCoefficients()) f.Add(k);
}

void AddColmap(Fingerprint& f, const ColmapOptions& o) {
  f.Add(o.camera_model).Add(o.known_camera.has_value());
  if (o.known_camera) AddCamera(f, *o.known_camera);
  f.Add(static_cast<int>(o.photo_cameras.size()));
  for (const auto& [name, camera] : o.photo_cameras) {
    f.Add(name);
    AddCamera(f, camera);
  }
  f.Add(o.max_image_size).Add(o.max_num_features).Add(o.sift_first_octave.value_or(-2));
  f.Add(o.sift_doubling_below_px);
  f.Add(static_cast<int>(o.matcher)).Add(o.exhaustive_max_images).Add(o.sequential_overlap);
  f.Add(o.spatial_max_distance_m).Add(o.spatial_max_neighbors).Add(o.known_pose_neighbors);
  f.Add(o.refine_intrinsics).Add(o.match_descriptors).Add(o.global_ba_growth);
  f.Add(o.local_ba_refinements).Add(o.global_ba_refinements);
}

void AddSgm(Fingerprint& f, const stereo::SgmOptions& o) {
  f.Add(o.min_disparity).Add(o.num_disparities).Add(static_cast<int>(o.census_window));
  f.Add(static_cast<int>(o.pixel_cost)).Add(o.pixel_cost_weight).Add(o.pixel_cost_truncation);
  f.Add(o.p1).Add(o.p2).Add(o.p2_alpha).Add(o.num_paths).Add(o.subpixel);
  f.Add(o.uniqueness_ratio).Add(o.lr_tolerance).Add(o.speckle_size).Add(o.speckle_range);
  f.Add(o.median_filter).Add(o.fill_holes).Add(static_cast<int>(o.hole_filling));
  f.Add(o.guided_median_radius).Add(o.guided_median_sigma);
  f.Add(static_cast<int>(o.slant_hypotheses.size()));
  for (float s : o.slant_hypotheses) f.Add(static_cast<double>(s));
  f.Add(o.slant_selection_radius).Add(o.slant_selection_margin);
  f.Add(static_cast<int>(o.fusion)).Add(o.forest_min_confidence).Add(o.forest != nullptr);
  if (o.forest) {
    // The trees themselves, not the file's name: a retrained forest at the
    // same path is another stereo.
    f.Add(o.forest->num_paths()).Add(static_cast<int>(o.forest->roots().size()));
    for (std::int32_t r : o.forest->roots()) f.Add(static_cast<std::int64_t>(r));
    for (const stereo::SgmForest::Node& n : o.forest->nodes()) {
      f.Add(static_cast<std::int64_t>(n.feature)).Add(static_cast<double>(n.threshold));
      f.Add(static_cast<std::int64_t>(n.left)).Add(static_cast<std::int64_t>(n.right));
    }
  }
}

void AddMvs(Fingerprint& f, const MvsOptions& o) {
  const ViewSelectionOptions& v = o.view_selection;
  f.Add(v.min_sources).Add(v.max_sources).Add(v.min_shared_points);
  f.Add(v.min_angle_deg).Add(v.max_angle_deg).Add(v.best_angle_deg);
  AddSgm(f, o.sgm);
  f.Add(o.scale).Add(o.max_disparities).Add(o.depth_margin).Add(o.pair_consistency);
  f.Add(o.min_agreeing_pairs);
}

void AddGeoreference(Fingerprint& f, const ReconstructOptions& o) {
  f.Add(o.georeference.has_value());
  if (o.georeference) {
    const scenes::GeodeticPoint& p = o.georeference->origin();
    f.Add(p.latitude_deg).Add(p.longitude_deg).Add(p.ellipsoidal_height_m);
  }
  f.Add(o.crs).Add(o.heights);
}

// A settings file given by path: its contents, or a marker when unset.
void AddOptionalFile(Fingerprint& f, const std::string& path) {
  f.Add(!path.empty());
  if (!path.empty()) f.AddFile(path);
}

}  // namespace

const std::vector<std::string>& ReconstructionStages() {
  static const std::vector<std::string> stages = {"photos",  "sparse",       "stereo",
                                                  "fusion",  "georeference", "free space",
                                                  "meshing", "mesh error",   "texture"};
  return stages;
}

std::string StageNamed(const std::string& name) {
  std::string spaced = name;
  for (char& c : spaced) c = c == '-' || c == '_' ? ' ' : c;
  std::string list;
  for (const std::string& s : ReconstructionStages()) {
    if (s == spaced) return s;
    std::string hyphened = s;
    for (char& c : hyphened) c = c == ' ' ? '-' : c;
    list += (list.empty() ? "" : ", ") + hyphened;
  }
  throw BadInputError("--from " + name + ": not a stage; the stages are " + list);
}

Fingerprint PhotoSetFingerprint(const std::vector<fs::path>& photos) {
  Fingerprint f;
  f.Add(static_cast<int>(photos.size()));
  for (const fs::path& p : photos) f.Add(p.filename().string()).AddFile(p.string());
  return f;
}

Fingerprint StageSettings(const std::string& stage, const ReconstructOptions& o) {
  Fingerprint f;
  f.Add(stage).Add(ProgramFingerprint());
  if (stage == "photos") {
    // The intrinsics decide which photos share a camera.
    f.Add(o.max_image_size);
    AddColmap(f, o.colmap);
    f.Add(!o.known_poses_dir.empty());
    if (!o.known_poses_dir.empty()) f.AddTree(o.known_poses_dir);
  } else if (stage == "sparse") {
    AddColmap(f, o.colmap);
    f.Add(!o.known_poses_dir.empty());
    if (!o.known_poses_dir.empty()) f.AddTree(o.known_poses_dir);
    AddOptionalFile(f, o.reference_positions);
    f.Add(o.horizontal_georegistration).Add(o.altitude_problem).Add(o.trust_altitudes);
    f.Add(static_cast<int>(o.ground_control.size()));
    for (const GroundMark& m : o.ground_control) {
      f.Add(m.name).Add(m.position.x()).Add(m.position.y()).Add(m.position.z());
      f.Add(static_cast<int>(m.observations.size()));
      for (const auto& [photo, pixel] : m.observations) f.Add(photo).Add(pixel.x()).Add(pixel.y());
    }
    f.Add(o.alignment_max_error_m).Add(o.position_sigma_m.has_value());
    if (o.position_sigma_m)
      f.Add(o.position_sigma_m->x()).Add(o.position_sigma_m->y()).Add(o.position_sigma_m->z());
    f.Add(o.position_prior_ba.huber_px).Add(o.position_prior_ba.refine_distortion);
    f.Add(o.position_prior_ba.max_iterations);
  } else if (stage == "stereo") {
    AddMvs(f, o.mvs);
    AddOptionalFile(f, o.prior_mesh);
  } else if (stage == "fusion") {
    const FusionOptions& u = o.fusion;
    f.Add(u.min_views).Add(u.max_relative_depth_error).Add(u.max_reprojection_error_px);
    f.Add(u.max_normal_error_deg).Add(u.pixel_step).Add(u.max_neighbours);
    f.Add(u.neighbour_min_shared_points);
  } else if (stage == "georeference") {
    AddGeoreference(f, o);
  } else if (stage == "free space") {
    const FreeSpaceOptions& s = o.free_space;
    f.Add(s.resolution_m).Add(s.endpoint_spacing_voxels).Add(s.free_beyond_box);
    f.Add(s.min_free_photos);
  } else if (stage == "meshing") {
    const MeshingOptions& m = o.meshing;
    f.Add(static_cast<int>(m.method)).Add(static_cast<std::int64_t>(m.max_points));
    f.Add(m.radius_ratio_bound).Add(m.beta).Add(m.max_edge_spacings);
    f.Add(m.poisson_trim_spacings).Add(static_cast<std::int64_t>(m.target_faces));
  } else if (stage == "mesh error") {
    const MeshErrorOptions& e = o.mesh_error_options;
    f.Add(e.quantile).Add(e.min_points).Add(e.gap_spacings);
  } else if (stage == "texture") {
    const TexturingOptions& t = o.texturing;
    f.Add(t.max_atlas_size).Add(t.padding_px).Add(t.max_incidence_deg).Add(t.smoothness);
    f.Add(t.smoothing_iterations).Add(t.level_seams);
    f.Add(static_cast<std::int64_t>(o.preview_faces));
    f.Add(static_cast<std::int64_t>(o.preview_atlas_pixels));
    AddGeoreference(f, o);
  } else {
    throw Error("no settings known for stage " + stage);
  }
  return f;
}

StageRecords::StageRecords(fs::path out, std::vector<std::string> stages)
    : dir_(out / "records"), out_(std::move(out)), stages_(std::move(stages)) {
  for (const std::string& stage : stages_) {
    const fs::path path = dir_ / RecordFileName(stage);
    std::ifstream in(path);
    if (!in) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      StageRecord r;
      r.stage = j.at("stage").get<std::string>();
      r.input = j.at("input").get<std::string>();
      for (const auto& file : j.at("files"))
        r.files.emplace_back(file.at("path").get<std::string>(),
                             file.at("fingerprint").get<std::string>());
      r.seconds = j.at("seconds").get<double>();
      r.details = j.at("details").get<std::string>();
      r.summary = j.at("summary");
      if (r.stage == stage) records_[stage] = std::move(r);
    } catch (const nlohmann::json::exception&) {
      // A record this build cannot read is no record: the stage runs again.
    }
  }
}

const StageRecord* StageRecords::Find(const std::string& stage) const {
  const auto it = records_.find(stage);
  return it == records_.end() ? nullptr : &it->second;
}

std::string StageRecords::FileFingerprint(const std::string& relative) const {
  const fs::path path = out_ / relative;
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Fingerprint().AddTree(path.string()).Hex();
  if (!fs::is_regular_file(path, ec)) return "missing";
  return Fingerprint().AddFile(path.string()).Hex();
}

std::optional<StageRecord> StageRecords::Finished(const std::string& stage,
                                                  const std::string& input) const {
  const StageRecord* record = Find(stage);
  if (!record || record->input != input) return std::nullopt;
  for (const auto& [path, fingerprint] : record->files) {
    // The file as the last stage that wrote it left it.
    std::string expected = fingerprint;
    bool later = false;
    for (const std::string& s : stages_) {
      if (s == stage) later = true;
      const StageRecord* r = later && s != stage ? Find(s) : nullptr;
      if (!r) continue;
      for (const auto& [p, fp] : r->files)
        if (p == path) expected = fp;
    }
    if (FileFingerprint(path) != expected) return std::nullopt;
  }
  return *record;
}

void StageRecords::Forget(const std::string& stage) {
  records_.erase(stage);
  std::error_code ec;
  fs::remove(dir_ / RecordFileName(stage), ec);
}

const StageRecord& StageRecords::Finish(StageRecord record, const std::vector<std::string>& files) {
  record.files.clear();
  for (const std::string& f : files) record.files.emplace_back(f, FileFingerprint(f));
  nlohmann::json list = nlohmann::json::array();
  for (const auto& [path, fingerprint] : record.files)
    list.push_back({{"path", path}, {"fingerprint", fingerprint}});
  const nlohmann::json j = {
      {"stage", record.stage},     {"input", record.input},     {"files", list},
      {"seconds", record.seconds}, {"details", record.details}, {"summary", record.summary}};
  MakeDirectories(dir_.string());
  WriteFileAtomically((dir_ / RecordFileName(record.stage)).string(),
                      [&](std::ostream& o) { o << j.dump(2) << "\n"; });
  const std::string stage = record.stage;
  records_[stage] = std::move(record);
  return records_[stage];
}

}  // namespace aeroscan::reconstruction
