// The live viewer: an OpenCV window showing the overlay of each frame, with the per-stage latency
// bar, and keys:
//   space  pause / resume          n or .  one frame forward while paused
//   s      save a snapshot PNG      q or Esc  stop the run
//   left click on an object: make it the target (requested_target()).
//
// Threading: the window lives on the viewer's own thread (OpenCV's GUI backends want every call
// from one thread; the pipeline's sink may run on any worker). on_frame() hands the overlay over
// and returns, except while paused, when it blocks until resumed, stepped or stopped, so a paused
// viewer holds the pipeline. Without a display (no DISPLAY, or the X server cannot be reached) the
// viewer runs headless: no window, on_frame() does nothing, the other outputs are unaffected.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "unstack/viz/sinks.hpp"

namespace unstack::viz {

/// Whether a window can be opened: DISPLAY is set and its X server answers.
[[nodiscard]] bool display_available();

struct ViewerOptions {
  std::string window = "unstack";
  bool start_paused = false;            ///< wait on the first frame until space or n
  std::filesystem::path snapshot_dir = ".";  ///< where `s` writes snapshot-NNNNNN-K.png
};

class Viewer final : public SceneSink {
 public:
  explicit Viewer(ViewerOptions options = {});
  ~Viewer() override;
  Viewer(const Viewer&) = delete;
  Viewer& operator=(const Viewer&) = delete;

  /// False when running headless.
  [[nodiscard]] bool has_window() const noexcept;
  void on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                bool plan_event) override;
  /// Closes the window and joins the viewer thread.
  void finish() override;

  /// q or Esc was pressed, or the window was closed.
  [[nodiscard]] bool quit_requested() const noexcept;
  /// The region last clicked (a label id of the frame on screen), if any.
  [[nodiscard]] std::optional<std::uint16_t> requested_target() const noexcept;
  /// Paused (and not stopping). on_frame() also returns while paused when the target was clicked,
  /// so the caller can draw the same frame again for the new target.
  [[nodiscard]] bool paused() const noexcept;
  /// Snapshots written so far.
  [[nodiscard]] std::size_t snapshots() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace unstack::viz
