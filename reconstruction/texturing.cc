#include "reconstruction/texturing.h"

#include <fmt/format.h>
#include <omp.h>

#include <Eigen/Sparse>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <numeric>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <unordered_map>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "reconstruction/meshing.h"
#include "scenes/ray_caster.h"

namespace aeroscan::reconstruction {
namespace fs = std::filesystem;

void TexturingOptions::Check() const {
  const OptionCheck check("TexturingOptions");
  check.Require(max_atlas_size >= 256 && max_atlas_size <= 16384, "max_atlas_size", max_atlas_size,
                "must be in [256, 16384]");
  check.Require(padding_px >= 1 && padding_px <= 16, "padding_px", padding_px,
                "must be in [1, 16]");
  check.Require(max_incidence_deg > 0 && max_incidence_deg < 90, "max_incidence_deg",
                max_incidence_deg, "must be in (0, 90)");
  check.Require(smoothness >= 0 && std::isfinite(smoothness), "smoothness", smoothness,
                "must be >= 0");
  check.Require(smoothing_iterations >= 0 && smoothing_iterations <= 100, "smoothing_iterations",
                smoothing_iterations, "must be in [0, 100]");
}

namespace {

constexpr int kNoView = -1;

// Faces sharing an edge, per face.
std::vector<std::vector<int>> FaceNeighbours(const scenes::Mesh& mesh) {
  std::unordered_map<std::uint64_t, int> first;
  std::vector<std::vector<int>> out(mesh.triangles.size());
  for (int f = 0; f < static_cast<int>(mesh.triangles.size()); ++f)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = mesh.triangles[f][e], b = mesh.triangles[f][(e + 1) % 3];
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      const auto [it, inserted] = first.emplace(key, f);
      if (!inserted) {
        out[f].push_back(it->second);
        out[it->second].push_back(f);
      }
    }
  return out;
}

// Projected area of each face in each view where it is seen, front-facing,
// inside the image, within the incidence limit and unoccluded.
std::vector<std::vector<std::pair<int, float>>> DataTerms(const scenes::Mesh& mesh,
                                                          const std::vector<TextureView>& views,
                                                          const TexturingOptions& o) {
  const scenes::RayCaster caster(mesh);
  const size_t nf = mesh.triangles.size();
  std::vector<std::vector<std::pair<int, float>>> terms(nf);
  const double cos_max = std::cos(o.max_incidence_deg * M_PI / 180);
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (long f = 0; f < static_cast<long>(nf); ++f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const Eigen::Vector3d n = (b - a).cross(c - a);
    if (n.norm() <= 0) continue;
    const Eigen::Vector3d centre = (a + b + c) / 3, unit = n.normalized();
    for (int v = 0; v < static_cast<int>(views.size()); ++v) {
      const TextureView& view = views[v];
      const Eigen::Vector3d eye = view.pose.Center();
      const Eigen::Vector3d to_eye = eye - centre;
      const double dist = to_eye.norm();
      // Either side: meshing does not orient every face consistently, and
      // the ray below proves which side the photo sees.
      if (std::abs(unit.dot(to_eye)) < cos_max * dist) continue;  // too oblique
      Eigen::Vector2d px[3];
      bool inside = true;
      const Eigen::Vector3d* corners[3] = {&a, &b, &c};
      for (int k = 0; k < 3 && inside; ++k) {
        const Eigen::Vector3d pc = view.pose.ToCamera(*corners[k]);
        if (pc.z() <= 1e-6) {
          inside = false;
          break;
        }
        px[k] = view.camera.Project(pc);
        inside = px[k].x() >= 1 && px[k].y() >= 1 && px[k].x() <= view.camera.width - 1 &&
                 px[k].y() <= view.camera.height - 1;
      }
      if (!inside) continue;
      const double area = 0.5 * std::abs((px[1] - px[0]).x() * (px[2] - px[0]).y() -
                                         (px[1] - px[0]).y() * (px[2] - px[0]).x());
      if (area <= 0) continue;
      scenes::Ray ray;
      ray.origin = eye.cast<float>();
      ray.direction = (centre - eye).cast<float>();
      ray.t_far = 1.01f;
      const scenes::Hit hit = caster.Intersect(ray);
      if (!hit.hit() || (hit.triangle != f && hit.t < 0.999f)) continue;  // occluded
      terms[f].emplace_back(v, static_cast<float>(area));
    }
  }
  return terms;
}

// Texture coordinates interpolate linearly over a face while the photo maps
// it in perspective, so a large face (a CAD facade) would be textured off
// by many pixels. Faces are bisected on their longest edge until every edge
// is at most `max_edge_m`; an edge a neighbour split is split on this side
// too, so the surface stays without T-junctions.
scenes::Mesh SplitLongEdges(const scenes::Mesh& mesh, double max_edge_m) {
  scenes::Mesh out;
  out.vertices = mesh.vertices;
  std::vector<Eigen::Vector3i> tris = mesh.triangles;
  std::unordered_map<std::uint64_t, int> midpoint;
  auto key = [](int a, int b) {
    return (std::uint64_t(std::min(a, b)) << 32) | std::uint32_t(std::max(a, b));
  };
  const double limit2 = max_edge_m * max_edge_m;
  for (int pass = 0; pass < 64; ++pass) {
    std::vector<Eigen::Vector3i> next;
    next.reserve(tris.size());
    bool changed = false;
    for (const Eigen::Vector3i& t : tris) {
      int split = -1;
      double longest = limit2;
      for (int e = 0; e < 3; ++e) {
        const int a = t[e], b = t[(e + 1) % 3];
        if (midpoint.count(key(a, b))) {
          split = e;
          break;
        }
        const double l2 = (out.vertices[a] - out.vertices[b]).squaredNorm();
        if (l2 > longest) {
          longest = l2;
          split = e;
        }
      }
      if (split < 0) {
        next.push_back(t);
        continue;
      }
      const int a = t[split], b = t[(split + 1) % 3], c = t[(split + 2) % 3];
      auto [it, inserted] = midpoint.emplace(key(a, b), static_cast<int>(out.vertices.size()));
      if (inserted) out.vertices.push_back(0.5 * (out.vertices[a] + out.vertices[b]));
      next.emplace_back(a, it->second, c);
      next.emplace_back(it->second, b, c);
      changed = true;
    }
    tris.swap(next);
    if (!changed) break;
  }
  out.triangles = std::move(tris);
  return out;
}

// The edge length at which a face spans about 32 pixels of a typical photo:
// 32 x the median over the views of (distance to the mesh's centre / fx).
double LongestEdgeFor(const scenes::Mesh& mesh, const std::vector<TextureView>& views) {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& v : mesh.vertices) centre += v;
  centre /= std::max<size_t>(1, mesh.vertices.size());
  std::vector<double> gsd;
  for (const TextureView& v : views) gsd.push_back((v.pose.Center() - centre).norm() / v.camera.fx);
  if (gsd.empty()) return 1e30;
  std::nth_element(gsd.begin(), gsd.begin() + gsd.size() / 2, gsd.end());
  return 32 * gsd[gsd.size() / 2];
}

