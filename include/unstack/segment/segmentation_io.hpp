// The files `unstack segment` writes per frame (format in docs/SEGMENTATION.md).
#pragma once

#include <filesystem>

#include "unstack/core/frame.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack {

/// Writes DIR/N.labels.png (16-bit ids, RGB grid, 0 = none), DIR/N.overlay.png and DIR/N.json,
/// N = `index` zero-padded to six digits. Throws InputError naming the file that cannot be written.
void write_segmentation(const std::filesystem::path& dir, std::size_t index, const Frame& frame,
                        const Segmentation& segmentation);

}  // namespace unstack
