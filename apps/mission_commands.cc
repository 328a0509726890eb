// aeroscan commands of drone_io: export, import-mission, import-photos.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "apps/cli_common.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/mission_format.h"
#include "drone_io/photo_import.h"
#include "scenes/flight_plan.h"

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string plan;
  std::string format = "all";
  std::string output;
  drone_io::ExportOptions options;
};

void RunExport(const ExportArgs& args) {
  const scenes::FlightPlan plan = scenes::ReadFlightPlan(args.plan);
  std::vector<drone_io::MissionFormat> formats;
  if (args.format == "all") {
    formats = drone_io::AllMissionFormats();
  } else {
    formats.push_back(drone_io::ParseMissionFormat(args.format));
  }
  // Every format is checked before any file is written, so a plan that one
  // format refuses leaves no partial set of missions behind.
  for (drone_io::MissionFormat format : formats) drone_io::CheckExport(plan, format, args.options);
  for (drone_io::MissionFormat format : formats) {
    const std::vector<std::string> files =
        drone_io::ExportMission(plan, format, args.output, args.options);
    for (const std::string& file : files) {
      std::printf("%-8s %s\n", drone_io::MissionFormatName(format).c_str(), file.c_str());
    }
  }
  std::printf(
      "%zu waypoints, %d photos; altitudes relative to take-off (KML: AMSL, GeoJSON: "
      "ellipsoidal)\n",
      plan.waypoints.size(), plan.CaptureCount());
}

struct ImportMissionArgs {
  std::string input;
  std::string output;
  std::string camera = "p4pro";
  std::string frame;  // plan.json whose georeference to use
};

void RunImportMission(const ImportMissionArgs& args) {
  drone_io::ImportOptions options;
  options.camera = scenes::CameraPreset(args.camera);
  if (!args.frame.empty()) options.georeference = scenes::ReadFlightPlan(args.frame).georeference;
  const drone_io::ImportedMission imported = drone_io::ImportMission(args.input, options);
  scenes::WriteFlightPlan(imported.plan, args.output);
  std::printf("%s mission: %zu waypoints, %d photos, %.0f m, %.0f s -> %s\n",
              drone_io::MissionFormatName(imported.format).c_str(), imported.plan.waypoints.size(),
              imported.plan.CaptureCount(), imported.plan.summary.length_m,
              imported.plan.summary.duration_s, args.output.c_str());
  for (const std::string& note : imported.notes) std::printf("note: %s\n", note.c_str());
}

struct ImportPhotosArgs {
  std::string folder;
  std::string output;
  std::string frame;
};

void RunImportPhotos(const ImportPhotosArgs& args) {
  drone_io::PhotoImportOptions options;
  if (!args.frame.empty()) options.georeference = scenes::ReadFlightPlan(args.frame).georeference;
  const drone_io::PhotoSet set = drone_io::ImportPhotos(args.folder, options);
  const fs::path out(args.output);
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  MakeDirectories(dir.string());
  drone_io::WritePhotoSet(set, args.output);
  const std::string refs = (dir / "reference_positions.txt").string();
  const std::string camera = (dir / "colmap_cameras.txt").string();
  const std::string flags = (dir / "feature_extractor_args.txt").string();
  drone_io::WriteColmapReferencePositions(set, refs);
  drone_io::WriteColmapCamera(set, camera);
  const std::string arguments = drone_io::FeatureExtractorArguments(set);
  WriteFileAtomically(flags, [&](std::ostream& o) { o << arguments; });

  std::printf("%zu photos, %d usable, %zu flagged, %zu other files skipped\n", set.photos.size(),
              set.UsableCount(), set.photos.size() - set.UsableCount(), set.skipped.size());
  for (const drone_io::ImportedPhoto& p : set.photos) {
    if (!p.usable) std::printf("flagged %s: %s\n", p.name.c_str(), p.reason.c_str());
  }
  for (const drone_io::SkippedFile& f : set.skipped)
    std::printf("skipped %s: %s\n", f.name.c_str(), f.reason.c_str());
  if (!set.altitude_note.empty()) std::printf("%s\n", set.altitude_note.c_str());
  if (!set.altitude_problem.empty())
    std::printf("GPS altitudes are wrong: %s; reconstruct georegisters east and north only\n",
                set.altitude_problem.c_str());
  const scenes::GeodeticPoint& o = set.georeference.origin();
  std::printf("origin %.8f, %.8f, %.2f m ellipsoidal (%s)\n", o.latitude_deg, o.longitude_deg,
              o.ellipsoidal_height_m, set.origin_source.c_str());
  std::printf("camera %s %s %dx%d fx %.2f cx %.2f cy %.2f (%s)\n", set.camera.make.c_str(),
              set.camera.model.c_str(), set.camera.width, set.camera.height, set.camera.fx,
              set.camera.cx, set.camera.cy, set.camera_source.c_str());
  if (set.cameras.size() > 1) {
    for (const drone_io::PhotoCamera& c : set.cameras)
      std::printf("  camera %s: %zu photos, fx %.2f (%s)\n", c.label.c_str(), c.photos.size(),
                  c.camera.fx, c.source.c_str());
  }
  std::printf(
      "%s\n%s (model_aligner --ref_images_path, --ref_is_gps 0 --alignment_type custom)\n"
      "%s (COLMAP cameras.txt)\n%s (feature_extractor options)\n",
      args.output.c_str(), refs.c_str(), camera.c_str(), flags.c_str());
}

}  // namespace

