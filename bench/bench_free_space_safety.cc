// Flying only through the first flight's free space, measured.
//
// Part 1, the verifier (seconds): 1000 random legs near the `block` scene;
// the exact segment distance against dense sampling every 1 cm (it must
// never miss a violation the sampling finds) and against the sampling
// verifier it replaced (every margin / 8 metres), with both times.
//
// Part 2, the flights (hours at full size): for each scene x seed x budget
// it runs `aeroscan demo --plans-only` twice on the same coarse mesh and map
// (the first flight of that scene and seed, made once): with the free-space
// map and without it (`--no-free-space`, the planner before the map). Each
// run checks the three plans against the true scene; the table gives the
// legs closer than the margin, the smallest clearance, planning seconds and
// the map's share of the coarse stage. Every run is appended to a JSON-lines
// file as it ends.
//
//   bench_free_space_safety [--verifier-only] [--scenes block,tower] [--seeds 1-10]
//                           [--budgets 300,600] [--quick] [--results FILE] [--work DIR]
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "planner/plan_verifier.h"
#include "scenes/mesh_distance.h"
#include "scenes/synthetic_scene.h"

#ifndef AEROSCAN_CLI_PATH
#define AEROSCAN_CLI_PATH "aeroscan"
#endif

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void VerifierPart() {
  aeroscan::scenes::SceneOptions so;
  so.preset = "block";
  so.seed = 1;
  const aeroscan::scenes::Scene scene = aeroscan::scenes::GenerateScene(so);
  const aeroscan::scenes::MeshDistance distance(scene.mesh);
  const double margin = 5;
  std::mt19937 rng(7);
  const Eigen::Vector3d lo = scene.mesh.BoundsMin(), hi = scene.mesh.BoundsMax();
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(2, hi.z() + 10),
      len(2, 60);
  std::uniform_real_distribution<double> dir(-1, 1);
  // Legs near the mesh: start within 8 m of it, so about half come closer
  // than the margin somewhere.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> legs;
  while (legs.size() < 1000) {
    const Eigen::Vector3d a(ux(rng), uy(rng), uz(rng));
    if (distance.DistanceUpTo(a, 8) >= 8 || distance.DistanceUpTo(a, 0.5) < 0.5) continue;
    const Eigen::Vector3d d = Eigen::Vector3d(dir(rng), dir(rng), 0.4 * dir(rng)).normalized();
    legs.push_back({a, a + len(rng) * d});
  }
  int dense_violations = 0, exact_violations = 0, missed = 0, sampled_missed = 0;
  double worst_gap = 0;
  auto t = Clock::now();
  std::vector<double> exact(legs.size());
  for (size_t i = 0; i < legs.size(); ++i)
    exact[i] = distance.SegmentDistanceUpTo(legs[i].first, legs[i].second, margin);
  const double exact_s = Since(t);
  t = Clock::now();
  std::vector<double> sampled(legs.size());
  for (size_t i = 0; i < legs.size(); ++i)
    sampled[i] = distance.SegmentMinDistance(legs[i].first, legs[i].second, margin, margin / 8);
  const double sampled_s = Since(t);
  t = Clock::now();
  for (size_t i = 0; i < legs.size(); ++i) {
    const double dense = distance.SegmentMinDistance(legs[i].first, legs[i].second, margin, 0.01);
    const bool dense_bad = dense < margin - 1e-9, exact_bad = exact[i] < margin - 1e-9;
    dense_violations += dense_bad;
    exact_violations += exact_bad;
    missed += dense_bad && !exact_bad;
    sampled_missed += dense_bad && !(sampled[i] < margin - 1e-9);
    worst_gap = std::max(worst_gap, exact[i] - dense);  // > 0 would be a miss
  }
  const double dense_s = Since(t);
  std::printf("verifier on 1000 random legs near the block scene (margin %.0f m):\n", margin);
  std::printf("  dense sampling every 1 cm: %d legs closer than the margin (%.2f s)\n",
              dense_violations, dense_s);
  std::printf(
      "  exact segment distance:    %d, missed %d, largest excess over the dense minimum %.2e m "
      "(%.3f s)\n",
      exact_violations, missed, worst_gap, exact_s);
  std::printf("  sampling every margin/8:   missed %d (%.3f s)\n", sampled_missed, sampled_s);
  std::printf("  time exact / margin-8 sampling: %.2fx\n\n", exact_s / sampled_s);
  std::fflush(stdout);
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::vector<int> ParseInts(const std::string& s) {
  std::vector<int> out;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, ',')) {
    const auto dash = part.find('-');
    if (dash != std::string::npos) {
      for (int v = std::stoi(part.substr(0, dash)); v <= std::stoi(part.substr(dash + 1)); ++v)
        out.push_back(v);
    } else if (!part.empty()) {
      out.push_back(std::stoi(part));
    }
  }
  return out;
}

std::vector<std::string> ParseNames(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string part;
  while (std::getline(in, part, ','))
    if (!part.empty()) out.push_back(part);
  return out;
}

