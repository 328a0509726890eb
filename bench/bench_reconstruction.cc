// End-to-end reconstruction benchmark: runs `aeroscan` as a user would on
// three photo sets and prints the issue's figures, one table per set.
//   block   a simulated orbit + grid over the block scene (about 60 photos):
//           registration, camera centres against the truth, F-score at
//           3 × mean GSD with COLMAP poses and with known poses, and our
//           fusion against COLMAP's stereo_fusion on the same depth maps
//   temple  the real templeRing photos (../shared/data/mvs): registration
//           and camera centres against the given cameras after a similarity
//           alignment, as a share of the object's size; pictures
//   turin   the real DJI nadir flight (../shared/data/drone): registration
//           and camera centres against their EXIF GPS; pictures
// Run: build/bench/bench_reconstruction [--sets block,temple,turin]
//      [--data ../shared/data] [--work bench_reconstruction] [--image-width 1280]
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "reconstruction/position_prior_ba.h"
#include "reconstruction/sparse_model.h"
#include "scenes/colmap_model.h"
#include "scenes/mesh_io.h"
#include "scenes/ray_caster.h"

namespace fs = std::filesystem;
using namespace aeroscan;

namespace {

struct Settings {
  std::string aeroscan = AEROSCAN_BIN_PATH;
  std::string data = AEROSCAN_DEFAULT_DATA_DIR;
  std::string work = "bench_reconstruction";
  std::vector<std::string> sets = {"block", "temple", "turin"};
  int image_width = 1280;
  int threads = 0;
};

std::string Quote(const std::string& s) { return "'" + s + "'"; }

// Runs one aeroscan command in `dir`, its output in dir/LOG.log; returns
// the wall time, or -1 (and says so) when it failed.
double Run(const Settings& settings, const fs::path& dir, const std::string& log,
           const std::string& args) {
  const std::string command = "cd " + Quote(dir.string()) + " && " + Quote(settings.aeroscan) +
                              " " + args + " >" + Quote(log + ".log") + " 2>&1";
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::printf("  FAILED (%s): aeroscan %s\n  see %s\n", log.c_str(), args.c_str(),
                (dir / (log + ".log")).c_str());
    return -1;
  }
  return seconds;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nlohmann::json();
  return nlohmann::json::parse(in, nullptr, false);
}

std::string ThreadsArg(const Settings& s) { return " --threads " + std::to_string(s.threads); }

// The summary's stage line, e.g. "stereo 41.0 s".
void PrintStages(const nlohmann::json& summary) {
  if (!summary.contains("stages")) return;
  for (const auto& stage : summary["stages"]) {
    std::printf("    %-8s %7.1f s  %s\n", stage["name"].get<std::string>().c_str(),
                stage["seconds"].get<double>(), stage["details"].get<std::string>().c_str());
  }
}

// F-score (and P, R) at the first tau of an evaluate JSON.
struct Score {
  double precision = -1, recall = -1, f = -1;
};
Score ScoreAt(const nlohmann::json& eval, size_t index) {
  Score s;
  if (!eval.contains("scores") || eval["scores"].size() <= index) return s;
  const auto& row = eval["scores"][index];
  s.precision = row["precision"].get<double>();
  s.recall = row["recall"].get<double>();
  s.f = row["f_score"].get<double>();
  return s;
}

// ------------------------------------------------------------------ block --

// The block scene flown as an orbit and a grid; false when a step failed.
bool SimulateBlockFlights(const Settings& settings, const fs::path& dir) {
  const std::string width = " --image-width " + std::to_string(settings.image_width);
  if (Run(settings, dir, "scene", "scene --preset block -o block.ply") < 0) return false;
  if (Run(settings, dir, "orbit", "orbit --scene block --step 10 -o orbit.json") < 0) return false;
  if (Run(settings, dir, "grid",
          "grid --scene block --front-overlap 0.6 --side-overlap 0.5 -o grid.json") < 0)
    return false;
  for (const std::string flight : {"orbit", "grid"}) {
    if (Run(settings, dir, "simulate_" + flight,
            "simulate --scene block.ply --plan " + flight + ".json --no-depth" + width +
                ThreadsArg(settings) + " -o flight_" + flight) < 0)
      return false;
  }
  return true;
}

