#include "unstack/pipeline/plan_stage.hpp"
#include "unstack/pipeline/target_stage.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "unstack/classify/structure.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/core/error.hpp"
#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/support/scene.hpp"
#include "unstack/plan/scene_plan.hpp"

namespace unstack::pipeline {

namespace {

using Versions = std::map<std::uint16_t, std::uint64_t>;

// Answers classify(a, b) (scene indices) from the scene's classifier, remembering every answer by
// (id, version) of both regions across frames.
class CachedClassifier final : public support::PairClassifier {
 public:
  using Key = std::tuple<std::uint16_t, std::uint64_t, std::uint16_t, std::uint64_t>;
  CachedClassifier(support::PairClassifier& base, std::vector<std::uint16_t> labels,
                   std::vector<std::uint64_t> versions, std::map<Key, support::PairResult>& cache,
                   PairCacheStats& stats)
      : base_(base),
        labels_(std::move(labels)),
        versions_(std::move(versions)),
        cache_(cache),
        stats_(stats) {}

  support::PairResult classify(support::RegionId a, support::RegionId b) override {
    const Key key{labels_[a], versions_[a], labels_[b], versions_[b]};
    if (auto it = cache_.find(key); it != cache_.end()) {
      ++stats_.hits;
      ++hits_;
      return it->second;
    }
    ++stats_.misses;
    ++misses_;
    const support::PairResult r = base_.classify(a, b);
    cache_.emplace(key, r);
    return r;
  }
  std::uint64_t hits_ = 0, misses_ = 0;

