#include "reconstruction/colmap_driver.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/sparse_model.h"
#include "scenes/colmap_model.h"

namespace aeroscan::reconstruction {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& s) {
  if (s.find_first_of(" \t'\"") == std::string::npos) return s;
  return "'" + s + "'";
}

std::string LastLines(const std::string& path, int count) {
  std::ifstream in(path);
  std::deque<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    lines.push_back(line);
    if (static_cast<int>(lines.size()) > count) lines.pop_front();
  }
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : " | ") + l;
  return out;
}

// Runs argv with stdout and stderr appended to log_path; kills it after
// timeout_s. Returns the exit code (124 on timeout, 127 when it cannot start).
// posix_spawn, not fork + exec: a forked child of a process whose OpenMP
// threads are running may not allocate (a lock held by another thread stays
// held in the child), and building argv or opening the log there would.
int RunProcess(const std::vector<std::string>& argv, const std::string& log_path,
               double timeout_s) {
  // A COLMAP left running by an aeroscan killed with SIGKILL would go on
  // writing the database a resumed run starts again with: util-linux's
  // setpriv has it sent SIGKILL when the thread that started it dies.
  static const bool have_setpriv = ::access("/usr/bin/setpriv", X_OK) == 0;
  std::vector<std::string> command = argv;
  if (have_setpriv)
    command.insert(command.begin(), {"/usr/bin/setpriv", "--pdeathsig", "KILL", "--"});
  std::vector<char*> args;
  for (const auto& a : command) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // Opened here, so that a spawn failure can only mean the executable.
  const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log < 0)
    throw IoError("cannot write the COLMAP log " + log_path + ": " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  if (::posix_spawn_file_actions_init(&actions) != 0) {
    ::close(log);
    throw ExternalToolError("cannot start " + argv[0] + ": out of memory");
  }
  int spawned = ::posix_spawn_file_actions_adddup2(&actions, log, 1);
  if (spawned == 0) spawned = ::posix_spawn_file_actions_adddup2(&actions, log, 2);
  pid_t pid = 0;
  if (spawned == 0)
    spawned = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  ::posix_spawn_file_actions_destroy(&actions);
  ::close(log);
  if (spawned == ENOENT || spawned == EACCES) return 127;
  if (spawned != 0)
    throw ExternalToolError("cannot start " + argv[0] + ": " + std::strerror(spawned));
  const auto start = std::chrono::steady_clock::now();
  while (true) {
    int status = 0;
    const pid_t done = ::waitpid(pid, &status, WNOHANG);
    if (done == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > timeout_s) {
      ::kill(pid, SIGTERM);
      std::this_thread::sleep_for(std::chrono::seconds(2));
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return 124;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::string ThreadsArg(int threads) { return std::to_string(threads > 0 ? threads : -1); }

// COLMAP's parameter list for a known camera in the chosen model; terms the
// model lacks are left out (a start value for the mapper to refine).
std::string CameraParams(const scenes::Camera& c, const std::string& model) {
  std::ostringstream s;
  s.precision(17);
  const char* separator = "";
  for (double p : scenes::ColmapParams(c, model)) {
    s << separator << p;
    separator = ",";
  }
  return s.str();
}

}  // namespace

const char* MatcherName(MatcherKind kind) {
  switch (kind) {
    case MatcherKind::kAuto:
      return "auto";
    case MatcherKind::kExhaustive:
      return "exhaustive";
    case MatcherKind::kSequential:
      return "sequential";
    case MatcherKind::kSpatial:
      return "spatial";
    case MatcherKind::kListedPairs:
      return "listed-pairs";
  }
  return "?";
}

void ColmapOptions::Check() const {
  const OptionCheck check("ColmapOptions");
  check.Require(known_pose_neighbors >= 1, "known_pose_neighbors", known_pose_neighbors,
                "must be at least 1");
  check.Require(!executable.empty(), "executable", executable, "name the colmap binary");
  if (!(timeout_s > 0)) check.Fail("timeout_s", timeout_s, "must be > 0 seconds");
  const scenes::ColmapCameraModel* model = scenes::FindColmapCameraModel(camera_model);
  check.Require(model && model->supported, "camera_model", camera_model,
                "use " + scenes::SupportedColmapModelList());
  if (max_image_size < 100) check.Fail("max_image_size", max_image_size, "must be >= 100 pixels");
  if (max_num_features < 100) check.Fail("max_num_features", max_num_features, "must be >= 100");
  if (sift_first_octave && *sift_first_octave != -1 && *sift_first_octave != 0)
    check.Fail("sift_first_octave", *sift_first_octave, "must be -1 (photos doubled first) or 0");
  if (sift_doubling_below_px < 0)
    check.Fail("sift_doubling_below_px", sift_doubling_below_px, "must be >= 0");
  if (exhaustive_max_images < 2)
    check.Fail("exhaustive_max_images", exhaustive_max_images, "must be >= 2");
  if (sequential_overlap < 1) check.Fail("sequential_overlap", sequential_overlap, "must be >= 1");
  if (!(global_ba_growth > 1)) check.Fail("global_ba_growth", global_ba_growth, "must be > 1");
  if (local_ba_refinements < 1)
    check.Fail("local_ba_refinements", local_ba_refinements, "must be >= 1");
  if (global_ba_refinements < 1)
    check.Fail("global_ba_refinements", global_ba_refinements, "must be >= 1");
  if (!(spatial_max_distance_m > 0))
    check.Fail("spatial_max_distance_m", spatial_max_distance_m, "must be > 0");
  if (spatial_max_neighbors < 1)
    check.Fail("spatial_max_neighbors", spatial_max_neighbors, "must be >= 1");
  if (known_camera) known_camera->Check("ColmapOptions::known_camera");
  for (const auto& [name, camera] : photo_cameras)
    camera.Check("ColmapOptions::photo_cameras[" + name + "]");
}

ColmapDriver::ColmapDriver(const ColmapOptions& options, const std::string& workspace)
    : options_(options), workspace_(workspace) {
  options_.Check();
  MakeDirectories((fs::path(workspace) / "logs").string());
}

void ColmapDriver::Run(const std::string& stage, const std::vector<std::string>& args) {
  ColmapCall call;
  call.stage = stage;
  call.log_path = (fs::path(workspace_) / "logs" / (stage + ".log")).string();
  std::vector<std::string> argv = {options_.executable, stage};
  argv.insert(argv.end(), args.begin(), args.end());
  for (const auto& a : argv) call.command += (call.command.empty() ? "" : " ") + Quote(a);
  { std::ofstream(call.log_path, std::ios::app) << "$ " << call.command << "\n"; }
  const auto start = std::chrono::steady_clock::now();
  call.exit_code = RunProcess(argv, call.log_path, options_.timeout_s);
  call.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  calls_.push_back(call);
  if (call.exit_code == 127) {
    throw ExternalToolError("COLMAP " + stage + ": cannot run '" + options_.executable +
                            "'; install COLMAP (scripts/install_deps.sh). Log: " + call.log_path);
  }
  if (call.exit_code == 124) {
    throw ExternalToolError("COLMAP " + stage + " ran past its " +
                            std::to_string(options_.timeout_s) +
                            " s timeout. Log: " + call.log_path);
  }
  if (call.exit_code != 0) {
    throw ExternalToolError("COLMAP " + stage + " failed with exit code " +
                            std::to_string(call.exit_code) + ": " + LastLines(call.log_path, 3) +
                            " (log: " + call.log_path + ")");
  }
}

int ColmapDriver::FirstOctave(int longer_side_px) const {
  return options_.sift_first_octave.value_or(longer_side_px < options_.sift_doubling_below_px ? -1
                                                                                              : 0);
}

namespace {

// The longer side of the folder's first photo that decodes, 0 if none.
int LongerSideInFolder(const std::string& image_dir) {
  // A folder that cannot be read is COLMAP's to report, with its log.
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(image_dir, error)) {
    const cv::Mat photo = cv::imread(entry.path().string(), cv::IMREAD_REDUCED_GRAYSCALE_8);
    // The reduced decode is an eighth of the size, rounded up.
    if (!photo.empty()) return 8 * std::max(photo.cols, photo.rows);
  }
  return 0;
}

}  // namespace

void ColmapDriver::ExtractFeatures(const std::string& image_dir, const std::string& database) {
  first_octave_ = FirstOctave(LongerSideInFolder(image_dir));
  RunFeatureExtractor(image_dir, database, "", options_.known_camera);
}

void ColmapDriver::ExtractFeatures(const std::string& image_dir, const std::string& database,
                                   const std::vector<std::string>& names,
                                   const std::optional<scenes::Camera>& camera,
                                   int longer_side_px) {
  first_octave_ = FirstOctave(longer_side_px);
  const std::string list =
      (fs::path(workspace_) / ("images_" + std::to_string(calls_.size()) + ".txt")).string();
  WriteFileAtomically(list, [&](std::ostream& out) {
    for (const std::string& name : names) out << name << "\n";
  });
  RunFeatureExtractor(image_dir, database, list, camera);
}

void ColmapDriver::RunFeatureExtractor(const std::string& image_dir, const std::string& database,
                                       const std::string& image_list,
                                       const std::optional<scenes::Camera>& camera) {
  std::vector<std::string> args = {"--database_path",
                                   database,
                                   "--image_path",
                                   image_dir,
                                   "--ImageReader.single_camera",
                                   "1",
                                   "--ImageReader.camera_model",
                                   options_.camera_model,
                                   "--SiftExtraction.use_gpu",
                                   "0",
                                   "--SiftExtraction.num_threads",
                                   ThreadsArg(options_.threads),
                                   "--SiftExtraction.max_image_size",
                                   std::to_string(options_.max_image_size),
                                   "--SiftExtraction.max_num_features",
                                   std::to_string(options_.max_num_features),
                                   "--SiftExtraction.first_octave",
                                   std::to_string(first_octave_)};
  if (!image_list.empty()) args.insert(args.end(), {"--image_list_path", image_list});
  if (camera)
    args.insert(args.end(),
                {"--ImageReader.camera_params", CameraParams(*camera, options_.camera_model)});
  Run("feature_extractor", args);
}

MatcherKind ColmapDriver::Match(const std::string& database, int image_count, bool have_gps) {
  MatcherKind kind = options_.matcher;
  if (kind == MatcherKind::kAuto) {
    kind = image_count <= options_.exhaustive_max_images ? MatcherKind::kExhaustive
           : have_gps                                    ? MatcherKind::kSpatial
                                                         : MatcherKind::kSequential;
  }
  std::vector<std::string> args = {"--database_path",
                                   database,
                                   "--SiftMatching.use_gpu",
                                   "0",
                                   "--SiftMatching.num_threads",
                                   ThreadsArg(options_.threads)};
  switch (kind) {
    case MatcherKind::kExhaustive:
      Run("exhaustive_matcher", args);
      break;
    case MatcherKind::kSequential:
      // No vocabulary tree ships with Debian's COLMAP, so no loop detection.
      args.insert(args.end(),
                  {"--SequentialMatching.overlap", std::to_string(options_.sequential_overlap),
                   "--SequentialMatching.loop_detection", "0"});
      Run("sequential_matcher", args);
      break;
    case MatcherKind::kListedPairs:
      throw BadInputError("ColmapOptions::matcher = listed pairs: the pairs come from MatchPairs");
    case MatcherKind::kSpatial:
    case MatcherKind::kAuto:
      args.insert(
          args.end(),
          {"--SpatialMatching.is_gps", "1", "--SpatialMatching.ignore_z", "0",
           "--SpatialMatching.max_distance", std::to_string(options_.spatial_max_distance_m),
           "--SpatialMatching.max_num_neighbors", std::to_string(options_.spatial_max_neighbors)});
      Run("spatial_matcher", args);
      kind = MatcherKind::kSpatial;
      break;
  }
  return kind;
}

void ColmapDriver::MatchPairs(const std::string& database,
                              const std::vector<std::pair<std::string, std::string>>& pairs) {
  const std::string list = workspace_ + "/match_pairs.txt";
  WriteFileAtomically(list, [&](std::ostream& out) {
    for (const auto& [a, b] : pairs) out << a << " " << b << "\n";
  });
  Run("matches_importer",
      {"--database_path", database, "--match_list_path", list, "--match_type", "pairs",
       "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", ThreadsArg(options_.threads)});
}

std::string ColmapDriver::Map(const std::string& database, const std::string& image_dir,
                              const std::string& output_dir) {
  MakeDirectories(output_dir);
  const std::string refine = options_.refine_intrinsics ? "1" : "0";
  Run("mapper", {"--database_path",
                 database,
                 "--image_path",
                 image_dir,
                 "--output_path",
                 output_dir,
                 "--Mapper.num_threads",
                 ThreadsArg(options_.threads),
                 "--Mapper.ba_refine_focal_length",
                 refine,
                 "--Mapper.ba_refine_principal_point",
                 "0",
                 "--Mapper.ba_refine_extra_params",
                 refine,
                 "--Mapper.ba_global_images_ratio",
                 std::to_string(options_.global_ba_growth),
                 "--Mapper.ba_global_points_ratio",
                 std::to_string(options_.global_ba_growth),
                 "--Mapper.ba_local_max_refinements",
                 std::to_string(options_.local_ba_refinements),
                 "--Mapper.ba_global_max_refinements",
                 std::to_string(options_.global_ba_refinements)});
  std::string best;
  size_t most = 0;
  for (const auto& entry : fs::directory_iterator(output_dir)) {
    if (!entry.is_directory()) continue;
    const size_t registered = ReadSparseModel(entry.path().string()).images.size();
    if (registered > most) {
      most = registered;
      best = entry.path().string();
    }
  }
  if (best.empty()) {
    throw ExternalToolError(
        "COLMAP mapper registered no images (too little overlap or texture?); log: " +
        calls_.back().log_path);
  }
  return best;
}

void ColmapDriver::AlignToReference(const std::string& model_dir, const std::string& reference_path,
                                    const std::string& output_dir, double max_error_m) {
  MakeDirectories(output_dir);
  Run("model_aligner",
      {"--input_path", model_dir, "--output_path", output_dir, "--ref_images_path", reference_path,
       "--ref_is_gps", "0", "--alignment_type", "custom", "--robust_alignment", "1",
       "--robust_alignment_max_error", std::to_string(max_error_m)});
}

void ColmapDriver::TriangulateKnownPoses(const std::string& database, const std::string& image_dir,
                                         const std::string& known_model_dir,
                                         const std::string& output_dir) {
  const SparseModel known = ReadSparseModel(known_model_dir);
  const std::map<std::string, int> ids = ReadDatabaseImageIds(database);
  if (known.cameras.size() != 1) {
    throw BadInputError(known_model_dir +
                        ": triangulation with known poses expects one camera; found " +
                        std::to_string(known.cameras.size()));
  }
  // The feature extractor ran with single_camera, so the database has camera 1.
  std::vector<scenes::ColmapImage> images;
  for (const auto& [id, image] : known.images) {
    const auto it = ids.find(image.name);
    if (it == ids.end()) continue;  // a pose without a photo
    images.push_back({it->second, 1, image.name, image.pose});
  }
  if (images.size() < 2) {
    throw BadInputError(known_model_dir + ": fewer than two of its images are in " + database);
  }
  const std::string input = (fs::path(workspace_) / "known_poses").string();
  scenes::WriteColmapTextModel(input, known.cameras.begin()->second, images);
  MakeDirectories(output_dir);
  Run("point_triangulator",
      {"--database_path", database, "--image_path", image_dir, "--input_path", input,
       "--output_path", output_dir, "--Mapper.ba_refine_focal_length", "0",
       "--Mapper.ba_refine_principal_point", "0", "--Mapper.ba_refine_extra_params", "0"});
}

std::map<std::string, int> ReadDatabaseImageIds(const std::string& database) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(database.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string message = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw BadInputError("cannot open COLMAP database " + database + ": " + message);
  }
  std::map<std::string, int> ids;
  sqlite3_stmt* statement = nullptr;
  if (sqlite3_prepare_v2(db, "SELECT image_id, name FROM images", -1, &statement, nullptr) !=
      SQLITE_OK) {
    const std::string message = sqlite3_errmsg(db);
    sqlite3_close(db);
    throw BadInputError(database + " is not a COLMAP database: " + message);
  }
  while (sqlite3_step(statement) == SQLITE_ROW) {
    ids[reinterpret_cast<const char*>(sqlite3_column_text(statement, 1))] =
        sqlite3_column_int(statement, 0);
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return ids;
}

}  // namespace aeroscan::reconstruction
