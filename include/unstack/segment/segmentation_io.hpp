// The files `unstack segment` writes per frame (format in docs/SEGMENTATION.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>

#include "unstack/core/frame.hpp"
#include "unstack/core/structure.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack {

/// The structure class of one region and the classifier's probability for it (classify/).
struct RegionStructure {
  std::uint16_t id = 0;
  StructureClass cls = StructureClass::kOther;
  double probability = 0.0;
};

/// Writes DIR/N.labels.png (16-bit ids, RGB grid, 0 = none), DIR/N.overlay.png and DIR/N.json,
/// N = `index` zero-padded to six digits. Regions listed in `structure` get "structure_class" and
/// "structure_probability" in N.json. Throws InputError naming the file that cannot be written.
void write_segmentation(const std::filesystem::path& dir, std::size_t index, const Frame& frame,
                        const Segmentation& segmentation,
                        std::span<const RegionStructure> structure = {});

}  // namespace unstack
