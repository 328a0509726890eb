// Ray casting throughput on a 1M-triangle terrain: coherent primary-ray grids
// (a 1920 x 1080 camera, as batches and as 16-ray packets) and incoherent
// random rays (closest hit and occlusion). Reports rays per second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "scenes/camera.h"
#include "scenes/pose.h"
#include "scenes/ray_caster.h"

namespace aeroscan::scenes {
namespace {

// 708 x 708 vertex grid: 2 * 707^2 = 999,698 triangles over 500 x 500 m of
// rolling hills with 2 m bumps (so no ray sees a trivially flat scene).
const Mesh& Terrain() {
  static const Mesh mesh = [] {
    Mesh m;
    const int n = 708;
    const double size = 500;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const double x = -size / 2 + size * i / (n - 1), y = -size / 2 + size * j / (n - 1);
        const double z =
            15 * std::sin(x / 40) * std::cos(y / 55) + 2 * std::sin(x * 1.3) * std::sin(y * 1.7);
        m.vertices.emplace_back(x, y, z);
      }
    }
    for (int j = 0; j + 1 < n; ++j) {
      for (int i = 0; i + 1 < n; ++i) {
        const int a = j * n + i;
        m.triangles.emplace_back(a, a + 1, a + n + 1);
        m.triangles.emplace_back(a, a + n + 1, a + n);
      }
    }
    return m;
  }();
  return mesh;
}

const RayCaster& Caster() {
  static const RayCaster caster(Terrain());
  return caster;
}

std::vector<Ray> PrimaryRays() {
  const Camera camera = Camera::FromFov(1920, 1080, DegToRad(75));
  const Pose pose = PoseFromAttitude({{-150, -150, 80}, DegToRad(45), DegToRad(-25)});
  const Eigen::Matrix3d to_world = pose.R.transpose();
  std::vector<Ray> rays(static_cast<size_t>(camera.width) * camera.height);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      Ray& r = rays[static_cast<size_t>(y) * camera.width + x];
      r.origin = pose.Center().cast<float>();
      r.direction = (to_world * camera.Unproject({x + 0.5, y + 0.5})).cast<float>();
    }
  }
  return rays;
}

std::vector<Ray> RandomRays(size_t count) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> xy(-250, 250), z(0, 100), u(-1, 1);
  std::vector<Ray> rays(count);
  for (Ray& r : rays) {
    r.origin = {xy(rng), xy(rng), 20 + z(rng)};
    Eigen::Vector3f d;
    do d = {u(rng), u(rng), u(rng)};
    while (d.squaredNorm() > 1 || d.squaredNorm() < 1e-4);
    r.direction = d.normalized();
  }
  return rays;
}

void BM_BuildBvh(benchmark::State& state) {
  const Mesh& mesh = Terrain();
  for (auto _ : state) {
    const RayCaster caster(mesh);
    benchmark::DoNotOptimize(caster.triangle_count());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * mesh.triangles.size()));
}

void BM_PrimaryGridBatch(benchmark::State& state) {
  Caster();  // built outside the timed loop
  const std::vector<Ray> rays = PrimaryRays();
  const int threads = static_cast<int>(state.range(0));
  size_t hits = 0;
  for (auto _ : state) {
    const std::vector<Hit> result = Caster().Intersect(rays, threads);
    hits = 0;
    for (const Hit& h : result) hits += h.hit();
    benchmark::DoNotOptimize(hits);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * rays.size()));
  state.counters["hit_fraction"] = static_cast<double>(hits) / rays.size();
  state.counters["triangles"] = Caster().triangle_count();
}

void BM_PrimaryGridPackets16(benchmark::State& state) {
  // 4 x 4 pixel tiles, one packet each, as the renderer casts them.
  const Camera camera = Camera::FromFov(1920, 1080, DegToRad(75));
  const std::vector<Ray> rays = PrimaryRays();
  const int tiles_x = camera.width / 4, tiles_y = camera.height / 4;
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    long hits = 0;
#pragma omp parallel for schedule(dynamic, 16) num_threads(threads) reduction(+ : hits)
    for (int t = 0; t < tiles_x * tiles_y; ++t) {
      Ray packet[16];
      bool valid[16];
      Hit out[16];
      const int x0 = (t % tiles_x) * 4, y0 = (t / tiles_x) * 4;
      for (int k = 0; k < 16; ++k) {
        packet[k] = rays[static_cast<size_t>(y0 + k / 4) * camera.width + x0 + k % 4];
        valid[k] = true;
      }
      Caster().Intersect16(packet, valid, out);
      for (const Hit& h : out) hits += h.hit();
    }
    benchmark::DoNotOptimize(hits);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * tiles_x * tiles_y * 16);
}

void BM_RandomRaysClosestHit(benchmark::State& state) {
  const std::vector<Ray> rays = RandomRays(1 << 21);
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(Caster().Intersect(rays, threads));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * rays.size()));
}

void BM_RandomRaysOcclusion(benchmark::State& state) {
  std::vector<Ray> rays = RandomRays(1 << 21);
  for (Ray& r : rays) r.t_far = 50;
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(Caster().Occluded(rays, threads));
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * rays.size()));
}

BENCHMARK(BM_BuildBvh)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PrimaryGridBatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PrimaryGridPackets16)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RandomRaysClosestHit)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RandomRaysOcclusion)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace aeroscan::scenes
