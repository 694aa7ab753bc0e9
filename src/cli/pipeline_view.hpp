// The adapter from the pipeline's outputs of one frame to what the drawing code draws
// (viz/scene_view.hpp): regions and their structure classes, the target, the support relations of
// the plan in force and its order, the stage latencies.
#pragma once

#include "cli/view_options.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/viz/scene_view.hpp"

namespace unstack::cli {

[[nodiscard]] viz::SceneView scene_view_of(const pipeline::FrameContext& ctx);

/// Hands one output frame to the view outputs (--overlay, --video, --dot, --view): the pipeline's
/// own view (its segmentation, structure classes, target, relations and order) when it plans for a
/// target (--target), else what ViewOutputs draws from the source itself (a synthetic scene's
/// ground truth, a labelled recording's labels, the RGB image). Nothing is drawn when no output
/// was asked for.
void show(ViewOutputs& views, const pipeline::FrameContext& ctx);

}  // namespace unstack::cli
