// The benchmarks' command lines, on CLI11 as aeroscan's own: `--help` lists
// each program's options with their defaults, and a bad option or value
// prints one line and exits 2.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>

namespace aeroscan::bench {

// Parses argv into `app`'s options; exits 0 after --help, 2 on bad input.
inline void ParseOrExit(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    std::exit(app.exit(e));
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "%s: %s (see --help)\n", app.get_name().c_str(), e.what());
    std::exit(2);
  }
}

}  // namespace aeroscan::bench