// Iterated conditional modes on the Potts energy, from each face's best view.
std::vector<int> SelectViews(const std::vector<std::vector<std::pair<int, float>>>& terms,
                             const std::vector<std::vector<int>>& neighbours,
                             const TexturingOptions& o, long* relabelled) {
  const size_t nf = terms.size();
  std::vector<int> label(nf, kNoView);
  std::vector<float> best(nf, 0);
  for (size_t f = 0; f < nf; ++f)
    for (const auto& [v, area] : terms[f])
      if (area > best[f]) {
        best[f] = area;
        label[f] = v;
      }
  const std::vector<int> initial = label;
  for (int it = 0; it < o.smoothing_iterations; ++it) {
    long changed = 0;
    for (size_t f = 0; f < nf; ++f) {
      if (terms[f].empty()) continue;
      double best_cost = 1e300;
      int best_label = label[f];
      for (const auto& [v, area] : terms[f]) {
        double cost = 1.0 - area / best[f];
        for (int g : neighbours[f]) cost += o.smoothness * (label[g] != v);
        if (cost < best_cost - 1e-12) {
          best_cost = cost;
          best_label = v;
        }
      }
      if (best_label != label[f]) {
        label[f] = best_label;
        ++changed;
      }
    }
    if (changed == 0) break;
  }
  *relabelled = 0;
  for (size_t f = 0; f < nf; ++f) *relabelled += label[f] != initial[f];
  return label;
}

