// Runs the aeroscan binary as a user would, capturing exit code and output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace aeroscan::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out, err;
};

inline std::string AeroscanBinary() {
  const char* bin = std::getenv("AEROSCAN_BIN");
  return bin ? bin : AEROSCAN_BIN_PATH;
}

inline std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `args` is appended to the binary path as shell words.
inline CommandResult RunAeroscan(const std::string& args, const std::filesystem::path& workdir) {
  const auto out = workdir / "stdout.txt", err = workdir / "stderr.txt";
  const std::string command = "cd '" + workdir.string() + "' && '" + AeroscanBinary() + "' " +
                              args + " >'" + out.string() + "' 2>'" + err.string() + "'";
  const int status = std::system(command.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadAll(out);
  result.err = ReadAll(err);
  return result;
}

inline int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

}  // namespace aeroscan::testing