// One photo folder and one true model for both flights, names prefixed.
std::vector<scenes::ColmapImage> MergeFlights(const fs::path& dir, scenes::Camera* camera) {
  fs::remove_all(dir / "photos");
  fs::create_directories(dir / "photos");
  std::vector<scenes::ColmapImage> true_images;
  for (const std::string flight : {"orbit", "grid"}) {
    const auto model =
        scenes::ReadColmapTextModel((dir / ("flight_" + flight) / "true" / "sparse").string());
    *camera = model.cameras.front().second;
    for (scenes::ColmapImage image : model.images) {
      fs::create_symlink(dir / ("flight_" + flight) / "images" / image.name,
                         dir / "photos" / (flight + "_" + image.name));
      image.name = flight + "_" + image.name;
      image.image_id = static_cast<int>(true_images.size()) + 1;
      true_images.push_back(image);
    }
  }
  scenes::WriteColmapTextModel((dir / "true_sparse").string(), *camera, true_images);
  return true_images;
}

// Mean ground sampling distance: the central ray's distance to the true
// surface over the focal length, averaged over the photos.
double MeanGsd(const scenes::Mesh& scene, const std::vector<scenes::ColmapImage>& images,
               const scenes::Camera& camera) {
  const scenes::RayCaster caster(scene);
  double gsd_sum = 0;
  int gsd_n = 0;
  for (const auto& image : images) {
    scenes::Ray ray;
    ray.origin = image.pose.Center().cast<float>();
    ray.direction = image.pose.Forward().cast<float>();
    const scenes::Hit hit = caster.Intersect(ray);
    if (!hit.hit()) continue;
    gsd_sum += hit.t / camera.fx;
    ++gsd_n;
  }
  return gsd_sum / std::max(1, gsd_n);
}

// COLMAP's own fusion of the known-pose depth maps, as the baseline for
// ours: a workspace in COLMAP's dense layout around them, then evaluated.
// Returns its seconds, -1 when it did not run.
double RunColmapFusion(const Settings& settings, const fs::path& dir,
                       const std::string& eval_args) {
  const fs::path ws = dir / "known_poses" / "colmap_dense";
  const fs::path depth_maps = dir / "known_poses" / "dense" / "stereo" / "depth_maps";
  if (!fs::exists(depth_maps)) return -1;
  fs::remove_all(ws);
  fs::create_directories(ws / "stereo");
  fs::create_directory_symlink(dir / "known_poses" / "images", ws / "images");
  fs::create_directory_symlink(dir / "known_poses" / "sparse", ws / "sparse");
  fs::create_directory_symlink(depth_maps, ws / "stereo" / "depth_maps");
  fs::create_directory_symlink(dir / "known_poses" / "dense" / "stereo" / "normal_maps",
                               ws / "stereo" / "normal_maps");
  {
    std::ofstream cfg(ws / "stereo" / "fusion.cfg");
    for (const auto& e : fs::directory_iterator(depth_maps)) {
      const std::string name = e.path().filename().string();
      const std::string suffix = ".geometric.bin";
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
        cfg << name.substr(0, name.size() - suffix.size()) << "\n";
    }
  }
  const std::string command =
      "cd " + Quote(dir.string()) + " && colmap stereo_fusion --workspace_path " +
      Quote(ws.string()) + " --input_type geometric --output_path known_poses/stereo_fusion.ply" +
      " --StereoFusion.num_threads " +
      std::to_string(settings.threads > 0 ? settings.threads : -1) + " > stereo_fusion.log 2>&1";
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::printf("  COLMAP stereo_fusion failed: see %s\n", (dir / "stereo_fusion.log").c_str());
    return -1;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  Run(settings, dir, "evaluate_stereo_fusion",
      "evaluate --model known_poses/stereo_fusion.ply" + eval_args +
          " -o known_poses/stereo_fusion_eval.json");
  return seconds;
}