struct Chart {
  int view = kNoView;
  std::vector<int> faces;
  cv::Rect source;           // in the photo (or the grey patch)
  int page = 0;              // where it lands
  cv::Point2i target{0, 0};  // top-left in the page
  Eigen::Vector3d gain = Eigen::Vector3d::Ones();
};

std::vector<Chart> MakeCharts(const std::vector<int>& label,
                              const std::vector<std::vector<int>>& neighbours,
                              std::vector<int>* face_chart) {
  std::vector<Chart> charts;
  face_chart->assign(label.size(), -1);
  for (size_t f0 = 0; f0 < label.size(); ++f0) {
    if ((*face_chart)[f0] >= 0) continue;
    Chart chart;
    chart.view = label[f0];
    std::vector<int> stack = {static_cast<int>(f0)};
    (*face_chart)[f0] = static_cast<int>(charts.size());
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      chart.faces.push_back(f);
      for (int g : neighbours[f])
        if ((*face_chart)[g] < 0 && label[g] == chart.view) {
          (*face_chart)[g] = static_cast<int>(charts.size());
          stack.push_back(g);
        }
    }
    charts.push_back(std::move(chart));
  }
  return charts;
}

// Shelf packing, tallest first, into pages of at most `size` per side.
std::vector<cv::Size> PackCharts(std::vector<Chart>& charts, int size) {
  std::vector<int> order(charts.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return charts[a].source.height > charts[b].source.height; });
  long area = 0;
  int widest = 1;
  for (const Chart& c : charts) {
    area += static_cast<long>(c.source.width) * c.source.height;
    widest = std::max({widest, c.source.width, c.source.height});
  }
  if (widest > size)
    throw BadInputError(fmt::format(
        "texturing: a chart of {} pixels does not fit an atlas page of {}: raise max_atlas_size",
        widest, size));
  // A square page about 1.2 times the charts' area, up to the limit.
  int width = 256;
  while (width < size && (static_cast<long>(width) * width < area * 6 / 5 || width < widest))
    width *= 2;
  width = std::min(width, size);
  std::vector<cv::Size> pages = {cv::Size(width, 0)};
  int x = 0, y = 0, shelf = 0;
  for (int i : order) {
    Chart& c = charts[i];
    if (x + c.source.width > width) {
      x = 0;
      y += shelf;
      shelf = 0;
    }
    if (y + c.source.height > size) {
      pages.emplace_back(width, 0);
      x = y = shelf = 0;
    }
    c.page = static_cast<int>(pages.size()) - 1;
    c.target = cv::Point2i(x, y);
    x += c.source.width;
    shelf = std::max(shelf, c.source.height);
    pages.back().height = std::max(pages.back().height, y + c.source.height);
  }
  return pages;
}

Eigen::Vector3d SampleBgr(const cv::Mat& image, const Eigen::Vector2d& pixel) {
  // COLMAP pixels: the centre of pixel (i, j) is (i + 0.5, j + 0.5).
  const double x = std::clamp(pixel.x() - 0.5, 0.0, image.cols - 1.001);
  const double y = std::clamp(pixel.y() - 0.5, 0.0, image.rows - 1.001);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  Eigen::Vector3d out = Eigen::Vector3d::Zero();
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const cv::Vec3b p =
          image.at<cv::Vec3b>(std::min(y0 + dy, image.rows - 1), std::min(x0 + dx, image.cols - 1));
      const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy);
      out += w * Eigen::Vector3d(p[0], p[1], p[2]);
    }
  return out;
}

