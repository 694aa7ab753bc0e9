// The product pipeline on synthetic sequences with exact ground truth (docs/SYNTH.md): a removal
// at n/4, an addition at n/2 while a hand passes (n/3 for n/4 frames), a move at 3n/4, camera
// shake every frame. The plan must be made once at the start and re-made exactly once per scene
// change, never for the hand; each plan's order must agree with the ground truth's for the scene
// of that frame; the graph runner must give the sequential runner's plans.
// The benchmark's 300-frame sequence must also give the ground truth's order at every plan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <vector>

#include "memory_source.hpp"
#include "synth_targets.hpp"
#include "test_support.hpp"
#include "unstack/pipeline/output.hpp"
#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/pipeline/plan_stage.hpp"
#include "unstack/pipeline/runner.hpp"
#include "unstack/pipeline/stages.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::pipeline {
namespace {

struct PlanEvent {
  std::uint64_t frame = 0;
  std::vector<std::uint16_t> order;   // region ids
  std::vector<int> order_gt;          // the same mapped to ground-truth object ids
  std::size_t cache_entries = 0;      // pair answers the plan stage keeps after this plan
  std::size_t regions = 0;            // regions of the plan's scene
};

// The ground-truth object under most of a region's pixels.
int gt_label_of(const Segmentation& seg, const LabelImage& gt, std::uint16_t id) {
  std::map<int, std::size_t> votes;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    if (seg.labels.data()[i] == id) ++votes[gt.data()[i]];
  }
  int best = 0;
  std::size_t n = 0;
  for (const auto& [l, c] : votes) {
    if (l != 0 && c > n) best = l, n = c;
  }
  return best;
}


struct RunOut {
  RunResult result;
  std::vector<PlanEvent> plans;
};

RunOut run_sequence(const synth::SynthRecording& rec, const std::vector<Frame>& frames, int target,
                 RunnerKind kind) {
  PipelineConfig cfg;
  cfg.calibration = rec.info().calibration;
  cfg.target = "label:" + std::to_string(target);
  const Pipeline p = make_frame_pipeline(cfg);
  testing::MemorySource src(rec.info(), frames);
  RunOptions o;
  o.runner = kind;
  o.threads = 2;
  RunOut run;
  run.result = pipeline::run(
      src, p,
      [&](const FrameContext& ctx) {
        if (!ctx.replanned()) return;
        const auto& out = ctx.at<PlanOut>();
        const auto& seg = *ctx.at<SceneSegmentation>().segmentation;
        PlanEvent e;
        e.frame = ctx.frame().sequence();
        e.order = out.plan->order;
        e.cache_entries = ctx.event().at("cache").at("entries").get<std::size_t>();
        e.regions = out.plan->regions.size();
        for (auto id : e.order) e.order_gt.push_back(gt_label_of(seg, *ctx.frame().labels(), id));
        run.plans.push_back(e);
      },
      o);
  return run;
}

// Checks what every run must give, for a run whose callers asserted its 4 plans (the first, one
// per change: removal, addition, move; none for the hand): the plans at or after their changes;
// each plan's order against the ground truth's for the scene it was made on.
// Asserted: the plan never proposes to remove an object that does not rest on the target
// (directly or through others) and always ends with the target, in the ground truth's relative
// order. Returns how many plans match the ground truth's order exactly (printed; how much of the
// order a plan finds depends on segmentation and the support model, measured by `unstack eval`,
// docs/EVAL.md).
std::size_t check_plans(const RunOut& run, const synth::SynthRecording& rec, std::size_t n_frames,
                        int target, std::uint64_t seed) {
  const auto& seq = rec.sequence();
  EXPECT_EQ(run.result.frames, n_frames);
  EXPECT_EQ(run.result.dropped, 0u);
  EXPECT_EQ(run.result.replans, 4u);
  EXPECT_EQ(run.plans[0].frame, 0u);
  std::vector<int> changes;
  for (const auto& e : seq.events) {
    if (e.type == synth::SequenceEvent::Type::kRemove || e.type == synth::SequenceEvent::Type::kAdd ||
        e.type == synth::SequenceEvent::Type::kMove) {
      changes.push_back(e.frame);
    }
  }
  std::sort(changes.begin(), changes.end());
  for (std::size_t k = 1; k < run.plans.size() && k - 1 < changes.size(); ++k) {
    EXPECT_GE(static_cast<int>(run.plans[k].frame), changes[k - 1]) << "re-plan " << k;
  }
  std::size_t exact = 0;
  for (const auto& e : run.plans) {
    const synth::Scene s = seq.at(static_cast<int>(e.frame));
    const auto gt = synth::support_plan(s.active_links(), target);
    EXPECT_FALSE(e.order_gt.empty());
    if (e.order_gt.empty()) continue;
    EXPECT_EQ(e.order_gt.back(), target) << "frame " << e.frame;
    std::size_t pos = 0;
    for (int id : e.order_gt) {
      const auto it = std::find(gt.removal_order.begin() + static_cast<long>(pos), gt.removal_order.end(), id);
      EXPECT_NE(it, gt.removal_order.end())
          << "seed " << seed << " frame " << e.frame << ": object " << id
          << " is not above the target or out of order";
      if (it != gt.removal_order.end()) pos = static_cast<std::size_t>(it - gt.removal_order.begin()) + 1;
    }
    exact += e.order_gt == gt.removal_order ? 1 : 0;
    std::printf("seed %llu frame %llu: order %zu of %zu objects%s\n",
                static_cast<unsigned long long>(seed), static_cast<unsigned long long>(e.frame),
                e.order_gt.size(), gt.removal_order.size(),
                e.order_gt == gt.removal_order ? " (exact)" : "");
  }
  return exact;
}

