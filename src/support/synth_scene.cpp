// Support scenes from synthetic frames (support/synth_scene.hpp).
#include "unstack/support/synth_scene.hpp"

#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::support {

StructureClass structure_of(synth::StructureClass c) noexcept {
  switch (c) {
    case synth::StructureClass::kFloor:
      return StructureClass::kFloor;
    case synth::StructureClass::kWall:
      return StructureClass::kWall;
    case synth::StructureClass::kFurniture:
      return StructureClass::kFurniture;
    case synth::StructureClass::kGraspable:
      return StructureClass::kGraspable;
    case synth::StructureClass::kOther:
      return StructureClass::kOther;
  }
  return StructureClass::kUnknown;
}

std::vector<RegionSpec> synth_region_specs(const synth::Scene& scene) {
  std::vector<RegionSpec> specs;
  specs.reserve(scene.objects.size());
  for (const auto& o : scene.objects) {
    const bool plane = o.structure == synth::StructureClass::kFloor ||
                       o.structure == synth::StructureClass::kWall ||
                       o.structure == synth::StructureClass::kFurniture;
    specs.push_back(RegionSpec{static_cast<std::uint16_t>(o.id),
                               plane ? RegionKind::kPlane : RegionKind::kObject,
                               structure_of(o.structure)});
  }
  return specs;
}

Scene build_ground_truth_scene(const synth::Scene& scene, const LabelImage& labels,
                               const DepthStageResult& depth, const SceneConfig& config) {
  const auto specs = synth_region_specs(scene);
  return build_scene_from_labels(labels, depth, specs, config);
}

std::vector<SupportType> ground_truth_support(const synth::Scene& scene,
                                              const Scene& support_scene) {
  const auto links = scene.active_links();
  const std::size_t n = support_scene.size();
  std::vector<SupportType> truth(n * n, SupportType::kNone);
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = 0; b < n; ++b) {
      if (a == b) continue;
      truth[a * n + b] = synth::support_class(links, support_scene.regions[a].label,
                                              support_scene.regions[b].label);
    }
  }
  return truth;
}

SynthSupportSample synth_support_sample(std::uint64_t seed, synth::SceneKind kind,
                                        const Calibration& calibration, const SceneConfig& config) {
  const synth::SynthRecording rec(synth::SynthSpec{seed, kind, 1}, calibration);
  SynthSupportSample s{seed, rec.sequence().at(0), rec.frame(0), {}, {}, {}};
  const DepthStage stage(calibration);
  s.depth = stage.process(s.frame);
  if (!s.frame.labels()) throw std::logic_error("synth_support_sample: frame without labels");
  s.regions = build_ground_truth_scene(s.scene, *s.frame.labels(), s.depth, config);
  s.truth = ground_truth_support(s.scene, s.regions);
  return s;
}

}  // namespace unstack::support