cv::Mat ReadPhoto(const TextureView& view) {
  cv::Mat image = cv::imread(view.image_path, cv::IMREAD_COLOR);
  if (image.empty())
    throw BadInputError(view.image_path + ": cannot read the photo to texture from");
  if (image.cols != view.camera.width || image.rows != view.camera.height)
    throw BadInputError(fmt::format("{}: {} x {} pixels, the camera has {} x {}", view.image_path,
                                    image.cols, image.rows, view.camera.width, view.camera.height));
  return image;
}

// One gain per chart and channel: at each vertex two charts share, their
// colours (sampled in their photos) should agree; a weak prior keeps the
// gains near 1.
void LevelSeams(const scenes::Mesh& mesh, const std::vector<TextureView>& views,
                const std::vector<int>& face_chart, std::vector<Chart>& charts,
                const std::vector<cv::Mat>& photos, TexturingSummary* summary) {
  // (vertex, chart) pairs, and the colour of each.
  std::map<std::pair<int, int>, Eigen::Vector3d> colour;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const int c = face_chart[f];
    if (charts[c].view == kNoView) continue;
    const TextureView& view = views[charts[c].view];
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[f][k];
      if (colour.count({v, c})) continue;
      colour[{v, c}] = SampleBgr(photos[charts[c].view],
                                 view.camera.Project(view.pose.ToCamera(mesh.vertices[v])));
    }
  }
  std::vector<std::tuple<int, int, Eigen::Vector3d, Eigen::Vector3d>> pairs;
  for (auto it = colour.begin(); it != colour.end();) {
    auto end = it;
    while (end != colour.end() && end->first.first == it->first.first) ++end;
    // Colours that differ by more than a quarter are not the same surface
    // point (the vertex hidden in one photo, or off by a pixel on an
    // edge): they would bend the gains, so they are left out.
    for (auto a = it; a != end; ++a)
      for (auto b = std::next(a); b != end; ++b) {
        const double la = a->second.sum() + 3, lb = b->second.sum() + 3;
        if (std::max(la, lb) > 1.25 * std::min(la, lb)) continue;
        pairs.emplace_back(a->first.second, b->first.second, a->second, b->second);
      }
    it = end;
  }
  const int n = static_cast<int>(charts.size());
  // The prior holds each gain near 1 as strongly as about ten of its
  // seam vertices pull it.
  const double prior = 10 * 0.25;
  summary->gain_min = summary->gain_max = 1;
  for (int ch = 0; ch < 3; ++ch) {
    std::vector<Eigen::Triplet<double>> triplets;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
    for (int c = 0; c < n; ++c) {
      triplets.emplace_back(c, c, prior);
      rhs[c] = prior;
    }
    for (const auto& [a, b, ca, cb] : pairs) {
      const double ia = ca[ch] / 255.0, ib = cb[ch] / 255.0;
      triplets.emplace_back(a, a, ia * ia);
      triplets.emplace_back(b, b, ib * ib);
      triplets.emplace_back(a, b, -ia * ib);
      triplets.emplace_back(b, a, -ia * ib);
    }
    Eigen::SparseMatrix<double> A(n, n);
    A.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg;
    cg.compute(A);
    const Eigen::VectorXd g = cg.solve(rhs);
    for (int c = 0; c < n; ++c) {
      const double gain = std::clamp(std::isfinite(g[c]) ? g[c] : 1.0, 0.5, 2.0);
      charts[c].gain[ch] = gain;
      summary->gain_min = std::min(summary->gain_min, gain);
      summary->gain_max = std::max(summary->gain_max, gain);
    }
  }
}

}  // namespace

