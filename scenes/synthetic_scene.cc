#include "scenes/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "base/atomic_file.h"
#include "base/error.h"
#include "base/option_check.h"
#include "scenes/internal/albedo.h"
#include "scenes/mesh_io.h"
#include "scenes/pose.h"

namespace aeroscan::scenes {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Polygon = std::vector<Vector2d>;  // counter-clockwise seen from above

// Road layout shared by both presets: two 10 m streets crossing at the
// origin (the take-off point), with 2.5 m pavements.
constexpr double kRoadHalfWidth = 5.0;
constexpr double kPavementWidth = 2.5;
constexpr double kBuildingClearance = kRoadHalfWidth + kPavementWidth + 1.5;

class MeshBuilder {
 public:
  int Vertex(const Vector3d& p, Material m) {
    mesh_.vertices.push_back(p);
    mesh_.vertex_colors.push_back(MeanAlbedo(m));
    return static_cast<int>(mesh_.vertices.size()) - 1;
  }
  void Triangle(int a, int b, int c, Material m) {
    mesh_.triangles.emplace_back(a, b, c);
    mesh_.face_materials.push_back(m);
  }
  void Triangle(const Vector3d& a, const Vector3d& b, const Vector3d& c, Material m) {
    Triangle(Vertex(a, m), Vertex(b, m), Vertex(c, m), m);
  }
  // Quad a-b-c-d, counter-clockwise seen from the side it faces.
  void Quad(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d,
            Material m) {
    const int ia = Vertex(a, m), ib = Vertex(b, m), ic = Vertex(c, m), id = Vertex(d, m);
    Triangle(ia, ib, ic, m);
    Triangle(ia, ic, id, m);
  }
  Mesh& mesh() { return mesh_; }

