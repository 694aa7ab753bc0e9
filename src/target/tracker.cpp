#include "unstack/target/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "target_internal.hpp"

namespace unstack::target {

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kFound: return "found";
    case TrackStatus::kTracked: return "tracked";
    case TrackStatus::kLost: return "lost";
  }
  return "?";
}

nlohmann::json TargetState::to_json() const {
  nlohmann::json j;
  j["frame"] = frame;
  j["status"] = to_string(status);
  j["method"] = method;
  j["confidence"] = std::round(confidence * 1000.0) / 1000.0;
  j["inliers"] = inliers;
  j["inlier_ratio"] = std::round(inlier_ratio * 1000.0) / 1000.0;
  j["matches"] = matches;
  j["regions"] = regions;
  if (ever_found) {
    j[status == TrackStatus::kLost ? "last_bbox" : "bbox"] = {x0, y0, x1, y1};
  } else {
    j["bbox"] = nullptr;
  }
  j["pixels"] = pixels;
  j["ms"] = std::round(ms * 1000.0) / 1000.0;
  j["sift"] = sift_ran;
  if (!note.empty()) j["note"] = note;
  return j;
}

namespace {

using Ms = std::chrono::duration<double, std::milli>;

/// A binary mask over a rectangle of the frame.
struct Mask {
  cv::Mat m;  // CV_8U, 255 = target
  cv::Point org{0, 0};
  std::size_t area = 0;
  [[nodiscard]] cv::Rect rect() const { return {org.x, org.y, m.cols, m.rows}; }
  [[nodiscard]] bool empty() const { return area == 0; }
};

cv::Rect clip(const cv::Rect& r, int w, int h) { return r & cv::Rect(0, 0, w, h); }

}  // namespace

struct TargetTracker::Impl {
  TargetSpec spec;
  TrackerConfig cfg;
  Detector detector;
  std::optional<Template> appearance;  // the template, or a crop learned at first sight
  std::string appearance_note;
  std::optional<TargetState> last;

  bool tracking = false;   // found or tracked in the previous frame
  bool ever = false;
  int lost_frames = 0;
  int unseen_frames = 0;   // frames before the first sighting
  Mask ref;                // the target as last fully seen (moved with the flow)
  cv::Rect bbox;           // last known bbox
  std::optional<Frame> prev;
  std::vector<cv::Point2f> points;  // flow points, frame pixels of `prev`

  std::vector<std::uint32_t> count = std::vector<std::uint32_t>(65536, 0);
  std::vector<std::uint16_t> touched;

  Impl(TargetSpec s, TrackerConfig c) : spec(std::move(s)), cfg(c), detector(c.detector) {}

  // Counts the labels of `seg` under the set pixels of mask `k` shifted by `d`.
  std::size_t count_under(const Segmentation& seg, const Mask& k, cv::Point d) {
    for (auto id : touched) count[id] = 0;
    touched.clear();
    const int w = seg.labels.width(), h = seg.labels.height();
    std::size_t n = 0;
    for (int y = 0; y < k.m.rows; ++y) {
      const int fy = y + k.org.y + d.y;
      if (fy < 0 || fy >= h) continue;
      const std::uint8_t* mr = k.m.ptr<std::uint8_t>(y);
      const std::uint16_t* lr = seg.labels.row(fy);
      for (int x = 0; x < k.m.cols; ++x) {
        const int fx = x + k.org.x + d.x;
        if (!mr[x] || fx < 0 || fx >= w) continue;
        const std::uint16_t l = lr[fx];
        if (count[l]++ == 0) touched.push_back(l);
        ++n;
      }
    }
    return n;
  }

  // The pixels of regions `ids` as a mask.
  static Mask mask_of(const Segmentation& seg, const std::vector<std::uint16_t>& ids) {
    Mask k;
    const auto b = detail::regions_bbox(seg, ids);
    if (b[2] < b[0]) return k;
    k.org = {b[0], b[1]};
    k.m = cv::Mat(b[3] - b[1] + 1, b[2] - b[0] + 1, CV_8UC1, cv::Scalar(0));
    for (int y = 0; y < k.m.rows; ++y) {
      const std::uint16_t* lr = seg.labels.row(y + b[1]) + b[0];
      std::uint8_t* mr = k.m.ptr<std::uint8_t>(y);
      for (int x = 0; x < k.m.cols; ++x) {
        if (std::find(ids.begin(), ids.end(), lr[x]) != ids.end()) {
          mr[x] = 255;
          ++k.area;
        }
      }
    }
    return k;
  }