// Every frame of `rec`, rendered once.
std::vector<Frame> all_frames(const synth::SynthRecording& rec) {
  std::vector<Frame> frames;
  for (std::size_t i = 0; i < rec.size(); ++i) frames.push_back(rec.frame(i));
  return frames;
}

class Replan : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(Replan, OncePerSceneChangeAgreeingWithTheGroundTruth) {
  const std::uint64_t seed = GetParam();
  synth::SynthRecording rec({seed, synth::SceneKind::kSequence, 120});
  const std::vector<Frame> frames = all_frames(rec);
  const int target = testing::most_loaded_untouched_object(rec.sequence());
  ASSERT_NE(target, 0);

  const RunOut seq_run = run_sequence(rec, frames, target, RunnerKind::kSequential);
  if (seq_run.result.error) std::rethrow_exception(seq_run.result.error);
  ASSERT_EQ(seq_run.plans.size(), 4u);
  const std::size_t exact = check_plans(seq_run, rec, frames.size(), target, seed);
  RecordProperty("exact_orders", static_cast<int>(exact));
  // The pair cache keeps only answers about the current scene's regions: bounded by its pairs.
  for (const auto& e : seq_run.plans) {
    EXPECT_GT(e.cache_entries, 0u) << "frame " << e.frame;
    EXPECT_LE(e.cache_entries, e.regions * (e.regions - 1)) << "frame " << e.frame;
  }
  // Unchanged regions are not classified again: later plans hit the pair cache.
  ASSERT_TRUE(seq_run.result.counters.count("cache_hits"));
  EXPECT_GT(seq_run.result.counters.at("cache_hits"), 0u);

  // The graph runner (2 threads, as fast as possible) makes the same plans on the same frames.
  const RunOut graph_run = run_sequence(rec, frames, target, RunnerKind::kGraph);
  if (graph_run.result.error) std::rethrow_exception(graph_run.result.error);
  ASSERT_EQ(graph_run.plans.size(), seq_run.plans.size());
  for (std::size_t k = 0; k < seq_run.plans.size(); ++k) {
    EXPECT_EQ(graph_run.plans[k].frame, seq_run.plans[k].frame);
    EXPECT_EQ(graph_run.plans[k].order, seq_run.plans[k].order);
  }
}

// Issue 7's throughput sequence (tests/bench/bench_replan.cpp: synth:3:sequence, 300 frames, the
// target with most on it), through the graph runner as the benchmark runs it: exactly three
// re-plans after the first, and every plan gives the ground truth's removal order exactly.
// Release only: the 120-frame cases above run the same code under the sanitizers, where 300
// rendered frames take minutes.
TEST(ReplanBenchmarkSequence, EveryPlanGivesTheGroundTruthOrder) {
  if (unstack::testing::time_scale() > 1.0) GTEST_SKIP() << "Release only (sanitizer build)";
  synth::SynthRecording rec({3, synth::SceneKind::kSequence, 300});
  const std::vector<Frame> frames = all_frames(rec);
  const int target = testing::most_loaded_untouched_object(rec.sequence());
  ASSERT_NE(target, 0);
  const RunOut run = run_sequence(rec, frames, target, RunnerKind::kGraph);
  if (run.result.error) std::rethrow_exception(run.result.error);
  ASSERT_EQ(run.plans.size(), 4u);
  EXPECT_EQ(check_plans(run, rec, frames.size(), target, 3), 4u);
}

INSTANTIATE_TEST_SUITE_P(Synth, Replan, ::testing::Values(3ull, 19ull));

}  // namespace
}  // namespace unstack::pipeline
