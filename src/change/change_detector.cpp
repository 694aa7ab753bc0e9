#include "unstack/change/change_detector.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <memory>
#include <stdexcept>

namespace unstack::change {

namespace {

constexpr float kNoReading = 1e6f;  // stands for "no reading" in the min-filtered reference

cv::Mat as_mat(const DepthImage& d) {
  // OpenCV only reads through this header; the pixels stay owned by the Image.
  return cv::Mat(d.height(), d.width(), CV_32FC1, const_cast<float*>(d.data()));
}

cv::Mat subsample(const DepthImage& d, int step) {
  cv::Mat m = as_mat(d);
  if (step <= 1) return m;
  cv::Mat out((d.height() + step - 1) / step, (d.width() + step - 1) / step, CV_32FC1);
  for (int y = 0; y < out.rows; ++y) {
    const float* src = m.ptr<float>(y * step);
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) dst[x] = src[x * step];
  }
  return out;
}

}  // namespace

// A depth image on the comparison grid, with the nearest and farthest reading around each pixel
// (the tolerance window): made once per frame, used as "current" and later as "reference".
struct PreparedDepth {
  cv::Mat z;   // subsampled depth, 0 = none
  cv::Mat lo;  // min over the window, kNoReading where there is none
  cv::Mat hi;  // max over the window
  int width = 0, height = 0;  // full grid
};

namespace {

std::shared_ptr<PreparedDepth> prepare(const DepthImage& d, const ChangeConfig& c) {
  auto p = std::make_shared<PreparedDepth>();
  const int step = std::max(1, c.step);
  p->width = d.width();
  p->height = d.height();
  p->z = subsample(d, step);
  if (step <= 1) p->z = p->z.clone();  // own the pixels: the image may go away
  const int r = std::max(0, (c.tolerance_px + step - 1) / step);
  cv::Mat for_min = p->z.clone();
  for_min.setTo(kNoReading, p->z <= 0.0f);
  if (r > 0) {
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1));
    cv::erode(for_min, p->lo, k);
    cv::dilate(p->z, p->hi, k);
  } else {
    p->lo = for_min;
    p->hi = p->z;
  }
  return p;
}

// The changed-pixel mask on the subsampled grid, and for each changed pixel whether it came nearer.
struct RawChange {
  cv::Mat changed;  // CV_8U, 1 = changed
  cv::Mat nearer;   // CV_8U, 1 = changed and nearer
};

// A pixel of `current` changed when it is outside [lo - t, hi + t] of the reference window.
RawChange raw_change(const PreparedDepth& current, const PreparedDepth& reference,
                     const ChangeConfig& c) {
  const cv::Mat& cur = current.z;
  RawChange out{cv::Mat::zeros(cur.size(), CV_8U), cv::Mat::zeros(cur.size(), CV_8U)};
  for (int y = 0; y < cur.rows; ++y) {
    const float* z = cur.ptr<float>(y);
    const float* lo = reference.lo.ptr<float>(y);
    const float* hi = reference.hi.ptr<float>(y);
    std::uint8_t* ch = out.changed.ptr<std::uint8_t>(y);
    std::uint8_t* nr = out.nearer.ptr<std::uint8_t>(y);
    for (int x = 0; x < cur.cols; ++x) {
      const float d = z[x];
      if (!(d > 0.0f) || lo[x] >= kNoReading) continue;  // no reading here or around it
      const auto t = static_cast<float>(change_threshold(d, c));
      if (d < lo[x] - t) {
        ch[x] = 1;
        nr[x] = 1;
      } else if (d > hi[x] + t) {
        ch[x] = 1;
      }
    }
  }
  return out;
}

