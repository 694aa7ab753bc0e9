// Frames per second through the pipeline on a real recording, preloaded into memory so that file
// reading is not measured: the sequential runner vs the oneTBB graph (2 threads, as fast as
// possible, nothing dropped). Stages: what exists today (depth conversion + registration).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/pipeline/depth_stage.hpp"
#include "unstack/pipeline/runner.hpp"

namespace unstack::pipeline {
namespace {

/// Yields preloaded frames (copies share the pixels).
class MemorySource final : public FrameSource {
 public:
  MemorySource(const SourceInfo& info, const std::vector<Frame>& frames)
      : info_(info), frames_(frames) {}
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override {
    if (i_ >= frames_.size()) return std::nullopt;
    return frames_[i_++];
  }

 private:
  const SourceInfo& info_;
  const std::vector<Frame>& frames_;
  std::size_t i_ = 0;
};

struct Loaded {
  std::unique_ptr<FakenectRecording> rec;
  std::vector<Frame> frames;
};

const Loaded* load() {
  static const Loaded* loaded = [] {
    const auto dir = testing::real_data("openiss-desk");
    if (!std::filesystem::exists(dir)) return static_cast<Loaded*>(nullptr);
    auto* l = new Loaded;
    l->rec = std::make_unique<FakenectRecording>(dir);
    for (std::size_t i = 0; i < l->rec->size(); ++i) l->frames.push_back(l->rec->read(i));
    return l;
  }();
  return loaded;
}

void run_bench(benchmark::State& state, RunnerKind kind) {
  const Loaded* l = load();
  if (l == nullptr) {
    state.SkipWithError("shared real data absent: openiss-desk");
    return;
  }
  Pipeline p;
  p.add(DepthStage(l->rec->info().calibration));
  RunOptions o;
  o.runner = kind;
  o.threads = static_cast<int>(state.range(0));
  std::uint64_t frames = 0;
  for (auto _ : state) {
    MemorySource src(l->rec->info(), l->frames);
    const auto r = run(src, p, nullptr, o);
    if (r.error || r.dropped != 0) state.SkipWithError("run failed or dropped frames");
    frames += r.frames;
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}

void BM_PipelineSequential(benchmark::State& s) { run_bench(s, RunnerKind::kSequential); }
void BM_PipelineGraph(benchmark::State& s) { run_bench(s, RunnerKind::kGraph); }

BENCHMARK(BM_PipelineSequential)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PipelineGraph)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace unstack::pipeline
