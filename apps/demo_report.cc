#include "apps/demo_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "apps/model_pictures.h"
#include "apps/report_page_sources.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "scenes/camera.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "scenes/pose.h"
#include "scenes/ray_caster.h"
#include "scenes/renderer.h"

#ifndef AEROSCAN_VIEWER_BUNDLE
#define AEROSCAN_VIEWER_BUNDLE ""
#endif

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

// ---------------------------------------------------------------- checks --

void CheckInput(const DemoReportInput& input) {
  auto bad = [](const std::string& what) {
    throw BadInputError("Invalid demo report input: " + what);
  };
  if (input.strategies.empty()) bad("strategies is empty (the report compares at least one)");
  if (!(input.headline_tau >= 0) || !std::isfinite(input.headline_tau)) {
    bad("headline_tau = " + std::to_string(input.headline_tau) + ", must be >= 0 metres");
  }
  if (input.image_width < 64)
    bad("image_width = " + std::to_string(input.image_width) + ", must be >= 64");
  if (input.viewer_max_triangles <= 0) bad("viewer_max_triangles must be > 0");
  if (input.viewer_max_points <= 0) bad("viewer_max_points must be > 0");
  std::set<std::string> names;
  for (const StrategyResult& s : input.strategies) {
    if (s.name.empty()) bad("a strategy has no name");
    if (!names.insert(s.name).second) bad("strategy \"" + s.name + "\" appears twice");
    const size_t n = s.taus.size();
    if (s.precision.size() != n || s.recall.size() != n || s.fscore.size() != n) {
      bad("strategy \"" + s.name +
          "\": taus, precision, recall and fscore must have one entry per tau (" +
          std::to_string(n) + " taus)");
    }
    for (size_t i = 1; i < n; ++i) {
      if (!(s.taus[i] > s.taus[i - 1])) bad("strategy \"" + s.name + "\": taus must be ascending");
    }
    const auto& c = s.colmap_poses;
    const size_t m = c.fscore.size();
    if (c.photos >= 0 && (c.precision.size() != m || c.recall.size() != m || (m != 0 && m != n) ||
                          (m == 0 && c.failure.empty()))) {
      bad("strategy \"" + s.name +
          "\": colmap_poses needs precision, recall and fscore per tau, or a failure");
    }
  }
}

// A name safe in a file name: letters, digits, '-' and '_' kept.
std::string FileStem(const std::string& name) {
  std::string out;
  for (char c : name)
    out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return out;
}

bool IsFile(const std::string& path) {
  std::error_code ec;
  return !path.empty() && fs::is_regular_file(path, ec);
}

// -------------------------------------------------------------- colours --

std::string StrategyColor(const std::string& name, size_t index) {
  static const std::map<std::string, std::string> known = {
      {"optimized", "#e4572e"}, {"orbit", "#1f77b4"}, {"grid", "#2ca02c"}};
  static const char* const others[] = {"#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"};
  const auto it = known.find(name);
  return it != known.end() ? it->second : others[index % 5];
}

cv::Scalar HexToBgr(const std::string& hex, double scale = 1.0) {
  const unsigned v = static_cast<unsigned>(std::stoul(hex.substr(1), nullptr, 16));
  return cv::Scalar(scale * (v & 0xff), scale * ((v >> 8) & 0xff), scale * ((v >> 16) & 0xff));
}

// ------------------------------------------------------------ formatting --

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Nearest τ of a strategy to `tau`; -1 when it has none.
int NearestTau(const StrategyResult& s, double tau) {
  int best = -1;
  for (size_t i = 0; i < s.taus.size(); ++i) {
    if (best < 0 || std::abs(s.taus[i] - tau) < std::abs(s.taus[best] - tau)) best = int(i);
  }
  return best;
}

double TotalSeconds(const std::vector<StageTiming>& timings) {
  double sum = 0;
  for (const auto& t : timings) sum += t.seconds;
  return sum;
}

// --------------------------------------------------------------- views --

void DrawTour(cv::Mat& bgr, const View& view, const scenes::FlightPlan& plan,
              const std::string& color, double frustum_depth) {
  DrawTour(bgr, view, plan, HexToBgr(color), HexToBgr(color, 0.6), frustum_depth);
}

