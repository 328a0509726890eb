#include "base/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "base/error.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;

// A unique name in the target's folder, so the final rename stays on one
// file system and is atomic. The extension is kept for writers that choose
// the format by it.
std::string TemporaryPathFor(const std::string& path) {
  const fs::path target(path);
  static thread_local std::mt19937_64 rng(std::random_device{}() ^ ::getpid());
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(rng() % 1000000007ULL);
  fs::path temp = target.parent_path() /
                  ("." + target.stem().string() + ".tmp" + tag + target.extension().string());
  return temp.string();
}

void RenameOver(const std::string& temp, const std::string& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw IoError("cannot move the finished file into place at " + path + ": " + ec.message());
  }
}

}  // namespace

void MakeDirectories(const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec || !fs::is_directory(path)) {
    throw IoError("cannot create folder " + path + ": " +
                  (ec ? ec.message() : std::string("a file of that name exists")));
  }
}

void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  WriteFileAtomicallyByName(path, [&](const std::string& temp) {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot write " + path + ": " + std::strerror(errno));
    write(out);
    out.flush();
    if (!out) throw IoError("writing " + path + " failed (disk full?)");
  });
}

void WriteFileAtomicallyByName(const std::string& path,
                               const std::function<void(const std::string&)>& write) {
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty() && !fs::is_directory(parent)) MakeDirectories(parent.string());
  const std::string temp = TemporaryPathFor(path);
  try {
    write(temp);
  } catch (...) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw;
  }
  if (!fs::exists(temp)) throw IoError("writer produced no file for " + path);
  RenameOver(temp, path);
}

}  // namespace aeroscan
