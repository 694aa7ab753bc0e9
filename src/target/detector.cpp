#include "unstack/target/detector.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "target_internal.hpp"

namespace unstack::target {

struct Template::Features {
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
};

std::size_t Template::keypoints() const noexcept { return features_->keypoints.size(); }

namespace detail {

cv::Mat grey_of(const RgbImage& rgb) {
  // NOLINTNEXTLINE: a read-only header over the image's pixels.
  const cv::Mat view(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data()));
  cv::Mat grey;
  cv::cvtColor(view, grey, cv::COLOR_RGB2GRAY);
  return grey;
}

cv::Mat grey_roi(const RgbImage& rgb, const cv::Rect& r) {
  const cv::Mat view(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data()));
  cv::Mat grey;
  cv::cvtColor(view(r), grey, cv::COLOR_RGB2GRAY);
  return grey;
}

}  // namespace detail

namespace {

cv::Ptr<cv::SIFT> make_sift(const DetectorConfig& c) {
  return cv::SIFT::create(0, c.sift_layers, c.sift_contrast);
}

Template::Features compute(const cv::Mat& grey, const cv::Mat& mask, const DetectorConfig& c) {
  Template::Features f;
  auto sift = make_sift(c);
  sift->detectAndCompute(grey, mask.empty() ? cv::noArray() : cv::InputArray(mask), f.keypoints,
                         f.descriptors);
  return f;
}

void check_features(const Template::Features& f, const std::string& name,
                    const DetectorConfig& config) {
  if (static_cast<int>(f.keypoints.size()) < config.min_template_features) {
    throw TemplateError(name, "template has " + std::to_string(f.keypoints.size()) +
                                  " SIFT features, fewer than the " +
                                  std::to_string(config.min_template_features) +
                                  " needed to detect it (a plain or tiny object?); name the "
                                  "target by a region or a pixel instead: --target region:N or "
                                  "--target px:X,Y");
  }
}

std::vector<std::array<float, 2>> outline_of(const cv::Mat& mask, int w, int h) {
  std::vector<std::array<float, 2>> out;
  if (!mask.empty()) {
    std::vector<cv::Point> pts, hull;
    cv::findNonZero(mask, pts);
    if (pts.size() >= 3) {
      cv::convexHull(pts, hull);
      for (const auto& p : hull) out.push_back({static_cast<float>(p.x) + 0.5f, static_cast<float>(p.y) + 0.5f});
    }
  }
  if (out.size() < 3) {
    const auto fw = static_cast<float>(w), fh = static_cast<float>(h);
    out = {{0, 0}, {fw, 0}, {fw, fh}, {0, fh}};
  }
  return out;
}

}  // namespace

Template Template::load(const std::string& path, const DetectorConfig& config) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw TemplateError(path, "template image not found (templates are config/templates/NAME.png "
                              "or a path to an image)");
  }
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    img.release();
  }
  if (img.empty()) throw TemplateError(path, "cannot read the template image (not an image?)");
  if (img.depth() != CV_8U) {
    cv::Mat t;
    img.convertTo(t, CV_8U, img.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
    img = t;
  }
  cv::Mat grey, mask;
  switch (img.channels()) {
    case 1: grey = img; break;
    case 3: cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY); break;
    case 4: {
      cv::cvtColor(img, grey, cv::COLOR_BGRA2GRAY);
      cv::extractChannel(img, mask, 3);
      mask = mask > 0;
      break;
    }
    default: throw TemplateError(path, "unsupported number of channels " + std::to_string(img.channels()));
  }
  Template t;
  t.name_ = path;
  t.width_ = grey.cols;
  t.height_ = grey.rows;
  auto f = compute(grey, mask, config);
  check_features(f, path, config);
  t.outline_ = outline_of(mask, grey.cols, grey.rows);
  t.features_ = std::make_shared<const Features>(std::move(f));
  return t;
}

Template Template::from_image(const RgbImage& rgb, const Image<std::uint8_t>& mask,
                              const std::string& name, const DetectorConfig& config) {
  if (rgb.empty()) throw TemplateError(name, "template image is empty");
  const cv::Mat grey = detail::grey_of(rgb);
  cv::Mat m;
  if (!mask.empty()) {
    if (mask.width() != rgb.width() || mask.height() != rgb.height()) {
      throw TemplateError(name, "template mask size differs from the image");
    }
    m = cv::Mat(mask.height(), mask.width(), CV_8UC1, const_cast<std::uint8_t*>(mask.data())) > 0;
  }
  Template t;
  t.name_ = name;
  t.width_ = rgb.width();
  t.height_ = rgb.height();
  auto f = compute(grey, m, config);
  check_features(f, name, config);
  t.outline_ = outline_of(m, rgb.width(), rgb.height());
  t.features_ = std::make_shared<const Features>(std::move(f));
  return t;
}