 private:
  Mesh mesh_;
};

double Cross2(const Vector2d& a, const Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

bool PointInPolygon(const Vector2d& p, const Polygon& poly) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vector2d& a = poly[i];
    const Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

// Ear clipping of a simple counter-clockwise polygon (footprints have few
// corners, so O(n^2) is nothing).
std::vector<Eigen::Vector3i> Triangulate(const Polygon& poly) {
  std::vector<int> idx(poly.size());
  for (size_t i = 0; i < poly.size(); ++i) idx[i] = static_cast<int>(i);
  std::vector<Eigen::Vector3i> tris;
  while (idx.size() > 3) {
    bool clipped = false;
    for (size_t k = 0; k < idx.size(); ++k) {
      const int a = idx[(k + idx.size() - 1) % idx.size()], b = idx[k],
                c = idx[(k + 1) % idx.size()];
      if (Cross2(poly[b] - poly[a], poly[c] - poly[b]) <= 1e-12) continue;  // reflex
      bool empty = true;
      for (int o : idx) {
        if (o == a || o == b || o == c) continue;
        const Polygon t = {poly[a], poly[b], poly[c]};
        if (PointInPolygon(poly[o], t)) {
          empty = false;
          break;
        }
      }
      if (!empty) continue;
      tris.emplace_back(a, b, c);
      idx.erase(idx.begin() + static_cast<long>(k));
      clipped = true;
      break;
    }
    if (!clipped) break;  // not simple; keep what we have
  }
  if (idx.size() == 3) tris.emplace_back(idx[0], idx[1], idx[2]);
  return tris;
}

Polygon Rectangle(const Vector2d& center, double half_w, double half_d, double angle) {
  const Vector2d u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
  return {center - half_w * u - half_d * v, center + half_w * u - half_d * v,
          center + half_w * u + half_d * v, center - half_w * u + half_d * v};
}

Vector3d At(const Vector2d& p, double z) { return {p.x(), p.y(), z}; }

// Walls along a counter-clockwise polygon from z0 to z1, facing out
// (or in, for a courtyard's inner ring).
void Walls(MeshBuilder& b, const Polygon& poly, double z0, double z1, Material m,
           bool facing_out = true) {
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vector2d& p = poly[i];
    const Vector2d& q = poly[(i + 1) % poly.size()];
    if (facing_out) {
      b.Quad(At(p, z0), At(q, z0), At(q, z1), At(p, z1), m);
    } else {
      b.Quad(At(q, z0), At(p, z0), At(p, z1), At(q, z1), m);
    }
  }
}

// Horizontal cap: facing up (roof) or down (soffit under an overhang).
void Cap(MeshBuilder& b, const Polygon& poly, double z, Material m, bool up = true) {
  for (const auto& t : Triangulate(poly)) {
    if (up) {
      b.Triangle(At(poly[t[0]], z), At(poly[t[1]], z), At(poly[t[2]], z), m);
    } else {
      b.Triangle(At(poly[t[0]], z), At(poly[t[2]], z), At(poly[t[1]], z), m);
    }
  }
}

struct Footprint {
  Polygon outline;
  double height = 0;  // top of the structure above ground
};

// Flat-roofed prism with a parapet 0.8 m high around the roof.
void FlatBuilding(MeshBuilder& b, const Polygon& poly, double height, Material wall) {
  Walls(b, poly, 0, height + 0.8, wall);
  // Parapet inner face and top, so the roof edge has thickness.
  Polygon inner;
  for (size_t i = 0; i < poly.size(); ++i) {
    // Move each corner 0.25 m inward along the bisector of its edges.
    const Vector2d& prev = poly[(i + poly.size() - 1) % poly.size()];
    const Vector2d& next = poly[(i + 1) % poly.size()];
    const Vector2d n1 = Vector2d(-(poly[i] - prev).y(), (poly[i] - prev).x()).normalized();
    const Vector2d n2 = Vector2d(-(next - poly[i]).y(), (next - poly[i]).x()).normalized();
    Vector2d bis = n1 + n2;
    const double s = 0.25 / std::max(0.3, bis.normalized().dot(n1));
    inner.push_back(poly[i] + bis.normalized() * s);
  }
  Walls(b, inner, height, height + 0.8, Material::kConcrete, false);
  for (size_t i = 0; i < poly.size(); ++i) {
    const size_t j = (i + 1) % poly.size();
    b.Quad(At(poly[i], height + 0.8), At(poly[j], height + 0.8), At(inner[j], height + 0.8),
           At(inner[i], height + 0.8), Material::kConcrete);
  }
  Cap(b, inner, height, Material::kRoofGravel);
}

// Gable (hip = false) or hip roof over a rectangle; eaves overhang the walls
// by `overhang`, so their undersides are seen only from low oblique views.
void PitchedBuilding(MeshBuilder& b, const Vector2d& center, double half_w, double half_d,
                     double angle, double eave, double pitch_rad, bool hip, Material wall) {
  const Vector2d u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
  auto P = [&](double a, double d, double z) { return At(center + a * u + d * v, z); };
  Walls(b, Rectangle(center, half_w, half_d, angle), 0, eave, wall);
  const double o = 0.6;  // eave overhang, metres
  const double rise = (half_d + o) * std::tan(pitch_rad);
  const double ridge_z = eave + rise;
  const double wall_rise = half_d * std::tan(pitch_rad);
  const Material roof = Material::kRoofTiles;
  const double eave_z = eave - 0.0;
  if (!hip) {
    // Roof planes run past the gable walls by the overhang too.
    const double ax = half_w + o;
    b.Quad(P(-ax, -half_d - o, eave_z), P(ax, -half_d - o, eave_z), P(ax, 0, ridge_z),
           P(-ax, 0, ridge_z), roof);
    b.Quad(P(ax, half_d + o, eave_z), P(-ax, half_d + o, eave_z), P(-ax, 0, ridge_z),
           P(ax, 0, ridge_z), roof);
    // Gable triangles on the end walls.
    b.Triangle(P(half_w, -half_d, eave), P(half_w, half_d, eave), P(half_w, 0, eave + wall_rise),
               wall);
    b.Triangle(P(-half_w, half_d, eave), P(-half_w, -half_d, eave), P(-half_w, 0, eave + wall_rise),
               wall);
  } else {
    const double ax = half_w + o, ad = half_d + o;
    const double ridge_half = std::max(0.0, ax - ad);
    b.Quad(P(-ax, -ad, eave_z), P(ax, -ad, eave_z), P(ridge_half, 0, ridge_z),
           P(-ridge_half, 0, ridge_z), roof);
    b.Quad(P(ax, ad, eave_z), P(-ax, ad, eave_z), P(-ridge_half, 0, ridge_z),
           P(ridge_half, 0, ridge_z), roof);
    b.Triangle(P(ax, -ad, eave_z), P(ax, ad, eave_z), P(ridge_half, 0, ridge_z), roof);
    b.Triangle(P(-ax, ad, eave_z), P(-ax, -ad, eave_z), P(-ridge_half, 0, ridge_z), roof);
  }
  // Soffit: the underside of the eaves, between the walls and the roof edge.
  const Polygon outer = Rectangle(center, half_w + o, half_d + o, angle);
  const Polygon inner = Rectangle(center, half_w, half_d, angle);
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    b.Quad(At(outer[i], eave_z), At(inner[i], eave_z), At(inner[j], eave_z), At(outer[j], eave_z),
           Material::kPlaster);
  }
}

