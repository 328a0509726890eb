// The closed loop, measured: for each scene x seed x budget it runs
// `aeroscan demo` (first flight, coarse mesh, the three plans on it, the
// simulator over the true scene, reconstruction with known poses, evaluation
// over the surface any of the three flights saw), reads the run's
// report/summary.json and prints one row per strategy: photos, flight time,
// coverage f, predicted recall, P / R / F at tau = 3 x GSD and 1.5 x GSD, and
// the seconds the strategy took. Every row is appended to a JSON-lines
// results file as soon as it ends, so a long matrix can run row by row.
//
//   bench_closed_loop [--size quick|full] [--scene S --seed N --budget B]
//                     [--colmap-poses] [--results FILE] [--work DIR] [--aeroscan PATH]
//                     [--extra "ARGS"]
//
// --size quick: block and tower, seed 1, at demo --quick size (minutes each).
// --size full: block and tower x seeds 1, 2, 3 x 300 s and 600 s at the demo's
// default size (hours on 2 cores), then the two shared meshes.
// --scene/--seed/--budget: that one row (at the default size unless --size quick).
// --colmap-poses: each photo set is also reconstructed without known poses
// (demo --colmap-poses) and the rows say how many photos registered and the
// F-score from COLMAP's poses beside the known-pose one.
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"

#ifndef AEROSCAN_DEFAULT_DATA_DIR
#define AEROSCAN_DEFAULT_DATA_DIR "../shared/data"
#endif
#ifndef AEROSCAN_CLI_PATH
#define AEROSCAN_CLI_PATH "aeroscan"
#endif

namespace fs = std::filesystem;

