#include "scenes/renderer.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "base/error.h"
#include "base/option_check.h"
#include "scenes/internal/albedo.h"

namespace aeroscan::scenes {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr int kTile = 4;  // 4 x 4 pixels = one 16-ray packet per sample

// Sample offsets inside a pixel [0, 1)^2 for the supported counts.
std::vector<Eigen::Vector2f> SampleOffsets(int spp) {
  if (spp == 1) return {{0.5f, 0.5f}};
  if (spp == 4) {
    // Rotated grid: four distinct x and y positions, best for near-axis edges
    // such as building outlines.
    return {{0.375f, 0.125f}, {0.875f, 0.375f}, {0.125f, 0.625f}, {0.625f, 0.875f}};
  }
  const int n = spp == 9 ? 3 : 4;
  std::vector<Eigen::Vector2f> offsets;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) offsets.emplace_back((i + 0.5f) / n, (j + 0.5f) / n);
  }
  return offsets;
}

inline float LinearToSrgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

// Deterministic per-pixel Gaussian noise (Box-Muller on a hash), so images
// do not depend on the thread count.
inline float PixelNoise(std::uint64_t seed, std::uint64_t index, int channel) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull + index * 3 + channel;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  const double u1 = ((h >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = (((h * 0x2545F4914F6CDD1Dull) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  return static_cast<float>(std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2));
}

}  // namespace

void RenderOptions::Check() const {
  const OptionCheck check("RenderOptions");
  if (samples_per_pixel != 1 && samples_per_pixel != 4 && samples_per_pixel != 9 &&
      samples_per_pixel != 16)
    check.Fail("samples_per_pixel", samples_per_pixel, "must be 1, 4, 9 or 16");
  if (!(sun_elevation_deg > 0 && sun_elevation_deg <= 90))
    check.Fail("sun_elevation_deg", sun_elevation_deg, "must be in (0, 90]");
  if (!std::isfinite(sun_azimuth_deg))
    check.Fail("sun_azimuth_deg", sun_azimuth_deg, "must be finite");
  if (!(sun_intensity >= 0) || !std::isfinite(sun_intensity))
    check.Fail("sun_intensity", sun_intensity, "must be >= 0");
  if (!(ambient >= 0 && ambient <= 2)) check.Fail("ambient", ambient, "must be in [0, 2]");
  if (!(exposure > 0) || !std::isfinite(exposure)) check.Fail("exposure", exposure, "must be > 0");
  if (!(noise_sigma >= 0 && noise_sigma <= 50))
    check.Fail("noise_sigma", noise_sigma, "must be in [0, 50]");
}

Renderer::Renderer(const Mesh& mesh) : mesh_(mesh), caster_(mesh) {
  face_normals_.resize(mesh.triangles.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    face_normals_[i] = mesh.FaceNormal(static_cast<int>(i)).normalized().cast<float>();
  }
}

namespace {

// Radiance of a surface hit (linear RGB), shadow visibility applied later.
struct Shade {
  Vector3f albedo = Vector3f::Zero();
  float direct = 0;  // n·sun, 0 when facing away
  float sky = 0;     // ambient term from the sky dome
  Vector3f point = Vector3f::Zero();
  Vector3f normal = Vector3f::Zero();
};

// What every pixel of one photo shares: the scene, the camera and its pose,
// the sun and the sampling pattern.
struct Frame {
  Frame(const Mesh& mesh, const std::vector<Vector3f>& face_normals, const Camera& camera,
        const Pose& pose, const RenderOptions& options)
      : mesh(mesh),
        face_normals(face_normals),
        camera(camera),
        options(options),
        offsets(SampleOffsets(options.samples_per_pixel)),
        spp(static_cast<int>(offsets.size())),
        cam_to_world(pose.R.transpose().cast<float>()),
        origin(pose.Center().cast<float>()),
        sample_spacing(1.0f / std::sqrt(static_cast<float>(spp))),
        inv_f(static_cast<float>(1.0 / std::sqrt(camera.fx * camera.fy))),
        distorted(camera.HasDistortion()) {
    const double az = DegToRad(options.sun_azimuth_deg), el = DegToRad(options.sun_elevation_deg);
    sun =
        Vector3f(static_cast<float>(std::cos(el) * std::sin(az)),
                 static_cast<float>(std::cos(el) * std::cos(az)), static_cast<float>(std::sin(el)));
  }

  // Camera-frame ray (x, y, 1) through a pixel position; with this
  // unnormalised direction the hit parameter t is the camera z-depth itself.
  Vector3f CameraRay(float px, float py) const {
    if (distorted) return camera.Unproject(Vector2d(px, py)).cast<float>();
    return Vector3f(static_cast<float>((px - camera.cx) / camera.fx),
                    static_cast<float>((py - camera.cy) / camera.fy), 1.0f);
  }

  Shade ShadeHit(const Hit& hit, const Vector3f& dir) const {
    Shade s;
    const Eigen::Vector3i& f = mesh.triangles[hit.triangle];
    s.point = origin + hit.t * dir;
    Vector3f n = face_normals[hit.triangle];
    if (n.dot(dir) > 0) n = -n;  // two-sided: shade the side the camera sees
    s.normal = n;
    const float w0 = 1 - hit.u - hit.v;
    Vector3f base = Vector3f::Zero();
    if (mesh.HasColors()) {
      base = w0 * mesh.vertex_colors[f[0]] + hit.u * mesh.vertex_colors[f[1]] +
             hit.v * mesh.vertex_colors[f[2]];
    }
    const Material material =
        mesh.HasMaterials() ? mesh.face_materials[hit.triangle] : Material::kDefault;
    const float cos_view = std::max(0.2f, std::abs(n.dot(dir)) / dir.norm());
    const float footprint = hit.t * inv_f * sample_spacing / cos_view;
    s.albedo = EvaluateAlbedo(material, s.point, n, base, footprint);
    s.direct = std::max(0.0f, n.dot(sun));
    s.sky = 0.6f + 0.4f * n.z();
    return s;
  }

  const Mesh& mesh;
  const std::vector<Vector3f>& face_normals;
  const Camera& camera;
  const RenderOptions& options;
  std::vector<Eigen::Vector2f> offsets;
  int spp;
  Eigen::Matrix3f cam_to_world;
  Vector3f origin, sun;
  float sample_spacing, inv_f;
  bool distorted;
};

// Light gathered by the 16 pixels of the tile at (x0, y0), summed over the
// frame's samples: one packet of primary rays and one of shadow rays each.
void GatherTile(const Frame& frame, const RayCaster& caster, int x0, int y0, const bool* valid,
                Vector3f* accum) {
  const RenderOptions& options = frame.options;
  Ray rays[16], shadow_rays[16];
  bool shadow_valid[16], occluded[16];
  Hit hits[16];
  Shade shades[16];
  for (int s = 0; s < frame.spp; ++s) {
    for (int lane = 0; lane < 16; ++lane) {
      const int x = x0 + lane % kTile, y = y0 + lane / kTile;
      rays[lane].origin = frame.origin;
      rays[lane].direction =
          frame.cam_to_world * frame.CameraRay(x + frame.offsets[s].x(), y + frame.offsets[s].y());
      rays[lane].t_near = 0;
      rays[lane].t_far = std::numeric_limits<float>::infinity();
    }
    caster.Intersect16(rays, valid, hits);
    for (int lane = 0; lane < 16; ++lane) {
      shadow_valid[lane] = false;
      if (!valid[lane] || !hits[lane].hit()) continue;
      shades[lane] = frame.ShadeHit(hits[lane], rays[lane].direction);
      if (options.cast_shadows && shades[lane].direct > 0) {
        const float eps = 2e-3f + 1e-5f * hits[lane].t;
        shadow_rays[lane].origin = shades[lane].point + eps * shades[lane].normal;
        shadow_rays[lane].direction = frame.sun;
        shadow_rays[lane].t_near = 0;
        shadow_rays[lane].t_far = std::numeric_limits<float>::infinity();
        shadow_valid[lane] = true;
      }
    }
    if (options.cast_shadows) {
      caster.Occluded16(shadow_rays, shadow_valid, occluded);
    } else {
      std::fill(occluded, occluded + 16, false);
    }
    for (int lane = 0; lane < 16; ++lane) {
      if (!valid[lane]) continue;
      if (!hits[lane].hit()) {
        const float up = std::max(0.0f, rays[lane].direction.normalized().z());
        accum[lane] += options.sky_color * (0.9f + 0.3f * up);
        continue;
      }
      const Shade& sh = shades[lane];
      const float light =
          static_cast<float>(options.sun_intensity) * sh.direct * (occluded[lane] ? 0.0f : 1.0f) +
          static_cast<float>(options.ambient) * sh.sky;
      accum[lane] += sh.albedo * light;
    }
  }
}

// Depth and normal at the exact pixel centres of the tile (the ground truth).
void TileDepth(const Frame& frame, const RayCaster& caster, int x0, int y0, const bool* valid,
               RenderedImage* image) {
  Ray rays[16];
  Hit hits[16];
  for (int lane = 0; lane < 16; ++lane) {
    const int x = x0 + lane % kTile, y = y0 + lane / kTile;
    rays[lane].origin = frame.origin;
    rays[lane].direction = frame.cam_to_world * frame.CameraRay(x + 0.5f, y + 0.5f);
    rays[lane].t_near = 0;
    rays[lane].t_far = std::numeric_limits<float>::infinity();
  }
  caster.Intersect16(rays, valid, hits);
  for (int lane = 0; lane < 16; ++lane) {
    if (!valid[lane] || !hits[lane].hit()) continue;
    const size_t index = static_cast<size_t>(y0 + lane / kTile) * image->width + x0 + lane % kTile;
    image->depth[index] = hits[lane].t;
    Vector3f n = frame.face_normals[hits[lane].triangle];
    if (n.dot(rays[lane].direction) > 0) n = -n;
    image->normals[index] = n;
  }
}

}  // namespace

RenderedImage Renderer::Render(const Camera& camera, const Pose& pose,
                               const RenderOptions& options) const {
  camera.Check();
  options.Check();
  const int width = camera.width, height = camera.height;
  RenderedImage image;
  image.width = width;
  image.height = height;
  image.rgb.assign(static_cast<size_t>(width) * height * 3, 0);
  if (options.render_depth) {
    image.depth.assign(static_cast<size_t>(width) * height, std::numeric_limits<float>::infinity());
    image.normals.assign(static_cast<size_t>(width) * height, Vector3f::Zero());
  }
  const Frame frame(mesh_, face_normals_, camera, pose, options);
  const int tiles_x = (width + kTile - 1) / kTile, tiles_y = (height + kTile - 1) / kTile;
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads)
  for (int tile = 0; tile < tiles_x * tiles_y; ++tile) {
    const int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
    bool valid[16];
    for (int lane = 0; lane < 16; ++lane) {
      const int x = x0 + lane % kTile, y = y0 + lane / kTile;
      valid[lane] = x < width && y < height;
    }
    Vector3f accum[16];
    for (auto& a : accum) a.setZero();
    GatherTile(frame, caster_, x0, y0, valid, accum);
    if (options.render_depth) TileDepth(frame, caster_, x0, y0, valid, &image);
    const float scale = static_cast<float>(options.exposure) / frame.spp;
    for (int lane = 0; lane < 16; ++lane) {
      if (!valid[lane]) continue;
      const size_t index = static_cast<size_t>(y0 + lane / kTile) * width + x0 + lane % kTile;
      for (int c = 0; c < 3; ++c) {
        float v = 255.0f * LinearToSrgb(accum[lane][c] * scale);
        if (options.noise_sigma > 0) {
          v += static_cast<float>(options.noise_sigma) * PixelNoise(options.seed, index, c);
        }
        image.rgb[index * 3 + c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }
  return image;
}

StereoPair RenderStereoPair(const Renderer& renderer, const Camera& camera, const Pose& left_pose,
                            double baseline_m, const RenderOptions& options) {
  if (!(baseline_m > 0) || !std::isfinite(baseline_m)) {
    throw BadInputError("stereo baseline_m = " + std::to_string(baseline_m) + ": must be > 0");
  }
  if (camera.HasDistortion()) {
    throw BadInputError(
        "a rectified stereo pair needs a camera without distortion (every k and p zero)");
  }
  StereoPair pair;
  pair.camera = camera;
  pair.baseline_m = baseline_m;
  pair.left_pose = left_pose;
  pair.right_pose = left_pose;
  // Same orientation, centre moved along the camera's x axis: t' = t − B e_x.
  pair.right_pose.t = left_pose.t - Vector3d(baseline_m, 0, 0);
  RenderOptions left_options = options, right_options = options;
  left_options.render_depth = true;
  right_options.seed = options.seed + 1;
  pair.left = renderer.Render(camera, pair.left_pose, left_options);
  pair.right = renderer.Render(camera, pair.right_pose, right_options);
  pair.disparity.resize(pair.left.depth.size());
  for (size_t i = 0; i < pair.left.depth.size(); ++i) {
    const float z = pair.left.depth[i];
    pair.disparity[i] = std::isfinite(z) ? static_cast<float>(camera.fx * baseline_m / z)
                                         : std::numeric_limits<float>::quiet_NaN();
  }
  return pair;
}

}  // namespace aeroscan::scenes
