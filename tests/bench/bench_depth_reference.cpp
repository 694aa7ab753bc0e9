// The offline colorization reference (unstack/depth/colorization.hpp) at VGA on a synthetic frame
// (synth:9, the first test-split seed: Kinect-noised, quantised, holed depth registered to the RGB
// grid), the toolbox's system with its two solvers and Levin's energy with LDLT, and the real-time depth stage on the same frame in the same run.
// docs/DEPTH.md has the figures. Run pinned: taskset -c 1 ... --benchmark_repetitions=5.
#include <benchmark/benchmark.h>

#include "unstack/depth/colorization.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/synth/recording.hpp"

namespace {

using namespace unstack;

struct Data {
  Calibration calib;
  DepthImage depth;  ///< registered noisy depth, RGB grid
  RgbImage rgb;
};

const Data& data() {
  static const Data d = [] {
    const synth::SynthRecording rec(synth::SynthSpec{9, synth::SceneKind::kMixed, 1});
    const synth::RenderedFrame f = rec.render(0);
    Data out;
    out.calib = rec.info().calibration;
    const DepthRegistrar reg(out.calib);
    out.depth = reg.register_disparity(f.raw, DisparityConverter(out.calib.disparity));
    out.rgb = f.rgb;
    return out;
  }();
  return d;
}

void BM_Colorization(benchmark::State& state, ColorizationSolver solver, double tolerance,
                     ColorizationSystem system = ColorizationSystem::kToolbox) {
  ColorizationConfig c;
  c.system = system;
  c.solver = solver;
  c.cg_tolerance = tolerance;
  c.cg_max_iterations = 100000;
  ColorizationStats st;
  for (auto _ : state) benchmark::DoNotOptimize(colorization_fill(data().depth, data().rgb, c, &st));
  state.counters["unknowns"] = static_cast<double>(st.unknowns);
  state.counters["nonzeros"] = static_cast<double>(st.nonzeros);
  state.counters["assemble_ms"] = st.assemble_ms;
  state.counters["solve_ms"] = st.solve_ms;
  state.counters["cg_iterations"] = st.iterations;
}
BENCHMARK_CAPTURE(BM_Colorization, ldlt, ColorizationSolver::kSimplicialLdlt, 0.0)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Colorization, cg_1e-3, ColorizationSolver::kConjugateGradient, 1e-3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Colorization, cg_1e-4, ColorizationSolver::kConjugateGradient, 1e-4)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Colorization, energy_ldlt, ColorizationSolver::kSimplicialLdlt, 0.0,
                  ColorizationSystem::kEnergy)
    ->Unit(benchmark::kMillisecond);

void BM_DepthStageFilter(benchmark::State& state, DepthFilter filter) {
  DepthStageConfig c;
  c.filter = filter;
  const DepthStage stage(data().calib, c);
  for (auto _ : state) benchmark::DoNotOptimize(stage.filter(data().depth, data().rgb));
}
BENCHMARK_CAPTURE(BM_DepthStageFilter, domain_transform, DepthFilter::kDomainTransform)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthStageFilter, box, DepthFilter::kBox)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthStageFilter, joint_bilateral, DepthFilter::kJointBilateral)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthStageFilter, guided, DepthFilter::kGuided)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthStageFilter, fgs, DepthFilter::kFastGlobalSmoother)
    ->Unit(benchmark::kMillisecond);

// The whole stage (filter, cloud, normals, gravity), the default filter.
void BM_DepthStageProcess(benchmark::State& state) {
  const DepthStage stage(data().calib);
  for (auto _ : state) benchmark::DoNotOptimize(stage.process(data().depth, data().rgb));
}
BENCHMARK(BM_DepthStageProcess)->Unit(benchmark::kMillisecond);

}  // namespace
