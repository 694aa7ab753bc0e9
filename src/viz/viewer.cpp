#include "unstack/viz/viewer.hpp"

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "viz/cv_image.hpp"

#if UNSTACK_VIZ_HAVE_X11
#include <X11/Xlib.h>
#endif

namespace unstack::viz {

bool display_available() {
  const char* d = std::getenv("DISPLAY");
  if (d == nullptr || *d == '\0') return false;
#if UNSTACK_VIZ_HAVE_X11
  // OpenCV's Qt backend aborts the process when it cannot reach the display: ask X first.
  Display* x = XOpenDisplay(nullptr);
  if (x == nullptr) return false;
  XCloseDisplay(x);
#endif
  return true;
}

struct Viewer::Impl {
  ViewerOptions opt;
  bool window = false;
  std::thread gui;

  std::mutex m;
  std::condition_variable cv;
  // Handed from on_frame() to the GUI thread.
  bool has_pending = false;
  cv::Mat pending;
  LabelImage pending_labels;
  std::int64_t pending_frame = -1;
  // GUI thread → caller.
  bool paused = false;
  int steps = 0;
  bool quit = false;
  bool closing = false;
  int target = -1;
  std::size_t snapshots = 0;

  // GUI thread only.
  cv::Mat shown;
  LabelImage shown_labels;
  std::int64_t shown_frame = -1;

  void show_locked_copy(bool paused_now) {
    if (shown.empty()) return;
    cv::Mat img = shown.clone();
    if (paused_now) {
      const std::string text = "PAUSED  space: play  n: step  s: snapshot  q: quit";
      const int y = 40;  // under the title line
      cv::rectangle(img, cv::Rect(0, y - 16, img.cols, 22), cv::Scalar(0, 0, 0), cv::FILLED);
      cv::putText(img, text, cv::Point(6, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    cv::imshow(opt.window, img);
  }

  static void on_mouse(int event, int x, int y, int, void* self) {
    auto* impl = static_cast<Impl*>(self);
    if (event != cv::EVENT_LBUTTONDOWN) return;
    if (impl->shown_labels.empty() || !impl->shown_labels.contains(x, y)) return;
    const std::uint16_t l = impl->shown_labels.at(x, y);
    if (l == 0) return;
    {
      std::lock_guard lk(impl->m);
      impl->target = l;
    }
    impl->cv.notify_all();
  }

  void run() {
    cv::namedWindow(opt.window, cv::WINDOW_AUTOSIZE | cv::WINDOW_GUI_NORMAL);
    cv::setMouseCallback(opt.window, &Impl::on_mouse, this);
    bool shown_paused = false;
    for (;;) {
      bool redraw = false, now_paused = false;
      {
        std::lock_guard lk(m);
        if (closing) break;
        if (has_pending) {
          shown = pending;
          shown_labels = pending_labels;
          shown_frame = pending_frame;
          has_pending = false;
          redraw = true;
        }
        now_paused = paused;
      }
      if (redraw || now_paused != shown_paused) {
        show_locked_copy(now_paused);
        shown_paused = now_paused;
      }
      const int key = cv::waitKey(15);
      bool changed = false;
      if (key >= 0) {
        std::lock_guard lk(m);
        switch (key & 0xff) {
          case ' ':
            paused = !paused;
            changed = true;
            break;
          case 'n':
          case '.':
            if (paused) ++steps;
            changed = true;
            break;
          case 's':
            if (!shown.empty()) {
              char name[64];
              std::snprintf(name, sizeof name, "snapshot-%06lld-%zu.png",
                            static_cast<long long>(shown_frame), snapshots + 1);
              const auto path = opt.snapshot_dir / name;
              if (cv::imwrite(path.string(), shown)) {
                ++snapshots;
                std::fprintf(stderr, "unstack: snapshot %s\n", path.string().c_str());
              } else {
                std::fprintf(stderr, "unstack: warning: cannot write snapshot %s\n",
                             path.string().c_str());
              }
            }
            break;
          case 'q':
          case 27:
            quit = true;
            changed = true;
            break;
          default:
            break;
        }
      }
      if (!shown.empty()) {
        double visible = 1;
        try {
          visible = cv::getWindowProperty(opt.window, cv::WND_PROP_VISIBLE);
        } catch (const cv::Exception&) {
        }
        if (visible < 1) {
          std::lock_guard lk(m);
          quit = true;
          changed = true;
        }
      }
      if (changed) cv.notify_all();
    }
    cv::destroyWindow(opt.window);
    cv::waitKey(1);
  }
};

Viewer::Viewer(ViewerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->opt = std::move(options);
  impl_->paused = impl_->opt.start_paused;
  impl_->window = display_available();
  if (impl_->window) {
    impl_->gui = std::thread([this] { impl_->run(); });
  } else {
    std::fprintf(stderr, "unstack: warning: no display, --view runs headless (no window)\n");
  }
}

Viewer::~Viewer() { finish(); }

bool Viewer::has_window() const noexcept { return impl_->window; }

void Viewer::on_frame(const Frame&, const SceneView& view, const Overlay& overlay, bool) {
  if (!impl_->window) return;
  std::unique_lock lk(impl_->m);
  impl_->pending = to_bgr(overlay.image);
  impl_->pending_labels = view.labels;
  impl_->pending_frame = view.frame;
  impl_->has_pending = true;
  const int target_before = impl_->target;
  impl_->cv.wait(lk, [&] {
    return !impl_->paused || impl_->steps > 0 || impl_->quit || impl_->closing ||
           impl_->target != target_before;
  });
  if (impl_->paused && impl_->steps > 0) --impl_->steps;
}

bool Viewer::paused() const noexcept {
  std::lock_guard lk(impl_->m);
  return impl_->window && impl_->paused && !impl_->quit && !impl_->closing;
}

void Viewer::finish() {
  if (!impl_->gui.joinable()) return;
  {
    std::lock_guard lk(impl_->m);
    impl_->closing = true;
  }
  impl_->cv.notify_all();
  impl_->gui.join();
}

bool Viewer::quit_requested() const noexcept {
  std::lock_guard lk(impl_->m);
  return impl_->quit;
}

std::optional<std::uint16_t> Viewer::requested_target() const noexcept {
  std::lock_guard lk(impl_->m);
  if (impl_->target < 0) return std::nullopt;
  return static_cast<std::uint16_t>(impl_->target);
}

std::size_t Viewer::snapshots() const noexcept {
  std::lock_guard lk(impl_->m);
  return impl_->snapshots;
}

}  // namespace unstack::viz
