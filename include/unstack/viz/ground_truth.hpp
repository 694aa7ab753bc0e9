// SceneViews from a synthetic scene's construction record: exact regions, structure classes,
// support relations and the removal order, to draw before (and to compare with) the pipeline.
#pragma once

#include <optional>
#include <string>

#include "unstack/synth/scene.hpp"
#include "unstack/viz/scene_view.hpp"

namespace unstack::viz {

/// The graspable object whose ground-truth removal order is longest (ties: lowest id), among the
/// objects visible in `labels`; nullopt when none is visible.
[[nodiscard]] std::optional<int> default_ground_truth_target(const synth::Scene& scene,
                                                             const LabelImage& labels);

/// The view of `scene` as rendered in (rgb, labels): one region per visible object (name "<kind>
/// <id>", its structure class, planes for floor, walls and tables), the kept edges of the target's
/// tree of support as relations and the ground-truth removal order (synth/ground_truth.hpp).
/// `target` nullopt: default_ground_truth_target(). A target that is not visible gives a view
/// without target, relations or order. target_state is "ground truth".
[[nodiscard]] SceneView ground_truth_view(const synth::Scene& scene, const RgbImage& rgb,
                                          const LabelImage& labels,
                                          std::optional<int> target = std::nullopt);

}  // namespace unstack::viz
