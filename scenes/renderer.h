// Renders a Camera at a Pose over a scene mesh: RGB with Lambert shading
// under a sun with cast shadows and sky ambient, supersampled; and the true
// z-depth and world normal at every pixel centre.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scenes/camera.h"
#include "scenes/mesh.h"
#include "scenes/pose.h"
#include "scenes/ray_caster.h"

namespace aeroscan::scenes {

struct RenderOptions {
  // Samples per pixel for colour: 1, 4 (rotated grid), 9 or 16 (jittered grid).
  int samples_per_pixel = 4;
  // Sun direction: azimuth clockwise from north, elevation above horizon.
  double sun_azimuth_deg = 135.0;
  double sun_elevation_deg = 50.0;
  double sun_intensity = 1.0;  // direct irradiance factor
  double ambient = 0.35;       // sky light, fraction of sun
  double exposure = 1.0;       // scales radiance before tone mapping
  // Sensor noise standard deviation in 8-bit levels (0 = none); seeded.
  double noise_sigma = 1.0;
  std::uint64_t seed = 0;
  bool render_depth = true;  // z-depth and normals at pixel centres
  bool cast_shadows = true;
  int threads = 0;  // <= 0: all cores
  Eigen::Vector3f sky_color = Eigen::Vector3f(0.62f, 0.74f, 0.90f);

  void Check() const;
};

struct RenderedImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // sRGB, row-major, 3 bytes per pixel
  // Camera z of the surface at each pixel centre; +inf where the ray misses.
  std::vector<float> depth;
  std::vector<Eigen::Vector3f> normals;  // world unit normals; zero on a miss
};

class Renderer {
 public:
  // Builds the ray caster over `mesh` and keeps a reference to the mesh,
  // which must outlive the renderer.
  explicit Renderer(const Mesh& mesh);

  RenderedImage Render(const Camera& camera, const Pose& pose, const RenderOptions& options) const;

  const RayCaster& ray_caster() const { return caster_; }

 private:
  const Mesh& mesh_;
  RayCaster caster_;
  std::vector<Eigen::Vector3f> face_normals_;
};

// A rectified stereo pair: the right camera is the left one moved `baseline_m`
// along its own x axis, so disparity = fx * baseline / depth exactly.
struct StereoPair {
  RenderedImage left, right;
  std::vector<float> disparity;  // left view, pixels; NaN where depth is inf
  Camera camera;
  Pose left_pose, right_pose;
  double baseline_m = 0;
};
StereoPair RenderStereoPair(const Renderer& renderer, const Camera& camera, const Pose& left_pose,
                            double baseline_m, const RenderOptions& options);

}  // namespace aeroscan::scenes
