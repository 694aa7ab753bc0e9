// What a person sees, as command-line options shared by `replay` and `live`:
//   --overlay DIR    a PNG per plan event, DIR/frame-NNNNNN.png
//   --video FILE     every frame into an MP4 at the recording's frame rate
//   --dot FILE       the tree of support of the latest plan as Graphviz DOT (+ FILE.png)
//   --view           a window (keys: space, n, s, q; click an object to make it the target)
//   --paused         with --view: start paused on the first frame
// and ViewOutputs, the consumer that gets every output frame in order.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/frame.hpp"
#include "unstack/io/source.hpp"
#include "unstack/viz/scene_view.hpp"

namespace unstack::cli {

struct ViewOptions {
  std::string overlay_dir;
  std::string video;
  std::string dot;
  bool view = false;
  bool paused = false;
  std::string snapshot_dir = ".";
};

/// Adds --overlay, --video, --dot, --view, --paused and --snapshots to `app`.
void add_view_options(CLI::App& app, ViewOptions& options);

/// The consumer of a run's output frames: draws each frame once and hands the picture to every
/// output asked for. Call from one thread at a time, in frame order (the pipeline's sink).
class ViewOutputs {
 public:
  /// `info`: the source (its location names the scene in the overlays; a synth: source's ground
  /// truth is what on_frame(frame) draws). Throws InputError when an output cannot be created.
  ViewOutputs(const ViewOptions& options, const SourceInfo& info);
  ~ViewOutputs();
  ViewOutputs(const ViewOutputs&) = delete;
  ViewOutputs& operator=(const ViewOutputs&) = delete;

  /// Whether any output was asked for (when not, on_frame() does nothing).
  [[nodiscard]] bool active() const noexcept;

  /// One output frame with the view the pipeline made of it (adapter: the pipeline's outputs
  /// converted to a SceneView). `plan_event`: the frame carries a new plan.
  void on_frame(const Frame& frame, const viz::SceneView& view, bool plan_event);
  /// One output frame without a pipeline view: draws the source's ground truth. For a synth:
  /// source, the scene's regions, structure classes, tree of support and removal order (a plan
  /// event on the first frame, at each of the sequence's scene changes and whenever the plan
  /// changes); for a source with labels (OSD), the labelled regions; else the
  /// RGB image. The target is the clicked object (--view), else the default ground-truth target.
  void on_frame(const Frame& frame);

  /// Flushes and closes every output (also renders the DOT PNG). Idempotent.
  void finish();

  /// q / Esc in the viewer, or its window closed: the run should stop.
  [[nodiscard]] bool stop_requested() const noexcept;
  /// The object last clicked in the viewer (a label id), for the target stage.
  [[nodiscard]] std::optional<std::uint16_t> requested_target() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes the DOT graph of `view` to `path` and, when Graphviz is installed, renders it to `path`
/// with extension .png. Returns the PNG's path, or empty when Graphviz is absent.
std::string write_plan_dot(const std::string& path, const viz::SceneView& view);

}  // namespace unstack::cli
