#include "unstack/pipeline/stages.hpp"

#include "unstack/pipeline/depth_stage.hpp"

namespace unstack::pipeline {

Pipeline make_frame_pipeline(const Calibration& calibration) {
  Pipeline p;
  p.add(DepthStage(calibration));
  return p;
}

}  // namespace unstack::pipeline
