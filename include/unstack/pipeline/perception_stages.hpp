// The perception stages of the product pipeline (stages.hpp composes them), in frame order:
//
//   depth (stateless)    raw disparity -> metres on the RGB grid             (depth_stage.hpp)
//   change (stateful)    the SceneMonitor: static / changing / settled / first (change module)
//   smooth (stateless)   hole filling, smoothing, normals, gravity — only on frames that re-plan
//   segment (stateful)   full segmentation on the first frame, incremental after a settled change,
//                        the previous segmentation reused on every other frame
//
// The change verdict decides how much work a frame costs: a static frame stops after `change`
// (everything downstream reuses what it has), a settled change pays for smoothing and an
// incremental re-segmentation of the changed area only. Stateless stages are const; the stateful
// ones keep their state in the stage object and see frames in order (stage.hpp).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string_view>

#include "unstack/change/change_detector.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/pipeline/stage.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::pipeline {

/// Output of ChangeStage.
struct SceneChange {
  change::MonitorVerdict verdict;
  /// Admission number of the reference frame `verdict.vs_reference` compares with (the frame of
  /// the previous re-plan); none on the first frame.
  std::optional<std::uint64_t> reference;
};

/// Output of SmoothStage, on frames whose verdict asks for a re-plan only.
struct SmoothedDepth {
  std::shared_ptr<const DepthStageResult> result;
};

/// Output of SegmentStage, on every frame: the segmentation in force and where it came from.
struct SceneSegmentation {
  std::shared_ptr<const Segmentation> segmentation;  ///< null until the first frame with depth
  /// The depth stage result the segmentation was made from (cloud, normals, gravity).
  std::shared_ptr<const DepthStageResult> depth;
  /// Version of each region id: bumped whenever the region was (re)segmented, so caches keyed by
  /// (id, version) stay valid exactly as long as the region is unchanged.
  std::shared_ptr<const std::map<std::uint16_t, std::uint64_t>> versions;
  bool fresh = false;        ///< segmented on this frame (else reused)
  bool incremental = false;  ///< ... incrementally
  std::size_t resegmented = 0;  ///< regions (re)segmented on this frame
};

/// Stateful: the scene monitor (change/change_detector.hpp) on the registered depth. Event fields
/// "scene" (first|static|changing|settled) and, when the frame differs from the plan's scene,
/// "changed": [{"x0","y0","x1","y1","pixels","nearer"}].
class ChangeStage {
 public:
  static constexpr bool kStateful = true;
  explicit ChangeStage(change::ChangeConfig config = {});
  [[nodiscard]] std::string_view name() const { return "change"; }
  void process(FrameContext& ctx);

 private:
  change::SceneMonitor monitor_;
  std::optional<std::uint64_t> reference_;
};

/// Stateless: the depth stage (depth/depth_stage.hpp) on frames that re-plan; nothing otherwise.
class SmoothStage {
 public:
  static constexpr bool kStateful = false;
  SmoothStage(const Calibration& calibration, DepthStageConfig config = {});
  [[nodiscard]] std::string_view name() const { return "smooth"; }
  void process(FrameContext& ctx) const;

 private:
  // Qualified: an unqualified DepthStage named unstack::pipeline::DepthStage (depth_stage.hpp, the
  // registration stage) in a file that included that header first and unstack::DepthStage (the
  // smoothing) elsewhere: two layouts of SmoothStage in one program, whose destructor then freed
  // garbage (found by ASan; tests/unit/pipeline/test_smooth_stage_layout.cpp).
  ::unstack::DepthStage stage_;
};

/// Stateful: segments the first frame, re-segments the changed area after a settled change (region
/// ids of unchanged regions stay), and hands the current segmentation on otherwise. Incremental
/// only when the change mask is relative to the frame the current segmentation was made from (a
/// background scene job can skip a superseded re-plan; then the frame is segmented in full).
/// Event fields "regions" (count) and "segmented" ("full", "incremental" or "reused").
class SegmentStage {
 public:
  static constexpr bool kStateful = true;
  SegmentStage(const Calibration& calibration, SegmenterConfig config = {});
  [[nodiscard]] std::string_view name() const { return "segment"; }
  void process(FrameContext& ctx);

 private:
  Segmenter segmenter_;
  SceneSegmentation current_;
  std::optional<std::uint64_t> segmented_from_;  // admission number of current_'s frame
  std::uint64_t next_version_ = 1;
};

}  // namespace unstack::pipeline