namespace {

struct Row {
  std::string scene;  // preset name or mesh path
  unsigned seed = 1;
  double budget_s = 0;
  bool quick = false;
};

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string RowName(const Row& r) {
  std::ostringstream name;
  name << fs::path(r.scene).stem().string() << "_s" << r.seed << "_b"
       << static_cast<int>(r.budget_s) << (r.quick ? "_quick" : "");
  return name.str();
}

// The metrics of `tau` nearest to the wanted one.
const nlohmann::json* Nearest(const nlohmann::json& metrics, double tau) {
  const nlohmann::json* best = nullptr;
  double err = 1e300;
  for (const auto& m : metrics) {
    const double e = std::abs(m.at("tau_m").get<double>() - tau);
    if (e < err) {
      err = e;
      best = &m;
    }
  }
  return best;
}

nlohmann::json RunRow(const Row& row, const std::string& aeroscan, const fs::path& work,
                      const std::string& extra) {
  nlohmann::json out;
  out["row"] = RowName(row);
  out["scene"] = row.scene;
  out["seed"] = row.seed;
  out["budget_s"] = row.budget_s;
  out["size"] = row.quick ? "quick" : "default";
  const fs::path dir = work / RowName(row);
  std::ostringstream cmd;
  cmd << Quote(aeroscan) << " demo --scene " << Quote(row.scene) << " --seed " << row.seed
      << " --budget-s " << row.budget_s << (row.quick ? " --quick" : "") << " " << extra << " -o "
      << Quote(dir.string()) << " > " << Quote((work / (RowName(row) + ".log")).string())
      << " 2>&1";
  out["command"] = cmd.str();
  std::fprintf(stderr, "%s\n", cmd.str().c_str());
  const int status = std::system(cmd.str().c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  out["exit_code"] = code;
  const fs::path summary_path = dir / "report" / "summary.json";
  std::ifstream in(summary_path);
  if (!in) {
    // Say why: the last line of the run's log.
    std::ifstream log(work / (RowName(row) + ".log"));
    std::string line, last;
    while (std::getline(log, line))
      if (!line.empty()) last = line;
    out["failure"] = "no report (exit " + std::to_string(code) + "): " + last;
    return out;
  }
  nlohmann::json summary;
  try {
    in >> summary;
  } catch (const std::exception& e) {
    out["failure"] = summary_path.string() + ": " + e.what();
    return out;
  }
  const double tau = summary.at("headline_tau_m").get<double>();
  out["tau_m"] = tau;
  out["tau_fine_m"] = tau / 2;
  out["winner"] = summary["winner_at_headline_tau"];
  for (const auto& s : summary.at("strategies")) {
    nlohmann::json e;
    e["photos"] = s["photos"];
    e["flight_time_s"] = s["budget_used_s"];
    e["coverage_m2"] = s["coverage_m2"];
    e["predicted_recall"] = s.value("predicted_recall", nlohmann::json());
    e["seconds"] = s["total_seconds"];
    e["status"] = s["status"];
    if (s["status"] != "ok") e["failure"] = s["failure"];
    if (s.contains("colmap_poses")) {
      const nlohmann::json& c = s["colmap_poses"];
      e["colmap_poses"] = {{"photos", c["photos"]},
                           {"registered", c["registered"]},
                           {"camera_rms_to_gps_m", c["camera_rms_to_gps_m"]},
                           {"failure", c["failure"]}};
      const nlohmann::json* m = c["metrics"].empty() ? nullptr : Nearest(c["metrics"], tau);
      if (m)
        e["colmap_poses"]["at_3gsd"] = {{"precision", (*m)["precision"]},
                                        {"recall", (*m)["recall"]},
                                        {"fscore", (*m)["fscore"]}};
    }
    for (const auto& [key, t] :
         {std::pair<const char*, double>{"at_3gsd", tau}, {"at_1.5gsd", tau / 2}}) {
      const nlohmann::json* m = Nearest(s.at("metrics"), t);
      if (m)
        e[key] = {{"precision", (*m)["precision"]},
                  {"recall", (*m)["recall"]},
                  {"fscore", (*m)["fscore"]}};
    }
    out["strategies"][s.at("name").get<std::string>()] = e;
  }
  if (code != 0)
    out["failure"] = "demo exited " + std::to_string(code) + " (the report holds the rest)";
  return out;
}

std::string Fixed(const nlohmann::json& v, int digits) {
  if (!v.is_number()) return "—";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v.get<double>());
  return buf;
}

void PrintTable(const std::vector<nlohmann::json>& rows) {
  std::printf(
      "\n| row | strategy | photos | flight s | coverage f m² | predicted R | P@3GSD | R@3GSD | "
      "F@3GSD | F@1.5GSD | "
      "s |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  double margin_sum = 0;
  int margins = 0, wins = 0;
  std::vector<double> predicted, achieved;
  for (const auto& r : rows) {
    if (!r.contains("strategies")) {
      std::printf("| %s | failed | %s |\n", r["row"].get<std::string>().c_str(),
                  r.value("failure", std::string("?")).c_str());
      continue;
    }
    for (const char* name : {"optimized", "orbit", "grid"}) {
      if (!r["strategies"].contains(name)) continue;
      const auto& s = r["strategies"][name];
      const auto& m3 = s.value("at_3gsd", nlohmann::json::object());
      const auto& m15 = s.value("at_1.5gsd", nlohmann::json::object());
      std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n",
                  r["row"].get<std::string>().c_str(), name, Fixed(s["photos"], 0).c_str(),
                  Fixed(s["flight_time_s"], 0).c_str(), Fixed(s["coverage_m2"], 0).c_str(),
                  Fixed(s["predicted_recall"], 3).c_str(),
                  Fixed(m3.value("precision", nlohmann::json()), 3).c_str(),
                  Fixed(m3.value("recall", nlohmann::json()), 3).c_str(),
                  Fixed(m3.value("fscore", nlohmann::json()), 3).c_str(),
                  Fixed(m15.value("fscore", nlohmann::json()), 3).c_str(),
                  Fixed(s["seconds"], 0).c_str());
      if (s["predicted_recall"].is_number() && m3.contains("recall")) {
        predicted.push_back(s["predicted_recall"].get<double>());
        achieved.push_back(m3["recall"].get<double>());
      }
    }
    auto f = [&](const char* name) {
      const auto& s = r["strategies"].value(name, nlohmann::json::object());
      return s.contains("at_3gsd") ? s["at_3gsd"]["fscore"].get<double>() : 0.0;
    };
    const double margin = f("optimized") - std::max(f("orbit"), f("grid"));
    margin_sum += margin;
    ++margins;
    wins += margin > 0;
  }
  if (margins > 0) {
    std::printf(
        "\nrows %d; optimized wins %d; mean margin of optimized F over the better baseline at 3 x "
        "GSD: %+.3f\n",
        margins, wins, margin_sum / margins);
  }
  std::fflush(stdout);
  // Spearman rank correlation of predicted against achieved recall.
  if (predicted.size() >= 3) {
    auto ranks = [](const std::vector<double>& v) {
      std::vector<double> r(v.size());
      for (size_t i = 0; i < v.size(); ++i) {
        double less = 0, equal = 0;
        for (size_t j = 0; j < v.size(); ++j) {
          less += v[j] < v[i];
          equal += v[j] == v[i];
        }
        r[i] = less + (equal + 1) / 2;
      }
      return r;
    };
    const auto a = ranks(predicted), b = ranks(achieved);
    double ma = 0, mb = 0;
    for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
    ma /= a.size();
    mb /= b.size();
    double sab = 0, saa = 0, sbb = 0, worst = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      sab += (a[i] - ma) * (b[i] - mb);
      saa += (a[i] - ma) * (a[i] - ma);
      sbb += (b[i] - mb) * (b[i] - mb);
      worst = std::max(worst, std::abs(predicted[i] - achieved[i]));
    }
    std::printf(
        "predicted against achieved recall: rank correlation %.3f over %zu runs, largest error "
        "%.3f\n",
        saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0, predicted.size(), worst);
  }
  std::fflush(stdout);
}