 private:
  support::PairClassifier& base_;
  std::vector<std::uint16_t> labels_;
  std::vector<std::uint64_t> versions_;
  std::map<Key, support::PairResult>& cache_;
  PairCacheStats& stats_;
};

// The segmentation with the target's regions merged into the first of them (the tracker merges
// regions of a target that segmentation split).
Segmentation merge_regions(const Segmentation& seg, const std::vector<std::uint16_t>& ids) {
  if (ids.size() < 2) return seg;
  std::vector<std::uint16_t> map(65536);
  for (std::size_t i = 0; i < map.size(); ++i) map[i] = static_cast<std::uint16_t>(i);
  for (std::uint16_t id : ids) map[id] = ids.front();
  std::vector<std::uint16_t> px(seg.labels.data(), seg.labels.data() + seg.labels.size());
  for (auto& v : px) v = map[v];
  Segmentation out = seg;
  out.labels = LabelImage(seg.labels.width(), seg.labels.height(), std::move(px));
  std::erase_if(out.regions, [&](const Region& r) {
    return r.id != ids.front() && map[r.id] == ids.front();
  });
  return out;
}

}  // namespace

struct PlanStage::State {
  // (supported id, version, supporter id, version) -> answer, across frames
  std::map<CachedClassifier::Key, support::PairResult> pairs;
  PairCacheStats cache;
  std::shared_ptr<const plan::FramePlan> plan;
  std::shared_ptr<const Segmentation> planned_segmentation;
  std::vector<std::uint16_t> planned_target;
};

void SceneGeometryStage::process(FrameContext& ctx) {
  const auto& seg = ctx.at<SceneSegmentation>();
  if (seg.segmentation && seg.depth && seg.segmentation != current_.of) {
    current_.scene = std::make_shared<const support::Scene>(support::build_scene(*seg.segmentation, *seg.depth));
    current_.of = seg.segmentation;
  }
  ctx.put(current_);
}

PairCacheStats PlanStage::cache_stats() const noexcept { return state_->cache; }

PlanStage::PlanStage(PlanStageConfig config)
    : config_(std::move(config)), state_(std::make_shared<State>()) {
  if (config_.model != SupportModelKind::kGeometric) {
    learned_ = std::make_shared<const classify::LearnedSupportModel>(
        classify::LearnedSupportModel::load(
            classify::model_in(config_.models_dir, classify::default_support_model())));
  }
}

void PlanStage::process(FrameContext& ctx) {
  State& st = *state_;
  const auto& seg = ctx.at<SceneSegmentation>();
  const TargetOut* tgt = ctx.get<TargetOut>();
  const auto& structure = ctx.at<SceneStructure>();
  PlanOut out{st.plan, structure.classes, false};
  auto keep = [&](const char* why) {
    ctx.event()["plan_state"] = why;
    if (st.plan) ctx.event()["order"] = st.plan->order;
    ctx.put(std::move(out));
  };
  if (!seg.segmentation || !seg.depth) return keep("no-scene");

  const bool new_scene = seg.segmentation != st.planned_segmentation;
  if (tgt == nullptr) {
    st.planned_segmentation = seg.segmentation;
    return keep("no-target");
  }
  if (tgt->state.status == target::TrackStatus::kLost || tgt->state.regions.empty()) {
    return keep("target-lost");
  }
  std::vector<std::uint16_t> target_regions = tgt->state.regions;
  std::sort(target_regions.begin(), target_regions.end());
  // Same segmentation: re-plan only when the target is now elsewhere (none of the regions it was
  // planned on). A target whose region set only gains or loses a fragment from frame to frame (a
  // small split region, camera shake at its border) keeps its plan.
  if (!new_scene && st.plan) {
    const bool overlaps = std::any_of(target_regions.begin(), target_regions.end(), [&](auto id) {
      return std::binary_search(st.planned_target.begin(), st.planned_target.end(), id);
    });
    if (overlaps) return keep("kept");
  }

  // Re-plan: the scene of this segmentation (target regions merged) with the structure classes,
  // the configured model over it behind the pair cache, and the planner.
  // A target in one region: the scene built with the segmentation (SceneGeometryStage); a split
  // one: its regions merged first.
  const SceneGeometry* geometry = ctx.get<SceneGeometry>();
  support::Scene scene =
      target_regions.size() == 1 && geometry != nullptr && geometry->of == seg.segmentation
          ? *geometry->scene
          : support::build_scene(merge_regions(*seg.segmentation, target_regions), *seg.depth);
  const std::uint16_t target_id = target_regions.front();
  std::vector<std::uint16_t> labels;
  std::vector<std::uint64_t> versions;
  for (support::RegionId i = 0; i < scene.size(); ++i) {
    auto& r = scene.regions[i];
    if (structure.classes && structure.of == seg.segmentation) {
      if (const auto sc = structure.classes->find(r.label); sc != structure.classes->end()) {
        r.structure = classify::to_support(sc->second.cls);
      }
    }
    if (r.label == target_id) r.structure = support::StructureClass::kGraspable;
    labels.push_back(r.label);
    std::uint64_t v = 0;
    if (r.label == target_id) {
      for (std::uint16_t id : target_regions) v = v * 1000003u + seg.versions->at(id);
    } else {
      v = seg.versions->at(r.label);
    }
    versions.push_back(v);
  }
  classify::SceneSupportModel model(scene, config_.model, learned_.get());
  CachedClassifier cached(model.classifier(), labels, versions, st.pairs, st.cache);
  std::shared_ptr<const plan::FramePlan> plan;
  try {
    plan = std::make_shared<const plan::FramePlan>(
        plan::plan_scene(scene, target_id, cached, config_.options));
  } catch (const plan::PlanError& e) {
    // This frame cannot be planned (e.g. the target's region has no depth): say so, keep the
    // plan in force and the stream running.
    ctx.event()["plan_error"] = e.what();
    ctx.count("plan_errors");
    return keep("error");
  }
  ctx.count("cache_hits", cached.hits_);
  ctx.count("classifier_calls", cached.misses_);
  // Drop the answers about regions that are gone or have changed since: versions only grow, so
  // they would never be asked for again and would pile up over a long run.
  {
    std::map<std::uint16_t, std::uint64_t> current;
    for (std::size_t i = 0; i < labels.size(); ++i) current[labels[i]] = versions[i];
    const auto is_current = [&](std::uint16_t id, std::uint64_t v) {
      const auto it = current.find(id);
      return it != current.end() && it->second == v;
    };
    std::erase_if(st.pairs, [&](const auto& kv) {
      const auto& [ia, va, ib, vb] = kv.first;
      return !is_current(ia, va) || !is_current(ib, vb);
    });
    st.cache.entries = st.pairs.size();
  }
  st.plan = plan;
  st.planned_segmentation = seg.segmentation;
  st.planned_target = target_regions;
  out.plan = plan;
  out.fresh = true;
  ctx.mark_replan();
  ctx.event()["plan_state"] = "new";
  ctx.event()["plan"] = nlohmann::json::parse(plan::to_json(*plan).dump());
  ctx.event()["order"] = plan->order;
  ctx.event()["cache"] = {
      {"hits", cached.hits_}, {"calls", cached.misses_}, {"entries", st.cache.entries}};
  ctx.put(std::move(out));
}

}  // namespace unstack::pipeline