// Courtyard block: a rectangular ring of building around an open yard.
void CourtyardBuilding(MeshBuilder& b, const Vector2d& center, double half_w, double half_d,
                       double ring, double height, Material wall) {
  const Polygon outer = Rectangle(center, half_w, half_d, 0);
  const Polygon inner = Rectangle(center, half_w - ring, half_d - ring, 0);
  Walls(b, outer, 0, height, wall);
  Walls(b, inner, 0, height, wall, false);
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    b.Quad(At(outer[i], height), At(outer[j], height), At(inner[j], height), At(inner[i], height),
           Material::kRoofGravel);
  }
  Cap(b, inner, 0.02, Material::kPaving);  // the yard's own paving
}

double Uniform(std::mt19937& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

Material WallMaterial(std::mt19937& rng) {
  const Material options[] = {Material::kBrick,    Material::kPlaster, Material::kPanels,
                              Material::kConcrete, Material::kPlaster, Material::kBrick};
  return options[std::uniform_int_distribution<int>(0, 5)(rng)];
}

Material GroundMaterial(double x, double y) {
  const double ax = std::abs(x), ay = std::abs(y);
  if (ax < kRoadHalfWidth || ay < kRoadHalfWidth) return Material::kAsphalt;
  if (ax < kRoadHalfWidth + kPavementWidth || ay < kRoadHalfWidth + kPavementWidth)
    return Material::kPaving;
  return Material::kGrass;
}

// Ground grid over the square, without the cells wholly under a footprint.
void Ground(MeshBuilder& b, double half, double cell, const std::vector<Footprint>& footprints) {
  const int n = static_cast<int>(std::ceil(2 * half / cell));
  const double step = 2 * half / n;
  std::vector<int> ids((n + 1) * (n + 1));
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double x = -half + i * step, y = -half + j * step;
      ids[j * (n + 1) + i] = b.Vertex({x, y, 0}, GroundMaterial(x, y));
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = -half + (i + 0.5) * step, y = -half + (j + 0.5) * step;
      bool covered = false;
      for (const auto& f : footprints) {
        int corners = 0;
        for (int c = 0; c < 4; ++c) {
          const Vector2d corner(-half + (i + (c & 1)) * step, -half + (j + (c >> 1)) * step);
          corners += PointInPolygon(corner, f.outline);
        }
        if (corners == 4) covered = true;
      }
      if (covered) continue;
      const Material m = GroundMaterial(x, y);
      const int a = ids[j * (n + 1) + i], bb = ids[j * (n + 1) + i + 1];
      const int c = ids[(j + 1) * (n + 1) + i + 1], d = ids[(j + 1) * (n + 1) + i];
      b.Triangle(a, bb, c, m);
      b.Triangle(a, c, d, m);
    }
  }
}