// A mesh with vertex colours (coverage.ply), ray cast and shaded by a fixed
// light; the colours themselves carry the meaning, so no texture or noise.
// `depth`, when given, gets each pixel's camera z (+inf on a miss).
// ---------------------------------------------------------- viewer data --

// Vertex clustering on a grid, coarsened until at most `max_triangles`
// remain: fast, keeps the silhouette, good enough to orient a viewer.
scenes::Mesh Decimate(const scenes::Mesh& mesh, int max_triangles) {
  if (int(mesh.triangles.size()) <= max_triangles) return mesh;
  const Eigen::Vector3d lo = mesh.BoundsMin();
  double cell = (mesh.BoundsMax() - lo).norm() / 400;
  for (int round = 0; round < 30; ++round, cell *= 1.3) {
    std::unordered_map<long long, int> cluster_of_cell;
    std::vector<int> cluster(mesh.vertices.size());
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      const Eigen::Vector3d q = (mesh.vertices[v] - lo) / cell;
      const long long key =
          (static_cast<long long>(q.x()) * 1000003LL + static_cast<long long>(q.y())) * 1000003LL +
          static_cast<long long>(q.z());
      const auto it = cluster_of_cell.emplace(key, int(cluster_of_cell.size())).first;
      cluster[v] = it->second;
    }
    std::vector<Eigen::Vector3i> triangles;
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3i c(cluster[t[0]], cluster[t[1]], cluster[t[2]]);
      if (c[0] != c[1] && c[1] != c[2] && c[0] != c[2]) triangles.push_back(c);
    }
    if (int(triangles.size()) > max_triangles) continue;
    scenes::Mesh out;
    const size_t n = cluster_of_cell.size();
    out.vertices.assign(n, Eigen::Vector3d::Zero());
    std::vector<int> count(n, 0);
    if (mesh.HasColors()) out.vertex_colors.assign(n, Eigen::Vector3f::Zero());
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      out.vertices[cluster[v]] += mesh.vertices[v];
      if (mesh.HasColors()) out.vertex_colors[cluster[v]] += mesh.vertex_colors[v];
      ++count[cluster[v]];
    }
    for (size_t c = 0; c < n; ++c) {
      out.vertices[c] /= count[c];
      if (mesh.HasColors()) out.vertex_colors[c] /= float(count[c]);
    }
    out.triangles = std::move(triangles);
    return out;
  }
  throw BadInputError("cannot decimate the scene mesh for the viewer");
}

void AppendNumbers(std::ostream& out, const std::vector<double>& values, int digits) {
  out << '[';
  char buf[48];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.*f", digits, values[i]);
    if (i) out << ',';
    out << buf;
  }
  out << ']';
}

struct ViewerTour {
  std::string name, color;
  std::vector<double> path, frustums;
  std::vector<double> error_positions, error_colors;  // thinned error-coloured points
  bool model = false;  // viewer_model_<name>.js holds its textured model
};

// Every k-th point of an error-coloured cloud, at most `max_points`.
void ThinErrorPoints(const scenes::Mesh& cloud, int max_points, ViewerTour* tour) {
  const size_t n = cloud.vertices.size();
  const size_t step = std::max<size_t>(1, (n + max_points - 1) / max_points);
  for (size_t i = 0; i < n; i += step) {
    const Eigen::Vector3d& p = cloud.vertices[i];
    tour->error_positions.insert(tour->error_positions.end(), {p.x(), p.y(), p.z()});
    const Eigen::Vector3f c =
        cloud.HasColors() ? cloud.vertex_colors[i] : Eigen::Vector3f(0.5f, 0.5f, 0.5f);
    tour->error_colors.insert(tour->error_colors.end(), {c.x(), c.y(), c.z()});
  }
}

std::string Base64(const std::string& bytes) {
  static const char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const size_t left = bytes.size() - i;
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (left > 1) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    if (left > 2) v |= static_cast<unsigned char>(bytes[i + 2]);
    out += kDigits[(v >> 18) & 63];
    out += kDigits[(v >> 12) & 63];
    out += left > 1 ? kDigits[(v >> 6) & 63] : '=';
    out += left > 2 ? kDigits[v & 63] : '=';
  }
  return out;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream content;
  content << in.rdbuf();
  if (!in) throw IoError("cannot read " + path);
  return content.str();
}

