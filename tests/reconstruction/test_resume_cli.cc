// reconstruct --resume and --from: a run killed with SIGKILL in a stage
// and resumed keeps what finished, redoes the rest and ends where an
// uninterrupted run ends; changed settings redo only what they touch; a
// folder of other photos is refused without a change to it.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "tests/apps/cli_runner.h"
#include "tests/test_support.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;

bool ColmapInstalled() { return std::system("command -v colmap >/dev/null 2>&1") == 0; }

const char kReconstruct[] =
    "reconstruct --photos flight/images --known-poses flight/true/sparse --frame plan.json ";

nlohmann::json ReadJson(const fs::path& path) {
  return nlohmann::json::parse(testing::ReadAll(path));
}

// Each recorded stage's output fingerprints, by stage.
std::map<std::string, std::string> Outputs(const fs::path& out) {
  std::map<std::string, std::string> outputs;
  if (!fs::is_directory(out / "records")) return outputs;
  for (const auto& e : fs::directory_iterator(out / "records")) {
    const nlohmann::json j = ReadJson(e.path());
    outputs[j["stage"]] = j["files"].dump();
  }
  return outputs;
}

// The stages a run kept ("kept" in its table) and the ones it ran.
std::string KeptStages(const std::string& out) {
  std::string kept;
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string stage, second;
    words >> stage >> second;
    if (second == "error") words >> second;  // "mesh error"
    if (second == "space") words >> second;  // "free space"
    if (second == "kept") kept += stage + " ";
  }
  return kept;
}

class ResumeCli : public ::testing::Test {
 public:
  static void SetUpTestSuite() {
    if (!ColmapInstalled()) return;
    dir_ = new testing::TempDir();
    auto run = [](const std::string& args) {
      const auto r = testing::RunAeroscan(args, dir_->path());
      ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.err;
    };
    run("scene --preset tower -o tower.ply");
    run("orbit --scene tower --center 25,25 --ring 55,45 --ring 40,75 --target-height 30 "
        "--step 30 -o plan.json");
    run("simulate --scene tower.ply --plan plan.json --image-width 640 --no-depth -o flight");
    run(std::string(kReconstruct) + "--no-texture -o ref");
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!ColmapInstalled()) GTEST_SKIP() << "colmap is not installed";
  }

  static testing::CommandResult Run(const std::string& args) {
    return testing::RunAeroscan(args, dir_->path());
  }
  // A copy of the uninterrupted run to resume from.
  static fs::path CopyOfReference(const std::string& name) {
    const fs::path copy = dir_->path() / name;
    fs::remove_all(copy);
    fs::copy(dir_->path() / "ref", copy,
             fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    return copy;
  }
  // Starts aeroscan with `args`, sends it SIGKILL after `seconds`, and
  // returns true when it was still running then (killed, not finished).
  static bool KillAfter(const std::string& args, double seconds) {
    const std::string script =
        "cd '" + dir_->path().string() + "' && '" + testing::AeroscanBinary() + "' " + args +
        " >killed.out 2>killed.err & pid=$!; sleep " + std::to_string(seconds) +
        "; if kill -0 $pid 2>/dev/null; then kill -9 $pid; wait $pid; exit 9; fi; wait $pid; exit "
        "0";
    const int status = std::system(script.c_str());
    return WIFEXITED(status) && WEXITSTATUS(status) == 9;
  }

  static testing::TempDir* dir_;
};
testing::TempDir* ResumeCli::dir_ = nullptr;

void AFinishedRunIsKeptWhole() {
  ResumeCli::CopyOfReference("whole");
  const auto r = ResumeCli::Run(std::string(kReconstruct) + "--no-texture --resume -o whole");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(KeptStages(r.out), "photos sparse stereo fusion georeference meshing ");
  EXPECT_EQ(Outputs(ResumeCli::dir_->path() / "whole"), Outputs(ResumeCli::dir_->path() / "ref"));
  const auto summary = ReadJson(ResumeCli::dir_->path() / "whole" / "summary.json");
  EXPECT_EQ(summary["fused_points"],
            ReadJson(ResumeCli::dir_->path() / "ref" / "summary.json")["fused_points"]);
  for (const auto& stage : summary["stages"]) EXPECT_TRUE(stage["resumed"].get<bool>());
}

void KilledInStereoOrMeshingResumesToTheUninterruptedOutputs() {
  const auto ref = Outputs(ResumeCli::dir_->path() / "ref");
  // Stereo, fusion and georeferencing are deterministic: their outputs are
  // the uninterrupted run's, byte for byte. CGAL's advancing front is not
  // (its order follows memory addresses), so the mesh is compared by size.
  const long ref_faces = ReadJson(ResumeCli::dir_->path() / "ref" / "summary.json")["mesh_faces"];
  for (const std::string stage : {"stereo", "meshing"}) {
    SCOPED_TRACE(stage);
    const std::string name = "killed_" + stage;
    ResumeCli::CopyOfReference(name);
    ASSERT_TRUE(ResumeCli::KillAfter(
        std::string(kReconstruct) + "--no-texture --from " + stage + " -o " + name, 3.0));
    EXPECT_EQ(Outputs(ResumeCli::dir_->path() / name).count(stage), 0u)
        << "the killed stage left a record";
    const auto r = ResumeCli::Run(std::string(kReconstruct) + "--no-texture --resume -o " + name);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto resumed = Outputs(ResumeCli::dir_->path() / name);
    // Stereo redone gives the same depth maps, so the later stages' records
    // (from the run copied) still hold and are kept.
    EXPECT_EQ(KeptStages(r.out), stage == "stereo" ? "photos sparse fusion georeference meshing "
                                                   : "photos sparse stereo fusion georeference ");
    for (const char* same : {"photos", "sparse", "stereo", "fusion", "georeference"})
      EXPECT_EQ(resumed.at(same), ref.at(same)) << same;
    const long faces = ReadJson(ResumeCli::dir_->path() / name / "summary.json")["mesh_faces"];
    EXPECT_NEAR(faces, ref_faces, 0.01 * ref_faces);
  }
}