nlohmann::json RunPlans(const std::string& aeroscan, const std::string& scene, int seed, int budget,
                        bool map, bool quick, const fs::path& work) {
  const fs::path dir = work / (scene + "_s" + std::to_string(seed) + (quick ? "_quick" : ""));
  const fs::path log = work / (scene + "_s" + std::to_string(seed) + "_b" + std::to_string(budget) +
                               (map ? "_map" : "_nomap") + ".log");
  std::ostringstream cmd;
  cmd << Quote(aeroscan) << " demo --plans-only --reuse-coarse --allow-unsafe --scene " << scene
      << " --seed " << seed << " --budget-s " << budget << (quick ? " --quick" : "")
      << (map ? "" : " --no-free-space") << " -o " << Quote(dir.string()) << " > "
      << Quote(log.string()) << " 2>&1";
  std::fprintf(stderr, "%s\n", cmd.str().c_str());
  const auto t = Clock::now();
  const int status = std::system(cmd.str().c_str());
  nlohmann::json out = {{"scene", scene},
                        {"seed", seed},
                        {"budget_s", budget},
                        {"free_space", map},
                        {"seconds", Since(t)}};
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  out["exit_code"] = code;
  std::ifstream in(dir / "plans_summary.json");
  if (code != 0 || !in) {
    std::ifstream l(log);
    std::string line, last;
    while (std::getline(l, line))
      if (!line.empty()) last = line;
    out["failure"] = "exit " + std::to_string(code) + ": " + last;
    return out;
  }
  nlohmann::json summary;
  in >> summary;
  out["summary"] = summary;
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool verifier_only = false, quick = false;
  std::string scenes = "block,tower", seeds = "1-10", budgets = "300,600";
  std::string results = "free_space_safety.jsonl", work = "free_space_safety_work",
              aeroscan = AEROSCAN_CLI_PATH;
  CLI::App app{
      "Flying only through the first flight's free space: the exact verifier, then plans with and "
      "without the map",
      "bench_free_space_safety"};
  app.add_flag("--verifier-only", verifier_only, "only the verifier part (seconds)");
  app.add_flag("--quick", quick, "demo --quick size");
  app.add_option("--scenes", scenes, "comma-separated presets")->capture_default_str();
  app.add_option("--seeds", seeds, "seeds, a range or a list")->capture_default_str();
  app.add_option("--budgets", budgets, "comma-separated budgets, s")->capture_default_str();
  app.add_option("--results", results, "JSON-lines file each run is appended to")
      ->capture_default_str();
  app.add_option("--work", work, "folder of the runs")->capture_default_str();
  app.add_option("--aeroscan", aeroscan, "the aeroscan binary")->capture_default_str();
  aeroscan::bench::ParseOrExit(app, argc, argv);
  VerifierPart();
  if (verifier_only) return 0;
  fs::create_directories(work);
  std::printf(
      "| scene | seed | budget s | map | unsafe legs opt / orbit / grid | min clearance opt / "
      "orbit / grid m | plan s | map s of coarse s |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::fflush(stdout);
  int unsafe[2] = {0, 0}, flights[2] = {0, 0};
  double plan_seconds[2] = {0, 0};
  for (const std::string& scene : ParseNames(scenes))
    for (int seed : ParseInts(seeds))
      for (int budget : ParseInts(budgets))
        for (bool map : {true, false}) {
          nlohmann::json row = RunPlans(aeroscan, scene, seed, budget, map, quick, work);
          std::ofstream(results, std::ios::app) << row.dump() << "\n";
          if (!row.contains("summary")) {
            std::printf("| %s | %d | %d | %s | failed: %s |\n", scene.c_str(), seed, budget,
                        map ? "yes" : "no", row.value("failure", std::string("?")).c_str());
            std::fflush(stdout);
            continue;
          }
          const auto& s = row["summary"];
          std::string legs, clear;
          double plan_s = 0;
          for (const auto& st : s["strategies"]) {
            legs += (legs.empty() ? "" : " / ") + std::to_string(st["unsafe_legs"].get<int>());
            char buf[32];
            std::snprintf(buf, sizeof(buf), "%.2f", st["true_clearance_m"].get<double>());
            clear += (clear.empty() ? "" : " / ") + std::string(buf);
            plan_s += st["plan_seconds"].get<double>();
            if (st["name"] == "optimized") {
              unsafe[map] += st["unsafe_legs"].get<int>() > 0;
              ++flights[map];
              plan_seconds[map] += st["plan_seconds"].get<double>();
            }
          }
          std::printf("| %s | %d | %d | %s | %s | %s | %.0f | %.1f of %.0f |\n", scene.c_str(),
                      seed, budget, map ? "yes" : "no", legs.c_str(), clear.c_str(), plan_s,
                      s["free_space_seconds"].get<double>(), s["coarse_seconds"].get<double>());
          std::fflush(stdout);
        }
  std::printf(
      "\noptimized flights with a leg closer than the margin to the true scene: %d of %d with the "
      "map, %d of %d without\n",
      unsafe[1], flights[1], unsafe[0], flights[0]);
  if (flights[0] > 0 && flights[1] > 0)
    std::printf("optimized planning time with the map / without: %.2fx\n",
                (plan_seconds[1] / flights[1]) / (plan_seconds[0] / flights[0]));
  return 0;
}
