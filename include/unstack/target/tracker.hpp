// Following the target from frame to frame: a stateful stage object (no threads, call update()
// once per frame, in order).
//
// Per frame, cheaply: the previous target mask is carried to the new frame by the median optical
// flow of a few points inside it (pyramidal Lucas-Kanade in a window around the target), and the
// regions of the new segmentation that lie mostly inside the carried mask become the target (so a
// region id that the incremental segmentation kept is followed by identity, and renumbered or
// re-split regions by overlap). The full SIFT detection runs only when this loses confidence (too
// little of the target is seen again, the flow points are lost) or the image changed around the
// target; a target that is not seen again is `lost`, with its last known position, and is looked
// for again (SIFT every `lost_retry_frames` frames) until it comes back.
//
// The appearance model for re-detection is the template (template:NAME) or, for region and pixel
// targets, a crop of the target taken when it was first seen. label:N targets are read from the
// frame's ground-truth labels every frame.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/frame.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/target/detector.hpp"
#include "unstack/target/spec.hpp"

namespace unstack::target {

enum class TrackStatus : std::uint8_t {
  kFound,    ///< detected this frame (SIFT, or resolved from the spec / the labels)
  kTracked,  ///< followed from the previous frame without a detection
  kLost,     ///< not seen this frame (covered, out of view, removed, or never found)
};
const char* to_string(TrackStatus s);

/// The target as the tracker sees it in one frame.
struct TargetState {
  std::uint64_t frame = 0;  ///< Frame::sequence()
  TrackStatus status = TrackStatus::kLost;
  std::string method;  ///< "sift", "spec", "labels", "overlap", "none"
  double confidence = 0.0;  ///< 0..1: detection inlier ratio, or the share of the target seen again
  int inliers = 0;           ///< SIFT inliers (when it ran this frame)
  double inlier_ratio = 0.0;
  int matches = 0;
  std::vector<std::uint16_t> regions;  ///< target region ids in this frame's segmentation
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  ///< bbox (pixels, inclusive); the last known one when lost
  std::size_t pixels = 0;                ///< target pixels this frame (0 when lost)
  bool ever_found = false;               ///< whether a last known position exists
  double ms = 0.0;         ///< time spent in update(), milliseconds
  bool sift_ran = false;   ///< whether the full detection ran this frame
  std::string note;        ///< why (lost: "covered or out of view", "not found: 3 inliers < 8")

  [[nodiscard]] nlohmann::json to_json() const;
};

struct TrackerConfig {
  DetectorConfig detector;
  /// Tracked while at least this share of the reference target area is seen again.
  double min_visible = 0.6;
  /// A region joins the tracked target when this share of its pixels lies inside the carried mask.
  double min_region_inside = 0.5;
  /// The reference mask (what a fully seen target looks like) is refreshed when the seen share is
  /// at least this.
  double refresh_visible = 0.85;
  /// The image changed around the target when this share of the window's pixels changed by more
  /// than change_grey grey levels (then SIFT verifies, when an appearance model exists).
  double change_share = 0.12;
  int change_grey = 40;
  /// Optical flow: points tracked, minimum surviving share, forward-backward tolerance (pixels).
  int flow_points = 24;
  double min_flow_share = 0.4;
  double flow_fb_px = 1.0;
  /// While lost, SIFT runs on every n-th frame (1 = every frame).
  int lost_retry_frames = 3;
  /// Window around the target for flow and change checks: bbox grown by this many pixels.
  int window_margin = 24;
};

/// Throws TemplateError (template spec: missing, unreadable or featureless template) from the
/// constructor; never throws from update() for a frame it can read (no RGB: lost with a note).
class TargetTracker {
 public:
  TargetTracker(TargetSpec spec, TrackerConfig config = {},
                std::string templates_dir = default_templates_dir());
  /// A template given directly (tests, tools).
  TargetTracker(TargetSpec spec, Template templ, TrackerConfig config = {});
  ~TargetTracker();
  TargetTracker(TargetTracker&&) noexcept;
  TargetTracker& operator=(TargetTracker&&) noexcept;

  /// The target in `frame`, segmented as `seg` (labels on the RGB grid).
  TargetState update(const Frame& frame, const Segmentation& seg);

  [[nodiscard]] const TargetSpec& spec() const noexcept;
  /// The last state update() returned (nothing before the first call).
  [[nodiscard]] const std::optional<TargetState>& last() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unstack::target
