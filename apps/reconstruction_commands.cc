// aeroscan evaluate: a reconstruction against the ground-truth surface.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "apps/cli_common.h"
#include "reconstruction/evaluation.h"
#include "scenes/atomic_file.h"
#include "scenes/colmap_model.h"
#include "scenes/error.h"
#include "scenes/mesh_io.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::apps {
namespace {

struct EvaluateArgs {
  std::string truth;
  unsigned seed = 1;
  std::string model;
  std::string taus = "0.02,0.05,0.1,0.2";
  std::string views;  // COLMAP text model folder of the photos
  double spacing_m = 0;
  std::string output;
  std::string error_ply;
  int threads = 0;
};

std::vector<double> ParseTaus(const std::string& text) {
  std::vector<double> taus;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      taus.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw BadInputError("--tau '" + text + "': '" + item + "' is not a number of metres");
    }
  }
  return taus;
}

void RunEvaluate(const EvaluateArgs& args) {
  reconstruction::EvaluationOptions options;
  options.taus_m = ParseTaus(args.taus);
  options.sample_spacing_m = args.spacing_m;
  options.threads = args.threads;
  options.Check();
  const scenes::Mesh truth = scenes::LoadOrGenerateScene(args.truth, args.seed).mesh;
  const scenes::Mesh model = scenes::ReadPointCloud(args.model);
  std::vector<reconstruction::EvaluationView> views;
  if (!args.views.empty()) {
    const scenes::ColmapTextModel colmap = scenes::ReadColmapTextModel(args.views);
    for (const auto& image : colmap.images) {
      for (const auto& [id, camera] : colmap.cameras) {
        if (id == image.camera_id) views.push_back({camera, image.pose});
      }
    }
  }
  const reconstruction::EvaluationResult result = reconstruction::Evaluate(truth, model, views, options);
  nlohmann::json scores = nlohmann::json::array();
  for (const auto& s : result.scores) {
    scores.push_back({{"tau_m", s.tau_m}, {"precision", s.precision}, {"recall", s.recall},
                      {"f_score", s.f_score}});
  }
  const nlohmann::json report = {
      {"schema", "aeroscan.evaluation"},
      {"version", 1},
      {"truth", args.truth},
      {"model", args.model},
      {"model_kind", model.triangles.empty() ? "points" : "mesh"},
      {"scores", scores},
      {"model_points", result.model_points},
      {"truth_samples", result.truth_samples},
      {"truth_samples_seen", result.truth_samples_seen},
      {"views", views.size()},
      {"sample_spacing_m", result.sample_spacing_m},
      {"accuracy_median_m", result.accuracy_median_m},
      {"accuracy_p90_m", result.accuracy_p90_m},
      {"completeness_median_m", result.completeness_median_m},
      {"completeness_p90_m", result.completeness_p90_m}};
  WriteFileAtomically(args.output, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  if (!args.error_ply.empty()) {
    scenes::WriteMesh(reconstruction::ErrorColoredPoints(result, options.taus_m.back()), args.error_ply);
  }
  std::printf("%ld model points, %ld of %ld true-surface samples seen (spacing %.3f m)\n",
              result.model_points, result.truth_samples_seen, result.truth_samples,
              result.sample_spacing_m);
  for (const auto& s : result.scores) {
    std::printf("  tau %.3f m: precision %.4f  recall %.4f  F %.4f\n", s.tau_m, s.precision,
                s.recall, s.f_score);
  }
  std::printf("  accuracy median %.4f m, completeness median %.4f m\n  %s\n",
              result.accuracy_median_m, result.completeness_median_m, args.output.c_str());
}

}  // namespace

void AddReconstructionCommands(CLI::App& app) {
  auto args = std::make_shared<EvaluateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate", "Precision, recall and F-score of a point cloud or mesh against the true surface");
  cmd->add_option("--gt", args->truth, "ground-truth mesh file or scene preset")->required();
  cmd->add_option("--seed", args->seed, "seed of a preset scene")->capture_default_str();
  cmd->add_option("--model", args->model, "reconstructed point cloud or mesh (PLY, OBJ, ...)")->required();
  cmd->add_option("--tau", args->taus, "tolerances in metres, comma-separated, ascending")->capture_default_str();
  cmd->add_option("--views", args->views,
                  "COLMAP text model of the photos: recall counts only surface they could see");
  cmd->add_option("--spacing", args->spacing_m, "surface sample spacing, m (0 = a fifth of the smallest tau)")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "threads (0 = all cores)")->capture_default_str();
  cmd->add_option("-o,--output", args->output, "eval.json to write")->required();
  cmd->add_option("--error-ply", args->error_ply, "model points coloured by error (blue 0 .. red >= largest tau)");
  cmd->callback([args] { RunEvaluate(*args); });
}

}  // namespace aeroscan::apps
