// Atomic output: content goes to a temporary file in the target's folder and
// is renamed over the target only once complete, so an interrupted run never
// leaves a half-written file where a good one is expected.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace aeroscan {

// Calls write(stream) on a temporary file beside `path`, then renames it to
// `path`. Throws IoError (and removes the temporary) on any failure.
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// For writers that need a file name (OpenCV, exiv2): calls write(temp_path),
// then renames temp_path to path. The temporary keeps path's extension.
void WriteFileAtomicallyByName(const std::string& path,
                               const std::function<void(const std::string&)>& write);

// Creates a folder and its parents; throws IoError naming it on failure.
void MakeDirectories(const std::string& path);

}  // namespace aeroscan
