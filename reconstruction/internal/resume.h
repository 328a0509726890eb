// What lets a killed or changed reconstruction redo only what it must.
// When a stage finishes, OUT/records/STAGE.json is written, after the
// stage's outputs and atomically, with
//   input    a fingerprint of the stage's settings and of the outputs of the
//            stages before it, so a changed setting or upstream file redoes it;
//   files    the stage's outputs (paths relative to OUT) and their
//            fingerprints, so an output removed or changed since redoes it;
//   seconds, details, summary: what it reported, given again when skipped.
// A stage's record is removed before it runs, so a run killed mid-stage
// leaves no record that claims the stage finished.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "base/fingerprint.h"

namespace aeroscan::reconstruction {

struct ReconstructOptions;

struct StageRecord {
  std::string stage;
  std::string input;
  std::vector<std::pair<std::string, std::string>> files;  // path in OUT, fingerprint
  double seconds = 0;
  std::string details;
  nlohmann::json summary;  // the stage's part of summary.json
};

class StageRecords {
 public:
  // Reads the records in OUT/records of the stages named, in pipeline order.
  StageRecords(std::filesystem::path out, std::vector<std::string> stages);

  // The record of `stage` when it is still good for `input`: same input
  // fingerprint, and every file it lists as the last stage to write it left
  // it (a later stage may rewrite an earlier one's file, as "mesh error"
  // rewrites mesh.ply). Nullopt otherwise.
  std::optional<StageRecord> Finished(const std::string& stage, const std::string& input) const;
  const StageRecord* Find(const std::string& stage) const;

  void Forget(const std::string& stage);
  // Fingerprints `files` (relative to OUT: a file or a folder) and writes
  // the record; returns it.
  const StageRecord& Finish(StageRecord record, const std::vector<std::string>& files);

 private:
  std::string FileFingerprint(const std::string& relative) const;
  std::filesystem::path dir_, out_;
  std::vector<std::string> stages_;
  std::map<std::string, StageRecord> records_;
};

// The stages of Reconstruct, in order, and the name --from accepts for
// each ("free space" or free-space).
const std::vector<std::string>& ReconstructionStages();
// Throws BadInputError listing the stages when `name` is none of them.
std::string StageNamed(const std::string& name);

// The photos by name and contents: what a folder of records belongs to.
Fingerprint PhotoSetFingerprint(const std::vector<std::filesystem::path>& photos);

// The fingerprint of what `stage` reads besides the photos and the earlier
// stages' outputs: its settings and the files those name (known poses,
// reference positions, a prior mesh, the forest's trees). Threads and the
// COLMAP executable's path are left out: they change how fast, not what.
// The running program's file is in: another build of aeroscan redoes all.
Fingerprint StageSettings(const std::string& stage, const ReconstructOptions& options);

}  // namespace aeroscan::reconstruction
