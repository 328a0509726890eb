// Shared pieces of the aeroscan command line: the progress bar, option
// parsing helpers and the table of commands.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "base/progress.h"
#include "reconstruction/pipeline.h"
#include "scenes/camera.h"
#include "scenes/georeference.h"
#include "stereo/sgm.h"

namespace aeroscan::apps {

// Draws a progress bar on stderr (a line per 10 % when stderr is no terminal).
ProgressCallback ProgressBar();

// Prints each stage of a reconstruction as it finishes, one line: seconds
// and details, or "kept" for a stage an earlier run finished (--resume).
reconstruction::StageCallback StagePrinter(std::string indent = "  ");

// `count` comma-separated numbers (0: any number, at least one); throws
// BadInputError naming the option.
std::vector<double> ParseNumberList(const std::string& text, size_t count,
                                    const std::string& option);
// SgmOptions::slant_hypotheses from "none" or comma-separated px per row.
std::vector<float> ParseSlants(const std::string& text, const std::string& option);
// SgmOptions::fusion from "sum" or "forest", and for forest the forest file
// (loaded and checked against sgm->num_paths); throws BadInputError naming
// the option or the file.
void SetStereoFusion(const std::string& fusion, const std::string& forest_path,
                     const std::string& option, stereo::SgmOptions* sgm);
// "x,y" / "x,y,z" → vector; throws BadInputError naming the option.
Eigen::Vector2d ParseVector2(const std::string& text, const std::string& option);
Eigen::Vector3d ParseVector3(const std::string& text, const std::string& option);

// A whole text file; throws BadInputError naming it when it cannot be read.
std::string ReadText(const std::string& path);

// A preset name, optionally rescaled to `width` pixels (0 keeps it).
scenes::Camera CameraFromOptions(const std::string& preset, int width);

// Photos of a real or simulated flight, before COLMAP: the intrinsics
// guess from EXIF and, when no reference positions are given, their GPS
// positions (written to OUTPUT_DIR/reference_positions.txt) for the
// georegistration, in `frame` or else at the take-off point; with
// `rtk_priors`, their RTK accuracy for the position-prior adjustment when
// every photo has a fixed solution. Altitudes that are wrong as a set
// (below sea level, jumping; unless `trust_altitudes`) georegister
// horizontally. Returns what was used, for the user to read. Defined in
// reconstruction_commands.cc.
std::string UsePhotoPriors(const std::string& photos_dir, const std::string& output_dir,
                           const std::optional<scenes::Georeference>& frame,
                           reconstruction::ReconstructOptions* options, bool rtk_priors = true,
                           bool trust_altitudes = false);

// Each file registers its commands on the app.
void AddSceneCommands(CLI::App& app);           // scene_commands.cc
void AddFlightCommands(CLI::App& app);          // flight_commands.cc
void AddPlannerCommands(CLI::App& app);         // planner_commands.cc
void AddMissionCommands(CLI::App& app);         // mission_commands.cc
void AddStereoCommands(CLI::App& app);          // stereo_commands.cc
void AddReconstructionCommands(CLI::App& app);  // reconstruction_commands.cc
// `demo` shows the command line that ran in its report.
void AddDemoCommand(CLI::App& app, const std::string& command_line);  // demo_command.cc

}  // namespace aeroscan::apps