void WriteViewerData(const scenes::Mesh& mesh, const std::vector<ViewerTour>& tours,
                     const std::string& path) {
  std::vector<double> positions, colors, indices;
  positions.reserve(mesh.vertices.size() * 3);
  for (const auto& v : mesh.vertices) positions.insert(positions.end(), {v.x(), v.y(), v.z()});
  for (const auto& c : mesh.vertex_colors) colors.insert(colors.end(), {c.x(), c.y(), c.z()});
  for (const auto& t : mesh.triangles)
    indices.insert(indices.end(), {double(t[0]), double(t[1]), double(t[2])});
  WriteFileAtomically(path, [&](std::ostream& out) {
    out << "// Written by aeroscan demo: scene mesh, tours and camera frustums for "
           "report_viewer.js.\n"
           "window.AEROSCAN_VIEWER_DATA = {\n\"scene\": {\"positions\": ";
    AppendNumbers(out, positions, 2);
    out << ",\n\"indices\": ";
    AppendNumbers(out, indices, 0);
    out << ",\n\"colors\": ";
    if (colors.empty()) {
      out << "null";
    } else {
      AppendNumbers(out, colors, 3);
    }
    out << "},\n\"strategies\": [";
    for (size_t i = 0; i < tours.size(); ++i) {
      out << (i ? ",\n" : "\n") << "{\"name\": " << Json(tours[i].name).dump()
          << ", \"color\": " << Json(tours[i].color).dump() << ", \"path\": ";
      AppendNumbers(out, tours[i].path, 2);
      out << ", \"frustums\": ";
      AppendNumbers(out, tours[i].frustums, 2);
      out << ", \"errors\": ";
      if (tours[i].error_positions.empty()) {
        out << "null";
      } else {
        out << "{\"positions\": ";
        AppendNumbers(out, tours[i].error_positions, 2);
        out << ", \"colors\": ";
        AppendNumbers(out, tours[i].error_colors, 2);
        out << '}';
      }
      out << ", \"model\": " << (tours[i].model ? "true" : "false") << '}';
    }
    out << "]\n};\n";
  });
}

ViewerTour TourForViewer(const scenes::FlightPlan& plan, const std::string& name,
                         const std::string& color, double frustum_depth) {
  ViewerTour tour;
  tour.name = name;
  tour.color = color;
  for (const auto& p : TourPoints(plan)) tour.path.insert(tour.path.end(), {p.x(), p.y(), p.z()});
  for (const auto& w : plan.waypoints) {
    if (!w.capture) continue;
    const auto q = FrustumCorners(plan.camera, w.CameraPose(), frustum_depth);
    auto segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      tour.frustums.insert(tour.frustums.end(), {a.x(), a.y(), a.z(), b.x(), b.y(), b.z()});
    };
    for (int k = 0; k < 4; ++k) {
      segment(w.position, q[k]);
      segment(q[k], q[(k + 1) % 4]);
    }
  }
  return tour;
}

// -------------------------------------------------------------- summary --

// What the report drew for a strategy, as summary.json lists it for the page.
struct StrategyPictures {
  std::string top, oblique, coverage, error;         // file names in the report; "" when absent
  std::string coverage_note, error_note, plan_note;  // why one is absent
};

// What the summary says beyond the input: the pictures drawn and the viewer.
struct DrawnReport {
  std::vector<StrategyPictures> pictures;  // one per strategy, or empty
  bool viewer_available = false;
  std::string viewer_note;                  // why there is no viewer
  std::vector<std::string> viewer_scripts;  // what the page loads for it, in order
};

// demo --colmap-poses, for summary.json.
Json FromPhotosAloneJson(const StrategyResult& s) {
  const auto& c = s.colmap_poses;
  Json metrics = Json::array();
  for (size_t i = 0; i < s.taus.size() && i < c.fscore.size(); ++i) {
    metrics.push_back({{"tau_m", s.taus[i]},
                       {"precision", c.precision[i]},
                       {"recall", c.recall[i]},
                       {"fscore", c.fscore[i]}});
  }
  return {{"photos", c.photos},
          {"registered", c.registered},
          {"registered_fraction",
           c.photos > 0 ? Json(static_cast<double>(c.registered) / c.photos) : Json(nullptr)},
          {"camera_rms_to_gps_m", c.gps_rms_m >= 0 ? Json(c.gps_rms_m) : Json(nullptr)},
          {"metrics", metrics},
          {"seconds", c.seconds},
          {"failure", c.failure.empty() ? Json(nullptr) : Json(c.failure)}};
}

}  // namespace