ChangeMap blobs_of(const RawChange& raw, int width, int height, const ChangeConfig& c,
                   bool want_mask) {
  const int step = std::max(1, c.step);
  ChangeMap out;
  cv::Mat opened;
  // Speckle (single pixels of noise, the flicker of an edge) goes; real blobs stay.
  cv::morphologyEx(raw.changed, opened, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(opened, labels, stats, centroids, 8, CV_32S);
  const auto scale = static_cast<std::size_t>(step) * static_cast<std::size_t>(step);
  std::vector<int> keep(static_cast<std::size_t>(n), 0);
  for (int i = 1; i < n; ++i) {
    const auto area = static_cast<std::size_t>(stats.at<int>(i, cv::CC_STAT_AREA));
    if (area * scale < c.min_blob_pixels) continue;
    keep[static_cast<std::size_t>(i)] = 1;
    ChangeBlob b;
    b.x0 = stats.at<int>(i, cv::CC_STAT_LEFT) * step;
    b.y0 = stats.at<int>(i, cv::CC_STAT_TOP) * step;
    b.x1 = std::min(width - 1, (stats.at<int>(i, cv::CC_STAT_LEFT) +
                                stats.at<int>(i, cv::CC_STAT_WIDTH)) * step - 1);
    b.y1 = std::min(height - 1, (stats.at<int>(i, cv::CC_STAT_TOP) +
                                 stats.at<int>(i, cv::CC_STAT_HEIGHT)) * step - 1);
    b.pixels = area * scale;
    out.blobs.push_back(b);
  }
  if (!out.blobs.empty()) {
    // Nearer share per kept blob (one pass over the labels).
    std::vector<std::size_t> nearer(static_cast<std::size_t>(n), 0), total(static_cast<std::size_t>(n), 0);
    for (int y = 0; y < labels.rows; ++y) {
      const int* l = labels.ptr<int>(y);
      const std::uint8_t* nr = raw.nearer.ptr<std::uint8_t>(y);
      for (int x = 0; x < labels.cols; ++x) {
        if (l[x] <= 0) continue;
        ++total[static_cast<std::size_t>(l[x])];
        nearer[static_cast<std::size_t>(l[x])] += nr[x];
      }
    }
    std::size_t k = 0;
    for (int i = 1; i < n; ++i) {
      if (!keep[static_cast<std::size_t>(i)]) continue;
      const auto t = total[static_cast<std::size_t>(i)];
      out.blobs[k++].nearer_share =
          t == 0 ? 0.0 : static_cast<double>(nearer[static_cast<std::size_t>(i)]) / static_cast<double>(t);
    }
    std::stable_sort(out.blobs.begin(), out.blobs.end(),
                     [](const ChangeBlob& a, const ChangeBlob& b) { return a.pixels > b.pixels; });
    for (const auto& b : out.blobs) out.changed_pixels += b.pixels;
  }
  if (want_mask) {
    std::vector<std::uint8_t> full(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0);
    if (!out.blobs.empty()) {
      cv::Mat small = cv::Mat::zeros(labels.size(), CV_8U);
      for (int y = 0; y < labels.rows; ++y) {
        const int* l = labels.ptr<int>(y);
        std::uint8_t* s = small.ptr<std::uint8_t>(y);
        for (int x = 0; x < labels.cols; ++x) s[x] = l[x] > 0 && keep[static_cast<std::size_t>(l[x])] ? 1 : 0;
      }
      cv::Mat big(height, width, CV_8U, full.data());
      cv::resize(small, big, big.size(), 0, 0, cv::INTER_NEAREST);
      if (c.mask_margin > 0) {
        const int m = c.mask_margin;
        cv::dilate(big, big, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * m + 1, 2 * m + 1)));
      }
    }
    out.mask = MaskImage(width, height, std::move(full));
  }
  return out;
}

}  // namespace

double change_threshold(double z, const ChangeConfig& c) {
  return c.abs + c.sigmas * kinect_sigma_z(z) + c.quant_steps * c.quant_coeff * z * z;
}

ChangeMap compare_depth(const DepthImage& current, const DepthImage& reference,
                        const ChangeConfig& config) {
  if (current.width() != reference.width() || current.height() != reference.height()) {
    throw std::invalid_argument("compare_depth: images of different sizes");
  }
  if (current.empty()) return {};
  return blobs_of(raw_change(*prepare(current, config), *prepare(reference, config), config),
                  current.width(), current.height(), config, true);
}

std::string_view to_string(SceneState state) noexcept {
  switch (state) {
    case SceneState::kFirst:
      return "first";
    case SceneState::kStatic:
      return "static";
    case SceneState::kChanging:
      return "changing";
    case SceneState::kSettled:
      return "settled";
  }
  return "static";
}

MonitorVerdict SceneMonitor::update(const DepthImage& depth) {
  MonitorVerdict v;
  if (depth.empty()) {
    v.state = SceneState::kChanging;
    v.moving = true;
    still_ = 0;
    v.still_frames = 0;
    return v;
  }
  // Each frame is prepared once: compared with the previous frame and the reference now, kept as
  // the previous frame (and maybe the reference) for the frames to come.
  std::shared_ptr<const PreparedDepth> now = prepare(depth, config_);
  if (reference_ == nullptr || reference_->width != depth.width() ||
      reference_->height != depth.height()) {
    reference_ = now;
    previous_ = now;
    reference_depth_ = depth;
    still_ = config_.settle_frames;
    v.state = SceneState::kFirst;
    v.replan = true;
    v.still_frames = still_;
    return v;
  }
  const int w = depth.width(), h = depth.height();
  // Frame to frame: is anything moving right now? Only the blobs matter, not the mask.
  const ChangeMap motion = blobs_of(raw_change(*now, *previous_, config_), w, h, config_, false);
  previous_ = now;
  v.moving = motion.any();
  still_ = v.moving ? 0 : still_ + 1;
  v.still_frames = still_;
  v.vs_reference = blobs_of(raw_change(*now, *reference_, config_), w, h, config_, true);
  if (!v.vs_reference.any()) {
    v.state = v.moving ? SceneState::kChanging : SceneState::kStatic;
    return v;
  }
  if (still_ >= config_.settle_frames) {
    v.state = SceneState::kSettled;
    v.replan = true;
    reference_ = now;
    reference_depth_ = depth;
    return v;
  }
  v.state = SceneState::kChanging;
  return v;
}

void SceneMonitor::reset() noexcept {
  reference_.reset();
  previous_.reset();
  reference_depth_ = {};
  still_ = 0;
}

}  // namespace unstack::change
