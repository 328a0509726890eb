// Shared pieces of the aeroscan command line: the progress bar, option
// parsing helpers and the table of commands.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "scenes/camera.h"
#include "scenes/progress.h"

namespace aeroscan::apps {

// Draws a progress bar on stderr (a line per 10 % when stderr is no terminal).
ProgressCallback ProgressBar();

// "x,y" / "x,y,z" → vector; throws BadInputError naming the option.
Eigen::Vector2d ParseVector2(const std::string& text, const std::string& option);
Eigen::Vector3d ParseVector3(const std::string& text, const std::string& option);

// A preset name, optionally rescaled to `width` pixels (0 keeps it).
scenes::Camera CameraFromOptions(const std::string& preset, int width);

// Each file registers its commands on the app.
void AddSceneCommands(CLI::App& app);      // scene_commands.cc
void AddFlightCommands(CLI::App& app);     // flight_commands.cc
void AddPlannerCommands(CLI::App& app);    // planner_commands.cc
void AddMissionCommands(CLI::App& app);    // mission_commands.cc
void AddStereoCommands(CLI::App& app);     // stereo_commands.cc
void AddReconstructionCommands(CLI::App& app);  // reconstruction_commands.cc

}  // namespace aeroscan::apps
