// The best-IoU region of one ground-truth object, for the segmenter's tests on synthetic scenes
// (labels are the generator's object ids; evaluation.hpp scores the OSD convention instead).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>

#include "unstack/core/image.hpp"

namespace unstack::testing {

struct Best {
  std::uint16_t region = 0;
  double iou = 0;
};

/// The region of `labels` with the highest IoU against ground-truth object `id` of `gt`.
inline Best best_region(const LabelImage& labels, const LabelImage& gt, std::uint16_t id) {
  std::map<std::uint16_t, std::size_t> inter, area;
  std::size_t n = 0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const std::uint16_t l = labels.data()[i];
    if (l) ++area[l];
    if (gt.data()[i] != id) continue;
    ++n;
    if (l) ++inter[l];
  }
  Best b;
  for (const auto& [l, k] : inter) {
    const double iou = static_cast<double>(k) / static_cast<double>(area[l] + n - k);
    if (iou > b.iou) b = {l, iou};
  }
  return b;
}

}  // namespace unstack::testing
