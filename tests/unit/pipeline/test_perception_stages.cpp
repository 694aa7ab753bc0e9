// The perception stages composed as the product composes them (stages.hpp), on a synthetic
// sequence with exact ground truth: segmentation runs in full on the first frame, incrementally
// once per settled scene change, and is reused on every other frame; region versions change only
// for regions the change touched.
#include <gtest/gtest.h>

#include <map>
#include <vector>

#include "memory_source.hpp"
#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/pipeline/runner.hpp"
#include "unstack/pipeline/stages.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::pipeline {
namespace {

TEST(PerceptionStages, SegmentOnlyWhenTheSceneSettledAfterAChange) {
  synth::SynthRecording rec({3, synth::SceneKind::kSequence, 120});
  std::vector<Frame> frames;
  for (std::size_t i = 0; i < rec.size(); ++i) frames.push_back(rec.frame(i));
  PipelineConfig cfg;
  cfg.calibration = rec.info().calibration;
  const Pipeline p = make_frame_pipeline(cfg);
  testing::MemorySource src(rec.info(), frames);
  RunOptions o;
  o.runner = RunnerKind::kSequential;
  std::vector<std::string> how;
  std::vector<std::map<std::uint16_t, std::uint64_t>> versions;
  std::vector<LabelImage> labels;
  std::vector<MaskImage> masks;
  std::vector<std::string> scene;
  const auto r = run(
      src, p,
      [&](const FrameContext& ctx) {
        how.push_back(ctx.event()["segmented"].get<std::string>());
        scene.push_back(ctx.event()["scene"].get<std::string>());
        const auto& s = ctx.at<SceneSegmentation>();
        ASSERT_NE(s.segmentation, nullptr);
        ASSERT_NE(s.versions, nullptr);
        EXPECT_EQ(s.versions->size(), s.segmentation->regions.size());
        versions.push_back(*s.versions);
        labels.push_back(s.segmentation->labels);
        masks.push_back(ctx.at<SceneChange>().verdict.vs_reference.mask);
        EXPECT_EQ(ctx.get<SmoothedDepth>() != nullptr, s.fresh) << ctx.frame().sequence();
      },
      o);
  if (r.error) std::rethrow_exception(r.error);
  ASSERT_EQ(how.size(), frames.size());
  EXPECT_EQ(how[0], "full");
  EXPECT_EQ(scene[0], "first");
  std::vector<std::size_t> incremental;
  for (std::size_t i = 1; i < how.size(); ++i) {
    if (how[i] == "incremental") incremental.push_back(i);
    else EXPECT_EQ(how[i], "reused") << i;
    EXPECT_EQ(how[i] == "incremental", scene[i] == "settled") << i;
  }
  ASSERT_EQ(incremental.size(), 3u);  // removal, addition, move; the hand re-plans nothing
  // Versions: a region the change mask did not touch, whose pixels are exactly those it had,
  // keeps its version; a region whose pixels changed has a new one. Some regions survive every
  // change.
  for (std::size_t k : incremental) {
    std::map<std::uint16_t, bool> same;  // id -> pixels identical before and after, untouched
    const LabelImage& a = labels[k - 1];
    const LabelImage& b = labels[k];
    ASSERT_EQ(masks[k].size(), a.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      const auto pa = a.data()[i], pb = b.data()[i];
      if (pb != 0 && !same.count(pb)) same[pb] = true;
      if (masks[k].data()[i] && pa != 0) same[pa] = false;
      if (pa != pb) {
        if (pa != 0) same[pa] = false;
        if (pb != 0) same[pb] = false;
      }
    }
    std::size_t kept = 0;
    for (const auto& [id, v] : versions[k]) {
      const auto it = versions[k - 1].find(id);
      const bool unchanged = it != versions[k - 1].end() && same.count(id) && same.at(id);
      if (unchanged) {
        EXPECT_EQ(v, it->second) << "frame " << k << " region " << id << " unchanged, new version";
        ++kept;
      } else if (it != versions[k - 1].end()) {
        EXPECT_NE(v, it->second) << "frame " << k << " region " << id << " changed, same version";
      }
    }
    EXPECT_GT(kept, 0u) << "frame " << k;
  }
  EXPECT_EQ(r.counters.at("static_frames") + r.counters.at("changing_frames") + 4, frames.size());
}

TEST(PerceptionStages, DepthLevelIsRegistrationOnly) {
  PipelineConfig cfg;
  cfg.level = PipelineLevel::kDepth;
  const Pipeline p = make_frame_pipeline(cfg);
  ASSERT_EQ(p.stages().size(), 1u);
  EXPECT_EQ(p.stages()[0].name, "depth");
  PipelineConfig full;
  const Pipeline q = make_frame_pipeline(full);
  std::vector<std::string> names;
  for (const auto& s : q.stages()) names.push_back(s.name);
  // No target: nothing is planned, so no support scene is built.
  EXPECT_EQ(names, (std::vector<std::string>{"depth", "change", "smooth", "segment", "structure",
                                             "plan"}));
  PipelineConfig targeted;
  targeted.target = "px:320,240";
  std::vector<std::string> with_target;
  const Pipeline t = make_frame_pipeline(targeted);
  for (const auto& s : t.stages()) with_target.push_back(s.name);
  EXPECT_EQ(with_target, (std::vector<std::string>{"depth", "change", "smooth", "segment",
                                                    "structure", "geometry", "target", "plan"}));
  // Re-segmenting in the background: the three scene stages are one stage of the frame path.
  targeted.async_scene = true;
  std::vector<std::string> async_names;
  const Pipeline a = make_frame_pipeline(targeted);
  for (const auto& s : a.stages()) async_names.push_back(s.name);
  EXPECT_EQ(async_names, (std::vector<std::string>{"depth", "change", "scene", "target", "plan"}));
}

}  // namespace
}  // namespace unstack::pipeline