std::vector<TextureView> TextureViewsOf(const SparseModel& model, const std::string& photos_dir) {
  std::vector<TextureView> views;
  for (const auto& [id, image] : model.images) {
    const fs::path photo = fs::path(photos_dir) / image.name;
    if (!fs::is_regular_file(photo))
      throw BadInputError(photo.string() + ": a photo of the model is missing from " + photos_dir);
    views.push_back({photo.string(), model.cameras.at(image.camera_id), image.pose});
  }
  return views;
}

TexturedMesh TextureMesh(const scenes::Mesh& input, const std::vector<TextureView>& views,
                         const TexturingOptions& options, TexturingSummary* summary_out) {
  options.Check();
  const auto t0 = std::chrono::steady_clock::now();
  if (input.triangles.empty()) throw BadInputError("texturing: the mesh has no triangles");
  const scenes::Mesh mesh = SplitLongEdges(input, LongestEdgeFor(input, views));
  TexturingSummary summary;
  summary.views = static_cast<int>(views.size());
  summary.faces = static_cast<long>(mesh.triangles.size());
  const auto terms = DataTerms(mesh, views, options);
  const auto neighbours = FaceNeighbours(mesh);
  const std::vector<int> label = SelectViews(terms, neighbours, options, &summary.faces_relabelled);
  summary.faces_without_view = std::count(label.begin(), label.end(), kNoView);
  if (summary.faces_without_view == summary.faces)
    throw BadInputError(
        "texturing: no face of the mesh is seen by any photo (the mesh and the model in different "
        "frames?)");
  std::vector<int> face_chart;
  std::vector<Chart> charts = MakeCharts(label, neighbours, &face_chart);

  // Each photo once, in view order (a chart reads only its own).
  std::vector<cv::Mat> photos(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    bool used = false;
    for (const Chart& c : charts) used = used || c.view == static_cast<int>(v);
    if (used) photos[v] = ReadPhoto(views[v]);
  }
  // Source rectangles: the chart's projected corners plus padding.
  const int pad = options.padding_px;
  std::vector<Eigen::Vector2d> corner_source(mesh.triangles.size() * 3);
  for (Chart& c : charts) {
    if (c.view == kNoView) {
      c.source = cv::Rect(0, 0, 4, 4);
      for (int f : c.faces)
        for (int k = 0; k < 3; ++k) corner_source[3 * f + k] = Eigen::Vector2d(2, 2);
      continue;
    }
    const TextureView& view = views[c.view];
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    for (int f : c.faces)
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2d p =
            view.camera.Project(view.pose.ToCamera(mesh.vertices[mesh.triangles[f][k]]));
        corner_source[3 * f + k] = p;
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
    const int x0 = std::max(0, static_cast<int>(std::floor(lo.x())) - pad);
    const int y0 = std::max(0, static_cast<int>(std::floor(lo.y())) - pad);
    const int x1 = std::min(view.camera.width, static_cast<int>(std::ceil(hi.x())) + pad);
    const int y1 = std::min(view.camera.height, static_cast<int>(std::ceil(hi.y())) + pad);
    c.source = cv::Rect(x0, y0, std::max(1, x1 - x0), std::max(1, y1 - y0));
  }
  if (options.level_seams) LevelSeams(mesh, views, face_chart, charts, photos, &summary);
  const std::vector<cv::Size> sizes = PackCharts(charts, options.max_atlas_size);

  TexturedMesh out;
  out.mesh = mesh;
  for (const cv::Size& s : sizes)
    out.pages.emplace_back(std::max(1, s.height), s.width, CV_8UC3, cv::Scalar(128, 128, 128));
  for (const Chart& c : charts) {
    cv::Mat target = out.pages[c.page](cv::Rect(c.target, c.source.size()));
    if (c.view == kNoView) continue;  // the page's grey
    cv::Mat source = photos[c.view](c.source);
    source.convertTo(target, CV_8UC3);
    if (c.gain != Eigen::Vector3d::Ones()) {
      std::vector<cv::Mat> channels;
      cv::split(target, channels);
      for (int ch = 0; ch < 3; ++ch) channels[ch].convertTo(channels[ch], CV_8U, c.gain[ch]);
      cv::merge(channels, target);
    }
  }
  out.corner_pixels.resize(mesh.triangles.size() * 3);
  out.face_page.resize(mesh.triangles.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Chart& c = charts[face_chart[f]];
    out.face_page[f] = c.page;
    for (int k = 0; k < 3; ++k)
      out.corner_pixels[3 * f + k] =
          (corner_source[3 * f + k] - Eigen::Vector2d(c.source.x, c.source.y) +
           Eigen::Vector2d(c.target.x, c.target.y))
              .cast<float>();
  }
  summary.charts = static_cast<int>(charts.size());
  summary.pages = static_cast<int>(out.pages.size());
  for (const cv::Mat& p : out.pages) summary.atlas_pixels += static_cast<long>(p.cols) * p.rows;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (summary_out) *summary_out = summary;
  return out;
}