// Lane dashes, stop lines and zebra crossings: thin quads 2 cm above the
// asphalt, strong features for matching from any height.
void RoadMarkings(MeshBuilder& b, double half) {
  const double z = 0.02;
  const Material m = Material::kMarking;
  for (int axis = 0; axis < 2; ++axis) {
    auto Q = [&](double a0, double a1, double c0, double c1) {
      // a along the road, c across it.
      if (axis == 0) {
        b.Quad({a0, c0, z}, {a1, c0, z}, {a1, c1, z}, {a0, c1, z}, m);
      } else {
        b.Quad({c1, a0, z}, {c1, a1, z}, {c0, a1, z}, {c0, a0, z}, m);
      }
    };
    for (double a = kRoadHalfWidth + 12; a + 3 < half; a += 6) {
      Q(a, a + 3, -0.07, 0.07);
      Q(-a - 3, -a, -0.07, 0.07);
    }
    for (double sign : {-1.0, 1.0}) {
      // Zebra crossing 7-10 m from the junction centre, stripes across.
      for (double c = -kRoadHalfWidth + 0.5; c + 0.5 < kRoadHalfWidth; c += 1.0) {
        const double a0 = sign > 0 ? kRoadHalfWidth + 2 : -kRoadHalfWidth - 6;
        Q(a0, a0 + 4, c, c + 0.5);
      }
      const double stop = sign > 0 ? kRoadHalfWidth + 7 : -kRoadHalfWidth - 7.3;
      Q(stop, stop + 0.3, sign > 0 ? -kRoadHalfWidth + 0.3 : 0.0,
        sign > 0 ? 0.0 : kRoadHalfWidth - 0.3);
    }
  }
}

// Parked cars: coloured boxes along the kerbs.
void Cars(MeshBuilder& b, std::mt19937& rng, double half) {
  const Eigen::Vector3f colors[] = {{0.7f, 0.1f, 0.1f}, {0.1f, 0.2f, 0.6f},  {0.8f, 0.8f, 0.8f},
                                    {0.1f, 0.1f, 0.1f}, {0.5f, 0.5f, 0.55f}, {0.8f, 0.6f, 0.1f}};
  for (int axis = 0; axis < 2; ++axis) {
    for (double side : {-1.0, 1.0}) {
      for (double a = -half + 10; a < half - 10; a += Uniform(rng, 6, 14)) {
        if (std::abs(a) < kRoadHalfWidth + 14) continue;
        if (Uniform(rng, 0, 1) < 0.45) continue;
        const double c = side * (kRoadHalfWidth - 1.2);
        const Vector2d center = axis == 0 ? Vector2d(a, c) : Vector2d(c, a);
        const double angle = axis == 0 ? 0 : kPi / 2;
        const Polygon body = Rectangle(center, 2.2, 0.9, angle);
        const Eigen::Vector3f color = colors[std::uniform_int_distribution<int>(0, 5)(rng)];
        const int first_vertex = static_cast<int>(b.mesh().vertices.size());
        Walls(b, body, 0.15, 1.45, Material::kDefault);
        Cap(b, body, 1.45, Material::kDefault);
        for (size_t v = first_vertex; v < b.mesh().vertices.size(); ++v)
          b.mesh().vertex_colors[v] = color;
      }
    }
  }
}

bool Overlaps(const Polygon& a, const std::vector<Footprint>& others, double gap) {
  Eigen::AlignedBox2d box;
  for (const auto& p : a) box.extend(p);
  for (const auto& o : others) {
    Eigen::AlignedBox2d ob;
    for (const auto& p : o.outline) ob.extend(p);
    ob.min().array() -= gap;
    ob.max().array() += gap;
    if (box.intersects(ob)) return true;
  }
  return false;
}

bool ClearOfRoads(const Polygon& poly, double half) {
  for (const auto& p : poly) {
    if (std::abs(p.x()) < kBuildingClearance || std::abs(p.y()) < kBuildingClearance) return false;
    if (std::abs(p.x()) > half - 4 || std::abs(p.y()) > half - 4) return false;
  }
  return true;
}