Detector::Detector(DetectorConfig config) : config_(config) {}

Detection Detector::detect(const Template& templ, const RgbImage& rgb,
                           const Segmentation& seg) const {
  Detection d;
  const auto& tf = templ.features();
  d.template_keypoints = static_cast<int>(tf.keypoints.size());
  if (rgb.empty()) {
    d.why = "frame has no RGB";
    return d;
  }
  const cv::Mat grey = detail::grey_of(rgb);
  std::vector<cv::KeyPoint> kp;
  cv::Mat desc;
  make_sift(config_)->detectAndCompute(grey, cv::noArray(), kp, desc);
  d.frame_keypoints = static_cast<int>(kp.size());
  if (kp.size() < 2 || tf.descriptors.empty()) {
    d.why = "frame has " + std::to_string(kp.size()) + " SIFT features";
    return d;
  }
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(tf.descriptors, desc, knn, 2);
  std::vector<cv::Point2f> pt, ps;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < static_cast<float>(config_.ratio) * m[1].distance) {
      pt.push_back(tf.keypoints[static_cast<std::size_t>(m[0].queryIdx)].pt);
      ps.push_back(kp[static_cast<std::size_t>(m[0].trainIdx)].pt);
    }
  }
  d.matches = static_cast<int>(pt.size());
  if (d.matches < std::max(4, config_.min_inliers)) {
    d.why = std::to_string(d.matches) + " matches < " + std::to_string(std::max(4, config_.min_inliers));
    return d;
  }
  std::vector<cv::Point2f> corners;
  for (const auto& p : templ.outline()) corners.emplace_back(p[0], p[1]);
  const double templ_area = std::abs(cv::contourArea(corners));
  const auto tw = static_cast<float>(templ.width()), th = static_cast<float>(templ.height());
  const std::vector<cv::Point2f> rect{{0, 0}, {tw, 0}, {tw, th}, {0, th}};

  // Fits a model, returns inliers and the outline; empty when implausible.
  auto fit = [&](bool homography, std::vector<std::uint8_t>& inl, std::vector<cv::Point2f>& out) {
    cv::Mat M;
    std::vector<cv::Point2f> box;
    if (homography) {
      M = cv::findHomography(pt, ps, cv::RANSAC, config_.ransac_px, inl, 2000, 0.995);
      if (M.empty()) return 0;
      cv::perspectiveTransform(corners, out, M);
      cv::perspectiveTransform(rect, box, M);
    } else {
      M = cv::estimateAffine2D(pt, ps, inl, cv::RANSAC, config_.ransac_px, 2000, 0.995);
      if (M.empty()) return 0;
      cv::transform(corners, out, M);
      cv::transform(rect, box, M);
    }
    const double area = std::abs(cv::contourArea(out));
    const double scale = std::sqrt(area / std::max(1.0, templ_area));
    if (!cv::isContourConvex(box) || !(scale > 1.0 / config_.max_scale) ||
        !(scale < config_.max_scale)) {
      return -1;
    }
    return static_cast<int>(std::count(inl.begin(), inl.end(), std::uint8_t{1}));
  };
  std::vector<std::uint8_t> inl;
  std::vector<cv::Point2f> outline;
  const bool small = std::min(templ.width(), templ.height()) < config_.small_template_px ||
                     d.matches < config_.affine_below_matches;
  int n = fit(!small, inl, outline);
  d.model = small ? "affine" : "homography";
  if (n <= 0 && !small) {
    n = fit(false, inl, outline);
    d.model = "affine";
  }
  if (n < 0) {
    d.model.clear();
    d.why = "no plausible model (outline not convex or scale beyond " +
            std::to_string(static_cast<int>(config_.max_scale)) + "x)";
    return d;
  }
  d.inliers = std::max(0, n);
  d.inlier_ratio = d.matches > 0 ? static_cast<double>(d.inliers) / d.matches : 0.0;
  if (d.inliers < config_.min_inliers) {
    d.why = std::to_string(d.inliers) + " inliers < " + std::to_string(config_.min_inliers);
    return d;
  }
  if (d.inlier_ratio < config_.min_inlier_ratio) {
    d.why = "inlier ratio " + std::to_string(d.inlier_ratio).substr(0, 4) + " < " +
            std::to_string(config_.min_inlier_ratio).substr(0, 4);
    return d;
  }
  d.found = true;
  for (const auto& p : outline) d.outline.push_back({p.x, p.y});
  for (std::size_t i = 0; i < inl.size(); ++i) {
    if (inl[i]) d.inlier_points.push_back({ps[i].x, ps[i].y});
  }
  // The outline's bbox, clipped to the frame.
  const cv::Rect frame_rect(0, 0, rgb.width(), rgb.height());
  std::vector<cv::Point> poly;
  for (const auto& p : outline) poly.emplace_back(cvRound(p.x), cvRound(p.y));
  const cv::Rect ob = cv::boundingRect(poly) & frame_rect;
  d.x0 = ob.x;
  d.y0 = ob.y;
  d.x1 = ob.x + ob.width - 1;
  d.y1 = ob.y + ob.height - 1;
  if (seg.labels.empty() || seg.labels.width() != rgb.width() ||
      seg.labels.height() != rgb.height()) {
    return d;
  }
  d.regions = detail::merge_regions(seg, d.inlier_points, poly, config_.min_region_inliers,
                                    config_.min_region_inside);
  if (!d.regions.empty()) {
    const auto b = detail::regions_bbox(seg, d.regions);
    d.x0 = b[0];
    d.y0 = b[1];
    d.x1 = b[2];
    d.y1 = b[3];
  }
  return d;
}