// The poses table (COLMAP's against known) and each run's stages.
void PrintPoseTable(const fs::path& dir, double tau, size_t photos,
                    const std::map<std::string, Eigen::Vector3d>& true_centres, double t_colmap,
                    double t_known) {
  std::printf(
      "\n  | poses | registered | centres vs truth (RMS) | P | R | F at %.3f m | F at %.3f m | "
      "reconstruct |\n",
      tau, 2 * tau);
  std::printf("  |---|---|---|---|---|---|---|---|\n");
  for (const std::string run : {"colmap_poses", "known_poses"}) {
    const nlohmann::json summary = ReadJson(dir / run / "summary.json");
    const nlohmann::json eval = ReadJson(dir / run / "eval.json");
    const Score s = ScoreAt(eval, 0), s2 = ScoreAt(eval, 1);
    int matched = 0;
    double rms = -1;
    if (fs::exists(dir / run / "sparse"))
      rms = reconstruction::CentreRms(
          reconstruction::ReadSparseModel((dir / run / "sparse").string()), true_centres, &matched);
    std::printf("  | %s | %d of %zu | %.3f m | %.3f | %.3f | %.3f | %.3f | %.0f s |\n",
                run == "colmap_poses" ? "COLMAP (GPS-aligned)" : "known",
                summary.value("registered", 0), photos, rms, s.precision, s.recall, s.f, s2.f,
                run == "colmap_poses" ? t_colmap : t_known);
  }
  for (const std::string run : {"colmap_poses", "known_poses"}) {
    std::printf("  stages, %s:\n", run.c_str());
    PrintStages(ReadJson(dir / run / "summary.json"));
  }
}

// Fusion: ours against COLMAP's on the same maps.
void PrintFusionTable(const fs::path& dir, double tau, double t_stereo_fusion) {
  const nlohmann::json known_summary = ReadJson(dir / "known_poses" / "summary.json");
  double t_ours = -1;
  if (known_summary.contains("stages"))
    for (const auto& stage : known_summary["stages"])
      if (stage["name"] == "fusion") t_ours = stage["seconds"].get<double>();
  const Score ours = ScoreAt(ReadJson(dir / "known_poses" / "eval.json"), 0);
  const Score theirs = ScoreAt(ReadJson(dir / "known_poses" / "stereo_fusion_eval.json"), 0);
  std::printf("\n  fusion of the known-pose depth maps at %.3f m:\n", tau);
  std::printf("  | fusion | P | R | F | time |\n  |---|---|---|---|---|\n");
  std::printf("  | ours | %.3f | %.3f | %.3f | %.1f s |\n", ours.precision, ours.recall, ours.f,
              t_ours);
  std::printf("  | COLMAP stereo_fusion | %.3f | %.3f | %.3f | %.1f s |\n", theirs.precision,
              theirs.recall, theirs.f, t_stereo_fusion);
  if (ours.f > 0 && theirs.f > 0 && t_stereo_fusion > 0 && t_ours > 0)
    std::printf("  ratios ours/COLMAP: F %.3f, time %.3f\n", ours.f / theirs.f,
                t_ours / t_stereo_fusion);
}

// Ours against COLMAP's defaults for the sparse stage: each stage's
// seconds, F, and the ratios.
void PrintSparseBaseline(const fs::path& dir, double tau, double t_ours, double t_baseline) {
  const nlohmann::json ours = ReadJson(dir / "colmap_poses" / "summary.json");
  const nlohmann::json base = ReadJson(dir / "colmap_defaults" / "summary.json");
  if (!ours.contains("stages") || !base.contains("stages")) return;
  std::printf(
      "\n  sparse stage: ours (own matcher, SIFT octave from the photo size, global adjustment "
      "at 2x growth, refinements 1 and 2) against COLMAP's defaults (its matcher, photos "
      "doubled, 1.1x, refinements 2 and 5):\n");
  std::printf("  | stage | ours | COLMAP defaults | ratio |\n  |---|---|---|---|\n");
  for (size_t i = 0; i < ours["stages"].size() && i < base["stages"].size(); ++i) {
    const double a = ours["stages"][i]["seconds"].get<double>();
    const double b = base["stages"][i]["seconds"].get<double>();
    std::printf("  | %s | %.1f s | %.1f s | %.2f |\n",
                ours["stages"][i]["name"].get<std::string>().c_str(), a, b, b > 0 ? a / b : 0);
  }
  const Score f_ours = ScoreAt(ReadJson(dir / "colmap_poses" / "eval.json"), 0);
  const Score f_base = ScoreAt(ReadJson(dir / "colmap_defaults" / "eval.json"), 0);
  std::printf("  | reconstruct | %.0f s | %.0f s | %.2f |\n  | F at %.3f m | %.4f | %.4f | |\n",
              t_ours, t_baseline, t_baseline > 0 ? t_ours / t_baseline : 0, tau, f_ours.f,
              f_base.f);
}