void KilledInTheSparseStageResumesWithinColmapsSpread() {
  fs::remove_all(ResumeCli::dir_->path() / "killed_sparse");
  ASSERT_TRUE(
      ResumeCli::KillAfter(std::string(kReconstruct) + "--no-texture -o killed_sparse", 5.0));
  const auto killed = Outputs(ResumeCli::dir_->path() / "killed_sparse");
  EXPECT_EQ(killed.count("photos"), 1u);
  EXPECT_EQ(killed.count("sparse"), 0u);
  const auto r =
      ResumeCli::Run(std::string(kReconstruct) + "--no-texture --resume -o killed_sparse");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(KeptStages(r.out), "photos ");
  const auto a = ReadJson(ResumeCli::dir_->path() / "killed_sparse" / "summary.json");
  const auto b = ReadJson(ResumeCli::dir_->path() / "ref" / "summary.json");
  EXPECT_EQ(a["registered"], b["registered"]);
  EXPECT_NEAR(a["fused_points"].get<double>(), b["fused_points"].get<double>(),
              0.05 * b["fused_points"].get<double>());
}

void KilledWhileTexturingKeepsTheMeshAndTexturesIt() {
  const fs::path out = ResumeCli::CopyOfReference("killed_texture");
  // The reference has no texture stage: a resume with texturing adds it.
  ASSERT_TRUE(ResumeCli::KillAfter(std::string(kReconstruct) + "--resume -o killed_texture", 4.0));
  EXPECT_EQ(Outputs(out).count("texture"), 0u);
  const auto r = ResumeCli::Run(std::string(kReconstruct) + "--resume -o killed_texture");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(KeptStages(r.out), "photos sparse stereo fusion georeference meshing ");
  EXPECT_TRUE(fs::is_regular_file(out / "textured" / "model.glb"));
  EXPECT_TRUE(fs::is_regular_file(out / "orthophoto.tif"));
  EXPECT_EQ(Outputs(out).at("meshing"), Outputs(ResumeCli::dir_->path() / "ref").at("meshing"));
}

void AChangedSettingRedoesItsStageAndTheLaterOnes() {
  ResumeCli::CopyOfReference("changed");
  const auto r =
      ResumeCli::Run(std::string(kReconstruct) + "--no-texture --min-views 4 --resume -o changed");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(KeptStages(r.out), "photos sparse stereo ");
  const auto a = ReadJson(ResumeCli::dir_->path() / "changed" / "summary.json");
  const auto b = ReadJson(ResumeCli::dir_->path() / "ref" / "summary.json");
  EXPECT_LT(a["fused_points"].get<long>(), b["fused_points"].get<long>());
}

void OtherPhotosOrUnknownStagesAreRefusedAndNothingChanges() {
  const fs::path out = ResumeCli::CopyOfReference("other");
  fs::create_directories(ResumeCli::dir_->path() / "fewer");
  int n = 0;
  for (const auto& e : fs::directory_iterator(ResumeCli::dir_->path() / "flight" / "images"))
    if (n++ < 20) fs::copy(e.path(), ResumeCli::dir_->path() / "fewer" / e.path().filename());
  const std::string before = testing::ReadAll(out / "summary.json");
  const auto records = Outputs(out);
  auto r = ResumeCli::Run("reconstruct --photos fewer --resume -o other");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("other photos"), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadAll(out / "summary.json"), before);
  EXPECT_EQ(Outputs(out), records);
  r = ResumeCli::Run(std::string(kReconstruct) + "--from sift -o other");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("photos, sparse, stereo"), std::string::npos) << r.err;
  r = ResumeCli::Run(std::string(kReconstruct) + "--no-texture --from texture -o other");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("no such stage"), std::string::npos) << r.err;
  EXPECT_EQ(testing::ReadAll(out / "summary.json"), before);
}

// One test, so that the reference run is made once: CTest runs each test
// in a process of its own.
TEST_F(ResumeCli, KilledRunsResumeAndChangedInputsRedoOnlyWhatTheyTouch) {
  {
    SCOPED_TRACE("AFinishedRunIsKeptWhole");
    AFinishedRunIsKeptWhole();
  }
  {
    SCOPED_TRACE("KilledInStereoOrMeshingResumesToTheUninterruptedOutputs");
    KilledInStereoOrMeshingResumesToTheUninterruptedOutputs();
  }
  {
    SCOPED_TRACE("KilledInTheSparseStageResumesWithinColmapsSpread");
    KilledInTheSparseStageResumesWithinColmapsSpread();
  }
  {
    SCOPED_TRACE("KilledWhileTexturingKeepsTheMeshAndTexturesIt");
    KilledWhileTexturingKeepsTheMeshAndTexturesIt();
  }
  {
    SCOPED_TRACE("AChangedSettingRedoesItsStageAndTheLaterOnes");
    AChangedSettingRedoesItsStageAndTheLaterOnes();
  }
  {
    SCOPED_TRACE("OtherPhotosOrUnknownStagesAreRefusedAndNothingChanges");
    OtherPhotosOrUnknownStagesAreRefusedAndNothingChanges();
  }
}

}  // namespace
}  // namespace aeroscan
