#include "unstack/viz/overlay.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "viz/cv_image.hpp"

namespace unstack::viz {

namespace {

using support::SupportType;

cv::Scalar bgr(Rgb8 c) { return {static_cast<double>(c.b), static_cast<double>(c.g), static_cast<double>(c.r)}; }

// Outline colours for regions: distinct, mid-bright, none equal to a palette colour.
constexpr std::array<Rgb8, 10> kRegionColours{{{230, 25, 75},
                                               {60, 180, 75},
                                               {67, 99, 216},
                                               {245, 130, 49},
                                               {145, 30, 180},
                                               {70, 240, 240},
                                               {240, 50, 230},
                                               {188, 246, 12},
                                               {250, 190, 190},
                                               {0, 128, 128}}};
constexpr Rgb8 kPlaneColour{150, 150, 150};
constexpr Rgb8 kWhite{255, 255, 255};
constexpr Rgb8 kBlack{0, 0, 0};

// Stage colours for the latency bar.
constexpr std::array<Rgb8, 8> kStageColours{{{86, 180, 233},
                                             {230, 159, 0},
                                             {0, 158, 115},
                                             {204, 121, 167},
                                             {213, 94, 0},
                                             {0, 114, 178},
                                             {240, 228, 66},
                                             {120, 120, 120}}};

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

// Text on a dark box; (x, y) is the top-left corner of the box. Returns the box.
cv::Rect label_box(cv::Mat& img, const std::string& text, cv::Point at, double scale, Rgb8 colour,
                   double alpha = 0.7) {
  int base = 0;
  const cv::Size ts = cv::getTextSize(text, kFont, scale, 1, &base);
  cv::Rect box(at.x, at.y, ts.width + 6, ts.height + base + 4);
  box.x = std::clamp(box.x, 0, std::max(0, img.cols - box.width));
  box.y = std::clamp(box.y, 0, std::max(0, img.rows - box.height));
  box &= cv::Rect(0, 0, img.cols, img.rows);
  if (box.area() > 0) {
    cv::Mat roi = img(box);
    roi.convertTo(roi, -1, 1.0 - alpha, 0.0);
  }
  cv::putText(img, text, cv::Point(box.x + 3, box.y + 2 + ts.height), kFont, scale, bgr(colour), 1,
              cv::LINE_AA);
  return box;
}

cv::Point2d unit(cv::Point2d v) {
  const double n = std::hypot(v.x, v.y);
  return n > 0 ? v / n : cv::Point2d(1, 0);
}

void dashed_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thickness,
                 double on, double off) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const cv::Point2d u = unit(b - a);
  for (double s = 0; s < len; s += on + off) {
    const double e = std::min(len, s + on);
    cv::line(img, a + u * s, a + u * e, c, thickness, cv::LINE_8);
  }
}

void dotted_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int radius,
                 double spacing) {
  const double len = std::hypot(b.x - a.x, b.y - a.y);
  const cv::Point2d u = unit(b - a);
  for (double s = 0; s <= len; s += spacing) {
    cv::circle(img, a + u * s, radius, c, cv::FILLED, cv::LINE_8);
  }
}

void arrow(cv::Mat& img, cv::Point2d tail, cv::Point2d head, SupportType type) {
  const cv::Scalar c = bgr(relation_colour(type));
  const cv::Scalar shadow = bgr(kBlack);
  const cv::Point2d u = unit(head - tail);
  const cv::Point2d n(-u.y, u.x);
  const double head_len = 11, head_w = 6;
  const cv::Point2d base = head - u * head_len;
  // A dark shadow under the whole arrow keeps it readable on any background.
  cv::line(img, tail, base, shadow, 5, cv::LINE_8);
  switch (type) {
    case SupportType::kSide:
      dashed_line(img, tail, base, c, 3, 9, 6);
      break;
    case SupportType::kContain:
      dotted_line(img, tail, base, c, 2, 7);
      break;
    default:
      cv::line(img, tail, base, c, 3, cv::LINE_8);
      break;
  }
  std::array<cv::Point, 3> tri{cv::Point(head), cv::Point(base + n * head_w),
                               cv::Point(base - n * head_w)};
  cv::polylines(img, tri, true, shadow, 2, cv::LINE_8);
  cv::fillConvexPoly(img, tri, c, cv::LINE_8);
}