void WriteTexturedObj(const TexturedMesh& textured, const std::string& out_dir,
                      const std::string& stem) {
  MakeDirectories(out_dir);
  const scenes::Mesh& mesh = textured.mesh;
  for (size_t k = 0; k < textured.pages.size(); ++k) {
    const std::string path = (fs::path(out_dir) / fmt::format("{}_atlas_{}.png", stem, k)).string();
    WriteFileAtomicallyByName(path, [&](const std::string& temp) {
      if (!cv::imwrite(temp, textured.pages[k])) throw IoError(path + ": cannot write the atlas");
    });
  }
  WriteFileAtomically((fs::path(out_dir) / (stem + ".mtl")).string(), [&](std::ostream& out) {
    for (size_t k = 0; k < textured.pages.size(); ++k)
      out << "newmtl atlas_" << k << "\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd " << stem
          << "_atlas_" << k << ".png\n\n";
  });
  WriteFileAtomically((fs::path(out_dir) / (stem + ".obj")).string(), [&](std::ostream& out) {
    out << "# aeroscan textured mesh: local ENU metres (x east, y north, z up); see model.json\n";
    out << "mtllib " << stem << ".mtl\n";
    out << std::setprecision(10);
    for (const Eigen::Vector3d& v : mesh.vertices)
      out << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
    // OBJ's texture v runs up from the bottom of the image.
    out << std::setprecision(7);
    for (size_t f = 0; f < mesh.triangles.size(); ++f) {
      const cv::Mat& page = textured.pages[textured.face_page[f]];
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector2f& p = textured.corner_pixels[3 * f + k];
        out << "vt " << p.x() / page.cols << " " << 1.0 - p.y() / page.rows << "\n";
      }
    }
    for (size_t k = 0; k < textured.pages.size(); ++k) {
      out << "usemtl atlas_" << k << "\n";
      for (size_t f = 0; f < mesh.triangles.size(); ++f) {
        if (textured.face_page[f] != static_cast<int>(k)) continue;
        out << "f";
        for (int c = 0; c < 3; ++c) out << " " << mesh.triangles[f][c] + 1 << "/" << 3 * f + c + 1;
        out << "\n";
      }
    }
  });
}

TexturedMesh TexturePreview(const scenes::Mesh& mesh, const std::vector<TextureView>& views,
                            const TexturingOptions& options, long max_faces,
                            long max_atlas_pixels) {
  if (max_faces < 4)
    throw BadInputError(fmt::format("TexturePreview: max_faces = {}, must be >= 4", max_faces));
  const scenes::Mesh small =
      static_cast<long>(mesh.triangles.size()) > max_faces ? SimplifyMesh(mesh, max_faces) : mesh;
  TexturedMesh preview = TextureMesh(small, views, options);
  ShrinkAtlas(&preview, max_atlas_pixels);
  return preview;
}

