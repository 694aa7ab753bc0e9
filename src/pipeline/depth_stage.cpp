#include "unstack/pipeline/depth_stage.hpp"

namespace unstack::pipeline {

DepthStage::DepthStage(const Calibration& calibration)
    : converter_(calibration.disparity), registrar_(calibration) {}

void DepthStage::process(FrameContext& ctx) const {
  const Frame& f = ctx.frame();
  RegisteredDepth out;
  if (f.raw_disparity()) {
    out.depth = registrar_.register_depth(converter_.convert(*f.raw_disparity()));
  } else if (f.metric_depth()) {
    out.depth = f.metric_depth_grid() == Grid::kRgbCamera
                    ? *f.metric_depth()
                    : registrar_.register_depth(*f.metric_depth());
  }
  out.valid_share = out.depth.empty() ? 0.0 : valid_share(out.depth);
  ctx.event()["valid_depth"] = out.valid_share;
  ctx.put(std::move(out));
}

}  // namespace unstack::pipeline
