// The depth stage: raw disparity (or metric depth) to metres registered on the RGB grid.
#pragma once

#include <string_view>

#include "unstack/core/calibration.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

/// Output of DepthStage: depth in metres on the RGB camera grid (0 = no reading).
struct RegisteredDepth {
  DepthImage depth;
  double valid_share = 0.0;  ///< share of RGB-grid pixels with a reading, 0..1
};

/// Stateless: converts and registers with tables built once; process() is const and safe to
/// call concurrently. Puts RegisteredDepth (empty image when the frame has no depth) and the
/// event field "valid_depth".
class DepthStage {
 public:
  static constexpr bool kStateful = false;
  explicit DepthStage(const Calibration& calibration);
  [[nodiscard]] std::string_view name() const { return "depth"; }
  void process(FrameContext& ctx) const;

 private:
  DisparityConverter converter_;
  DepthRegistrar registrar_;
};

}  // namespace unstack::pipeline