void ShrinkAtlas(TexturedMesh* textured, long max_pixels) {
  if (max_pixels <= 0)
    throw BadInputError(fmt::format("ShrinkAtlas: max_pixels = {}, must be > 0", max_pixels));
  double pixels = 0;
  for (const cv::Mat& page : textured->pages) pixels += double(page.total());
  if (pixels <= max_pixels) return;
  const double scale = std::sqrt(max_pixels / pixels);
  std::vector<Eigen::Vector2f> page_scale(textured->pages.size());
  for (size_t k = 0; k < textured->pages.size(); ++k) {
    cv::Mat& page = textured->pages[k];
    const cv::Size size(std::max(1, int(page.cols * scale)), std::max(1, int(page.rows * scale)));
    // Corner pixels are continuous with pixel edges at integers, so they
    // scale with the page's own factors.
    page_scale[k] = Eigen::Vector2f(float(size.width) / page.cols, float(size.height) / page.rows);
    cv::Mat small;
    cv::resize(page, small, size, 0, 0, cv::INTER_AREA);
    page = small;
  }
  for (size_t f = 0; f < textured->face_page.size(); ++f)
    for (int c = 0; c < 3; ++c)
      textured->corner_pixels[3 * f + c] =
          textured->corner_pixels[3 * f + c].cwiseProduct(page_scale[textured->face_page[f]]);
}

Eigen::Vector3d TexelAt(const TexturedMesh& textured, int f, float u, float v) {
  const Eigen::Vector2d uv =
      ((1 - u - v) * textured.corner_pixels[3 * f] + u * textured.corner_pixels[3 * f + 1] +
       v * textured.corner_pixels[3 * f + 2])
          .cast<double>();
  return SampleBgr(textured.pages[textured.face_page[f]], uv);
}

namespace {

// The mesh seen from a view through Embree, each covered pixel's colour
// (BGR, 0-255, from `colour(face, u, v)`) against the photo's: PSNR in dB.
template <typename Colour>
double SurfacePsnr(const scenes::Mesh& mesh, const TextureView& view, int step, long* covered,
                   Colour colour) {
  const cv::Mat photo = ReadPhoto(view);
  const scenes::RayCaster caster(mesh);
  const Eigen::Vector3d eye = view.pose.Center();
  double squared = 0;
  long n = 0;
  for (int y = 0; y < view.camera.height; y += step)
    for (int x = 0; x < view.camera.width; x += step) {
      const Eigen::Vector2d pixel(x + 0.5, y + 0.5);
      scenes::Ray ray;
      ray.origin = eye.cast<float>();
      ray.direction =
          (view.pose.R.transpose() * view.camera.Unproject(pixel)).normalized().cast<float>();
      const scenes::Hit hit = caster.Intersect(ray);
      if (!hit.hit()) continue;
      const Eigen::Vector3d c = colour(hit.triangle, hit.u, hit.v);
      const cv::Vec3b p = photo.at<cv::Vec3b>(y, x);
      squared += (c - Eigen::Vector3d(p[0], p[1], p[2])).squaredNorm() / 3;
      ++n;
    }
  if (covered) *covered = n;
  if (n == 0) return 0;
  const double mse = squared / n;
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}

}  // namespace

double TexturePsnr(const TexturedMesh& textured, const TextureView& view, int step, long* covered) {
  return SurfacePsnr(textured.mesh, view, step, covered,
                     [&](int face, float u, float v) { return TexelAt(textured, face, u, v); });
}

double VertexColorPsnr(const scenes::Mesh& mesh, const TextureView& view, int step, long* covered) {
  if (!mesh.HasColors()) throw BadInputError("VertexColorPsnr: the mesh has no vertex colours");
  return SurfacePsnr(mesh, view, step, covered, [&](int face, float u, float v) {
    const Eigen::Vector3i& t = mesh.triangles[face];
    const Eigen::Vector3f rgb = (1 - u - v) * mesh.vertex_colors[t[0]] +
                                u * mesh.vertex_colors[t[1]] + v * mesh.vertex_colors[t[2]];
    return Eigen::Vector3d(255.0 * rgb.z(), 255.0 * rgb.y(), 255.0 * rgb.x());  // BGR
  });
}

}  // namespace aeroscan::reconstruction
