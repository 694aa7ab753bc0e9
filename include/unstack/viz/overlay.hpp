// The overlay: a frame drawn the way unstack understands it.
//
// Segment outlines on the RGB image, the structure class of each region, the target highlighted,
// an arrow from each supporter to what it supports (solid orange: below, dashed cyan: side,
// dotted magenta: contain), the removal step number on each object, a legend, the title and the
// per-stage latency bar. Readable at 640x480. render_overlay() also returns what it drew, so tests
// (and tools) can check the picture against the scene.
#pragma once

#include <cstdint>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/viz/scene_view.hpp"

namespace unstack::viz {

/// The fixed colours of the overlay (RGB). Region outlines use other, hashed colours, which never
/// equal these.
namespace palette {
inline constexpr Rgb8 kTarget{0, 255, 0};        ///< target outline
inline constexpr Rgb8 kBelow{255, 140, 0};       ///< "below" arrows (solid)
inline constexpr Rgb8 kSide{0, 200, 255};        ///< "side" arrows (dashed)
inline constexpr Rgb8 kContain{255, 0, 255};     ///< "contain" arrows (dotted)
inline constexpr Rgb8 kStepFill{255, 230, 0};    ///< the disc a step number is written on
inline constexpr Rgb8 kStepText{0, 0, 0};
}  // namespace palette

/// The colour of arrows of `type` (kNone: grey).
[[nodiscard]] Rgb8 relation_colour(support::SupportType type) noexcept;

struct OverlayOptions {
  bool outlines = true;
  bool classes = true;   ///< name and structure class of each object region
  bool arrows = true;
  bool steps = true;
  bool legend = true;
  bool title = true;
  bool latency = true;   ///< the latency bar (when the view has latencies)
  double dim = 0.35;     ///< how much the RGB image is darkened under the drawing, 0..1
};

struct DrawnArrow {
  std::uint16_t supporter = 0, supported = 0;
  support::SupportType type = support::SupportType::kBelow;
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  ///< tail and head, pixels
};

struct DrawnStep {
  std::uint16_t id = 0;
  int step = 0;   ///< 1-based
  int x = 0, y = 0, radius = 0;  ///< the disc
};

/// What render_overlay() drew.
struct OverlayReport {
  std::vector<DrawnArrow> arrows;  ///< relations whose both regions are in the view
  std::vector<DrawnStep> steps;    ///< order entries whose region is in the view
  int outlined_regions = 0;
  bool target_outlined = false;
};

struct Overlay {
  RgbImage image;  ///< the size of the view's RGB image (or labels), 640x480 when both are empty
  OverlayReport report;
};

[[nodiscard]] Overlay render_overlay(const SceneView& view, const OverlayOptions& options = {});

}  // namespace unstack::viz
