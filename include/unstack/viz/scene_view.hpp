// What the drawing code draws: a plain description of one frame as unstack understands it.
//
// Everything in src/viz depends on these types only. Other modules' results (segmentation,
// structure classes, target tracking, support inference, the plan) are converted into a SceneView
// by an adapter; ground_truth.hpp builds one from a synthetic scene's construction record.
// Pixel coordinates are on the RGB grid (x right, y down), region ids are label values (>= 1).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::viz {

/// One region of the frame.
struct RegionView {
  std::uint16_t id = 0;        ///< the value of its pixels in SceneView::labels
  std::string name;            ///< shown on the overlay and in the DOT graph, e.g. "box 5"
  std::string structure;       ///< structure class name ("graspable", "furniture", ...); may be empty
  double probability = 1.0;    ///< confidence in `structure`, [0, 1]; shown when below 1
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< bounding box, inclusive, pixels
  int anchor_x = 0, anchor_y = 0;      ///< where arrows and the step number attach (inside it)
  bool plane = false;          ///< a large plane (floor, wall, table top): drawn more quietly
};

/// `supporter` holds `supported` (support/relations.hpp direction): the arrow points from the
/// supporter to what it supports.
struct RelationView {
  std::uint16_t supporter = 0;
  std::uint16_t supported = 0;
  support::SupportType type = support::SupportType::kBelow;
  double probability = 1.0;
};

/// Time one pipeline stage took on this frame.
struct StageLatency {
  std::string name;
  double ms = 0.0;
};

struct SceneView {
  RgbImage rgb;       ///< may be empty (then the overlay is drawn on black, the labels' size)
  LabelImage labels;  ///< RGB grid, 0 = none; may be empty (no outlines)
  std::vector<RegionView> regions;
  std::optional<std::uint16_t> target;
  std::string target_state;  ///< e.g. "tracked", "lost", "ground truth"; shown next to the target
  std::vector<RelationView> relations;
  /// Removal order, first removed first, usually ending with the target. Step k (1-based) is
  /// order[k - 1].
  std::vector<std::uint16_t> order;
  std::vector<StageLatency> latencies;
  std::string title;        ///< top line of the overlay, e.g. "synth:3:sequence frame 12"
  std::int64_t frame = -1;  ///< frame index in the recording, -1 when unknown

  /// The region with this id, or nullptr.
  [[nodiscard]] const RegionView* find(std::uint16_t id) const noexcept;
  /// 1-based removal step of `id`, 0 when it is not in the order.
  [[nodiscard]] int step_of(std::uint16_t id) const noexcept;
  /// The label at pixel (x, y), 0 outside the image or without labels.
  [[nodiscard]] std::uint16_t label_at(int x, int y) const noexcept;
};

/// One RegionView per label value present in `labels` (id order): bounding box, and an anchor on
/// the pixel farthest from the region's border (always inside the region, also for a ring or an
/// L shape). Names are "region <id>", structure empty.
[[nodiscard]] std::vector<RegionView> regions_from_labels(const LabelImage& labels);

}  // namespace unstack::viz