  static Mask mask_of_outline(const Detection& d, int w, int h) {
    Mask k;
    std::vector<cv::Point> poly;
    for (const auto& p : d.outline) poly.emplace_back(cvRound(p[0]), cvRound(p[1]));
    if (poly.size() < 3) return k;
    const cv::Rect r = clip(cv::boundingRect(poly), w, h);
    if (r.area() <= 0) return k;
    k.org = r.tl();
    k.m = cv::Mat(r.height, r.width, CV_8UC1, cv::Scalar(0));
    for (auto& p : poly) p -= r.tl();
    cv::fillPoly(k.m, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255));
    k.area = static_cast<std::size_t>(cv::countNonZero(k.m));
    return k;
  }

  // Flow points inside the target, in frame pixels.
  void seed_points(const Frame& f) {
    points.clear();
    if (!f.rgb() || ref.empty()) return;
    const cv::Rect r = clip(ref.rect(), f.rgb()->width(), f.rgb()->height());
    if (r.area() < 16) return;
    const cv::Mat g = detail::grey_roi(*f.rgb(), r);
    cv::Mat m = ref.m(cv::Rect(r.x - ref.org.x, r.y - ref.org.y, r.width, r.height)).clone();
    cv::erode(m, m, cv::Mat(), cv::Point(-1, -1), 2);
    std::vector<cv::Point2f> p;
    cv::goodFeaturesToTrack(g, p, cfg.flow_points, 0.01, 4, m, 3);
    for (auto& q : p) points.push_back(q + cv::Point2f(static_cast<float>(r.x), static_cast<float>(r.y)));
  }

  // Accepts a detection / resolution as the target of this frame.
  void accept(TargetState& s, const Segmentation& seg, Mask k, const Frame& f,
              std::vector<std::uint16_t> regions) {
    ref = std::move(k);
    const cv::Rect r = ref.rect();
    bbox = r;
    if (!regions.empty()) {
      const auto b = detail::regions_bbox(seg, regions);
      bbox = cv::Rect(b[0], b[1], b[2] - b[0] + 1, b[3] - b[1] + 1);
    }
    s.regions = std::move(regions);
    s.pixels = ref.area;
    tracking = true;
    ever = true;
    lost_frames = 0;
    seed_points(f);
  }

  void learn_appearance(const Frame& f, const Mask& k) {
    if (appearance || !f.rgb() || k.empty()) return;
    const cv::Rect r = clip(k.rect(), f.rgb()->width(), f.rgb()->height());
    std::vector<Rgb8> px;
    std::vector<std::uint8_t> mk;
    px.reserve(static_cast<std::size_t>(r.area()));
    mk.reserve(static_cast<std::size_t>(r.area()));
    for (int y = r.y; y < r.y + r.height; ++y) {
      for (int x = r.x; x < r.x + r.width; ++x) {
        px.push_back(f.rgb()->at(x, y));
        mk.push_back(k.m.at<std::uint8_t>(y - k.org.y, x - k.org.x));
      }
    }
    try {
      appearance = Template::from_image(RgbImage(r.width, r.height, std::move(px)),
                                        Image<std::uint8_t>(r.width, r.height, std::move(mk)),
                                        spec.text + " (first sight)", cfg.detector);
    } catch (const TemplateError& e) {
      appearance_note = "no appearance model, re-found by overlap only: " + e.message();
    }
  }

  // Runs the full detection; fills s (found) or returns false with the reason in s.note.
  bool run_sift(TargetState& s, const Frame& f, const Segmentation& seg) {
    s.sift_ran = true;
    const Detection d = detector.detect(*appearance, *f.rgb(), seg);
    s.inliers = d.inliers;
    s.inlier_ratio = d.inlier_ratio;
    s.matches = d.matches;
    if (!d.found) {
      s.note = "not found: " + d.why;
      return false;
    }
    Mask k = d.regions.empty() ? mask_of_outline(d, f.rgb()->width(), f.rgb()->height())
                               : mask_of(seg, d.regions);
    if (k.empty()) {
      s.note = "not found: detection outside the frame";
      return false;
    }
    s.status = TrackStatus::kFound;
    s.method = "sift";
    s.confidence = d.inlier_ratio;
    accept(s, seg, std::move(k), f, d.regions);
    return true;
  }

  // The regions mostly inside the reference mask shifted by d; `seen` = their share of it.
  std::vector<std::uint16_t> overlap(const Segmentation& seg, cv::Point d, double& seen) {
    count_under(seg, ref, d);
    std::vector<std::uint16_t> ids;
    std::size_t in = 0;
    for (auto id : touched) {
      if (id == 0) continue;
      const Region* r = seg.find(id);
      if (r == nullptr || r->kind == RegionKind::kPlane) continue;
      if (static_cast<double>(count[id]) >= cfg.min_region_inside * static_cast<double>(r->pixels)) {
        ids.push_back(id);
        in += count[id];
      }
    }
    std::sort(ids.begin(), ids.end());
    seen = ref.area ? static_cast<double>(in) / static_cast<double>(ref.area) : 0.0;
    return ids;
  }

  // Median flow of the points from prev to f inside window `win`; share of points kept.
  cv::Point2f flow(const Frame& f, const cv::Rect& win, double& share, bool& changed) {
    share = 1.0;
    changed = false;
    if (!prev || !prev->rgb() || !f.rgb() || win.area() < 64 ||
        prev->rgb()->width() != f.rgb()->width() || prev->rgb()->height() != f.rgb()->height()) {
      return {0, 0};
    }
    const cv::Mat g0 = detail::grey_roi(*prev->rgb(), win), g1 = detail::grey_roi(*f.rgb(), win);
    // Change around the target: quarter-resolution grey difference (robust to a pixel of jitter).
    cv::Mat s0, s1, diff;
    cv::resize(g0, s0, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
    cv::resize(g1, s1, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
    cv::absdiff(s0, s1, diff);
    const int big = cv::countNonZero(diff > cfg.change_grey);
    changed = s0.total() > 0 &&
              static_cast<double>(big) > cfg.change_share * static_cast<double>(s0.total());
    if (points.size() < 3) return {0, 0};
    std::vector<cv::Point2f> p0, p1, pb;
    for (const auto& p : points) p0.push_back(p - cv::Point2f(static_cast<float>(win.x), static_cast<float>(win.y)));
    std::vector<std::uint8_t> st, stb;
    std::vector<float> err;
    const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
    cv::calcOpticalFlowPyrLK(g0, g1, p0, p1, st, err, cv::Size(15, 15), 2, term);
    cv::calcOpticalFlowPyrLK(g1, g0, p1, pb, stb, err, cv::Size(15, 15), 2, term);
    std::vector<float> dx, dy;
    std::vector<cv::Point2f> kept;
    for (std::size_t i = 0; i < p0.size(); ++i) {
      if (!st[i] || !stb[i]) continue;
      const cv::Point2f e = pb[i] - p0[i];
      if (e.x * e.x + e.y * e.y > cfg.flow_fb_px * cfg.flow_fb_px) continue;
      dx.push_back(p1[i].x - p0[i].x);
      dy.push_back(p1[i].y - p0[i].y);
      kept.push_back(p1[i] + cv::Point2f(static_cast<float>(win.x), static_cast<float>(win.y)));
    }
    share = static_cast<double>(kept.size()) / static_cast<double>(points.size());
    points = std::move(kept);
    if (dx.empty()) return {0, 0};
    auto median = [](std::vector<float>& v) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    return {median(dx), median(dy)};
  }

  void lose(TargetState& s, std::string why) {
    tracking = false;
    s.status = TrackStatus::kLost;
    if (s.note.empty()) s.note = std::move(why);
    points.clear();
  }

  TargetState from_labels(const Frame& f, const Segmentation& seg, TargetState s) {
    s.method = "labels";
    if (!f.labels()) {
      s.note = "the source has no ground-truth labels (label: needs synth or OSD data)";
      s.status = TrackStatus::kLost;
      return s;
    }
    const LabelImage& gt = *f.labels();
    const bool osd = f.origin().source == "pcd";
    const std::uint16_t want = spec.id;
    auto is_target = [&](std::uint16_t l) { return osd ? (l / 10 == want && l >= 10) : l == want; };
    for (auto id : touched) count[id] = 0;
    touched.clear();
    std::size_t n = 0;
    int x0 = gt.width(), y0 = gt.height(), x1 = -1, y1 = -1;
    const bool seg_ok = seg.labels.width() == gt.width() && seg.labels.height() == gt.height();
    for (int y = 0; y < gt.height(); ++y) {
      const std::uint16_t* r = gt.row(y);
      for (int x = 0; x < gt.width(); ++x) {
        if (!is_target(r[x])) continue;
        ++n;
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
        if (seg_ok) {
          const std::uint16_t l = seg.labels.at(x, y);
          if (count[l]++ == 0) touched.push_back(l);
        }
      }
    }
    if (n == 0) {
      s.status = TrackStatus::kLost;
      s.note = "label " + std::to_string(want) + " not in this frame (covered, out of view or removed)";
      if (ever) {
        s.x0 = bbox.x;
        s.y0 = bbox.y;
        s.x1 = bbox.x + bbox.width - 1;
        s.y1 = bbox.y + bbox.height - 1;
      }
      return s;
    }
    // The object regions with at least half their pixels on the label; else the object region
    // holding most of the label's pixels, when that is at least kMinLabelShare of them. A plane
    // region (the table the object lies on) is never the target, nor a region that only touches
    // the object's border: then the object is not segmented, and the target is lost.
    constexpr double kMinLabelShare = 0.1;
    std::size_t covered = 0;
    std::uint16_t best = 0;
    std::uint32_t best_n = 0;
    for (auto id : touched) {
      const Region* r = seg.find(id);
      if (id == 0 || r == nullptr || r->kind != RegionKind::kObject) continue;
      if (count[id] > best_n) {
        best_n = count[id];
        best = id;
      }
      if (2 * count[id] >= r->pixels) {
        s.regions.push_back(id);
        covered += count[id];
      }
    }
    if (s.regions.empty() && best != 0 &&
        static_cast<double>(best_n) >= kMinLabelShare * static_cast<double>(n)) {
      s.regions.push_back(best);
      covered = best_n;
    }
    s.x0 = x0;
    s.y0 = y0;
    s.x1 = x1;
    s.y1 = y1;
    bbox = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
    ever = true;
    if (s.regions.empty()) {
      s.status = TrackStatus::kLost;
      s.note = "label " + std::to_string(want) + " (" + std::to_string(n) +
               " pixels) is not segmented: no object region holds a tenth of it";
      return s;
    }
    std::sort(s.regions.begin(), s.regions.end());
    s.status = TrackStatus::kFound;
    s.confidence = static_cast<double>(covered) / static_cast<double>(n);
    s.pixels = n;
    return s;
  }

  TargetState first_sight(const Frame& f, const Segmentation& seg, TargetState s) {
    const int w = seg.labels.width(), h = seg.labels.height();
    std::uint16_t id = 0;
    if (spec.kind == SpecKind::kTemplate) {
      // Not found yet: SIFT on the first frame, then every lost_retry_frames frames.
      if (unseen_frames++ % std::max(1, cfg.lost_retry_frames) != 0) {
        s.note = "not found yet (next detection in " +
                 std::to_string(std::max(1, cfg.lost_retry_frames) -
                                (unseen_frames - 1) % std::max(1, cfg.lost_retry_frames)) +
                 " frames)";
        return s;
      }
      if (!run_sift(s, f, seg)) s.status = TrackStatus::kLost;
      return s;
    }
    if (spec.kind == SpecKind::kRegion) {
      if (seg.find(spec.id) == nullptr) {
        s.note = "no region " + std::to_string(spec.id) + " in this segmentation (" +
                 std::to_string(seg.regions.size()) + " regions)";
        return s;
      }
      id = spec.id;
    } else {
      if (spec.x >= w || spec.y >= h) {
        s.note = "pixel (" + std::to_string(spec.x) + "," + std::to_string(spec.y) +
                 ") is outside the " + std::to_string(w) + "x" + std::to_string(h) + " frame";
        return s;
      }
      id = seg.labels.at(spec.x, spec.y);
      if (id == 0) {
        s.note = "no region under pixel (" + std::to_string(spec.x) + "," + std::to_string(spec.y) +
                 ") (no depth there?)";
        return s;
      }
    }
    Mask k = mask_of(seg, {id});
    learn_appearance(f, k);
    s.status = TrackStatus::kFound;
    s.method = "spec";
    s.confidence = 1.0;
    accept(s, seg, std::move(k), f, {id});
    return s;
  }

  TargetState track(const Frame& f, const Segmentation& seg, TargetState s) {
    const int w = seg.labels.width(), h = seg.labels.height();
    const cv::Rect win = clip(cv::Rect(bbox.x - cfg.window_margin, bbox.y - cfg.window_margin,
                                       bbox.width + 2 * cfg.window_margin,
                                       bbox.height + 2 * cfg.window_margin),
                              w, h);
    double flow_share = 1.0;
    bool changed = false;
    const cv::Point2f d = flow(f, win, flow_share, changed);
    const cv::Point di(cvRound(d.x), cvRound(d.y));
    double seen = 0;
    std::vector<std::uint16_t> ids = overlap(seg, di, seen);
    const bool confident = seen >= cfg.min_visible && flow_share >= cfg.min_flow_share;
    if ((!confident || changed) && appearance) {
      TargetState t = s;
      if (run_sift(t, f, seg)) return t;
      s.sift_ran = true;
      s.inliers = t.inliers;
      s.inlier_ratio = t.inlier_ratio;
      s.matches = t.matches;
      s.note = t.note;
    }
    if (seen < cfg.min_visible || ids.empty()) {
      lose(s, "covered or out of view: " + std::to_string(static_cast<int>(seen * 100)) +
                  " % of the target seen again");
      return s;
    }
    s.status = TrackStatus::kTracked;
    s.method = "overlap";
    s.confidence = std::min(1.0, seen) * std::min(1.0, flow_share / std::max(1e-9, cfg.min_flow_share));
    s.confidence = std::min(s.confidence, std::min(1.0, seen));
    Mask k = mask_of(seg, ids);
    const auto b = detail::regions_bbox(seg, ids);
    bbox = cv::Rect(b[0], b[1], b[2] - b[0] + 1, b[3] - b[1] + 1);
    s.regions = ids;
    s.pixels = k.area;
    if (seen >= cfg.refresh_visible) {
      ref = std::move(k);
    } else {
      ref.org += di;
    }
    if (points.size() < static_cast<std::size_t>(cfg.flow_points / 2)) seed_points(f);
    return s;
  }

  TargetState when_lost(const Frame& f, const Segmentation& seg, TargetState s) {
    ++lost_frames;
    double seen = 0;
    std::vector<std::uint16_t> ids;
    if (!ref.empty()) ids = overlap(seg, {0, 0}, seen);
    const bool back_here = !ids.empty() && seen >= cfg.refresh_visible;
    if (appearance) {
      const int every = std::max(1, cfg.lost_retry_frames);
      if (back_here || lost_frames % every == 0) {
        if (run_sift(s, f, seg)) return s;
      }
      lose(s, "lost (next detection in " + std::to_string(every - lost_frames % every) + " frames)");
      return s;
    }
    if (back_here) {
      s.status = TrackStatus::kFound;
      s.method = "overlap";
      s.confidence = std::min(1.0, seen);
      accept(s, seg, mask_of(seg, ids), f, ids);
      return s;
    }
    lose(s, "lost: not seen again at its last position");
    return s;
  }

  TargetState update(const Frame& f, const Segmentation& seg) {
    const auto t0 = std::chrono::steady_clock::now();
    TargetState s;
    s.frame = f.sequence();
    s.method = "none";
    if (spec.kind == SpecKind::kLabel) {
      s = from_labels(f, seg, s);
    } else if (!f.rgb() || seg.labels.empty() || f.rgb()->width() != seg.labels.width() ||
               f.rgb()->height() != seg.labels.height()) {
      s.note = !f.rgb() ? "frame has no RGB" : "segmentation and RGB sizes differ";
      tracking = false;
    } else if (!ever) {
      s = first_sight(f, seg, s);
    } else if (tracking) {
      s = track(f, seg, s);
    } else {
      s = when_lost(f, seg, s);
    }
    if (spec.kind != SpecKind::kLabel && ever) {
      s.x0 = bbox.x;
      s.y0 = bbox.y;
      s.x1 = bbox.x + bbox.width - 1;
      s.y1 = bbox.y + bbox.height - 1;
    }
    if (s.status == TrackStatus::kLost) {
      s.regions.clear();
      s.pixels = 0;
      s.confidence = 0.0;
      if (s.note.empty()) s.note = "lost";
    }
    if (!appearance_note.empty() && s.status == TrackStatus::kFound && s.method == "spec") {
      s.note = appearance_note;
    }
    s.ever_found = ever;
    prev = f;
    s.ms = Ms(std::chrono::steady_clock::now() - t0).count();
    last = s;
    return s;
  }
};

TargetTracker::TargetTracker(TargetSpec spec, TrackerConfig config, std::string templates_dir)
    : impl_(std::make_unique<Impl>(std::move(spec), config)) {
  if (impl_->spec.kind == SpecKind::kTemplate) {
    impl_->appearance = Template::load(template_path(impl_->spec.name, templates_dir), config.detector);
  }
}

TargetTracker::TargetTracker(TargetSpec spec, Template templ, TrackerConfig config)
    : impl_(std::make_unique<Impl>(std::move(spec), config)) {
  impl_->appearance = std::move(templ);
}

TargetTracker::~TargetTracker() = default;
TargetTracker::TargetTracker(TargetTracker&&) noexcept = default;
TargetTracker& TargetTracker::operator=(TargetTracker&&) noexcept = default;

TargetState TargetTracker::update(const Frame& frame, const Segmentation& seg) {
  return impl_->update(frame, seg);
}
const TargetSpec& TargetTracker::spec() const noexcept { return impl_->spec; }
const std::optional<TargetState>& TargetTracker::last() const noexcept { return impl_->last; }

}  // namespace unstack::target
