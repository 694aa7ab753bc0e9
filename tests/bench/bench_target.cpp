// Target stage costs (docs/TARGET.md): one tracking update on a VGA frame when nothing changed
// (overlap + optical flow in a window, no SIFT), and the full SIFT detection on a VGA frame.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "unit/target/scene_frames.hpp"
#include "unit/target/synth_templates.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/target/tracker.hpp"

namespace {

using namespace unstack;

// synth:29 (test split), object 9: a book at about 1 m (tests/unit/target/test_tracker.cpp).
struct Fixture {
  synth::Scene scene = synth::generate_scene(29, synth::SceneKind::kMixed);
  std::vector<Frame> frames;
  std::vector<Segmentation> segs;
  target::Template templ;
  Fixture()
      : templ([this] {
          const auto t = testing::studio_template(scene.object(9), scene.T_WD, 0.15, 0.6);
          return target::Template::from_image(t.rgb, t.mask, "synth-29-9");
        }()) {
    // One thread: the figures are the cost on one core (OpenCV's own thread pool off), so CPU
    // time and wall time agree on a quiet machine.
    cv::setNumThreads(1);
    const Segmenter segmenter(Calibration::nyu_default());
    for (int i = 0; i < 4; ++i) {
      frames.push_back(testing::frame_of(scene, static_cast<std::uint64_t>(i), 500 + static_cast<std::uint64_t>(i)));
      segs.push_back(segmenter.segment(frames.back()));
    }
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_TrackFrame(benchmark::State& state) {
  const Fixture& fx = fixture();
  target::TargetTracker tracker(target::parse_target("template:synth-29-9"), fx.templ);
  if (tracker.update(fx.frames[0], fx.segs[0]).status != target::TrackStatus::kFound) {
    state.SkipWithError("the book was not found");
    return;
  }
  std::size_t i = 1, sift = 0;
  for (auto _ : state) {
    const auto s = tracker.update(fx.frames[i], fx.segs[i]);
    sift += s.sift_ran;
    benchmark::DoNotOptimize(s);
    i = i % 3 + 1;
  }
  state.counters["sift_runs"] = static_cast<double>(sift);
}
BENCHMARK(BM_TrackFrame)->Unit(benchmark::kMillisecond);

void BM_SiftDetectVga(benchmark::State& state) {
  const Fixture& fx = fixture();
  const target::Detector detector;
  for (auto _ : state) {
    const auto d = detector.detect(fx.templ, *fx.frames[1].rgb(), fx.segs[1]);
    if (!d.found) state.SkipWithError("not found");
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_SiftDetectVga)->Unit(benchmark::kMillisecond);

}  // namespace