void BenchBlock(const Settings& settings) {
  const fs::path dir = fs::absolute(fs::path(settings.work) / "block");
  fs::create_directories(dir);
  std::printf(
      "\n== block: simulated orbit (36) + grid (24) at %d px, COLMAP poses and known poses ==\n",
      settings.image_width);
  if (!SimulateBlockFlights(settings, dir)) return;
  scenes::Camera camera;
  const std::vector<scenes::ColmapImage> true_images = MergeFlights(dir, &camera);
  std::map<std::string, Eigen::Vector3d> true_centres;
  for (const auto& image : true_images) true_centres[image.name] = image.pose.Center();
  const double gsd = MeanGsd(scenes::ReadMesh((dir / "block.ply").string()), true_images, camera);
  const double tau = 3 * gsd;
  char taus[64];
  std::snprintf(taus, sizeof taus, "%.4f,%.4f", tau, 2 * tau);
  std::printf("  %zu photos, %dx%d, mean GSD %.3f m, tau = 3 x GSD = %.3f m\n", true_images.size(),
              camera.width, camera.height, gsd, tau);

  // COLMAP poses: EXIF GPS georegistration in the scene's frame.
  const double t_colmap =
      Run(settings, dir, "reconstruct_colmap",
          "reconstruct --photos photos --frame orbit.json -o colmap_poses" + ThreadsArg(settings));
  // The baseline: COLMAP's own matcher, SIFT on doubled photos and its
  // mapper's global-adjustment schedule and refinements, the same photos
  // otherwise.
  const double t_baseline = Run(settings, dir, "reconstruct_colmap_defaults",
                                "reconstruct --photos photos --frame orbit.json --colmap-matching "
                                "--sift-first-octave -1 --global-ba-growth 1.1 "
                                "--ba-refinements 2,5 -o colmap_defaults" +
                                    ThreadsArg(settings));
  // Known poses: the simulator's.
  const double t_known =
      Run(settings, dir, "reconstruct_known",
          "reconstruct --photos photos --known-poses true_sparse -o known_poses" +
              ThreadsArg(settings));
  const std::string eval_args =
      " --gt block.ply --views true_sparse --tau " + std::string(taus) + ThreadsArg(settings);
  for (const std::string run : {"colmap_poses", "colmap_defaults", "known_poses"}) {
    if (fs::exists(dir / run / "fused.ply"))
      Run(settings, dir, "evaluate_" + run,
          "evaluate --model " + run + "/fused.ply" + eval_args + " -o " + run + "/eval.json");
  }
  const double t_stereo_fusion = RunColmapFusion(settings, dir, eval_args);
  PrintPoseTable(dir, tau, true_images.size(), true_centres, t_colmap, t_known);
  PrintFusionTable(dir, tau, t_stereo_fusion);
  PrintSparseBaseline(dir, tau, t_colmap, t_baseline);
}

// ----------------------------------------------------------------- temple --

// The object's bounding box diagonal from the set's README.txt: two lines
// "(x y z)" after the words "bounding box".
double ObjectSize(const fs::path& readme) {
  std::ifstream in(readme);
  std::stringstream text;
  text << in.rdbuf();
  const std::regex triple(R"(\(\s*([-0-9.eE]+)\s+([-0-9.eE]+)\s+([-0-9.eE]+)\s*\))");
  std::vector<Eigen::Vector3d> corners;
  const std::string s = text.str();
  for (auto it = std::sregex_iterator(s.begin(), s.end(), triple); it != std::sregex_iterator();
       ++it) {
    corners.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]));
  }
  return corners.size() >= 2 ? (corners[1] - corners[0]).norm() : -1;
}

