#include "cli/view_options.hpp"

#include <cstdio>
#include <filesystem>
#include <utility>

#include "unstack/core/error.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/viz/dot.hpp"
#include "unstack/viz/ground_truth.hpp"
#include "unstack/viz/overlay.hpp"
#include "unstack/viz/sinks.hpp"
#include "unstack/viz/viewer.hpp"

namespace unstack::cli {

void add_view_options(CLI::App& app, ViewOptions& o) {
  app.add_option("--overlay", o.overlay_dir,
                 "Write the overlay of each plan event to DIR/frame-NNNNNN.png");
  app.add_option("--video", o.video,
                 "Write every frame's overlay to an MP4 file at the recording's frame rate");
  app.add_option("--dot", o.dot,
                 "Write the latest plan's tree of support as Graphviz DOT to FILE (and FILE.png "
                 "when Graphviz is installed)");
  app.add_flag("--view", o.view,
               "Show a window: space pause, n step, s snapshot, q quit, click an object to make it "
               "the target (headless without a display)");
  app.add_flag("--paused", o.paused, "With --view: start paused on the first frame");
  app.add_option("--snapshots", o.snapshot_dir, "With --view: where `s` writes snapshots")
      ->capture_default_str();
}

std::string write_plan_dot(const std::string& path, const viz::SceneView& view) {
  const std::string text = viz::support_dot(view);
  viz::write_dot(text, path);
  if (!viz::graphviz_available()) return {};
  std::filesystem::path png = path;
  png.replace_extension(".png");
  if (png == std::filesystem::path(path)) png += ".png";
  viz::render_dot_png(text, png);
  return png.string();
}

namespace {

struct Pending {
  Frame frame;
  viz::SceneView view;
  viz::Overlay overlay;
  bool plan_event;
};

bool same_plan(const viz::SceneView& a, const viz::SceneView& b) {
  if (a.target != b.target || a.order != b.order || a.relations.size() != b.relations.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.relations.size(); ++i) {
    const auto& x = a.relations[i];
    const auto& y = b.relations[i];
    if (x.supporter != y.supporter || x.supported != y.supported || x.type != y.type) return false;
  }
  return true;
}

}  // namespace

struct ViewOutputs::Impl {
  ViewOptions opt;
  SourceInfo info;
  std::optional<synth::SceneSequence> sequence;  // synth: sources, for the ground truth
  std::unique_ptr<viz::OverlayDirSink> overlay;
  std::unique_ptr<viz::VideoSink> video;
  std::unique_ptr<viz::DotSink> dot;
  std::unique_ptr<viz::Viewer> viewer;
  // The video's rate comes from the first two frames' times: the first frame waits for the second.
  std::optional<Pending> first;
  double first_time = 0;
  bool finished = false;
  // Ground truth: the target sticks while visible, the last view decides plan events.
  std::optional<int> gt_target;
  std::optional<viz::SceneView> last_view;

  void video_frame(const Frame& frame, const viz::SceneView& view, const viz::Overlay& ov,
                   bool plan_event) {
    if (!opt.video.empty() && !video) {
      if (!first) {
        first = Pending{frame, view, ov, plan_event};
        first_time = frame.host_time();
        return;
      }
      const double dt = frame.host_time() - first_time;
      const double fps = dt > 1e-3 && dt < 1.0 ? 1.0 / dt : 30.0;
      open_video(fps);
    }
    if (video) video->on_frame(frame, view, ov, plan_event);
  }

  void open_video(double fps) {
    video = std::make_unique<viz::VideoSink>(opt.video, fps);
    if (first) {
      video->on_frame(first->frame, first->view, first->overlay, first->plan_event);
      first.reset();
    }
  }

  void deliver(const Frame& frame, const viz::SceneView& view, bool plan_event) {
    const viz::Overlay ov = viz::render_overlay(view);
    if (overlay) overlay->on_frame(frame, view, ov, plan_event);
    if (dot) dot->on_frame(frame, view, ov, plan_event);
    video_frame(frame, view, ov, plan_event);
    if (viewer) viewer->on_frame(frame, view, ov, plan_event);
  }

