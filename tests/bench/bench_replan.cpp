// The product pipeline (make_frame_pipeline, every stage) as fast as possible on synthetic
// sequences preloaded into memory (rendering is not measured):
//  - BM_SequenceWithChanges: a 300-frame sequence with three scene changes and a passing hand
//    (docs/SYNTH.md), the target the object with most on it; counters: frames/s, re-plans.
//  - BM_StaticScene: 300 frames of one static scene (fresh sensor noise every frame, camera
//    still): after the first plan every frame is static; frames/s.
// Issue 7's targets: >= 60 frames/s with changes, >= 300 frames/s static, at VGA on 2 threads.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "memory_source.hpp"
#include "synth_targets.hpp"
#include "unstack/pipeline/runner.hpp"
#include "unstack/pipeline/stages.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::pipeline {
namespace {

struct Loaded {
  std::unique_ptr<synth::SynthRecording> rec;
  std::vector<Frame> frames;
  int target = 0;
};


const Loaded& load(synth::SceneKind kind) {
  static std::map<synth::SceneKind, Loaded> cache;
  auto it = cache.find(kind);
  if (it != cache.end()) return it->second;
  Loaded l;
  l.rec = std::make_unique<synth::SynthRecording>(synth::SynthSpec{3, kind, 300});
  for (std::size_t i = 0; i < l.rec->size(); ++i) l.frames.push_back(l.rec->frame(i));
  l.target = testing::most_loaded_untouched_object(l.rec->sequence());
  return cache.emplace(kind, std::move(l)).first->second;
}

void run_bench(benchmark::State& state, synth::SceneKind kind) {
  const Loaded& l = load(kind);
  PipelineConfig cfg;
  cfg.calibration = l.rec->info().calibration;
  if (l.target != 0) cfg.target = "label:" + std::to_string(l.target);
  RunOptions o;
  o.runner = RunnerKind::kGraph;
  o.threads = static_cast<int>(state.range(0));
  std::uint64_t frames = 0, replans = 0, runs = 0;
  for (auto _ : state) {
    const Pipeline p = make_frame_pipeline(cfg);  // fresh state: every run plans from scratch
    testing::MemorySource src(l.rec->info(), l.frames);
    const auto r = run(src, p, nullptr, o);
    if (r.error || r.dropped != 0) state.SkipWithError("run failed or dropped frames");
    frames += r.frames;
    replans += r.replans;
    ++runs;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.counters["replans_per_run"] =
      static_cast<double>(replans) / static_cast<double>(std::max<std::uint64_t>(runs, 1));
}

void BM_SequenceWithChanges(benchmark::State& s) { run_bench(s, synth::SceneKind::kSequence); }
void BM_StaticScene(benchmark::State& s) { run_bench(s, synth::SceneKind::kStack); }

BENCHMARK(BM_SequenceWithChanges)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_StaticScene)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace unstack::pipeline