std::string DemoReportInput::DefaultViewerBundlePath() {
  const char* env = std::getenv("AEROSCAN_VIEWER_BUNDLE");
  return env && *env ? env : AEROSCAN_VIEWER_BUNDLE;
}

std::string DescribeMachine() {
  const unsigned cores = std::thread::hardware_concurrency();
  std::string os = "unknown OS";
  std::ifstream release("/etc/os-release");
  for (std::string line; std::getline(release, line);) {
    if (line.rfind("PRETTY_NAME=", 0) != 0) continue;
    os = line.substr(12);
    if (os.size() >= 2 && os.front() == '"' && os.back() == '"') os = os.substr(1, os.size() - 2);
  }
  return (cores ? std::to_string(cores) : std::string("?")) +
         (cores == 1 ? " core, " : " cores, ") + os;
}

std::vector<std::string> BestAt(const std::vector<StrategyResult>& strategies, double tau) {
  double best = -1;
  for (const auto& s : strategies) {
    const int i = NearestTau(s, tau);
    if (s.failure.empty() && i >= 0) best = std::max(best, s.fscore[i]);
  }
  std::vector<std::string> names;
  for (const auto& s : strategies) {
    const int i = NearestTau(s, tau);
    if (best >= 0 && s.failure.empty() && i >= 0 && s.fscore[i] == best) names.push_back(s.name);
  }
  return names;
}

std::string WinnerAt(const std::vector<StrategyResult>& strategies, double tau) {
  const std::vector<std::string> best = BestAt(strategies, tau);
  return best.size() == 1 ? best[0] : "";
}

namespace {

Json SummaryJson(const DemoReportInput& input, const DrawnReport& drawn) {
  auto timings = [](const std::vector<StageTiming>& list) {
    Json out = Json::array();
    for (const auto& t : list) out.push_back({{"stage", t.name}, {"seconds", t.seconds}});
    return out;
  };
  auto text_or_null = [](const std::string& s) { return s.empty() ? Json(nullptr) : Json(s); };
  Json j;
  j["schema_version"] = 1;
  j["scene"] = input.scene_name;
  j["command"] = input.command;
  j["machine"] = input.machine;
  j["headline_tau_m"] = input.headline_tau;
  j["winner_at_headline_tau"] = text_or_null(WinnerAt(input.strategies, input.headline_tau));
  j["best_at_headline_tau"] = BestAt(input.strategies, input.headline_tau);
  j["shared_timings"] = timings(input.shared_timings);
  j["scene_mesh"] = input.scene_mesh_path;
  j["coarse_mesh"] = input.coarse_mesh_path;
  Json strategies = Json::array();
  for (size_t k = 0; k < input.strategies.size(); ++k) {
    const StrategyResult& s = input.strategies[k];
    Json e;
    e["name"] = s.name;
    e["color"] = StrategyColor(s.name, k);
    e["status"] = s.failure.empty() ? "ok" : "failed";
    e["failure"] = text_or_null(s.failure);
    e["budget_s"] = s.budget_s;
    e["budget_used_s"] = s.flight_time_s;
    e["budget_used_fraction"] = s.budget_s > 0 ? Json(s.flight_time_s / s.budget_s) : Json(nullptr);
    e["path_length_m"] = s.path_length_m;
    e["photos"] = s.photos;
    e["coverage_m2"] = s.coverage_m2;
    e["coverage_fraction"] = s.coverage_fraction;
    e["predicted_recall"] = s.predicted_recall >= 0 ? Json(s.predicted_recall) : Json(nullptr);
    e["true_clearance_m"] = s.true_clearance_m >= 0 ? Json(s.true_clearance_m) : Json(nullptr);
    e["margin_m"] = s.margin_m;
    e["safe_against_truth"] =
        s.true_clearance_m >= 0 ? Json(s.truth_violations.empty()) : Json(nullptr);
    e["truth_violations"] = s.truth_violations;
    e["checked_against"] = text_or_null(s.checked_against);
    Json metrics = Json::array();
    for (size_t i = 0; i < s.taus.size(); ++i) {
      metrics.push_back({{"tau_m", s.taus[i]},
                         {"precision", s.precision[i]},
                         {"recall", s.recall[i]},
                         {"fscore", s.fscore[i]}});
    }
    e["metrics"] = metrics;
    e["timings"] = timings(s.timings);
    e["total_seconds"] = TotalSeconds(s.timings);
    e["plan"] = text_or_null(s.plan_path);
    e["plan_report"] = text_or_null(s.plan_report_dir);
    e["model"] = text_or_null(s.model_path);
    Json outputs = Json::object();
    for (const auto& [label, path] : s.outputs) outputs[label] = path;
    e["outputs"] = outputs;
    e["error_ply"] = text_or_null(s.error_ply);
    if (s.colmap_poses.photos >= 0) e["colmap_poses"] = FromPhotosAloneJson(s);
    const StrategyPictures pictures =
        k < drawn.pictures.size() ? drawn.pictures[k] : StrategyPictures{};
    e["pictures"] = {{"top", text_or_null(pictures.top)},
                     {"oblique", text_or_null(pictures.oblique)},
                     {"coverage", text_or_null(pictures.coverage)},
                     {"error", text_or_null(pictures.error)}};
    e["picture_notes"] = {{"plan", text_or_null(pictures.plan_note)},
                          {"coverage", text_or_null(pictures.coverage_note)},
                          {"error", text_or_null(pictures.error_note)}};
    strategies.push_back(e);
  }
  j["strategies"] = strategies;
  j["viewer"] = {{"available", drawn.viewer_available},
                 {"note", text_or_null(drawn.viewer_note)},
                 {"scripts", drawn.viewer_scripts}};
  return j;
}

}  // namespace