// Finds a free spot for a w x d footprint in one of the four quadrants.
bool Place(std::mt19937& rng, double half, double half_w, double half_d, double angle,
           const std::vector<Footprint>& taken, Vector2d* center, int quadrant) {
  for (int attempt = 0; attempt < 400; ++attempt) {
    const double sx = (quadrant & 1) ? 1 : -1, sy = (quadrant & 2) ? 1 : -1;
    const Vector2d c(sx * Uniform(rng, kBuildingClearance, half - 4),
                     sy * Uniform(rng, kBuildingClearance, half - 4));
    const Polygon poly = Rectangle(c, half_w + 1.0, half_d + 1.0, angle);
    if (!ClearOfRoads(poly, half) || Overlaps(poly, taken, 5.0)) continue;
    *center = c;
    return true;
  }
  return false;
}

// Streets, markings and cars around the buildings, and the scene record.
Scene FinishScene(const std::string& name, MeshBuilder& b, std::mt19937& rng, double half,
                  double ground_cell_m, const std::vector<Footprint>& footprints,
                  double max_height) {
  Ground(b, half, ground_cell_m, footprints);
  RoadMarkings(b, half);
  Cars(b, rng, half);
  Scene scene;
  scene.name = name;
  scene.building_count = static_cast<int>(footprints.size());
  scene.mesh = std::move(b.mesh());
  scene.ground_half_extent_m = half;
  scene.max_height_m = max_height;
  return scene;
}

Scene MakeBlock(const SceneOptions& options) {
  std::mt19937 rng(options.seed);
  const double half = 75;
  MeshBuilder b;
  std::vector<Footprint> footprints;
  // Every roof and facade type appears once; the rest are random. Heights
  // span 5-40 m: one low, one tall.
  enum Kind { kFlat, kGable, kHip, kEll, kCourtyard, kOverhang, kTall };
  std::vector<Kind> kinds = {kTall, kCourtyard, kEll, kOverhang, kGable, kHip, kFlat};
  const int extra = std::uniform_int_distribution<int>(2, 4)(rng);
  for (int i = 0; i < extra; ++i) {
    const Kind pool[] = {kFlat, kGable, kHip, kFlat};
    kinds.push_back(pool[std::uniform_int_distribution<int>(0, 3)(rng)]);
  }
  int quadrant = 0;
  double max_height = 0;
  for (Kind kind : kinds) {
    const Material wall = WallMaterial(rng);
    double half_w = Uniform(rng, 6, 11), half_d = Uniform(rng, 4.5, 8);
    double angle = (kind == kGable || kind == kHip) ? Uniform(rng, -0.4, 0.4) : 0.0;
    if (kind == kCourtyard) half_w = Uniform(rng, 11, 13), half_d = Uniform(rng, 10, 12), angle = 0;
    if (kind == kEll) half_w = Uniform(rng, 9, 12), half_d = Uniform(rng, 8, 10), angle = 0;
    if (kind == kTall) half_w = Uniform(rng, 7, 9), half_d = Uniform(rng, 6, 8), angle = 0;
    Vector2d c;
    bool placed = false;
    for (int tries = 0; tries < 4 && !placed; ++tries) {
      placed = Place(rng, half, half_w, half_d, angle, footprints, &c, quadrant % 4);
      ++quadrant;
    }
    if (!placed) continue;
    Footprint f;
    f.outline = Rectangle(c, half_w, half_d, angle);
    switch (kind) {
      case kTall:
        f.height = Uniform(rng, 34, 40);
        FlatBuilding(b, f.outline, f.height - 0.8, Material::kPanels);
        break;
      case kFlat:
        f.height = Uniform(rng, 5, 22);
        FlatBuilding(b, f.outline, f.height - 0.8, wall);
        break;
      case kGable:
      case kHip: {
        const double eave = Uniform(rng, 5, 12);
        const double pitch = DegToRad(Uniform(rng, 25, 40));
        PitchedBuilding(b, c, half_w, half_d, angle, eave, pitch, kind == kHip,
                        wall == Material::kPanels ? Material::kPlaster : wall);
        f.height = eave + (half_d + 0.6) * std::tan(pitch);
        break;
      }
      case kEll: {
        // L-shaped footprint: the rectangle minus one corner quarter.
        const double cw = half_w * Uniform(rng, 0.9, 1.1), cd = half_d * Uniform(rng, 0.9, 1.1);
        f.outline = {c + Vector2d(-half_w, -half_d),     c + Vector2d(half_w, -half_d),
                     c + Vector2d(half_w, -half_d + cd), c + Vector2d(-half_w + cw, -half_d + cd),
                     c + Vector2d(-half_w + cw, half_d), c + Vector2d(-half_w, half_d)};
        f.height = Uniform(rng, 10, 24);
        FlatBuilding(b, f.outline, f.height - 0.8, wall);
        break;
      }
      case kCourtyard:
        f.height = Uniform(rng, 12, 18);
        CourtyardBuilding(b, c, half_w, half_d, 6.0, f.height, wall);
        break;
      case kOverhang: {
        // Upper floors cantilever 2.5 m beyond a glazed ground floor; the
        // soffit under them faces the ground.
        f.height = Uniform(rng, 12, 20);
        const double base_h = 4.0;
        const Polygon base = Rectangle(c, half_w - 2.5, half_d - 2.5, 0);
        Walls(b, base, 0, base_h, Material::kPanels);
        Cap(b, f.outline, base_h, Material::kConcrete, /*up=*/false);
        Walls(b, f.outline, base_h, f.height, wall);
        Cap(b, f.outline, f.height, Material::kRoofGravel);
        f.outline = base;  // only the ground floor covers the ground
        break;
      }
    }
    max_height = std::max(max_height, f.height);
    footprints.push_back(f);
  }
  return FinishScene("block", b, rng, half, options.ground_cell_m, footprints, max_height);
}