void BenchTemple(const Settings& settings) {
  const fs::path photos = fs::absolute(fs::path(settings.data) / "mvs" / "temple_ring");
  std::printf("\n== temple: templeRing, real photos with calibrated cameras (%s) ==\n",
              photos.c_str());
  if (!fs::exists(photos / "templeR_par.txt")) {
    std::printf("  skipped: no %s\n", (photos / "templeR_par.txt").c_str());
    return;
  }
  const fs::path dir = fs::absolute(fs::path(settings.work) / "temple");
  fs::create_directories(dir);
  if (Run(settings, dir, "import_cameras",
          "import-cameras " + Quote((photos / "templeR_par.txt").string()) + " -o cameras") < 0)
    return;
  const auto cameras = scenes::ReadColmapTextModel((dir / "cameras").string());
  const scenes::Camera& c = cameras.cameras.front().second;
  char params[160];
  std::snprintf(params, sizeof params, "%.6f,%.6f,%.6f,%.6f", c.fx, c.fy, c.cx, c.cy);
  const double size = ObjectSize(photos / "README.txt");
  // Inliers of the alignment within 2 % of the object.
  char max_error[32];
  std::snprintf(max_error, sizeof max_error, "%.5f", 0.02 * size);
  const double t =
      Run(settings, dir, "reconstruct",
          "reconstruct --photos " + Quote(photos.string()) + " --camera-params " + params +
              " --reference cameras/reference_positions.txt --alignment-max-error " + max_error +
              " -o colmap_poses" + ThreadsArg(settings));
  const nlohmann::json summary = ReadJson(dir / "colmap_poses" / "summary.json");
  const double rms = summary.value("reference_rms_m", -1.0);
  std::printf(
      "  | registered | centres vs given cameras (RMS, similarity-aligned) | object size (bbox "
      "diagonal) | "
      "share | fused points | mesh faces | reconstruct |\n  |---|---|---|---|---|---|---|\n");
  std::printf("  | %d of %zu | %.5f | %.4f | %.2f %% | %ld | %ld | %.0f s |\n",
              summary.value("registered", 0), cameras.images.size(), rms, size, 100 * rms / size,
              summary.value("fused_points", 0L), summary.value("mesh_faces", 0L), t);
  PrintStages(summary);
  // Pictures: each model seen from two photos, beside the photo.
  for (const std::string photo : {"templeR0013.png", "templeR0022.png"}) {
    for (const std::string model : {"fused", "mesh"}) {
      Run(settings, dir, "snapshot",
          "snapshot colmap_poses/" + model + ".ply --view " + photo +
              " --sparse colmap_poses/sparse --photos " + Quote(photos.string()) + " -o " + model +
              "_" + photo);
    }
  }
  std::printf("  pictures: %s/{fused,mesh}_templeR00{13,22}.png\n", dir.c_str());
}

// ------------------------------------------------------------------ turin --

// Two-fold check photos: the aligned model is adjusted with the priors of
// every other photo, and the photos left out are measured against their own
// RTK positions (an error the adjustment could not fit).
void TurinCheckPhotos(const fs::path& out) {
  const fs::path aligned = out / "colmap" / "aligned";
  if (!fs::exists(aligned)) {
    std::printf("  check photos: no %s (the position-prior adjustment did not run)\n",
                aligned.c_str());
    return;
  }
  std::map<std::string, Eigen::Vector3d> rtk;
  std::ifstream in(out / "reference_positions.txt");
  std::string name;
  Eigen::Vector3d p;
  while (in >> name >> p.x() >> p.y() >> p.z()) rtk[name] = p;
  const nlohmann::json summary = ReadJson(out / "summary.json");
  const nlohmann::json& s = summary.at("position_sigma_m");
  const Eigen::Vector3d sigma(s[0].get<double>(), s[1].get<double>(), s[2].get<double>());
  double sum = 0, sum_h = 0, sum_v = 0;
  int n = 0;
  for (int fold = 0; fold < 2; ++fold) {
    reconstruction::SparseModel model = reconstruction::ReadSparseModel(aligned.string());
    std::map<std::string, reconstruction::PositionPrior> priors;
    int index = 0;
    for (const auto& [photo, position] : rtk) {
      if (index++ % 2 == fold) priors[photo] = {position, sigma};
    }
    reconstruction::AdjustWithPositionPriors(model, priors);
    for (const auto& [id, image] : model.images) {
      if (priors.count(image.name) || !rtk.count(image.name)) continue;
      const Eigen::Vector3d e = image.pose.Center() - rtk[image.name];
      sum += e.squaredNorm();
      sum_h += e.head<2>().squaredNorm();
      sum_v += e.z() * e.z();
      ++n;
    }
  }
  std::printf(
      "  check photos (two folds, priors on the other half): %d photos, %.3f m RMS (horizontal "
      "%.3f, "
      "vertical %.3f); RTK sigma %.3f, %.3f, %.3f m\n",
      n, std::sqrt(sum / n), std::sqrt(sum_h / n), std::sqrt(sum_v / n), sigma.x(), sigma.y(),
      sigma.z());
}

