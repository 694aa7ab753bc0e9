#include "unstack/segment/edge_model.hpp"

namespace unstack {

const std::array<const char*, kEdgeFeatures>& edge_feature_names() {
  static const std::array<const char*, kEdgeFeatures> names = {"normal_angle_deg",
                                                               "pairs",
                                                               "contact",
                                                               "convexity_centroids",
                                                               "convexity_local",
                                                               "convexity_continuous",
                                                               "flat",
                                                               "fits_one_plane",
                                                               "one_plane_rms_ratio",
                                                               "planar_rms_ratio_a",
                                                               "planar_rms_ratio_b",
                                                               "step_ratio",
                                                               "colour_difference",
                                                               "depth",
                                                               "planar_count",
                                                               "face_count",
                                                               "coloured_share",
                                                               "log_pixels_min",
                                                               "log_pixels_max"};
  return names;
}

}  // namespace unstack