std::string DemoSummaryJson(const DemoReportInput& input, bool viewer_available) {
  CheckInput(input);
  DrawnReport drawn;
  drawn.viewer_available = viewer_available;
  return SummaryJson(input, drawn).dump(2);
}

std::string DemoMarkdownTable(const DemoReportInput& input) {
  std::ostringstream out;
  out << "| strategy | budget used | photos | coverage f (coarse mesh) | predicted recall | "
         "precision | recall | "
         "F-score at "
      << Fixed(input.headline_tau, 2)
      << " m | total time |\n|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<std::string> best_names = BestAt(input.strategies, input.headline_tau);
  for (const StrategyResult& s : input.strategies) {
    out << "| " << s.name << " | " << Fixed(s.flight_time_s, 0) << " s of " << Fixed(s.budget_s, 0)
        << " s | " << s.photos << " | " << Fixed(s.coverage_m2, 0) << " m² ("
        << Fixed(100 * s.coverage_fraction, 1) << " % of reachable) | "
        << (s.predicted_recall >= 0 ? Fixed(s.predicted_recall, 3) : "—") << " | ";
    const int k = NearestTau(s, input.headline_tau);
    if (!s.failure.empty() || k < 0 || k >= static_cast<int>(s.fscore.size())) {
      out << "— | — | " << (s.failure.empty() ? "not measured" : "failed: " + s.failure) << " | ";
    } else {
      const bool best = std::find(best_names.begin(), best_names.end(), s.name) != best_names.end();
      out << Fixed(s.precision[k], 3) << " | " << Fixed(s.recall[k], 3) << " | "
          << (best ? "**" : "") << Fixed(s.fscore[k], 3) << (best ? "**" : "") << " | ";
    }
    out << Fixed(TotalSeconds(s.timings), 0) << " s |\n";
  }
  out << "\n" << input.machine << "; `" << input.command << "`; shared stages: ";
  for (size_t i = 0; i < input.shared_timings.size(); ++i) {
    out << (i ? ", " : "") << input.shared_timings[i].name << " "
        << Fixed(input.shared_timings[i].seconds, 0) << " s";
  }
  out << ".\n";
  return out.str();
}