Scene MakeTower(const SceneOptions& options) {
  std::mt19937 rng(options.seed);
  const double half = 75;
  MeshBuilder b;
  std::vector<Footprint> footprints;
  // The tower stands in the north-east quadrant, clear of the streets.
  const Vector2d c(kBuildingClearance + 16, kBuildingClearance + 16);
  const double total = Uniform(rng, 60, 80);
  const double hw = Uniform(rng, 8, 10), hd = Uniform(rng, 7, 9);
  const double podium = 8, mid = total * 0.55;
  // Podium, shaft with one setback, a cantilevered top floor.
  FlatBuilding(b, Rectangle(c, hw + 5, hd + 5, 0), podium - 0.8, Material::kConcrete);
  Walls(b, Rectangle(c, hw, hd, 0), podium + 0.0, mid, Material::kPanels);
  const Polygon upper = Rectangle(c, hw - 2, hd - 2, 0);
  Cap(b, Rectangle(c, hw, hd, 0), mid, Material::kRoofGravel);
  Walls(b, upper, mid, total - 4, Material::kConcrete);
  const Polygon crown = Rectangle(c, hw + 1.5, hd + 1.5, 0);
  Cap(b, crown, total - 4, Material::kPanels, /*up=*/false);
  Walls(b, crown, total - 4, total, Material::kPanels);
  Cap(b, crown, total, Material::kRoofGravel);
  footprints.push_back({Rectangle(c, hw + 5, hd + 5, 0), total});
  // A few low neighbours in the other quadrants.
  for (int q = 0; q < 3; ++q) {
    const double w = Uniform(rng, 6, 10), d = Uniform(rng, 5, 8);
    Vector2d nc;
    if (!Place(rng, half, w, d, 0, footprints, &nc, q)) continue;
    const double h = Uniform(rng, 5, 10);
    if (q == 1) {
      PitchedBuilding(b, nc, w, d, 0, h, DegToRad(30), false, Material::kBrick);
    } else {
      FlatBuilding(b, Rectangle(nc, w, d, 0), h, WallMaterial(rng));
    }
    footprints.push_back({Rectangle(nc, w, d, 0), h});
  }
  return FinishScene("tower", b, rng, half, options.ground_cell_m, footprints, total);
}

}  // namespace

