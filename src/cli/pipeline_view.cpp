#include "cli/pipeline_view.hpp"

#include "unstack/pipeline/perception_stages.hpp"
#include "unstack/pipeline/plan_stage.hpp"
#include "unstack/pipeline/target_stage.hpp"

namespace unstack::cli {

viz::SceneView scene_view_of(const pipeline::FrameContext& ctx) {
  viz::SceneView v;
  const Frame& f = ctx.frame();
  if (f.rgb()) v.rgb = *f.rgb();
  v.frame = static_cast<std::int64_t>(f.origin().index);
  v.title = f.origin().source + " frame " + std::to_string(f.origin().index);
  const auto* seg = ctx.get<pipeline::SceneSegmentation>();
  const auto* plan = ctx.get<pipeline::PlanOut>();
  if (seg != nullptr && seg->segmentation) {
    v.labels = seg->segmentation->labels;
    v.regions = viz::regions_from_labels(v.labels);
    for (auto& r : v.regions) {
      if (const Region* sr = seg->segmentation->find(r.id)) r.plane = sr->kind == RegionKind::kPlane;
      if (plan != nullptr && plan->structure) {
        const auto it = plan->structure->find(r.id);
        if (it != plan->structure->end()) {
          r.structure = it->second.name;
          r.probability = it->second.probability;
        }
      }
    }
  }
  if (const auto* t = ctx.get<pipeline::TargetOut>()) {
    v.target_state = target::to_string(t->state.status);
    if (!t->state.regions.empty()) v.target = t->state.regions.front();
  }
  if (plan != nullptr && plan->plan) {
    const plan::FramePlan& p = *plan->plan;
    if (!v.target) v.target = p.target;
    v.order = p.order;
    for (const auto& q : p.queries) {
      if (q.type == support::SupportType::kNone) continue;
      v.relations.push_back({q.supporter, q.supported, q.type, q.probability});
    }
  }
  return v;
}

void show(ViewOutputs& views, const pipeline::FrameContext& ctx) {
  if (!views.active()) return;
  const auto* seg = ctx.get<pipeline::SceneSegmentation>();
  if (seg != nullptr && seg->segmentation && ctx.get<pipeline::TargetOut>() != nullptr) {
    views.on_frame(ctx.frame(), scene_view_of(ctx), ctx.replanned());
  } else {
    views.on_frame(ctx.frame());
  }
}

}  // namespace unstack::cli