namespace {

// The report's pictures and 3D viewer, stage by stage: what each stage could
// not draw is said in its note, never thrown.
class ReportPictures {
 public:
  ReportPictures(const DemoReportInput& input, const fs::path& dir, DemoReportSummary* summary)
      : input_(input),
        strategies_(input.strategies),
        dir_(dir),
        summary_(summary),
        plans_(input.strategies.size()),
        pictures_(input.strategies.size()) {}

  const std::vector<StrategyPictures>& pictures() const { return pictures_; }
  const std::string& viewer_note() const { return viewer_note_; }
  const std::vector<std::string>& viewer_scripts() const { return viewer_scripts_; }

  void Draw() {
    ReadScene();
    ReadPlans();
    Frame();
    DrawTours();
    DrawSurfaces();
    WriteViewer();
  }

 private:
  // The mesh under the tours: the true scene, else the coarse mesh.
  void ReadScene() {
    for (const std::string& path : {input_.scene_mesh_path, input_.coarse_mesh_path}) {
      if (!IsFile(path)) continue;
      try {
        scene_ = scenes::ReadMesh(path);
        break;
      } catch (const BadInputError& e) {
        summary_->notes.push_back(std::string("unreadable mesh: ") + e.what());
      }
    }
    if (!scene_)
      summary_->notes.push_back(
          "no scene mesh: tour pictures and the 3D viewer show the tours alone");
  }

  void ReadPlans() {
    for (size_t k = 0; k < strategies_.size(); ++k) {
      const StrategyResult& s = strategies_[k];
      if (!IsFile(s.plan_path)) {
        pictures_[k].plan_note = "No plan" +
                                 (s.plan_path.empty() ? std::string() : " at " + s.plan_path) +
                                 (s.failure.empty() ? "" : ": " + s.failure);
        continue;
      }
      try {
        plans_[k] = scenes::ReadFlightPlan(s.plan_path);
      } catch (const Error& e) {
        pictures_[k].plan_note = std::string("Unreadable plan: ") + e.what();
      }
    }
  }

  // One frame for every strategy: the scene and every tour. Surfaces
  // (coverage, reconstructions) are framed on the scene alone.
  void Frame() {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    if (scene_) {
      lo = scene_->BoundsMin();
      hi = scene_->BoundsMax();
    }
    for (const auto& plan : plans_) {
      if (!plan) continue;
      for (const auto& p : TourPoints(*plan)) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    }
    framed_ = lo.allFinite() && hi.allFinite();
    views_ = framed_ ? FrameViews(lo, hi, input_.image_width) : Views{};
    frustum_depth_ = framed_ ? 0.04 * (hi - lo).norm() : 1.0;
    surface_views_ =
        scene_ ? FrameViews(scene_->BoundsMin(), scene_->BoundsMax(), input_.image_width) : views_;
  }

  // Each tour over the scene, from above and obliquely.
  void DrawTours() {
    if (!framed_) return;
    std::unique_ptr<scenes::Renderer> renderer;
    cv::Mat top, oblique;
    const int h = input_.image_width * 3 / 4;
    if (scene_) {
      renderer = std::make_unique<scenes::Renderer>(*scene_);
      top = RenderMesh(*renderer, views_.top, input_.threads);
      oblique = RenderMesh(*renderer, views_.oblique, input_.threads);
    } else {
      top = cv::Mat(h, input_.image_width, CV_8UC3, kBackgroundBgr);
      oblique = top.clone();
    }
    for (size_t k = 0; k < strategies_.size(); ++k) {
      if (!plans_[k]) continue;
      const std::string stem = FileStem(strategies_[k].name);
      const std::string color = StrategyColor(strategies_[k].name, k);
      cv::Mat a = top.clone(), b = oblique.clone();
      DrawTour(a, views_.top, *plans_[k], color, frustum_depth_);
      DrawTour(b, views_.oblique, *plans_[k], color, frustum_depth_);
      pictures_[k].top = stem + "_top.png";
      pictures_[k].oblique = stem + "_oblique.png";
      WritePng(a, (dir_ / pictures_[k].top).string());
      WritePng(b, (dir_ / pictures_[k].oblique).string());
    }
  }

