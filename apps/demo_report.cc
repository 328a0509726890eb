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
#include "base/atomic_file.h"
#include "base/error.h"
#include "drone_io/xml_tree.h"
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

// Text and attribute values: the same escaping as XML.
std::string Html(const std::string& text) { return drone_io::xml::Escape(text); }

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
};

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
      out << '}';
    }
    out << "]\n};\n";
  });
}

ViewerTour TourForViewer(const scenes::FlightPlan& plan, const std::string& name,
                         const std::string& color, double frustum_depth) {
  ViewerTour tour{name, color, {}, {}};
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

// ------------------------------------------------------------------ html --

struct StrategyPictures {
  std::string top, oblique, coverage, error;         // file names in the report; "" when absent
  std::string coverage_note, error_note, plan_note;  // why one is absent
};

std::string Picture(const std::string& file, const std::string& alt, const std::string& note) {
  if (file.empty()) return "<div class=\"missing\">" + Html(note) + "</div>";
  return "<a href=\"" + Html(file) + "\"><img src=\"" + Html(file) + "\" alt=\"" + Html(alt) +
         "\"></a>";
}

std::string TimingRows(const std::vector<StageTiming>& timings) {
  std::string rows;
  for (const auto& t : timings)
    rows +=
        "<tr><td>" + Html(t.name) + "</td><td class=\"num\">" + Fixed(t.seconds, 1) + "</td></tr>";
  rows += "<tr class=\"total\"><td>total</td><td class=\"num\">" + Fixed(TotalSeconds(timings), 1) +
          "</td></tr>";
  return rows;
}

const char* kStyle = R"(
body{font:15px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0 auto;max-width:1400px;padding:0 24px 48px;color:#1d2733;background:#fff}
h1{font-size:26px;margin:24px 0 4px}h2{font-size:20px;margin:32px 0 8px;border-bottom:1px solid #dde2e8;padding-bottom:4px}h3{margin:16px 0 6px;font-size:17px}
.meta{color:#4d5b6a}.meta code{background:#f1f3f5;padding:1px 4px;border-radius:3px}
.headline{font-size:17px;background:#eef6ee;border-left:4px solid #2ca02c;padding:8px 12px;margin:12px 0}
table{border-collapse:collapse;margin:6px 0 12px}th,td{padding:3px 10px;border-bottom:1px solid #e6e9ed;text-align:left}
td.num,th.num{text-align:right;font-variant-numeric:tabular-nums}tr.total td{font-weight:600}
td.best{font-weight:700;background:#eef6ee}
.failed{color:#b3261e;font-weight:600}.missing{display:flex;align-items:center;justify-content:center;min-height:120px;background:#f4f6f8;color:#6b7785;border:1px dashed #c5ccd4;padding:12px;text-align:center}
.grid{display:grid;gap:12px}.grid img{width:100%;border:1px solid #dde2e8;display:block}
.grid .label{font-weight:600;margin-bottom:4px}
.cards{display:grid;gap:16px;grid-template-columns:repeat(auto-fit,minmax(320px,1fr))}
.card{border:1px solid #dde2e8;border-radius:6px;padding:8px 14px}
.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;margin:0 2px 0 6px;vertical-align:middle}
#viewer{width:100%;height:600px;border:1px solid #dde2e8;background:#f4f6f8}
#viewer-toggles{margin:6px 0}#viewer-toggles label{margin-right:14px}#viewer-toggles button{margin-right:12px}#viewer-status{color:#4d5b6a;margin:6px 0}
.legend{display:inline-block;width:240px;height:12px;vertical-align:middle;background:linear-gradient(90deg,#00f,#0ff,#0f0,#ff0,#f00);border:1px solid #aaa}
#page-errors{color:#b3261e;white-space:pre-wrap}
)";

// Records every script error, failed resource load and console.error into
// the page (body[data-errors] and #page-errors), so a headless browser's DOM
// says whether the page ran cleanly.
const char* kErrorCapture = R"(<script>
(function(){
  var errors=[];
  function note(text){
    errors.push(text);
    document.documentElement.setAttribute('data-errors', String(errors.length));
    var box=document.getElementById('page-errors');
    if(box){box.textContent=errors.join('\n');}
  }
  window.addEventListener('error',function(e){
    var t=e.target;
    if(t&&t!==window&&(t.src||t.href)){note('failed to load '+(t.src||t.href));}
    else{note('error: '+(e.message||'unknown')+(e.filename?' at '+e.filename+':'+e.lineno:''));}
  },true);
  window.addEventListener('unhandledrejection',function(e){note('unhandled rejection: '+e.reason);});
  var original=console.error;
  console.error=function(){note('console.error: '+Array.prototype.join.call(arguments,' '));return original.apply(console,arguments);};
  document.documentElement.setAttribute('data-errors','0');
  document.addEventListener('DOMContentLoaded',function(){
    var box=document.getElementById('page-errors');
    if(box){box.textContent=errors.join('\n');}
  });
})();
</script>)";

void PageHead(const DemoReportInput& input, std::ostream& h) {
  h << "<!DOCTYPE html>\n<html lang=\"en\" data-errors=\"0\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">\n"
    << "<title>aeroscan demo report: " << Html(input.scene_name) << "</title>\n"
    << kErrorCapture << "\n<style>" << kStyle << "</style>\n</head>\n<body>\n";
  h << "<h1>aeroscan demo: " << Html(input.scene_name) << "</h1>\n";
  h << "<p class=\"meta\">Command: <code>" << Html(input.command)
    << "</code><br>Machine: " << Html(input.machine) << "</p>\n";
  h << "<p>The planned flight (<b>optimized</b>) against the baselines at the same flight budget: "
       "each was flown in simulation, reconstructed and evaluated against the true scene.</p>\n";
}

// Who has the best F-score at the headline τ, and every strategy's.
void Headline(const DemoReportInput& input, std::ostream& h) {
  const auto& strategies = input.strategies;
  h << "<div class=\"headline\" id=\"headline\">";
  const std::vector<std::string> best = BestAt(strategies, input.headline_tau);
  const std::string at = "At τ = " + Fixed(input.headline_tau, 2) + " m, ";
  if (best.empty()) {
    h << at << "no strategy has a score.";
  } else {
    if (best.size() == 1) {
      h << at << "<b>" << Html(best[0]) << "</b> has the best F-score:";
    } else {
      h << at;
      for (size_t i = 0; i < best.size(); ++i) {
        h << (i ? (i + 1 == best.size() ? " and " : ", ") : "") << "<b>" << Html(best[i]) << "</b>";
      }
      h << " tie for the best F-score:";
    }
    for (const auto& s : strategies) {
      const int i = NearestTau(s, input.headline_tau);
      h << " " << Html(s.name) << " ";
      if (!s.failure.empty()) {
        h << "<span class=\"failed\">failed</span>";
      } else if (i < 0) {
        h << "no score";
      } else {
        h << Fixed(s.fscore[i], 3);
      }
      h << (&s == &strategies.back() ? "." : ",");
    }
  }
  h << "</div>\n";
}

// A row of the comparison table: a label, then cell(s) per strategy.
template <typename Cell>
void ComparisonRow(const std::vector<StrategyResult>& strategies, const std::string& label,
                   Cell cell, std::ostream& h) {
  h << "<tr><td>" << label << "</td>";
  for (const auto& s : strategies) h << cell(s);
  h << "</tr>\n";
}

std::string NumberCell(const std::string& v) { return "<td class=\"num\">" + v + "</td>"; }

// Precision, recall and F-score at every τ; the best F at each is marked.
void ScoreRows(const std::vector<StrategyResult>& strategies, std::ostream& h) {
  std::set<double> all_taus;
  for (const auto& s : strategies) all_taus.insert(s.taus.begin(), s.taus.end());
  for (double tau : all_taus) {
    for (const char* metric : {"precision", "recall", "F-score"}) {
      double best = -1;
      for (const auto& s : strategies) {
        for (size_t i = 0; i < s.taus.size(); ++i) {
          if (s.failure.empty() && s.taus[i] == tau) best = std::max(best, s.fscore[i]);
        }
      }
      ComparisonRow(
          strategies, std::string(metric) + " @ τ = " + Fixed(tau, 2) + " m",
          [&](const StrategyResult& s) {
            for (size_t i = 0; i < s.taus.size(); ++i) {
              if (s.taus[i] != tau) continue;
              const double v = metric[0] == 'p'   ? s.precision[i]
                               : metric[0] == 'r' ? s.recall[i]
                                                  : s.fscore[i];
              const bool mark = metric[0] == 'F' && s.failure.empty() && v == best;
              return std::string(mark ? "<td class=\"num best\">" : "<td class=\"num\">") +
                     Fixed(v, 3) + "</td>";
            }
            return NumberCell("–");
          },
          h);
    }
  }
}

// demo --colmap-poses: registration and F-score at every τ from the photos
// alone, where any strategy has them.
void FromPhotosAloneRows(const std::vector<StrategyResult>& strategies, std::ostream& h) {
  const bool any = std::any_of(strategies.begin(), strategies.end(),
                               [](const StrategyResult& s) { return s.colmap_poses.photos >= 0; });
  if (!any) return;
  ComparisonRow(
      strategies, "<b>from photos alone (COLMAP poses, EXIF GPS):</b> registered",
      [&](const StrategyResult& s) {
        const auto& c = s.colmap_poses;
        if (c.photos < 0) return NumberCell("—");
        std::string v = std::to_string(c.registered) + " of " + std::to_string(c.photos);
        if (c.gps_rms_m >= 0) v += ", " + Fixed(c.gps_rms_m, 3) + " m RMS to GPS";
        if (!c.failure.empty())
          return "<td class=\"num failed\">" + v + ": " + Html(c.failure) + "</td>";
        return NumberCell(v);
      },
      h);
  std::set<double> all_taus;
  for (const auto& s : strategies) all_taus.insert(s.taus.begin(), s.taus.end());
  for (double tau : all_taus) {
    ComparisonRow(
        strategies, "F-score @ τ = " + Fixed(tau, 2) + " m, COLMAP poses",
        [&](const StrategyResult& s) {
          const auto& c = s.colmap_poses;
          for (size_t i = 0; i < s.taus.size() && i < c.fscore.size(); ++i)
            if (s.taus[i] == tau) return NumberCell(Fixed(c.fscore[i], 3));
          return NumberCell("–");
        },
        h);
  }
}

// Every stage any strategy timed, in first-seen order, and the totals.
void StageRows(const std::vector<StrategyResult>& strategies, std::ostream& h) {
  std::vector<std::string> stage_names;
  for (const auto& s : strategies) {
    for (const auto& t : s.timings) {
      if (std::find(stage_names.begin(), stage_names.end(), t.name) == stage_names.end())
        stage_names.push_back(t.name);
    }
  }
  for (const auto& stage : stage_names) {
    ComparisonRow(
        strategies, Html(stage) + " (s)",
        [&](const StrategyResult& s) {
          for (const auto& t : s.timings) {
            if (t.name == stage) return NumberCell(Fixed(t.seconds, 1));
          }
          return NumberCell("–");
        },
        h);
  }
  ComparisonRow(
      strategies, "<b>stages total (s)</b>",
      [&](const StrategyResult& s) { return NumberCell(Fixed(TotalSeconds(s.timings), 1)); }, h);
}

// The strategies side by side: a column per strategy.
void ComparisonTable(const std::vector<StrategyResult>& strategies, std::ostream& h) {
  h << "<h2>Strategies side by side</h2>\n<table id=\"comparison\">\n<tr><th></th>";
  for (size_t k = 0; k < strategies.size(); ++k) {
    h << "<th class=\"num\"><span class=\"swatch\" style=\"background:"
      << StrategyColor(strategies[k].name, k) << "\"></span>" << Html(strategies[k].name)
      << "</th>";
  }
  h << "</tr>\n";
  auto row = [&](const std::string& label, auto cell) {
    ComparisonRow(strategies, label, cell, h);
  };
  auto num = NumberCell;
  row("status", [&](const StrategyResult& s) {
    return s.failure.empty() ? num("ok") : "<td class=\"num failed\">failed</td>";
  });
  row("clearance from the true scene (m)", [&](const StrategyResult& s) {
    if (s.true_clearance_m < 0) return num("—");
    const std::string v = Fixed(s.true_clearance_m, 2) + " of " + Fixed(s.margin_m, 1);
    if (s.truth_violations.empty())
      return num(v + (s.true_clearance_m >= s.margin_m ? " (≥ margin)" : ""));
    return "<td class=\"num failed\">" + v + ": UNSAFE, " +
           std::to_string(s.truth_violations.size()) + " violation(s)</td>";
  });
  row("planned against", [&](const StrategyResult& s) {
    return num(s.checked_against.empty() ? "—" : Html(s.checked_against));
  });
  row("flight budget (s)", [&](const StrategyResult& s) { return num(Fixed(s.budget_s, 0)); });
  row("budget used (s)", [&](const StrategyResult& s) {
    std::string v = Fixed(s.flight_time_s, 0);
    if (s.budget_s > 0) v += " (" + Fixed(100 * s.flight_time_s / s.budget_s, 0) + " %)";
    return num(v);
  });
  row("path length (m)", [&](const StrategyResult& s) { return num(Fixed(s.path_length_m, 0)); });
  row("photos", [&](const StrategyResult& s) { return num(std::to_string(s.photos)); });
  row("coverage f (m²)", [&](const StrategyResult& s) { return num(Fixed(s.coverage_m2, 1)); });
  row("coverage, share of reachable",
      [&](const StrategyResult& s) { return num(Fixed(100 * s.coverage_fraction, 1) + " %"); });
  row("predicted recall (coarse mesh)", [&](const StrategyResult& s) {
    return num(s.predicted_recall >= 0 ? Fixed(s.predicted_recall, 3) : "—");
  });
  ScoreRows(strategies, h);
  FromPhotosAloneRows(strategies, h);
  StageRows(strategies, h);
  h << "</table>\n";
}

// Pictures: a row per kind, a column per strategy.
void PictureRows(const std::vector<StrategyResult>& strategies,
                 const std::vector<StrategyPictures>& pictures, double largest_tau,
                 std::ostream& h) {
  const std::string columns =
      "grid-template-columns:repeat(" + std::to_string(strategies.size()) + ",1fr)";
  auto picture_row = [&](const std::string& title, const std::string& caption,
                         std::string StrategyPictures::*file, std::string StrategyPictures::*note,
                         const std::string& id) {
    h << "<h3>" << title << "</h3>\n";
    if (!caption.empty()) h << "<p class=\"meta\">" << caption << "</p>\n";
    h << "<div class=\"grid\" id=\"" << id << "\" style=\"" << columns << "\">\n";
    for (size_t k = 0; k < strategies.size(); ++k) {
      h << "<div><div class=\"label\">" << Html(strategies[k].name) << "</div>"
        << Picture(pictures[k].*file, strategies[k].name + " " + title, pictures[k].*note)
        << "</div>\n";
    }
    h << "</div>\n";
  };
  h << "<h2>Pictures</h2>\n";
  picture_row("Tour from above",
              "Path from home (blue dot) and back, with a frustum per photo; the same view for "
              "every strategy.",
              &StrategyPictures::top, &StrategyPictures::plan_note, "pictures-top");
  picture_row("Tour, oblique", "", &StrategyPictures::oblique, &StrategyPictures::plan_note,
              "pictures-oblique");
  picture_row("Coverage on the coarse mesh",
              "The planner's coverage.ply: red where no viewing direction is covered, through "
              "yellow, to green where half of them or more are.",
              &StrategyPictures::coverage, &StrategyPictures::coverage_note, "pictures-coverage");
  const std::string error_caption =
      "Distance of each reconstructed point to the true surface (grey: true surface with no point "
      "on it): <span class=\"legend\"></span> 0 to " +
      Fixed(largest_tau, 2) + " m and beyond; the same view for every strategy.";
  picture_row("Reconstruction coloured by error", error_caption, &StrategyPictures::error,
              &StrategyPictures::error_note, "pictures-error");
}

// Per strategy: its own tables.
void StrategyCard(const StrategyResult& s, size_t k, std::ostream& h) {
  h << "<div class=\"card\" id=\"strategy-" << Html(FileStem(s.name))
    << "\"><h3><span class=\"swatch\" style=\"background:" << StrategyColor(s.name, k)
    << "\"></span>" << Html(s.name) << "</h3>\n";
  if (!s.failure.empty()) h << "<p class=\"failed\">Failed: " << Html(s.failure) << "</p>\n";
  for (const std::string& v : s.truth_violations)
    h << "<p class=\"failed\">Unsafe against the true scene: " << Html(v) << "</p>\n";
  h << "<table><tr><td>budget used</td><td class=\"num\">" << Fixed(s.flight_time_s, 0) << " of "
    << Fixed(s.budget_s, 0) << " s</td></tr><tr><td>photos</td><td class=\"num\">" << s.photos
    << "</td></tr><tr><td>path length</td><td class=\"num\">" << Fixed(s.path_length_m, 0)
    << " m</td></tr><tr><td>coverage f</td><td class=\"num\">" << Fixed(s.coverage_m2, 1) << " m² ("
    << Fixed(100 * s.coverage_fraction, 1) << " % of reachable)</td></tr></table>\n";
  if (!s.taus.empty()) {
    h << "<table><tr><th class=\"num\">τ (m)</th><th class=\"num\">precision</th><th "
         "class=\"num\">recall</th><th class=\"num\">F-score</th></tr>";
    for (size_t i = 0; i < s.taus.size(); ++i) {
      h << "<tr><td class=\"num\">" << Fixed(s.taus[i], 2) << "</td><td class=\"num\">"
        << Fixed(s.precision[i], 3) << "</td><td class=\"num\">" << Fixed(s.recall[i], 3)
        << "</td><td class=\"num\">" << Fixed(s.fscore[i], 3) << "</td></tr>";
    }
    h << "</table>\n";
  } else {
    h << "<p class=\"missing\">No evaluation.</p>\n";
  }
  if (!s.timings.empty()) {
    h << "<table><tr><th>stage</th><th class=\"num\">seconds</th></tr>" << TimingRows(s.timings)
      << "</table>\n";
  }
  if (!s.outputs.empty()) {
    h << "<p class=\"outputs\">Open in your own tools:";
    for (const auto& [label, path] : s.outputs)
      h << " <a href=\"../" << Html(path) << "\">" << Html(label) << "</a>";
    h << "</p>\n";
  }
  h << "</div>\n";
}

// The 3D viewer, or one line saying why there is none; the page's end.
void ViewerAndEnd(bool viewer_available, const std::string& viewer_note, std::ostream& h) {
  h << "<h2>3D viewer</h2>\n";
  if (viewer_available) {
    h << "<div id=\"viewer-toggles\"><button id=\"viewer-reset\" type=\"button\">Reset "
         "view</button> "
         "Tours and frustums:</div>\n<div id=\"viewer\"></div>\n"
      << "<p id=\"viewer-status\" data-state=\"loading\">3D viewer loading…</p>\n";
  } else {
    h << "<p id=\"viewer-status\" data-state=\"unavailable\">" << Html(viewer_note) << "</p>\n";
  }
  h << "<pre id=\"page-errors\"></pre>\n";
  h << "<p class=\"meta\">Figures for programs: <a href=\"summary.json\">summary.json</a>.</p>\n";
  if (viewer_available) {
    h << "<script src=\"viewer_data.js\"></script>\n<script src=\"report_viewer.js\"></script>\n";
  }
  h << "</body>\n</html>\n";
}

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

std::string HtmlPage(const DemoReportInput& input, const std::vector<StrategyPictures>& pictures,
                     bool viewer_available, const std::string& viewer_note, double largest_tau) {
  std::ostringstream h;
  PageHead(input, h);
  Headline(input, h);
  ComparisonTable(input.strategies, h);
  if (!input.shared_timings.empty()) {
    h << "<h3>Shared stages</h3>\n<table id=\"shared-timings\"><tr><th>stage</th><th "
         "class=\"num\">seconds</th></tr>"
      << TimingRows(input.shared_timings) << "</table>\n";
  }
  PictureRows(input.strategies, pictures, largest_tau, h);
  h << "<h2>Per strategy</h2>\n<div class=\"cards\">\n";
  for (size_t k = 0; k < input.strategies.size(); ++k) StrategyCard(input.strategies[k], k, h);
  h << "</div>\n";
  ViewerAndEnd(viewer_available, viewer_note, h);
  return h.str();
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

std::string DemoSummaryJson(const DemoReportInput& input, bool viewer_available) {
  CheckInput(input);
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
  for (const auto& s : input.strategies) {
    Json e;
    e["name"] = s.name;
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
    strategies.push_back(e);
  }
  j["strategies"] = strategies;
  j["viewer"] = {{"available", viewer_available}};
  return j.dump(2);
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

  // The 3D viewer: data, and the bundle copied from the build.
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
    std::vector<ViewerTour> tours;
    for (size_t k = 0; k < strategies_.size(); ++k) {
      if (plans_[k])
        tours.push_back(TourForViewer(*plans_[k], strategies_[k].name,
                                      StrategyColor(strategies_[k].name, k), frustum_depth_));
    }
    const scenes::Mesh shown =
        scene_ ? Decimate(*scene_, input_.viewer_max_triangles) : scenes::Mesh{};
    if (scene_ && shown.triangles.size() < scene_->triangles.size()) {
      summary_->notes.push_back("3D viewer: scene decimated from " +
                                std::to_string(scene_->triangles.size()) + " to " +
                                std::to_string(shown.triangles.size()) + " triangles");
    }
    WriteViewerData(shown, tours, (dir_ / "viewer_data.js").string());
    std::ifstream in(bundle, std::ios::binary);
    std::stringstream content;
    content << in.rdbuf();
    if (!in) throw IoError("cannot read the viewer bundle " + bundle);
    const std::string text = content.str();
    WriteFileAtomically((dir_ / "report_viewer.js").string(),
                        [&](std::ostream& out) { out << text; });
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
  const std::string json = DemoSummaryJson(input, summary.viewer_available);
  WriteFileAtomically((dir / "summary.json").string(),
                      [&](std::ostream& out) { out << json << "\n"; });
  WriteFileAtomically((dir / "table.md").string(),
                      [&](std::ostream& out) { out << DemoMarkdownTable(input); });
  double largest_tau = 0;
  for (const auto& s : input.strategies) {
    if (!s.taus.empty()) largest_tau = std::max(largest_tau, s.taus.back());
  }
  summary.index_html = (dir / "index.html").string();
  const std::string page = HtmlPage(input, pictures.pictures(), summary.viewer_available,
                                    pictures.viewer_note(), largest_tau);
  WriteFileAtomically(summary.index_html, [&](std::ostream& out) { out << page; });
  for (const StrategyResult& s : input.strategies) {
    if (!s.failure.empty()) summary.notes.push_back(s.name + " failed: " + s.failure);
  }
  return summary;
}

}  // namespace aeroscan::apps
