// Helpers shared by the test suites: a fresh folder per test, the shared
// data location, error-message capture, and a command's output.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "base/error.h"

namespace aeroscan::testing {

// A fresh folder named after the running test (or suite, when made in
// SetUpTestSuite), removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* unit = ::testing::UnitTest::GetInstance();
    const auto* info = unit->current_test_info();
    const auto* suite = unit->current_test_suite();
    const std::string name = info    ? std::string(info->test_suite_name()) + "_" + info->name()
                             : suite ? std::string(suite->name())
                                     : std::string("suite");
    path_ = std::filesystem::temp_directory_path() /
            ("aeroscan_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Runs a shell command and returns its stdout ("" when it could not run);
// `status` gets its exit status (-1 when it did not exit).
inline std::string Capture(const std::string& command, int* status = nullptr) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int rc = pclose(pipe);
  if (status) *status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

// The shared real data (AEROSCAN_DATA_DIR, set by CTest).
inline std::filesystem::path DataDir() {
  const char* env = std::getenv("AEROSCAN_DATA_DIR");
  return env ? std::filesystem::path(env) : std::filesystem::path("../shared/data");
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// The message of the BadInputError that f throws, or "" when it throws none.
template <typename F>
std::string ErrorMessage(F&& f) {
  try {
    f();
  } catch (const BadInputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace aeroscan::testing