std::string format_ms(double ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, ms < 10 ? "%.1f" : "%.0f", ms);
  return buf;
}

void draw_latency_bar(cv::Mat& img, const std::vector<StageLatency>& stages) {
  double total = 0;
  for (const auto& s : stages) total += std::max(0.0, s.ms);
  const int h = 18;
  const int y = img.rows - h;
  cv::Mat strip = img(cv::Rect(0, y, img.cols, h));
  strip.convertTo(strip, -1, 0.25, 0.0);
  const std::string label = "latency " + format_ms(total) + " ms";
  cv::putText(img, label, cv::Point(4, y + 13), kFont, 0.4, bgr(kWhite), 1, cv::LINE_AA);
  const int x0 = 130, width = img.cols - x0 - 4;
  // The bar's full width is max(total, 33.3 ms): a frame period at 30 Hz is the yardstick.
  const double scale = width / std::max(total, 1000.0 / 30.0);
  double x = x0;
  for (std::size_t i = 0; i < stages.size(); ++i) {
    const double w = std::max(0.0, stages[i].ms) * scale;
    const cv::Rect seg(static_cast<int>(x), y + 3, std::max(1, static_cast<int>(std::lround(w))),
                       h - 6);
    cv::rectangle(img, seg, bgr(kStageColours[i % kStageColours.size()]), cv::FILLED);
    const std::string name = stages[i].name + " " + format_ms(stages[i].ms);
    const cv::Size ts = cv::getTextSize(name, kFont, 0.33, 1, nullptr);
    if (ts.width + 4 < seg.width) {
      cv::putText(img, name, cv::Point(seg.x + 2, y + 13), kFont, 0.33, bgr(kBlack), 1, cv::LINE_AA);
    }
    x += w;
  }
}

void draw_legend(cv::Mat& img, int bottom) {
  const int w = 122, h = 92;
  const cv::Rect box(4, bottom - h - 4, w, h);
  if ((box & cv::Rect(0, 0, img.cols, img.rows)) != box) return;
  cv::Mat roi = img(box);
  roi.convertTo(roi, -1, 0.3, 0.0);
  int y = box.y + 14;
  const auto row = [&](SupportType t, const char* text) {
    arrow(img, cv::Point2d(box.x + 8, y - 4), cv::Point2d(box.x + 48, y - 4), t);
    cv::putText(img, text, cv::Point(box.x + 56, y), kFont, 0.4, bgr(kWhite), 1, cv::LINE_AA);
    y += 18;
  };
  row(SupportType::kBelow, "below");
  row(SupportType::kSide, "side");
  row(SupportType::kContain, "contain");
  cv::rectangle(img, cv::Rect(box.x + 20, y - 12, 16, 12), bgr(palette::kTarget), 2);
  cv::putText(img, "target", cv::Point(box.x + 56, y), kFont, 0.4, bgr(kWhite), 1, cv::LINE_AA);
  y += 18;
  cv::circle(img, cv::Point(box.x + 28, y - 5), 7, bgr(palette::kStepFill), cv::FILLED, cv::LINE_8);
  cv::putText(img, "1", cv::Point(box.x + 24, y - 1), kFont, 0.35, bgr(palette::kStepText), 1,
              cv::LINE_AA);
  cv::putText(img, "removal step", cv::Point(box.x + 44, y), kFont, 0.4, bgr(kWhite), 1, cv::LINE_AA);
}

}  // namespace

Rgb8 relation_colour(support::SupportType type) noexcept {
  switch (type) {
    case SupportType::kBelow:
      return palette::kBelow;
    case SupportType::kSide:
      return palette::kSide;
    case SupportType::kContain:
      return palette::kContain;
    case SupportType::kNone:
      break;
  }
  return {128, 128, 128};
}

