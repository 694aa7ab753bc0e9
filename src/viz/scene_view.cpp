#include "unstack/viz/scene_view.hpp"

#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>

namespace unstack::viz {

const RegionView* SceneView::find(std::uint16_t id) const noexcept {
  for (const RegionView& r : regions) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

int SceneView::step_of(std::uint16_t id) const noexcept {
  for (std::size_t i = 0; i < order.size(); ++i) {
    if (order[i] == id) return static_cast<int>(i) + 1;
  }
  return 0;
}

std::uint16_t SceneView::label_at(int x, int y) const noexcept {
  if (labels.empty() || !labels.contains(x, y)) return 0;
  return labels.at(x, y);
}

std::vector<RegionView> regions_from_labels(const LabelImage& labels) {
  struct Box {
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  };
  std::map<std::uint16_t, Box> boxes;
  for (int y = 0; y < labels.height(); ++y) {
    const std::uint16_t* row = labels.row(y);
    for (int x = 0; x < labels.width(); ++x) {
      if (row[x] == 0) continue;
      Box& b = boxes[row[x]];
      b.x0 = std::min(b.x0, x);
      b.y0 = std::min(b.y0, y);
      b.x1 = std::max(b.x1, x);
      b.y1 = std::max(b.y1, y);
    }
  }
  std::vector<RegionView> out;
  out.reserve(boxes.size());
  for (const auto& [id, b] : boxes) {
    RegionView r;
    r.id = id;
    r.name = "region " + std::to_string(id);
    r.x0 = b.x0;
    r.y0 = b.y0;
    r.x1 = b.x1;
    r.y1 = b.y1;
    // The pixel farthest from the border: distance transform of the mask, padded by one pixel so
    // the image edge counts as border.
    const int w = b.x1 - b.x0 + 1, h = b.y1 - b.y0 + 1;
    cv::Mat mask(h + 2, w + 2, CV_8U, cv::Scalar(0));
    for (int y = 0; y < h; ++y) {
      const std::uint16_t* row = labels.row(b.y0 + y) + b.x0;
      auto* m = mask.ptr<std::uint8_t>(y + 1) + 1;
      for (int x = 0; x < w; ++x) m[x] = row[x] == id ? 255 : 0;
    }
    cv::Mat dist;
    cv::distanceTransform(mask, dist, cv::DIST_L2, 3);
    cv::Point best;
    cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &best);
    r.anchor_x = b.x0 + best.x - 1;
    r.anchor_y = b.y0 + best.y - 1;
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace unstack::viz