void SceneOptions::Check() const {
  const auto names = ScenePresetNames();
  const OptionCheck check("SceneOptions");
  check.Require(std::find(names.begin(), names.end(), preset) != names.end(), "preset", preset,
                fmt::format("choose one of {} or give a mesh file", fmt::join(names, ", ")));
  check.Require(ground_cell_m > 0.5 && ground_cell_m <= 50, "ground_cell_m", ground_cell_m,
                "must be in (0.5, 50]");
}

std::vector<std::string> ScenePresetNames() { return {"block", "tower"}; }

Scene GenerateScene(const SceneOptions& options) {
  options.Check();
  Scene scene = options.preset == "tower" ? MakeTower(options) : MakeBlock(options);
  scene.georeference = Georeference(Georeference::DefaultOrigin());
  ValidateMesh(scene.mesh, "scene " + options.preset);
  return scene;
}

std::string SceneInfoPathFor(const std::string& mesh_path) {
  std::filesystem::path p(mesh_path);
  return (p.parent_path() / (p.stem().string() + ".geo.json")).string();
}

void WriteSceneInfo(const Scene& scene, const std::string& path) {
  const GeodeticPoint& o = scene.georeference.origin();
  nlohmann::json j;
  j["schema"] = "aeroscan.scene";
  j["version"] = 1;
  j["name"] = scene.name;
  j["georeference"] = {{"latitude_deg", o.latitude_deg},
                       {"longitude_deg", o.longitude_deg},
                       {"ellipsoidal_height_m", o.ellipsoidal_height_m}};
  j["frame"] = "local ENU metres, origin = take-off point at ground level";
  j["ground_half_extent_m"] = scene.ground_half_extent_m;
  j["max_height_m"] = scene.max_height_m;
  j["buildings"] = scene.building_count;
  j["vertices"] = scene.mesh.vertices.size();
  j["triangles"] = scene.mesh.triangles.size();
  WriteFileAtomically(path, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
}

Scene LoadScene(const std::string& mesh_path) {
  Scene scene;
  scene.mesh = ReadMesh(mesh_path);
  scene.name = std::filesystem::path(mesh_path).stem().string();
  const std::string info = SceneInfoPathFor(mesh_path);
  if (std::filesystem::exists(info)) {
    std::ifstream in(info);
    nlohmann::json j;
    try {
      in >> j;
      const auto& g = j.at("georeference");
      scene.georeference =
          Georeference({g.at("latitude_deg").get<double>(), g.at("longitude_deg").get<double>(),
                        g.at("ellipsoidal_height_m").get<double>()});
      scene.name = j.value("name", scene.name);
      scene.ground_half_extent_m = j.value("ground_half_extent_m", 0.0);
      scene.max_height_m = j.value("max_height_m", 0.0);
    } catch (const nlohmann::json::exception& e) {
      throw BadInputError(info + ": not a valid scene file (" + e.what() + ")");
    }
  }
  const Vector3d lo = scene.mesh.BoundsMin(), hi = scene.mesh.BoundsMax();
  if (scene.ground_half_extent_m <= 0) {
    scene.ground_half_extent_m = 0.5 * std::max(hi.x() - lo.x(), hi.y() - lo.y());
  }
  if (scene.max_height_m <= 0) scene.max_height_m = hi.z() - std::min(0.0, lo.z());
  return scene;
}

Scene LoadOrGenerateScene(const std::string& preset_or_path, std::uint32_t seed) {
  const auto names = ScenePresetNames();
  if (std::find(names.begin(), names.end(), preset_or_path) != names.end()) {
    SceneOptions options;
    options.preset = preset_or_path;
    options.seed = seed;
    return GenerateScene(options);
  }
  if (!std::filesystem::exists(preset_or_path)) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    throw BadInputError("scene '" + preset_or_path + "' is neither a preset (" + list +
                        ") nor an existing mesh file");
  }
  return LoadScene(preset_or_path);
}

}  // namespace aeroscan::scenes
