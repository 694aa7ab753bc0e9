// Consumers of SceneViews: one call per output frame, in frame order, from one thread at a time.
//
//  - OverlayDirSink: a PNG per plan event, DIR/frame-NNNNNN.png (NNNNNN = the frame index);
//  - VideoSink: every frame into an MP4 (OpenCV VideoWriter, MPEG-4 part 2 'mp4v'), at a fixed
//    frame rate, with the current plan drawn on it;
//  - DotSink: the DOT graph of the latest plan into FILE, and FILE with extension .png next to it
//    when Graphviz is installed;
//  - Viewer (viewer.hpp): a window.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "unstack/core/frame.hpp"
#include "unstack/viz/overlay.hpp"
#include "unstack/viz/scene_view.hpp"

namespace unstack::viz {

class SceneSink {
 public:
  virtual ~SceneSink() = default;
  /// One output frame. `plan_event`: this frame carries a new plan (the first frame always does).
  virtual void on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                        bool plan_event) = 0;
  /// Flushes and closes the outputs. Called once, after the last frame.
  virtual void finish() {}
};

/// Writes DIR/frame-NNNNNN.png per plan event. Creates DIR; InputError when it cannot.
class OverlayDirSink final : public SceneSink {
 public:
  explicit OverlayDirSink(std::filesystem::path dir);
  void on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                bool plan_event) override;
  [[nodiscard]] std::size_t written() const noexcept { return written_; }

 private:
  std::filesystem::path dir_;
  std::size_t written_ = 0;
};

/// Writes every frame to an MP4 file at `fps`. The file is opened on the first frame (its size);
/// InputError when OpenCV cannot open it or a later frame has another size.
class VideoSink final : public SceneSink {
 public:
  VideoSink(std::filesystem::path path, double fps);
  ~VideoSink() override;
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;
  void on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                bool plan_event) override;
  void finish() override;
  [[nodiscard]] std::size_t written() const noexcept { return written_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t written_ = 0;
};

/// Writes the DOT graph of each plan event's view to `path` (the latest one wins) and renders it
/// to `path` with extension .png when Graphviz is installed.
class DotSink final : public SceneSink {
 public:
  explicit DotSink(std::filesystem::path path);
  void on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                bool plan_event) override;
  void finish() override;

 private:
  std::filesystem::path path_;
  std::string last_;
};

/// PNG writing for the sinks and the viewer's snapshots: InputError naming `path` on failure.
void write_png(const RgbImage& image, const std::filesystem::path& path);

}  // namespace unstack::viz