  // Coverage heatmaps and error-coloured reconstructions, over a grey
  // rendering of the scene.
  void DrawSurfaces() {
    SurfaceBackdrop backdrop;
    if (framed_) {
      const View& v = surface_views_.oblique;
      if (scene_) {
        scenes::Mesh grey = *scene_;
        grey.vertex_colors.assign(grey.vertices.size(), Eigen::Vector3f(0.82f, 0.82f, 0.82f));
        backdrop.bgr = RenderVertexColors(grey, v, input_.threads, &backdrop.depth);
      } else {
        backdrop.bgr = cv::Mat(v.camera.height, v.camera.width, CV_8UC3, kBackgroundBgr);
        backdrop.depth.assign(size_t(v.camera.width) * v.camera.height,
                              std::numeric_limits<float>::infinity());
      }
    }
    for (size_t k = 0; k < strategies_.size(); ++k) {
      DrawCoverage(strategies_[k], &pictures_[k]);
      DrawErrors(strategies_[k], backdrop, &pictures_[k]);
    }
  }

  void DrawCoverage(const StrategyResult& s, StrategyPictures* pic) const {
    const std::string coverage_ply = s.plan_report_dir.empty()
                                         ? std::string()
                                         : (fs::path(s.plan_report_dir) / "coverage.ply").string();
    if (!IsFile(coverage_ply)) {
      pic->coverage_note =
          "No coverage map: the planner report" +
          (s.plan_report_dir.empty() ? std::string(" was not written") : " has no " + coverage_ply);
    } else if (!framed_) {
      pic->coverage_note = "No coverage map: nothing to frame the view on";
    } else {
      try {
        const scenes::Mesh coverage = scenes::ReadMesh(coverage_ply);
        pic->coverage = FileStem(s.name) + "_coverage.png";
        WritePng(RenderVertexColors(coverage, surface_views_.oblique, input_.threads),
                 (dir_ / pic->coverage).string());
      } catch (const BadInputError& e) {
        pic->coverage_note = std::string("Unreadable coverage map: ") + e.what();
      }
    }
  }

  void DrawErrors(const StrategyResult& s, const SurfaceBackdrop& backdrop,
                  StrategyPictures* pic) const {
    std::string cloud_path = s.error_ply;
    if (!IsFile(cloud_path)) cloud_path = IsFile(s.model_path) ? s.model_path : "";
    if (cloud_path.empty()) {
      pic->error_note =
          "No reconstruction" + (s.failure.empty() ? std::string() : ": " + s.failure);
    } else if (!framed_) {
      pic->error_note = "No picture: nothing to frame the view on";
    } else {
      try {
        scenes::Mesh cloud = scenes::ReadPointCloud(cloud_path);
        if (cloud_path != s.error_ply) {
          cloud.vertex_colors.clear();  // the model's own colours would read as errors
          pic->error_note = "model without error colours";
        }
        pic->error = FileStem(s.name) + "_error.png";
        WritePng(SplatPoints(cloud, surface_views_.oblique, backdrop),
                 (dir_ / pic->error).string());
      } catch (const BadInputError& e) {
        pic->error.clear();
        pic->error_note = std::string("Unreadable reconstruction: ") + e.what();
      }
    }
  }

