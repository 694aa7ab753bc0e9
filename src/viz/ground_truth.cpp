#include "unstack/viz/ground_truth.hpp"

#include <set>

#include "unstack/synth/ground_truth.hpp"

namespace unstack::viz {

namespace {

std::set<int> visible_ids(const LabelImage& labels) {
  std::vector<char> seen(65536, 0);
  for (const std::uint16_t l : labels.pixels()) seen[l] = 1;
  std::set<int> ids;
  for (std::size_t l = 1; l < seen.size(); ++l) {
    if (seen[l]) ids.insert(static_cast<int>(l));
  }
  return ids;
}

bool valid_object(const synth::Scene& scene, int id) {
  return id >= 1 && static_cast<std::size_t>(id) <= scene.objects.size();
}

}  // namespace

std::optional<int> default_ground_truth_target(const synth::Scene& scene, const LabelImage& labels) {
  const std::set<int> visible = visible_ids(labels);
  const auto links = scene.active_links();
  std::optional<int> best;
  std::size_t best_len = 0;
  for (const int id : visible) {
    if (!valid_object(scene, id)) continue;
    const synth::SceneObject& o = scene.object(id);
    if (!o.present || o.structure != synth::StructureClass::kGraspable) continue;
    const std::size_t len = synth::support_plan(links, id).removal_order.size();
    if (!best || len > best_len) {
      best = id;
      best_len = len;
    }
  }
  return best;
}

SceneView ground_truth_view(const synth::Scene& scene, const RgbImage& rgb, const LabelImage& labels,
                            std::optional<int> target) {
  SceneView v;
  v.rgb = rgb;
  v.labels = labels;
  v.regions = regions_from_labels(labels);
  for (RegionView& r : v.regions) {
    if (!valid_object(scene, r.id)) continue;
    const synth::SceneObject& o = scene.object(r.id);
    r.name = std::string(synth::to_string(o.kind)) + " " + std::to_string(o.id);
    r.structure = synth::to_string(o.structure);
    r.plane = o.structure == synth::StructureClass::kFloor ||
              o.structure == synth::StructureClass::kWall || o.kind == synth::ObjectKind::kTable;
  }
  if (!target) target = default_ground_truth_target(scene, labels);
  if (!target || v.find(static_cast<std::uint16_t>(*target)) == nullptr) return v;
  v.target = static_cast<std::uint16_t>(*target);
  v.target_state = "ground truth";
  const synth::SupportPlan plan = synth::support_plan(scene.active_links(), *target);
  for (const synth::TreeEdge& e : plan.tree) {
    v.relations.push_back({static_cast<std::uint16_t>(e.parent), static_cast<std::uint16_t>(e.child),
                           e.type, 1.0});
  }
  for (const int id : plan.removal_order) v.order.push_back(static_cast<std::uint16_t>(id));
  return v;
}

}  // namespace unstack::viz