void AddMissionCommands(CLI::App& app) {
  auto exp = std::make_shared<ExportArgs>();
  CLI::App* exp_cmd =
      app.add_subcommand("export", "Write plan.json as mission files flight software loads");
  exp_cmd->add_option("--plan", exp->plan, "plan.json to export")->required();
  exp_cmd->add_option("--format", exp->format, "qgc, wpl, litchi, dji, kml, geojson or all")
      ->capture_default_str();
  exp_cmd->add_option("-o,--output", exp->output, "output folder")->required();
  exp_cmd->add_option("--name", exp->options.name, "file name without extension")
      ->capture_default_str();
  exp_cmd->add_option("--firmware", exp->options.firmware, "QGC .plan autopilot: px4 or ardupilot")
      ->capture_default_str();
  exp_cmd
      ->add_option("--dji-height", exp->options.dji_height_mode,
                   "DJI heights: relativeToStartPoint or WGS84")
      ->capture_default_str();
  exp_cmd
      ->add_option("--litchi-max", exp->options.litchi_max_waypoints,
                   "waypoints per Litchi file (5 to 99)")
      ->capture_default_str();
  exp_cmd->callback([exp] { RunExport(*exp); });

  auto imp = std::make_shared<ImportMissionArgs>();
  CLI::App* imp_cmd = app.add_subcommand(
      "import-mission",
      "Read a mission file (.plan, .waypoints, Litchi CSV, KMZ, KML, GeoJSON) into plan.json");
  imp_cmd->add_option("file", imp->input, "mission file")->required();
  imp_cmd->add_option("-o,--output", imp->output, "plan.json to write")->required();
  imp_cmd->add_option("--camera", imp->camera, "camera preset for the plan: mavic3e, p4pro, p4m")
      ->capture_default_str();
  imp_cmd->add_option("--frame", imp->frame,
                      "plan.json whose georeference the plan is expressed in");
  imp_cmd->callback([imp] { RunImportMission(*imp); });

  auto photos = std::make_shared<ImportPhotosArgs>();
  CLI::App* photos_cmd = app.add_subcommand(
      "import-photos", "Read drone photos' GPS/XMP into pose priors and COLMAP inputs");
  photos_cmd->add_option("folder", photos->folder, "folder of photos")->required();
  photos_cmd
      ->add_option("-o,--output", photos->output,
                   "photos.json to write (COLMAP inputs go beside it)")
      ->required();
  photos_cmd->add_option("--frame", photos->frame,
                         "plan.json whose georeference positions are expressed in");
  photos_cmd->callback([photos] { RunImportPhotos(*photos); });
}

}  // namespace aeroscan::apps
