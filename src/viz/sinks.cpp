#include "unstack/viz/sinks.hpp"

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "unstack/core/error.hpp"
#include "unstack/viz/dot.hpp"
#include "viz/cv_image.hpp"

namespace unstack::viz {

void write_png(const RgbImage& image, const std::filesystem::path& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), to_bgr(image));
  } catch (const cv::Exception& e) {
    throw InputError(path.string(), std::string("cannot write the PNG: ") + e.what());
  }
  if (!ok) throw InputError(path.string(), "cannot write the PNG");
}

OverlayDirSink::OverlayDirSink(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec || !std::filesystem::is_directory(dir_)) {
    throw InputError(dir_.string(), "cannot create the overlay folder");
  }
}

void OverlayDirSink::on_frame(const Frame& frame, const SceneView& view, const Overlay& overlay,
                              bool plan_event) {
  if (!plan_event) return;
  const std::int64_t index = view.frame >= 0 ? view.frame : frame.origin().index;
  char name[32];
  std::snprintf(name, sizeof name, "frame-%06lld.png", static_cast<long long>(index));
  write_png(overlay.image, dir_ / name);
  ++written_;
}

struct VideoSink::Impl {
  std::filesystem::path path;
  double fps = 30;
  cv::VideoWriter writer;
  cv::Size size;
};

VideoSink::VideoSink(std::filesystem::path path, double fps) : impl_(std::make_unique<Impl>()) {
  impl_->path = std::move(path);
  impl_->fps = fps > 0 ? fps : 30.0;
}

VideoSink::~VideoSink() = default;

void VideoSink::on_frame(const Frame&, const SceneView&, const Overlay& overlay, bool) {
  const cv::Mat bgr = to_bgr(overlay.image);
  if (!impl_->writer.isOpened()) {
    impl_->size = bgr.size();
    impl_->writer.open(impl_->path.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                       impl_->fps, impl_->size, true);
    if (!impl_->writer.isOpened()) {
      throw InputError(impl_->path.string(),
                       "cannot open the video for writing (OpenCV VideoWriter, FFmpeg, mp4v)");
    }
  }
  if (bgr.size() != impl_->size) {
    throw InputError(impl_->path.string(), "frame size changed during the video");
  }
  impl_->writer.write(bgr);
  ++written_;
}

void VideoSink::finish() { impl_->writer.release(); }

DotSink::DotSink(std::filesystem::path path) : path_(std::move(path)) {}

void DotSink::on_frame(const Frame&, const SceneView& view, const Overlay&, bool plan_event) {
  if (!plan_event) return;
  std::string text = support_dot(view);
  if (text == last_) return;
  write_dot(text, path_);
  last_ = std::move(text);
}

void DotSink::finish() {
  if (last_.empty() || !graphviz_available()) return;
  std::filesystem::path png = path_;
  png.replace_extension(".png");
  if (png == path_) png += ".png";
  render_dot_png(last_, png);
}

}  // namespace unstack::viz
