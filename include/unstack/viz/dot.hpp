// The tree of support and the removal order as a Graphviz DOT graph.
//
// One node per region that takes part in a relation or in the order ("box 5\nstep 2"), the target
// drawn bold green; one edge from each supporter to what it supports, styled by type like the
// overlay (below solid, side dashed, contain dotted), labelled with the probability when below 1.
#pragma once

#include <filesystem>
#include <string>

#include "unstack/viz/scene_view.hpp"

namespace unstack::viz {

/// The DOT text of the view's relations and order (images are not used). Deterministic.
[[nodiscard]] std::string support_dot(const SceneView& view);

/// Whether Graphviz's `dot` program is on PATH.
[[nodiscard]] bool graphviz_available();

/// Writes `dot_text` to `dot_path` (InputError when it cannot be written).
void write_dot(const std::string& dot_text, const std::filesystem::path& dot_path);

/// Renders DOT text to a PNG with `dot -Tpng`. Throws InputError naming `png_path` when Graphviz
/// is absent or fails.
void render_dot_png(const std::string& dot_text, const std::filesystem::path& png_path);

}  // namespace unstack::viz
