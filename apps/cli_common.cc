#include "apps/cli_common.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string_view>

#include "base/error.h"
#include "base/number_parsing.h"
#include "stereo/forest.h"

namespace aeroscan::apps {

namespace {

// "1:23" (or "1:02:03"): what a person reads at a glance.
std::string Clock(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char text[32];
  if (s >= 3600)
    std::snprintf(text, sizeof text, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
  else
    std::snprintf(text, sizeof text, "%ld:%02ld", s / 60, s % 60);
  return text;
}

}  // namespace

ProgressCallback ProgressBar() {
  const bool tty = ::isatty(2);
  struct State {
    long last_decile = -1;
    std::string stage;
    std::chrono::steady_clock::time_point start;
  };
  auto state = std::make_shared<State>();
  return [tty, state](const std::string& stage, long done, long total) {
    if (total <= 0) return;
    const auto now = std::chrono::steady_clock::now();
    if (stage != state->stage || done == 0) {
      // A new stage: its own clock for the estimate.
      state->stage = stage;
      state->start = now;
      state->last_decile = -1;
    }
    const double fraction = std::min(1.0, static_cast<double>(done) / total);
    const double elapsed = std::chrono::duration<double>(now - state->start).count();
    // The rest at the pace so far; said only once there is a pace to go by.
    const std::string eta = done > 0 && done < total && elapsed > 1
                                ? "  ETA " + Clock(elapsed * (total - done) / done)
                                : std::string();
    if (tty) {
      const int width = 30;
      const int filled = static_cast<int>(std::lround(fraction * width));
      std::fprintf(stderr, "\r%-10s [%s%s] %ld/%ld%-12s", stage.c_str(),
                   std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done,
                   total, eta.c_str());
      if (done >= total) std::fprintf(stderr, "\n");
    } else {
      const long decile = static_cast<long>(fraction * 10);
      if (decile != state->last_decile) {
        state->last_decile = decile;
        std::fprintf(stderr, "%s: %ld/%ld%s\n", stage.c_str(), done, total, eta.c_str());
      }
    }
    std::fflush(stderr);
  };
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BadInputError(path + ": cannot open the file");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

reconstruction::StageCallback StagePrinter(std::string indent) {
  return [indent](const reconstruction::StageSummary& stage) {
    if (stage.resumed)
      std::printf("%s%-12s    kept    %s (an earlier run, %.1f s)\n", indent.c_str(),
                  stage.name.c_str(), stage.details.c_str(), stage.seconds);
    else
      std::printf("%s%-12s %7.1f s  %s\n", indent.c_str(), stage.name.c_str(), stage.seconds,
                  stage.details.c_str());
    std::fflush(stdout);
  };
}

std::vector<double> ParseNumberList(const std::string& text, size_t count,
                                    const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    // Blanks around an item are allowed ("--ring 50, 40"); "50x" and "nan" are not.
    const size_t first = item.find_first_not_of(" \t"), last = item.find_last_not_of(" \t");
    const std::optional<double> value =
        first == std::string::npos
            ? std::nullopt
            : ParseNumber(std::string_view(item).substr(first, last - first + 1));
    if (!value)
      throw BadInputError(option + " '" + text + "': '" + item + "' is not a finite number");
    values.push_back(*value);
  }
  if (count != 0 && values.size() != count) {
    throw BadInputError(option + " '" + text + "': expected " + std::to_string(count) +
                        " comma-separated numbers");
  }
  if (values.empty())
    throw BadInputError(option + " '" + text + "': expected comma-separated numbers");
  return values;
}

void SetStereoFusion(const std::string& fusion, const std::string& forest_path,
                     const std::string& option, stereo::SgmOptions* sgm) {
  if (fusion == "sum") {
    sgm->fusion = stereo::Fusion::kSum;
    sgm->forest = nullptr;
  } else if (fusion == "forest") {
    sgm->fusion = stereo::Fusion::kForest;
    sgm->forest =
        std::make_shared<stereo::SgmForest>(stereo::SgmForest::Load(forest_path, sgm->num_paths));
  } else {
    throw BadInputError(option + " " + fusion + ": expected sum or forest");
  }
}

std::vector<float> ParseSlants(const std::string& text, const std::string& option) {
  if (text == "none") return {};
  const std::vector<double> values = ParseNumberList(text, 0, option);
  return std::vector<float>(values.begin(), values.end());
}

Eigen::Vector2d ParseVector2(const std::string& text, const std::string& option) {
  const auto v = ParseNumberList(text, 2, option);
  return {v[0], v[1]};
}

Eigen::Vector3d ParseVector3(const std::string& text, const std::string& option) {
  const auto v = ParseNumberList(text, 3, option);
  return {v[0], v[1], v[2]};
}

scenes::Camera CameraFromOptions(const std::string& preset, int width) {
  scenes::Camera camera = scenes::CameraPreset(preset);
  if (width < 0 || (width > 0 && width < 16)) {
    throw BadInputError("--image-width " + std::to_string(width) +
                        ": must be at least 16 pixels (or 0 for the camera's full size)");
  }
  return width > 0 ? camera.Scaled(width) : camera;
}

}  // namespace aeroscan::apps
