// Rendering one synthetic VGA Kinect frame (raw disparity + RGB + labels) on one core.
// Issue 3 target: under 50 ms. Also times scene generation, which is paid once per scene.
#include <benchmark/benchmark.h>

#include "unstack/synth/generator.hpp"
#include "unstack/synth/renderer.hpp"

namespace {

using namespace unstack;

void BM_RenderMixedScene(benchmark::State& state) {
  const synth::Scene scene = synth::generate_scene(12345, synth::SceneKind::kMixed);
  const synth::KinectRenderer renderer(Calibration::nyu_default());
  std::uint64_t seed = 0;
  for (auto _ : state) {
    auto frame = renderer.render(scene, ++seed);
    benchmark::DoNotOptimize(frame.raw.data());
  }
  state.counters["objects"] = static_cast<double>(scene.objects.size());
}
BENCHMARK(BM_RenderMixedScene)->Unit(benchmark::kMillisecond);

void BM_GenerateMixedScene(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    auto scene = synth::generate_scene(++seed, synth::SceneKind::kMixed);
    benchmark::DoNotOptimize(scene.objects.data());
  }
}
BENCHMARK(BM_GenerateMixedScene)->Unit(benchmark::kMillisecond);

}  // namespace
