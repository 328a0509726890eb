// Rendering a 1920 x 1080 photo at 4 samples per pixel over the block scene,
// with shadows and true depth, against the target of 1 s on 2 cores. The
// counter target_ratio = seconds per photo / 1 s (below 1 meets it).
#include <benchmark/benchmark.h>

#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"

namespace aeroscan::scenes {
namespace {

constexpr double kTargetSeconds = 1.0;

const Scene& Block() {
  static const Scene scene = [] {
    SceneOptions options;
    return GenerateScene(options);
  }();
  return scene;
}

void BM_RenderPhoto(benchmark::State& state) {
  const Renderer renderer(Block().mesh);
  // Full HD with the Phantom 4 Pro's horizontal field of view.
  const Camera hd = Camera::FromFov(1920, 1080, CameraPreset("p4pro").HorizontalFovRad());
  RenderOptions options;
  options.samples_per_pixel = static_cast<int>(state.range(0));
  options.render_depth = state.range(1) != 0;
  options.threads = 2;
  const Pose oblique = PoseFromAttitude({{-85, -85, 60}, DegToRad(45), DegToRad(-35)});
  for (auto _ : state) benchmark::DoNotOptimize(renderer.Render(hd, oblique, options));
  state.counters["seconds_per_photo"] =
      benchmark::Counter(static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["target_ratio"] =
      benchmark::Counter(static_cast<double>(state.iterations()) / kTargetSeconds,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * hd.width * hd.height);
}

// Args: samples per pixel, with depth.
BENCHMARK(BM_RenderPhoto)
    ->Args({4, 1})
    ->Args({4, 0})
    ->Args({1, 1})
    ->Args({16, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(3.0);

}  // namespace
}  // namespace aeroscan::scenes