Overlay render_overlay(const SceneView& view, const OverlayOptions& options) {
  int width = 640, height = 480;
  if (!view.rgb.empty()) {
    width = view.rgb.width();
    height = view.rgb.height();
  } else if (!view.labels.empty()) {
    width = view.labels.width();
    height = view.labels.height();
  }
  cv::Mat img;
  if (!view.rgb.empty()) {
    img = to_bgr(view.rgb);
    img.convertTo(img, -1, 1.0 - std::clamp(options.dim, 0.0, 1.0), 0.0);
  } else {
    img = cv::Mat(height, width, CV_8UC3, cv::Scalar(0, 0, 0));
  }
  Overlay out;
  OverlayReport& rep = out.report;
  const bool labels_fit = !view.labels.empty() && view.labels.width() == width &&
                          view.labels.height() == height;

  // Outlines: a pixel is on the outline of its region when a 4-neighbour has another label.
  if (options.outlines && labels_fit) {
    cv::Mat target_mask(height, width, CV_8U, cv::Scalar(0));
    std::vector<char> seen(65536, 0);
    for (int y = 0; y < height; ++y) {
      const std::uint16_t* row = view.labels.row(y);
      const std::uint16_t* up = y > 0 ? view.labels.row(y - 1) : nullptr;
      const std::uint16_t* down = y + 1 < height ? view.labels.row(y + 1) : nullptr;
      auto* px = img.ptr<cv::Vec3b>(y);
      for (int x = 0; x < width; ++x) {
        const std::uint16_t l = row[x];
        if (l == 0) continue;
        const bool edge = (x > 0 && row[x - 1] != l) || (x + 1 < width && row[x + 1] != l) ||
                          (up && up[x] != l) || (down && down[x] != l);
        if (!edge) continue;
        seen[l] = 1;
        if (view.target && l == *view.target) {
          target_mask.at<std::uint8_t>(y, x) = 255;
          continue;
        }
        const RegionView* r = view.find(l);
        const Rgb8 c = (r && r->plane) ? kPlaneColour : kRegionColours[l % kRegionColours.size()];
        px[x] = cv::Vec3b(c.b, c.g, c.r);
      }
    }
    for (std::size_t l = 1; l < seen.size(); ++l) rep.outlined_regions += seen[l];
    if (cv::countNonZero(target_mask) > 0) {
      cv::dilate(target_mask, target_mask, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
      img.setTo(bgr(palette::kTarget), target_mask);
      rep.target_outlined = true;
    }
  }

  // Names and structure classes near each object's box, placed greedily where they overlap no
  // label placed before (above the box, inside its top, below it, then further up).
  if (options.classes) {
    std::vector<cv::Rect> placed;
    const auto place = [&](const std::string& text, const RegionView& r, double scale, Rgb8 colour,
                           double alpha, bool below_first) {
      int base = 0;
      const cv::Size ts = cv::getTextSize(text, kFont, scale, 1, &base);
      const int bh = ts.height + base + 4;
      std::vector<cv::Point> tries;
      if (below_first) tries.emplace_back(r.x0, r.y1 + 3);
      tries.insert(tries.end(), {cv::Point(r.x0, r.y0 - bh), cv::Point(r.x0, r.y0 + 1),
                                 cv::Point(r.x0, r.y1 + 3), cv::Point(r.x0, r.y0 - 2 * bh),
                                 cv::Point(r.x0, r.y0 + bh + 1)});
      cv::Point best = tries.front();
      for (const cv::Point& p : tries) {
        cv::Rect box(std::clamp(p.x, 0, std::max(0, img.cols - ts.width - 6)),
                     std::clamp(p.y, 0, std::max(0, img.rows - bh)), ts.width + 6, bh);
        bool free = true;
        for (const cv::Rect& q : placed) free = free && (box & q).area() == 0;
        if (free) {
          best = p;
          break;
        }
      }
      placed.push_back(label_box(img, text, best, scale, colour, alpha));
    };
    if (view.target) {
      if (const RegionView* t = view.find(*view.target)) {
        std::string text = "TARGET";
        if (!view.target_state.empty()) text += " (" + view.target_state + ")";
        place(text, *t, 0.42, palette::kTarget, 0.8, true);
      }
    }
    for (const RegionView& r : view.regions) {
      if (r.plane) continue;
      std::string text = r.name;
      if (!r.structure.empty()) text += " " + r.structure;
      if (r.probability < 1.0) {
        char buf[16];
        std::snprintf(buf, sizeof buf, " %.2f", r.probability);
        text += buf;
      }
      const bool is_target = view.target && r.id == *view.target;
      place(text, r, 0.36, is_target ? palette::kTarget : kWhite, 0.7, false);
    }
    for (const RegionView& r : view.regions) {
      if (!r.plane) continue;
      label_box(img, r.name, cv::Point(r.x1 - 60, r.y1 - 16), 0.33, kPlaneColour, 0.5);
    }
  }

  // Arrows from supporter to supported, ending short of the step discs.
  const int disc_r = 10;
  if (options.arrows) {
    for (const RelationView& rel : view.relations) {
      const RegionView* a = view.find(rel.supporter);
      const RegionView* b = view.find(rel.supported);
      if (a == nullptr || b == nullptr || rel.type == SupportType::kNone) continue;
      cv::Point2d tail(a->anchor_x, a->anchor_y), head(b->anchor_x, b->anchor_y);
      const double len = std::hypot(head.x - tail.x, head.y - tail.y);
      const cv::Point2d u = unit(head - tail);
      const double gap = disc_r + 3;
      if (len > 2 * gap + 14) {
        tail += u * gap;
        head -= u * gap;
      } else if (len < 20) {
        // Anchors (nearly) coincide, e.g. an object inside a container: a short arrow upwards.
        head = tail - cv::Point2d(0, gap + 2);
        tail = head - cv::Point2d(0, 24);
      }
      arrow(img, tail, head, rel.type);
      rep.arrows.push_back({rel.supporter, rel.supported, rel.type, static_cast<int>(tail.x),
                            static_cast<int>(tail.y), static_cast<int>(head.x),
                            static_cast<int>(head.y)});
    }
  }

  // Removal step numbers on each object.
  if (options.steps) {
    for (std::size_t i = 0; i < view.order.size(); ++i) {
      const RegionView* r = view.find(view.order[i]);
      if (r == nullptr) continue;
      const int step = static_cast<int>(i) + 1;
      const std::string text = std::to_string(step);
      const int rad = text.size() > 1 ? disc_r + 2 : disc_r;
      const cv::Point c(r->anchor_x, r->anchor_y);
      cv::circle(img, c, rad + 1, bgr(kBlack), cv::FILLED, cv::LINE_8);
      cv::circle(img, c, rad, bgr(palette::kStepFill), cv::FILLED, cv::LINE_8);
      int base = 0;
      const cv::Size ts = cv::getTextSize(text, kFont, 0.5, 1, &base);
      cv::putText(img, text, c + cv::Point(-ts.width / 2, ts.height / 2), kFont, 0.5,
                  bgr(palette::kStepText), 1, cv::LINE_AA);
      rep.steps.push_back({r->id, step, c.x, c.y, rad});
    }
  }

  const bool bar = options.latency && !view.latencies.empty();
  if (bar) draw_latency_bar(img, view.latencies);
  if (options.legend) draw_legend(img, bar ? height - 18 : height);
  if (options.title) {
    std::string title = view.title;
    if (!view.order.empty()) {
      title += (title.empty() ? "" : "  ") + std::to_string(view.order.size()) + " steps";
    }
    if (!title.empty()) label_box(img, title, cv::Point(0, 0), 0.45, kWhite, 0.6);
  }
  out.image = to_rgb_image(img);
  return out;
}

}  // namespace unstack::viz
