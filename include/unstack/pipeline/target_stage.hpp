// The target stage: the target tracker (target/tracker.hpp) as a pipeline stage, after
// segmentation (perception_stages.hpp): found / tracked / lost per frame.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "unstack/pipeline/stage.hpp"
#include "unstack/target/spec.hpp"
#include "unstack/target/tracker.hpp"

namespace unstack::pipeline {

/// Output of TargetStage.
struct TargetOut {
  target::TargetState state;
};

/// Stateful: follows the target named by the spec. Event field "target" (TargetState::to_json()).
class TargetStage {
 public:
  static constexpr bool kStateful = true;
  /// @throws target::SpecError / the tracker's template errors (a missing or featureless template).
  TargetStage(const target::TargetSpec& spec, const std::string& templates_dir);
  [[nodiscard]] std::string_view name() const { return "target"; }
  void process(FrameContext& ctx);

 private:
  std::shared_ptr<target::TargetTracker> tracker_;
};

}  // namespace unstack::pipeline