void BenchTurin(const Settings& settings) {
  const fs::path photos = fs::absolute(fs::path(settings.data) / "drone" / "turin_nadir");
  std::printf("\n== turin: real DJI nadir flight (%s), EXIF intrinsics and GPS ==\n",
              photos.c_str());
  if (!fs::exists(photos)) {
    std::printf("  skipped: no %s\n", photos.c_str());
    return;
  }
  const fs::path dir = fs::absolute(fs::path(settings.work) / "turin");
  fs::create_directories(dir);
  const double t = Run(
      settings, dir, "reconstruct",
      "reconstruct --photos " + Quote(photos.string()) + " -o colmap_poses" + ThreadsArg(settings));
  const nlohmann::json summary = ReadJson(dir / "colmap_poses" / "summary.json");
  std::printf(
      "  | registered | centres vs RTK, aligned only | after position priors | sparse points | "
      "fused points | "
      "mesh faces | reconstruct |\n  |---|---|---|---|---|---|---|\n");
  std::printf("  | %d of %d | %.3f m | %.3f m | %ld | %ld | %ld | %.0f s |\n",
              summary.value("registered", 0), summary.value("photos", 0),
              summary.value("aligned_rms_m", -1.0), summary.value("reference_rms_m", -1.0),
              summary.value("sparse_points", 0L), summary.value("fused_points", 0L),
              summary.value("mesh_faces", 0L), t);
  PrintStages(summary);
  TurinCheckPhotos(dir / "colmap_poses");
  for (const std::string model : {"fused", "mesh"}) {
    Run(settings, dir, "snapshot",
        "snapshot colmap_poses/" + model + ".ply --view top -o " + model + "_top.png");
    Run(settings, dir, "snapshot",
        "snapshot colmap_poses/" + model + ".ply --view oblique -o " + model + "_oblique.png");
  }
  Run(settings, dir, "snapshot",
      "snapshot colmap_poses/fused.ply --view DJI_0170.JPG --sparse colmap_poses/sparse --photos " +
          Quote(photos.string()) + " -o fused_DJI_0170.png");
  std::printf("  pictures: %s/{fused,mesh}_{top,oblique}.png, fused_DJI_0170.png\n", dir.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // tables appear as each set finishes, also into a file
  Settings settings;
  CLI::App app{"aeroscan reconstruct on a simulated block flight and the shared real photo sets",
               "bench_reconstruction"};
  app.add_option("--sets", settings.sets, "sets to run")
      ->delimiter(',')
      ->check(CLI::IsMember({"block", "temple", "turin"}))
      ->capture_default_str();
  app.add_option("--data", settings.data, "the shared data folder")->capture_default_str();
  app.add_option("--work", settings.work, "folder of the runs")->capture_default_str();
  app.add_option("--image-width", settings.image_width, "photo width, px")
      ->check(CLI::Range(64, 100000))
      ->capture_default_str();
  app.add_option("--threads", settings.threads, "threads (0: all cores)")->capture_default_str();
  app.add_option("--aeroscan", settings.aeroscan, "the aeroscan binary")->capture_default_str();
  aeroscan::bench::ParseOrExit(app, argc, argv);
  settings.aeroscan = fs::absolute(settings.aeroscan).string();
  settings.data = fs::absolute(settings.data).string();
  std::printf("bench_reconstruction: %s, data %s, work %s\n", settings.aeroscan.c_str(),
              settings.data.c_str(), settings.work.c_str());
  for (const std::string& set : settings.sets) {
    if (set == "block") BenchBlock(settings);
    if (set == "temple") BenchTemple(settings);
    if (set == "turin") BenchTurin(settings);
  }
  return 0;
}
