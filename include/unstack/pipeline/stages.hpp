// The product's pipeline: the one composition of stages that `unstack live` and `unstack replay`
// both run, so that a stage added here reaches every way of running frames.
#pragma once

#include "unstack/core/calibration.hpp"
#include "unstack/pipeline/stage.hpp"

namespace unstack::pipeline {

/// The stages every frame goes through, in order, for frames of this calibration.
[[nodiscard]] Pipeline make_frame_pipeline(const Calibration& calibration);

}  // namespace unstack::pipeline
