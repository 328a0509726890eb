// aeroscan: one binary, one subcommand per step of the loop. Each command
// parses its options into the library's option structs and calls the library;
// errors become one line on stderr and exit 2 (bad input) or 1 (failure).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "apps/cli_common.h"
#include "base/error.h"

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // progress lines appear as they happen, piped or not
  CLI::App app{"aeroscan: plan, fly (in simulation) and reconstruct aerial 3D scans"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "aeroscan 0.1.0");
  aeroscan::apps::AddSceneCommands(app);
  aeroscan::apps::AddFlightCommands(app);
  aeroscan::apps::AddPlannerCommands(app);
  aeroscan::apps::AddMissionCommands(app);
  aeroscan::apps::AddStereoCommands(app);
  aeroscan::apps::AddReconstructionCommands(app);
  std::string command_line = "aeroscan";
  for (int i = 1; i < argc; ++i) command_line += std::string(" ") + argv[i];
  aeroscan::apps::AddDemoCommand(app, command_line);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "aeroscan: %s (see --help)\n", e.what());
    return 2;
  } catch (const aeroscan::BadInputError& e) {
    std::fprintf(stderr, "aeroscan: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aeroscan: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