  viz::SceneView ground_truth(const Frame& frame) {
    viz::SceneView v;
    const std::int64_t index = frame.origin().index;
    if (sequence && frame.labels() && frame.rgb() && index >= 0 && index < sequence->frames) {
      const synth::Scene scene = sequence->at(static_cast<int>(index));
      if (viewer && viewer->requested_target()) gt_target = *viewer->requested_target();
      if (gt_target) {
        v = viz::ground_truth_view(scene, *frame.rgb(), *frame.labels(), *gt_target);
        if (!v.target) gt_target.reset();  // no longer visible: fall back to the default
      }
      if (!gt_target) {
        v = viz::ground_truth_view(scene, *frame.rgb(), *frame.labels());
        if (v.target) gt_target = *v.target;
      }
    } else {
      if (frame.rgb()) v.rgb = *frame.rgb();
      if (frame.labels()) {
        v.labels = *frame.labels();
        v.regions = viz::regions_from_labels(v.labels);
      }
    }
    v.frame = index;
    v.title = info.location + "  frame " + std::to_string(index) +
              (sequence ? "  (ground truth)" : frame.labels() ? "  (labels)" : "");
    return v;
  }
};

ViewOutputs::ViewOutputs(const ViewOptions& options, const SourceInfo& info)
    : impl_(std::make_unique<Impl>()) {
  impl_->opt = options;
  impl_->info = info;
  if (info.kind == "synth") {
    const synth::SynthSpec spec = synth::parse_synth_spec(info.location);
    impl_->sequence = synth::generate_sequence(spec.seed, spec.kind, spec.frames);
  }
  if (!options.overlay_dir.empty()) impl_->overlay = std::make_unique<viz::OverlayDirSink>(options.overlay_dir);
  if (!options.dot.empty()) impl_->dot = std::make_unique<viz::DotSink>(options.dot);
  if (options.view) {
    impl_->viewer = std::make_unique<viz::Viewer>(
        viz::ViewerOptions{"unstack", options.paused, options.snapshot_dir});
  }
}

ViewOutputs::~ViewOutputs() {
  try {
    finish();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unstack: warning: %s\n", e.what());
  }
}

bool ViewOutputs::active() const noexcept {
  return impl_->overlay || impl_->dot || impl_->viewer || !impl_->opt.video.empty();
}

void ViewOutputs::on_frame(const Frame& frame, const viz::SceneView& view, bool plan_event) {
  if (!active()) return;
  impl_->deliver(frame, view, plan_event);
}

void ViewOutputs::on_frame(const Frame& frame) {
  if (!active()) return;
  viz::SceneView v = impl_->ground_truth(frame);
  // A plan event: the first frame, a change of the scene (a synth sequence's removal, addition,
  // move, hand entering or leaving: what re-plans the pipeline) or of the plan itself.
  bool plan_event = !impl_->last_view || !same_plan(*impl_->last_view, v);
  if (impl_->sequence) {
    for (const auto& e : impl_->sequence->events) {
      plan_event = plan_event || e.frame == frame.origin().index;
    }
  } else if (impl_->last_view) {
    // Labelled recordings (OSD: one scene per file): another set of regions is another scene.
    const auto& a = impl_->last_view->regions;
    const auto& b = v.regions;
    bool same = a.size() == b.size();
    for (std::size_t i = 0; same && i < a.size(); ++i) {
      same = a[i].id == b[i].id && a[i].x0 == b[i].x0 && a[i].y0 == b[i].y0 &&
             a[i].x1 == b[i].x1 && a[i].y1 == b[i].y1;
    }
    plan_event = plan_event || !same;
  }
  impl_->deliver(frame, v, plan_event);
  impl_->last_view = v;
  // Paused in the viewer and an object clicked: draw the same frame again for the new target.
  while (impl_->viewer && impl_->viewer->paused() && impl_->viewer->requested_target() &&
         impl_->gt_target != static_cast<int>(*impl_->viewer->requested_target())) {
    const auto before = impl_->gt_target;
    v = impl_->ground_truth(frame);
    if (impl_->gt_target == before) break;  // the click did not change the target
    plan_event = !same_plan(*impl_->last_view, v);
    impl_->deliver(frame, v, plan_event);
    impl_->last_view = v;
  }
}

void ViewOutputs::finish() {
  if (impl_->finished) return;
  impl_->finished = true;
  if (impl_->viewer) impl_->viewer->finish();
  if (impl_->first && !impl_->video) impl_->open_video(30.0);
  if (impl_->video) impl_->video->finish();
  if (impl_->dot) impl_->dot->finish();
}

bool ViewOutputs::stop_requested() const noexcept {
  return impl_->viewer && impl_->viewer->quit_requested();
}

std::optional<std::uint16_t> ViewOutputs::requested_target() const noexcept {
  return impl_->viewer ? impl_->viewer->requested_target() : std::nullopt;
}

}  // namespace unstack::cli
