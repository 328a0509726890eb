// aeroscan scene | render | render-pair: make scenes and look at them.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/cli_common.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/colmap_model.h"
#include "scenes/mesh_io.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;

void WriteRgbPng(const std::string& path, const scenes::RenderedImage& image) {
  WriteFileAtomicallyByName(path, [&](const std::string& temp) {
    cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    if (!cv::imwrite(temp, bgr)) throw IoError("cannot write image " + path);
  });
}

struct SceneArgs {
  std::string preset = "block";
  unsigned seed = 1;
  double ground_cell_m = 2.5;
  std::string output;
};

void RunScene(const SceneArgs& args) {
  scenes::SceneOptions options;
  options.preset = args.preset;
  options.seed = args.seed;
  options.ground_cell_m = args.ground_cell_m;
  const scenes::Scene scene = scenes::GenerateScene(options);
  scenes::WriteMesh(scene.mesh, args.output);
  const std::string info = scenes::SceneInfoPathFor(args.output);
  scenes::WriteSceneInfo(scene, info);
  std::printf("scene %s (seed %u): %zu vertices, %zu triangles, tallest %.1f m\n  %s\n  %s\n",
              scene.name.c_str(), args.seed, scene.mesh.vertices.size(),
              scene.mesh.triangles.size(), scene.max_height_m, args.output.c_str(), info.c_str());
}

struct ViewArgs {
  std::string scene = "block";
  unsigned seed = 1;
  std::string camera = "p4pro";
  int width = 1600;
  std::string at = "-60,-60,50";
  double heading_deg = 45;
  double pitch_deg = -30;
  int spp = 4;
  double baseline_m = 1.0;
  std::string output;
};

scenes::RenderOptions ViewRenderOptions(const ViewArgs& args) {
  scenes::RenderOptions options;
  options.samples_per_pixel = args.spp;
  return options;
}

scenes::Pose ViewPose(const ViewArgs& args) {
  scenes::DroneAttitude attitude;
  attitude.center = ParseVector3(args.at, "--at");
  attitude.heading_rad = scenes::DegToRad(args.heading_deg);
  attitude.pitch_rad = scenes::DegToRad(args.pitch_deg);
  return scenes::PoseFromAttitude(attitude);
}

void RunRender(const ViewArgs& args) {
  const scenes::Scene scene = scenes::LoadOrGenerateScene(args.scene, args.seed);
  const scenes::Camera camera = CameraFromOptions(args.camera, args.width);
  const scenes::Renderer renderer(scene.mesh);
  const scenes::RenderedImage image =
      renderer.Render(camera, ViewPose(args), ViewRenderOptions(args));
  WriteRgbPng(args.output, image);
  std::printf("rendered %dx%d to %s\n", image.width, image.height, args.output.c_str());
}