namespace detail {

std::vector<std::uint16_t> merge_regions(const Segmentation& seg,
                                         const std::vector<std::array<float, 2>>& points,
                                         const std::vector<cv::Point>& poly, int min_inliers,
                                         double min_inside) {
  const int w = seg.labels.width(), h = seg.labels.height();
  std::vector<int> votes(65536, 0);
  for (const auto& p : points) {
    const int x = static_cast<int>(std::lround(p[0])), y = static_cast<int>(std::lround(p[1]));
    if (seg.labels.contains(x, y)) ++votes[seg.labels.at(x, y)];
  }
  const int need = std::max(min_inliers, static_cast<int>(std::ceil(0.1 * static_cast<double>(points.size()))));
  std::vector<std::size_t> inside(65536, 0);
  if (poly.size() >= 3) {
    const cv::Rect ob = cv::boundingRect(poly) & cv::Rect(0, 0, w, h);
    if (ob.area() > 0) {
      cv::Mat m(ob.height, ob.width, CV_8UC1, cv::Scalar(0));
      std::vector<cv::Point> shifted;
      for (const auto& p : poly) shifted.emplace_back(p.x - ob.x, p.y - ob.y);
      cv::fillPoly(m, std::vector<std::vector<cv::Point>>{shifted}, cv::Scalar(255));
      for (int y = 0; y < ob.height; ++y) {
        const std::uint8_t* mr = m.ptr<std::uint8_t>(y);
        const std::uint16_t* lr = seg.labels.row(y + ob.y) + ob.x;
        for (int x = 0; x < ob.width; ++x) {
          if (mr[x]) ++inside[lr[x]];
        }
      }
    }
  }
  std::vector<std::uint16_t> out;
  for (const Region& r : seg.regions) {
    if (r.kind == RegionKind::kPlane || r.pixels == 0) continue;
    const bool voted = votes[r.id] >= need;
    const bool covered = static_cast<double>(inside[r.id]) >= min_inside * static_cast<double>(r.pixels);
    if (voted || covered) out.push_back(r.id);
  }
  return out;
}

std::array<int, 4> regions_bbox(const Segmentation& seg, const std::vector<std::uint16_t>& ids) {
  std::array<int, 4> b{1 << 30, 1 << 30, -1, -1};
  for (auto id : ids) {
    const Region* r = seg.find(id);
    if (r == nullptr) continue;
    b[0] = std::min(b[0], r->x0);
    b[1] = std::min(b[1], r->y0);
    b[2] = std::max(b[2], r->x1);
    b[3] = std::max(b[3], r->y1);
  }
  if (b[2] < 0) b = {0, 0, -1, -1};
  return b;
}

}  // namespace detail

}  // namespace unstack::target