// --colmap-poses rows: registration and F from COLMAP's poses beside the
// known-pose F, and the optimized flight's margin either way.
void PrintColmapTable(const std::vector<nlohmann::json>& rows) {
  auto f3 = [](const nlohmann::json& m) {
    return m.contains("at_3gsd") ? m["at_3gsd"]["fscore"] : nlohmann::json();
  };
  bool header = false;
  int rows_with = 0, registered_95 = 0, wins = 0;
  for (const auto& r : rows) {
    if (!r.contains("strategies")) continue;
    double best_baseline = -1, optimized = -1;
    bool complete = true;
    for (const char* name : {"optimized", "orbit", "grid"}) {
      if (!r["strategies"].contains(name) || !r["strategies"][name].contains("colmap_poses")) {
        complete = false;
        continue;
      }
      const auto& s = r["strategies"][name];
      const auto& c = s["colmap_poses"];
      if (!header) {
        std::printf(
            "\nFrom photos alone (COLMAP poses, EXIF GPS):\n| row | strategy | registered | RMS to "
            "GPS m | F@3GSD known poses | F@3GSD COLMAP poses | failure |\n"
            "|---|---|---|---|---|---|---|\n");
        header = true;
      }
      std::printf("| %s | %s | %s of %s | %s | %s | %s | %s |\n",
                  r["row"].get<std::string>().c_str(), name, Fixed(c["registered"], 0).c_str(),
                  Fixed(c["photos"], 0).c_str(), Fixed(c["camera_rms_to_gps_m"], 3).c_str(),
                  Fixed(f3(s), 3).c_str(), Fixed(f3(c), 3).c_str(),
                  c["failure"].is_string() ? c["failure"].get<std::string>().c_str() : "");
      const double f = f3(c).is_number() ? f3(c).get<double>() : 0.0;
      if (std::string(name) == "optimized") {
        optimized = f;
        const int photos = c["photos"].is_number() ? c["photos"].get<int>() : 0;
        registered_95 += photos > 0 && c["registered"].get<int>() >= 0.95 * photos;
      } else {
        best_baseline = std::max(best_baseline, f);
      }
    }
    if (!complete) continue;
    ++rows_with;
    wins += optimized > best_baseline;
  }
  if (rows_with > 0) {
    std::printf(
        "\nCOLMAP poses: rows %d; optimized registers >= 95 %% of its photos in %d; optimized "
        "wins %d\n",
        rows_with, registered_95, wins);
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::string size = "";
  std::string scene, results = "closed_loop_results.jsonl", work = "closed_loop_runs", extra;
  std::string aeroscan = AEROSCAN_CLI_PATH;
  unsigned seed = 1;
  double budget = 0;
  CLI::App app{
      "The closed loop per scene x seed x budget: aeroscan demo, one table, one JSON line per row",
      "bench_closed_loop"};
  app.add_option("--size", size, "quick: block and tower at --quick size; full: the whole matrix")
      ->check(CLI::IsMember({"quick", "full"}));
  app.add_option("--scene", scene, "one row: block, tower or a mesh file");
  app.add_option("--seed", seed, "the row's seed")->capture_default_str();
  app.add_option("--budget", budget, "the row's budget, s (0: 240 at quick size, else 300)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--results", results, "JSON-lines file each row is appended to")
      ->capture_default_str();
  app.add_option("--work", work, "folder of the runs")->capture_default_str();
  app.add_option("--aeroscan", aeroscan, "the aeroscan binary")->capture_default_str();
  app.add_option("--extra", extra, "options passed on to aeroscan demo");
  bool colmap_poses = false;
  app.add_flag("--colmap-poses", colmap_poses,
               "also reconstruct each photo set without known poses and report registration and F");
  aeroscan::bench::ParseOrExit(app, argc, argv);
  std::vector<Row> rows;
  if (!scene.empty()) {
    rows.push_back(
        {scene, seed, budget > 0 ? budget : (size == "quick" ? 240.0 : 300.0), size == "quick"});
  } else if (size == "full") {
    for (const char* s : {"block", "tower"})
      for (unsigned sd : {1u, 2u, 3u})
        for (double b : {300.0, 600.0}) rows.push_back({s, sd, b, false});
    const fs::path data(AEROSCAN_DEFAULT_DATA_DIR);
    rows.push_back({(data / "meshes" / "gazebo_school.ply").string(), 1, 300, false});
    rows.push_back(
        {(data / "meshes" / "delft_lod1_buildings_terrain.obj").string(), 1, 900, false});
  } else {
    rows.push_back({"block", 1, 240, true});
    rows.push_back({"tower", 1, 240, true});
  }
  if (colmap_poses) extra += " --colmap-poses";
  fs::create_directories(work);
  std::vector<nlohmann::json> done;
  for (const Row& row : rows) {
    nlohmann::json r = RunRow(row, aeroscan, work, extra);
    if (!extra.empty()) r["extra"] = extra;
    std::ofstream(results, std::ios::app) << r.dump() << "\n";
    done.push_back(r);
    PrintTable({r});
    PrintColmapTable({r});
  }
  if (done.size() > 1) {
    PrintTable(done);
    PrintColmapTable(done);
  }
  return 0;
}