// Writes a pair in the layout of the stereo benchmark folders: im0.png,
// im1.png, disp0GT.png (uint16, disparity * disp_scale, 0 = unknown),
// meta.json, plus the cameras as a COLMAP text model.
void RunRenderPair(const ViewArgs& args) {
  const scenes::Scene scene = scenes::LoadOrGenerateScene(args.scene, args.seed);
  const scenes::Camera camera = CameraFromOptions(args.camera, args.width);
  const scenes::Renderer renderer(scene.mesh);
  const scenes::StereoPair pair = scenes::RenderStereoPair(
      renderer, camera, ViewPose(args), args.baseline_m, ViewRenderOptions(args));
  MakeDirectories(args.output);
  const fs::path dir(args.output);
  WriteRgbPng((dir / "im0.png").string(), pair.left);
  WriteRgbPng((dir / "im1.png").string(), pair.right);
  float max_disparity = 0;
  for (float d : pair.disparity) {
    if (std::isfinite(d)) max_disparity = std::max(max_disparity, d);
  }
  const double disp_scale =
      max_disparity > 0 ? std::min(256.0, std::floor(65535.0 / (max_disparity + 1))) : 256.0;
  cv::Mat gt(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const float d = pair.disparity[static_cast<size_t>(y) * camera.width + x];
      if (std::isfinite(d))
        gt.at<std::uint16_t>(y, x) = static_cast<std::uint16_t>(std::lround(d * disp_scale));
    }
  }
  WriteFileAtomicallyByName((dir / "disp0GT.png").string(), [&](const std::string& temp) {
    if (!cv::imwrite(temp, gt)) throw IoError("cannot write " + (dir / "disp0GT.png").string());
  });
  nlohmann::json meta = {{"name", scene.name + "_rendered"},
                         {"source", "aeroscan render-pair (exact disparity from rendered depth)"},
                         {"disp_scale", disp_scale},
                         {"ndisp", static_cast<int>(std::ceil(max_disparity)) + 1},
                         {"width", camera.width},
                         {"height", camera.height},
                         {"baseline_m", args.baseline_m},
                         {"fx", camera.fx}};
  WriteFileAtomically((dir / "meta.json").string(),
                      [&](std::ostream& out) { out << meta.dump(2) << "\n"; });
  scenes::WriteColmapTextModel(
      (dir / "sparse").string(), camera,
      {{1, 1, "im0.png", pair.left_pose}, {2, 1, "im1.png", pair.right_pose}});
  std::printf("stereo pair %dx%d, disparity up to %.1f px, in %s\n", camera.width, camera.height,
              max_disparity, args.output.c_str());
}

}  // namespace

void AddSceneCommands(CLI::App& app) {
  auto scene_args = std::make_shared<SceneArgs>();
  CLI::App* scene = app.add_subcommand(
      "scene", "Generate a synthetic scene: mesh (PLY/OBJ) + georeference (.geo.json)");
  scene->add_option("--preset", scene_args->preset, "block or tower")->capture_default_str();
  scene->add_option("--seed", scene_args->seed, "random seed; same seed, same scene")
      ->capture_default_str();
  scene->add_option("--ground-cell", scene_args->ground_cell_m, "ground grid cell size, metres")
      ->capture_default_str();
  scene->add_option("-o,--output", scene_args->output, "mesh file to write (.ply or .obj)")
      ->required();
  scene->callback([scene_args] { RunScene(*scene_args); });

  auto view = std::make_shared<ViewArgs>();
  auto add_view_options = [view](CLI::App* cmd) {
    cmd->add_option("--scene", view->scene, "preset name or mesh file")->capture_default_str();
    cmd->add_option("--seed", view->seed, "seed of a preset scene")->capture_default_str();
    cmd->add_option("--camera", view->camera, "camera preset: mavic3e, p4pro, p4m")
        ->capture_default_str();
    cmd->add_option("--image-width", view->width, "rendered width in pixels (0 = full)")
        ->capture_default_str();
    cmd->add_option("--at", view->at, "camera centre east,north,up in metres")
        ->capture_default_str();
    cmd->add_option("--heading", view->heading_deg, "degrees clockwise from north")
        ->capture_default_str();
    cmd->add_option("--pitch", view->pitch_deg, "gimbal pitch, degrees (-90 straight down)")
        ->capture_default_str();
    cmd->add_option("--spp", view->spp, "samples per pixel: 1, 4, 9 or 16")->capture_default_str();
  };
  CLI::App* render =
      app.add_subcommand("render", "Render one photo of a scene from a given viewpoint");
  add_view_options(render);
  render->add_option("-o,--output", view->output, "image file (.png or .jpg)")->required();
  render->callback([view] { RunRender(*view); });

  CLI::App* pair =
      app.add_subcommand("render-pair", "Render a rectified stereo pair with exact disparity");
  add_view_options(pair);
  pair->add_option("--baseline", view->baseline_m, "baseline in metres (right camera along +x)")
      ->capture_default_str();
  pair->add_option("-o,--output", view->output,
                   "folder for im0.png, im1.png, disp0GT.png, meta.json")
      ->required();
  pair->callback([view] { RunRenderPair(*view); });
}

}  // namespace aeroscan::apps
