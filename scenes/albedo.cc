#include "scenes/internal/albedo.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace aeroscan::scenes {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

inline std::uint32_t Hash(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  std::uint32_t h = static_cast<std::uint32_t>(x) * 0x8da6b343u ^
                    static_cast<std::uint32_t>(y) * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}
inline float Hash01(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  return (Hash(x, y, seed) & 0xFFFFFF) * (1.0f / 16777216.0f);
}

inline float Smooth(float t) { return t * t * (3 - 2 * t); }

// 2D value noise in [0, 1] on a unit lattice.
float Noise2(float x, float y, std::uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  const float tx = Smooth(x - fx), ty = Smooth(y - fy);
  const float a = Hash01(ix, iy, seed), b = Hash01(ix + 1, iy, seed);
  const float c = Hash01(ix, iy + 1, seed), d = Hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

// Weight of detail with wavelength `lambda` seen by samples `footprint`
// apart: 1 when well resolved, fading to 0 (its mean) below two samples per
// wavelength, so fine patterns average out instead of aliasing.
inline float Resolved(float lambda, float footprint) {
  return std::clamp(lambda / (2.0f * footprint) - 1.0f, 0.0f, 1.0f);
}

// Fractal noise around 0.5 from wavelength `coarsest` down to `finest`.
// Amplitudes fall slowly (0.75 per octave) and the sum is normalised by its
// RMS, so centimetre-scale detail keeps real contrast: grass, gravel and
// asphalt look grainy at drone distances, as they do in real photos.
float Fbm(const Vector2f& p, float coarsest, float finest, float footprint, std::uint32_t seed) {
  float sum = 0, norm = 0, amplitude = 1;
  for (float lambda = coarsest; lambda >= finest * 0.999f; lambda *= 0.5f) {
    const float w = Resolved(lambda, footprint);
    if (w > 0) sum += amplitude * w * (Noise2(p.x() / lambda, p.y() / lambda, seed) - 0.5f);
    norm += amplitude * amplitude;
    amplitude *= 0.75f;
    ++seed;
  }
  return std::clamp(0.5f + 1.2f * sum / std::sqrt(norm), 0.0f, 1.0f);
}

// Multiplicative grain from 2 m down to 5 mm: the small-scale contrast of
// real surfaces (blades, stones, stains) that matching locks onto.
inline float Grain(const Vector2f& p, float footprint, std::uint32_t seed, float strength = 0.5f) {
  return 1.0f + strength * (Fbm(p, 2.0f, 0.005f, footprint, seed) - 0.5f) * 2.0f;
}

// Anti-aliased indicator of "inside a band of half-width `half` around the
// lines u = k * period": 1 on the line, 0 away, blurred by the footprint.
inline float Lines(float u, float period, float half, float footprint) {
  const float d = std::abs(u - period * std::round(u / period));
  const float edge = std::max(footprint, 1e-4f);
  const float coverage = std::clamp((half - d) / edge + 0.5f, 0.0f, 1.0f);
  // Lines thinner than the footprint average to their area fraction.
  const float fraction = std::min(1.0f, 2 * half / period);
  const float w = Resolved(period, footprint);
  return coverage * w + fraction * (1 - w);
}

inline Vector3f Mix(const Vector3f& a, const Vector3f& b, float t) { return a + (b - a) * t; }

// Surface coordinates: along the wall and up for vertical faces, plan
// coordinates for horizontal and sloped ones.
Vector2f SurfaceUv(const Vector3f& p, const Vector3f& n, bool* vertical) {
  *vertical = std::abs(n.z()) < 0.5f;
  if (*vertical) {
    Vector2f t(-n.y(), n.x());
    t.normalize();
    return {p.x() * t.x() + p.y() * t.y(), p.z()};
  }
  return {p.x(), p.y()};
}

// Windows on a facade: a grid of openings per storey (3 m), dark glass
// with a light frame and per-window blinds. Returns the blend weight of the
// window and its colour.
float Window(const Vector2f& uv, float footprint, Vector3f* color) {
  const float bay = 3.2f, storey = 3.0f;
  const float cu = std::floor(uv.x() / bay), cv = std::floor(uv.y() / storey);
  if (cv < 1.0f) {
    // Ground floor: shop fronts wider and taller, on some bays only.
    if (Hash01(static_cast<int>(cu), 7, 91) > 0.5f) return 0;
  }
  const float lu = uv.x() - (cu + 0.5f) * bay, lv = uv.y() - (cv + 0.55f) * storey;
  const float hw = cv < 1.0f ? 1.2f : 0.65f, hh = cv < 1.0f ? 1.1f : 0.75f;
  const float edge = std::max(footprint, 1e-3f);
  const float inside = std::clamp((hw - std::abs(lu)) / edge + 0.5f, 0.0f, 1.0f) *
                       std::clamp((hh - std::abs(lv)) / edge + 0.5f, 0.0f, 1.0f);
  if (inside <= 0) return 0;
  const float frame = 0.07f;
  const float glass = std::clamp((hw - frame - std::abs(lu)) / edge + 0.5f, 0.0f, 1.0f) *
                      std::clamp((hh - frame - std::abs(lv)) / edge + 0.5f, 0.0f, 1.0f);
  const std::uint32_t id = Hash(static_cast<int>(cu), static_cast<int>(cv), 17);
  const float blind = ((id >> 8) & 0xFF) / 255.0f;  // fraction of the glass covered
  const float blind_line = hh - 2 * (hh - frame) * blind;
  Vector3f glass_color;
  if (lv > blind_line) {
    glass_color = Vector3f(0.55f, 0.52f, 0.45f) * (0.8f + 0.4f * ((id & 0xFF) / 255.0f));
  } else {
    glass_color =
        Vector3f(0.07f, 0.09f, 0.12f) + Vector3f::Constant(0.08f * Noise2(lu * 3, lv * 3, id));
  }
  *color = Mix(Vector3f(0.85f, 0.85f, 0.82f), glass_color, glass);
  return inside;
}

Vector3f Brick(const Vector2f& uv, float fp, const Vector3f& base) {
  const float bw = 0.25f, bh = 0.075f;
  const float row = std::floor(uv.y() / bh);
  const float shifted = uv.x() + (static_cast<int>(row) & 1) * 0.5f * bw;
  const float col = std::floor(shifted / bw);
  const float variation = Hash01(static_cast<int>(col), static_cast<int>(row), 3);
  Vector3f brick = Vector3f(0.50f, 0.24f, 0.16f) * (0.75f + 0.5f * variation);
  brick = Mix(brick, base.cwiseProduct(Vector3f(0.9f, 0.6f, 0.5f)), 0.3f);
  const float mortar = std::max(Lines(uv.y(), bh, 0.005f, fp), Lines(shifted, bw, 0.005f, fp));
  Vector3f c = Mix(brick, Vector3f(0.62f, 0.60f, 0.55f), mortar);
  c *= 0.7f + 0.6f * Fbm(uv, 8.0f, 0.5f, fp, 5);  // weathering
  return c;
}

Vector3f Plaster(const Vector2f& uv, float fp, const Vector3f& base) {
  Vector3f c = Mix(Vector3f(0.80f, 0.74f, 0.62f), base, 0.6f);
  c *= 0.62f + 0.7f * Fbm(uv, 6.0f, 0.01f, fp, 11);
  // Rain streaks: noise stretched vertically.
  const float streak = Fbm(Vector2f(uv.x() * 6.0f, uv.y() * 0.3f), 2.0f, 0.05f, fp, 12);
  c *= 0.85f + 0.3f * streak;
  return c * Grain(uv, fp, 13, 0.3f);
}

Vector3f Panels(const Vector2f& uv, float fp) {
  const float pw = 1.5f, ph = 3.0f;
  const int cu = static_cast<int>(std::floor(uv.x() / pw)),
            cv = static_cast<int>(std::floor(uv.y() / ph));
  const float tint = Hash01(cu, cv, 21);
  Vector3f glass = Vector3f(0.10f, 0.16f, 0.22f) * (0.6f + 0.9f * tint);
  // Reflections of the surroundings: smooth noise at panel scale.
  glass += Vector3f::Constant(0.12f * Fbm(uv, 4.0f, 0.1f, fp, 23));
  if (Hash01(cu, cv, 22) > 0.8f)
    glass = Vector3f(0.55f, 0.56f, 0.58f) * (0.8f + 0.3f * tint);  // spandrel
  const float mullion = std::max(Lines(uv.x(), pw, 0.04f, fp), Lines(uv.y(), ph, 0.06f, fp));
  return Mix(glass, Vector3f(0.70f, 0.72f, 0.74f), mullion);
}

Vector3f Concrete(const Vector2f& uv, float fp) {
  Vector3f c = Vector3f(0.58f, 0.57f, 0.54f) * (0.7f + 0.55f * Fbm(uv, 5.0f, 0.005f, fp, 31));
  const float joint = std::max(Lines(uv.x(), 2.4f, 0.008f, fp), Lines(uv.y(), 1.2f, 0.008f, fp));
  c = Mix(c, Vector3f(0.35f, 0.34f, 0.32f), joint);
  // Tie holes: dots in a 0.6 x 0.6 m lattice inside each panel.
  const float du = uv.x() - 0.6f * std::round(uv.x() / 0.6f),
              dv = uv.y() - 0.6f * std::round(uv.y() / 0.6f);
  const float r = std::sqrt(du * du + dv * dv);
  const float hole =
      std::clamp((0.015f - r) / std::max(fp, 1e-3f) + 0.5f, 0.0f, 1.0f) * Resolved(0.6f, fp);
  return Mix(c, Vector3f(0.2f, 0.2f, 0.2f), hole);
}

Vector3f RoofTiles(const Vector2f& uv, float fp, const Vector3f& base) {
  const float tw = 0.3f, th = 0.4f;
  const float row = std::floor(uv.y() / th);
  const float shifted = uv.x() + (static_cast<int>(row) & 1) * 0.5f * tw;
  const float col = std::floor(shifted / tw);
  const float v = Hash01(static_cast<int>(col), static_cast<int>(row), 41);
  Vector3f tile = Mix(Vector3f(0.55f, 0.25f, 0.15f), base, 0.35f) * (0.7f + 0.5f * v);
  const float gap = std::max(Lines(uv.y(), th, 0.02f, fp), Lines(shifted, tw, 0.01f, fp));
  tile = Mix(tile, tile * 0.45f, gap);
  const float moss = Fbm(uv, 6.0f, 0.2f, fp, 43);
  return Mix(tile, Vector3f(0.25f, 0.28f, 0.15f), std::clamp((moss - 0.6f) * 3.0f, 0.0f, 0.7f));
}

Vector3f RoofGravel(const Vector2f& uv, float fp) {
  Vector3f c = Vector3f(0.52f, 0.50f, 0.47f) * (0.55f + 0.8f * Fbm(uv, 8.0f, 0.005f, fp, 51));
  // Equipment and hatches: light boxes in 7 m cells.
  const int cu = static_cast<int>(std::floor(uv.x() / 7.0f)),
            cv = static_cast<int>(std::floor(uv.y() / 7.0f));
  if (Hash01(cu, cv, 52) > 0.55f) {
    const float lu = uv.x() - (cu + 0.5f) * 7.0f, lv = uv.y() - (cv + 0.5f) * 7.0f;
    const float s = 0.6f + 1.2f * Hash01(cu, cv, 53);
    const float edge = std::max(fp, 1e-3f);
    const float box = std::clamp((s - std::abs(lu)) / edge + 0.5f, 0.0f, 1.0f) *
                      std::clamp((0.7f * s - std::abs(lv)) / edge + 0.5f, 0.0f, 1.0f);
    c = Mix(c, Vector3f(0.78f, 0.79f, 0.80f) * (0.8f + 0.3f * Noise2(lu * 4, lv * 4, 54)), box);
  }
  return c * Grain(uv, fp, 55, 0.4f);
}

Vector3f Asphalt(const Vector2f& uv, float fp) {
  Vector3f c = Vector3f(0.20f, 0.20f, 0.21f) * (0.6f + 0.8f * Fbm(uv, 10.0f, 0.004f, fp, 61));
  // Patches of newer and older surface.
  const float patch = Fbm(uv, 12.0f, 1.5f, fp, 62);
  c *= patch > 0.6f ? 0.75f : (patch < 0.35f ? 1.3f : 1.0f);
  // Manhole covers: dark discs in a sparse lattice.
  const float du = uv.x() - 23.0f * std::round(uv.x() / 23.0f),
              dv = uv.y() - 17.0f * std::round(uv.y() / 17.0f);
  if (du * du + dv * dv < 0.36f)
    c = Vector3f(0.12f, 0.12f, 0.13f) * (0.8f + 0.4f * Noise2(du * 20, dv * 20, 63));
  return c * Grain(uv, fp, 64, 0.4f);
}

Vector3f Paving(const Vector2f& uv, float fp) {
  const float s = 0.6f;
  const int cu = static_cast<int>(std::floor(uv.x() / s)),
            cv = static_cast<int>(std::floor(uv.y() / s));
  Vector3f slab = Vector3f(0.62f, 0.58f, 0.52f) * (0.8f + 0.35f * Hash01(cu, cv, 71));
  slab *= 0.75f + 0.5f * Fbm(uv, 9.0f, 0.01f, fp, 72);
  slab *= Grain(uv, fp, 73, 0.3f);
  const float joint = std::max(Lines(uv.x(), s, 0.006f, fp), Lines(uv.y(), s, 0.006f, fp));
  return Mix(slab, slab * 0.5f, joint);
}

Vector3f Grass(const Vector2f& uv, float fp) {
  const float n = Fbm(uv, 16.0f, 0.01f, fp, 81);
  Vector3f c = Mix(Vector3f(0.16f, 0.26f, 0.08f), Vector3f(0.36f, 0.42f, 0.16f), n);
  const float soil = Fbm(uv, 10.0f, 0.5f, fp, 82);
  if (soil > 0.7f) c = Mix(c, Vector3f(0.40f, 0.33f, 0.22f), std::min(1.0f, (soil - 0.7f) * 6));
  // Clumps of darker growth at 0.3-1 m, then grain.
  const float clump = Fbm(uv, 1.0f, 0.25f, fp, 83);
  c *= clump > 0.6f ? 0.7f : 1.0f;
  return c * Grain(uv, fp, 84, 0.6f);
}

Vector3f Marking(const Vector2f& uv, float fp) {
  const float wear = Fbm(uv, 2.0f, 0.005f, fp, 91);
  return Mix(Vector3f(0.85f, 0.85f, 0.80f), Vector3f(0.35f, 0.35f, 0.35f),
             std::clamp((wear - 0.55f) * 2.5f, 0.0f, 0.8f));
}

}  // namespace