  // The 3D viewer: data, each strategy's model, and the bundle copied from
  // the build, in the order the page loads them.
  void WriteViewer() {
    const std::string bundle = input_.viewer_bundle_path;
    if (!IsFile(bundle)) {
      viewer_note_ =
          "3D viewer unavailable: the viewer bundle " +
          (bundle.empty() ? std::string("was not built") : "was not found at " + bundle) +
          " (run scripts/install_deps.sh, then rebuild aeroscan).";
      summary_->notes.push_back(viewer_note_);
      return;
    }
    viewer_scripts_ = {"viewer_data.js"};
    std::vector<ViewerTour> tours;
    for (size_t k = 0; k < strategies_.size(); ++k) {
      const StrategyResult& s = strategies_[k];
      if (!plans_[k]) continue;
      ViewerTour tour = TourForViewer(*plans_[k], s.name, StrategyColor(s.name, k), frustum_depth_);
      if (IsFile(s.error_ply)) {
        try {
          ThinErrorPoints(scenes::ReadPointCloud(s.error_ply), input_.viewer_max_points, &tour);
        } catch (const BadInputError& e) {
          summary_->notes.push_back("3D viewer: no error colours for " + s.name + ": " + e.what());
        }
      }
      if (IsFile(s.viewer_model_path)) {
        const std::string script = "viewer_model_" + FileStem(s.name) + ".js";
        const std::string glb = Base64(ReadBytes(s.viewer_model_path));
        WriteFileAtomically((dir_ / script).string(), [&](std::ostream& out) {
          out << "// Written by aeroscan demo: " << s.name
              << "'s textured model (glTF binary, base64) for report_viewer.js.\n"
                 "window.AEROSCAN_VIEWER_MODELS = window.AEROSCAN_VIEWER_MODELS || {};\n"
                 "window.AEROSCAN_VIEWER_MODELS["
              << Json(s.name).dump() << "] = \"" << glb << "\";\n";
        });
        viewer_scripts_.push_back(script);
        tour.model = true;
      }
      tours.push_back(std::move(tour));
    }
    const scenes::Mesh shown =
        scene_ ? Decimate(*scene_, input_.viewer_max_triangles) : scenes::Mesh{};
    if (scene_ && shown.triangles.size() < scene_->triangles.size()) {
      summary_->notes.push_back("3D viewer: scene decimated from " +
                                std::to_string(scene_->triangles.size()) + " to " +
                                std::to_string(shown.triangles.size()) + " triangles");
    }
    WriteViewerData(shown, tours, (dir_ / "viewer_data.js").string());
    const std::string text = ReadBytes(bundle);
    WriteFileAtomically((dir_ / "report_viewer.js").string(),
                        [&](std::ostream& out) { out << text; });
    viewer_scripts_.push_back("report_viewer.js");
    summary_->viewer_available = true;
  }

  const DemoReportInput& input_;
  const std::vector<StrategyResult>& strategies_;
  const fs::path dir_;
  DemoReportSummary* summary_;
  std::optional<scenes::Mesh> scene_;
  std::vector<std::optional<scenes::FlightPlan>> plans_;
  std::vector<StrategyPictures> pictures_;
  bool framed_ = false;
  Views views_, surface_views_;
  double frustum_depth_ = 1.0;
  std::string viewer_note_;
  std::vector<std::string> viewer_scripts_;
};

}  // namespace

DemoReportSummary WriteDemoReport(const DemoReportInput& input, const std::string& report_dir) {
  CheckInput(input);
  MakeDirectories(report_dir);
  const fs::path dir(report_dir);
  DemoReportSummary summary;
  summary.winner = WinnerAt(input.strategies, input.headline_tau);
  ReportPictures pictures(input, dir, &summary);
  pictures.Draw();
  DrawnReport drawn;
  drawn.pictures = pictures.pictures();
  drawn.viewer_available = summary.viewer_available;
  drawn.viewer_note = pictures.viewer_note();
  drawn.viewer_scripts = pictures.viewer_scripts();
  const std::string json = SummaryJson(input, drawn).dump(2);
  WriteFileAtomically((dir / "summary.json").string(),
                      [&](std::ostream& out) { out << json << "\n"; });
  // The page reads the summary through a script: browsers refuse to fetch
  // summary.json itself from a page opened as file://.
  WriteFileAtomically((dir / "report_data.js").string(), [&](std::ostream& out) {
    out << "// Written by aeroscan demo: report/summary.json for report_page.js.\n"
           "window.AEROSCAN_REPORT = "
        << json << ";\n";
  });
  WriteFileAtomically((dir / "report_page.js").string(),
                      [&](std::ostream& out) { out << web::kReportPageJs; });
  WriteFileAtomically((dir / "table.md").string(),
                      [&](std::ostream& out) { out << DemoMarkdownTable(input); });
  summary.index_html = (dir / "index.html").string();
  WriteFileAtomically(summary.index_html, [&](std::ostream& out) { out << web::kReportHtml; });
  for (const StrategyResult& s : input.strategies) {
    if (!s.failure.empty()) summary.notes.push_back(s.name + " failed: " + s.failure);
  }
  return summary;
}

}  // namespace aeroscan::apps
