// The segmenter's config as the commands run it, for the segmenter's tests: the library's
// defaults with the committed learned edge veto and region merge (config/models/).
#pragma once

#include "unstack/segment/edge_model.hpp"
#include "unstack/segment/region_model.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::testing {

inline SegmenterConfig commands_config() {
  SegmenterConfig c;
  c.edge_model = load_edge_model();
  c.region_model = load_region_model();
  return c;
}

}  // namespace unstack::testing
