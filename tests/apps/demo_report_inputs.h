// Small synthetic inputs for the demo report: a ground patch with a block on
// it, an orbit and a grid plan over it, a coverage map and error-coloured
// points, all written to a test folder with the scenes/ API.
#pragma once

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "apps/demo_report.h"
#include "scenes/flight_plan.h"
#include "scenes/mesh_io.h"
#include "scenes/pose.h"

namespace aeroscan::testing {

// A 60 m square of ground in `cells`² quads with a 12 × 8 × 10 m block.
inline scenes::Mesh BlockOnGround(int cells = 20) {
  scenes::Mesh mesh;
  const double half = 30, step = 2 * half / cells;
  for (int j = 0; j <= cells; ++j) {
    for (int i = 0; i <= cells; ++i) {
      mesh.vertices.emplace_back(-half + i * step, -half + j * step, 0);
      mesh.vertex_colors.emplace_back(0.3f + 0.2f * float(i) / cells, 0.5f, 0.25f);
    }
  }
  for (int j = 0; j < cells; ++j) {
    for (int i = 0; i < cells; ++i) {
      const int a = j * (cells + 1) + i, b = a + 1, c = a + cells + 1, d = c + 1;
      mesh.triangles.emplace_back(a, b, d);
      mesh.triangles.emplace_back(a, d, c);
    }
  }
  const int base = int(mesh.vertices.size());
  for (int k = 0; k < 8; ++k) {
    mesh.vertices.emplace_back(k & 1 ? 6 : -6, k & 2 ? 4 : -4, k & 4 ? 10 : 0.01);
    mesh.vertex_colors.emplace_back(0.7f, 0.6f, 0.55f);
  }
  const int faces[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                            {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& f : faces) mesh.triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
  return mesh;
}

inline scenes::FlightPlan TinyPlan(const std::string& strategy) {
  scenes::FlightPlan plan;
  plan.camera = scenes::Camera::FromFov(400, 300, scenes::DegToRad(70));
  plan.budget.max_time_s = 300;
  if (strategy == "grid") {
    for (int row = 0; row < 4; ++row) {
      for (int col = 0; col < 4; ++col) {
        scenes::Waypoint w;
        w.position = Eigen::Vector3d(-24 + 16 * (row % 2 ? 3 - col : col), -24 + 16 * row, 40);
        w.gimbal_pitch_rad = -scenes::kPi / 2;
        w.capture = true;
        plan.waypoints.push_back(w);
      }
    }
  } else {
    const double radius = strategy == "orbit" ? 28 : 20, altitude = strategy == "orbit" ? 25 : 15;
    for (int k = 0; k < 12; ++k) {
      const double a = 2 * scenes::kPi * k / 12;
      scenes::Waypoint w;
      w.position = Eigen::Vector3d(radius * std::sin(a), radius * std::cos(a), altitude + (k % 3));
      w.heading_rad = scenes::WrapTwoPi(a + scenes::kPi);  // facing the block
      w.gimbal_pitch_rad = -std::atan2(altitude - 5, radius);
      w.capture = true;
      plan.waypoints.push_back(w);
    }
  }
  plan.summary.strategy = strategy;
  plan.UpdateSummary();
  return plan;
}

// Points on the mesh's triangles, coloured as evaluate does (blue near, red far).
inline scenes::Mesh ErrorPoints(const scenes::Mesh& mesh, int count, double max_error,
                                unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  scenes::Mesh cloud;
  for (int n = 0; n < count; ++n) {
    const auto& t = mesh.triangles[size_t(u(rng) * (mesh.triangles.size() - 1))];
    double a = u(rng), b = u(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    cloud.vertices.push_back((1 - a - b) * mesh.vertices[t[0]] + a * mesh.vertices[t[1]] +
                             b * mesh.vertices[t[2]]);
    const float e = float(std::min(1.0, u(rng) * u(rng) * 0.3 / max_error));
    cloud.vertex_colors.emplace_back(e, 1 - std::abs(2 * e - 1), 1 - e);
  }
  return cloud;
}

// Writes everything a report needs under `dir` and returns the input that
// names it: three strategies, the last of them (grid) with a failed stage
// when `grid_fails`.
inline apps::DemoReportInput TinyReportInput(const std::filesystem::path& dir,
                                             bool grid_fails = false) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const scenes::Mesh scene = BlockOnGround();
  scenes::WriteMesh(scene, (dir / "scene.ply").string());
  scenes::WriteMesh(scene, (dir / "coarse.ply").string());
  apps::DemoReportInput input;
  input.scene_name = "tiny";
  input.command = "aeroscan demo --scene tiny -o out";
  input.machine = "2 cores, Debian 12";
  input.scene_mesh_path = (dir / "scene.ply").string();
  input.coarse_mesh_path = (dir / "coarse.ply").string();
  input.headline_tau = 0.1;
  input.shared_timings = {{"first flight", 3.5}, {"coarse", 20.25}, {"planning", 4.0}};
  input.image_width = 320;
  const double fscores[3] = {0.82, 0.71, 0.64};
  const char* names[3] = {"optimized", "orbit", "grid"};
  for (int k = 0; k < 3; ++k) {
    const fs::path sdir = dir / names[k];
    fs::create_directories(sdir);
    const scenes::FlightPlan plan = TinyPlan(names[k]);
    apps::StrategyResult s;
    s.name = names[k];
    s.budget_s = 300;
    s.flight_time_s = plan.Duration();
    s.path_length_m = plan.PathLength();
    s.photos = plan.CaptureCount();
    s.coverage_m2 = 1500 - 200 * k;
    s.coverage_fraction = 0.9 - 0.1 * k;
    s.taus = {0.05, 0.1, 0.2};
    for (double scale : {0.8, 1.0, 1.1}) {
      s.precision.push_back(std::min(1.0, fscores[k] * scale + 0.03));
      s.recall.push_back(std::min(1.0, fscores[k] * scale - 0.03));
      s.fscore.push_back(std::min(1.0, fscores[k] * scale));
    }
    s.timings = {{"simulate", 10.0 + k}, {"reconstruct", 60.5}, {"evaluate", 2.25}};
    s.plan_path = (sdir / "plan.json").string();
    scenes::WriteFlightPlan(plan, s.plan_path);
    if (k == 0) {  // only the planner writes a report with coverage.ply
      s.plan_report_dir = (sdir / "plan_report").string();
      scenes::Mesh coverage = scene;
      for (size_t v = 0; v < coverage.vertices.size(); ++v) {
        const float c = float(v % 7) / 6;
        coverage.vertex_colors[v] = Eigen::Vector3f(1 - c, c, 0);
      }
      fs::create_directories(s.plan_report_dir);
      scenes::WriteMesh(coverage, (fs::path(s.plan_report_dir) / "coverage.ply").string());
    }
    if (grid_fails && k == 2) {
      s.taus.clear();
      s.precision.clear();
      s.recall.clear();
      s.fscore.clear();
      s.timings.pop_back();
      s.failure = "reconstruct: COLMAP registered 2 of 16 photos";
    } else {
      s.model_path = (sdir / "mesh.ply").string();
      scenes::WriteMesh(scene, s.model_path);
      s.error_ply = (sdir / "errors.ply").string();
      scenes::WriteMesh(ErrorPoints(scene, 20000, 0.2, 7 + k), s.error_ply);
    }
    input.strategies.push_back(s);
  }
  return input;
}

}  // namespace aeroscan::testing
