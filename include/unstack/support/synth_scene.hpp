// Support scenes from synthetic frames, with the exact support class of every ordered region pair
// from the scene's construction record. Library unstack_support_synth (unstack_support +
// unstack_synth + unstack_depth), kept apart so unstack_synth, which needs unstack_support's
// relation types, does not depend on the scene builder.
#pragma once

#include <cstdint>
#include <vector>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/support/relations.hpp"
#include "unstack/support/scene.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/scene.hpp"

namespace unstack::support {

/// The structure class of a synthetic object in this module's terms.
[[nodiscard]] StructureClass structure_of(synth::StructureClass c) noexcept;

/// One RegionSpec per object of `scene` (label = object id): floor, walls and the table are
/// kPlane (the segmentation finds a table as its top plane), graspable objects kObject; structure
/// classes from the scene.
[[nodiscard]] std::vector<RegionSpec> synth_region_specs(const synth::Scene& scene);

/// The ground-truth regions of a synthetic frame: every object visible in `labels` (the frame's
/// ground-truth labels, RGB grid) over the depth stage's output of the same frame.
[[nodiscard]] Scene build_ground_truth_scene(const synth::Scene& scene, const LabelImage& labels,
                                             const DepthStageResult& depth,
                                             const SceneConfig& config = {});

/// truth[a * n + b]: how region b supports region a (kNone when it does not), from the scene's
/// active links (synth::support_class), for the regions of `support_scene` (labels = object ids).
[[nodiscard]] std::vector<SupportType> ground_truth_support(const synth::Scene& scene,
                                                            const Scene& support_scene);

/// Everything needed to train or evaluate on one synthetic frame.
struct SynthSupportSample {
  std::uint64_t seed = 0;
  synth::Scene scene;              ///< the scene model (objects, links, camera pose)
  Frame frame;                     ///< the rendered frame (raw disparity, RGB, labels, accel)
  DepthStageResult depth;          ///< the depth stage's output for it
  Scene regions;                   ///< the ground-truth regions
  std::vector<SupportType> truth;  ///< ground_truth_support(scene, regions)
};

/// Renders frame 0 of `synth:SEED:KIND` (sensor noise on, default options), runs the depth stage
/// (default config) and builds the ground-truth regions and classes. Deterministic.
[[nodiscard]] SynthSupportSample synth_support_sample(
    std::uint64_t seed, synth::SceneKind kind,
    const Calibration& calibration = Calibration::nyu_default(), const SceneConfig& config = {});

}  // namespace unstack::support