float ValueNoise3(const Vector3f& p) {
  // Two 2D layers blended along z: cheap and smooth enough for tests/tints.
  const float fz = std::floor(p.z());
  const float t = Smooth(p.z() - fz);
  const auto seed = static_cast<std::uint32_t>(static_cast<std::int32_t>(fz));
  return Noise2(p.x(), p.y(), seed) * (1 - t) + Noise2(p.x(), p.y(), seed + 1) * t;
}

Vector3f EvaluateAlbedo(Material material, const Vector3f& p, const Vector3f& n,
                        const Vector3f& base, float footprint) {
  bool vertical = false;
  const Vector2f uv = SurfaceUv(p, n, &vertical);
  Vector3f c;
  switch (material) {
    case Material::kGrass:
      c = Grass(uv, footprint);
      break;
    case Material::kAsphalt:
      c = Asphalt(uv, footprint);
      break;
    case Material::kPaving:
      c = Paving(uv, footprint);
      break;
    case Material::kBrick:
      c = Brick(uv, footprint, base);
      break;
    case Material::kPlaster:
      c = Plaster(uv, footprint, base);
      break;
    case Material::kPanels:
      c = Panels(uv, footprint);
      break;
    case Material::kConcrete:
      c = Concrete(uv, footprint);
      break;
    case Material::kRoofTiles:
      c = RoofTiles(uv, footprint, base);
      break;
    case Material::kRoofGravel:
      c = RoofGravel(uv, footprint);
      break;
    case Material::kMarking:
      c = Marking(uv, footprint);
      break;
    case Material::kDefault:
    case Material::kCount:
    default: {
      // Unknown meshes: keep their colour, add texture at several scales so
      // that matching has something to hold on to.
      const Vector2f q = vertical ? uv : Vector2f(p.x(), p.y());
      const Vector3f tint = base.isZero() ? Vector3f(0.6f, 0.6f, 0.58f) : base;
      c = tint * (0.55f + 0.9f * Fbm(q, 8.0f, 0.01f, footprint, 101));
      break;
    }
  }
  if (vertical && (material == Material::kBrick || material == Material::kPlaster ||
                   material == Material::kConcrete)) {
    Vector3f window;
    const float w = Window(uv, footprint, &window);
    if (w > 0) c = Mix(c, window, w);
  }
  return c.cwiseMax(0.0f).cwiseMin(1.0f);
}

Vector3f MeanAlbedo(Material material) {
  switch (material) {
    case Material::kGrass:
      return {0.26f, 0.34f, 0.12f};
    case Material::kAsphalt:
      return {0.20f, 0.20f, 0.21f};
    case Material::kPaving:
      return {0.60f, 0.56f, 0.50f};
    case Material::kBrick:
      return {0.50f, 0.28f, 0.20f};
    case Material::kPlaster:
      return {0.78f, 0.72f, 0.60f};
    case Material::kPanels:
      return {0.22f, 0.28f, 0.34f};
    case Material::kConcrete:
      return {0.58f, 0.57f, 0.54f};
    case Material::kRoofTiles:
      return {0.50f, 0.25f, 0.16f};
    case Material::kRoofGravel:
      return {0.52f, 0.50f, 0.47f};
    case Material::kMarking:
      return {0.82f, 0.82f, 0.78f};
    default:
      return {0.6f, 0.6f, 0.58f};
  }
}

}  // namespace aeroscan::scenes
