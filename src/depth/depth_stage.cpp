#include "unstack/depth/depth_stage.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>
#include <random>
#include <stdexcept>

#include "unstack/core/error.hpp"

namespace unstack {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

cv::Mat depth_mat(const DepthImage& d) {
  // OpenCV only reads through this header; the pixels stay owned by the Image.
  return cv::Mat(d.height(), d.width(), CV_32FC1, const_cast<float*>(d.data()));
}

cv::Mat rgb_float(const RgbImage& rgb) {
  cv::Mat m(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data()));
  cv::Mat f;
  m.convertTo(f, CV_32FC3);
  return f;
}

double spread_limit(const DepthStageConfig& c, double z) {
  return c.spread_abs + c.spread_rel * z * z;
}

}  // namespace

std::string to_string(DepthFilter filter) {
  switch (filter) {
    case DepthFilter::kNone:
      return "none";
    case DepthFilter::kBox:
      return "box";
    case DepthFilter::kJointBilateral:
      return "joint-bilateral";
    case DepthFilter::kGuided:
      return "guided";
    case DepthFilter::kFastGlobalSmoother:
      return "fgs";
  }
  return "?";
}

DepthFilter parse_depth_filter(const std::string& name) {
  for (DepthFilter f : {DepthFilter::kNone, DepthFilter::kBox, DepthFilter::kJointBilateral,
                        DepthFilter::kGuided, DepthFilter::kFastGlobalSmoother}) {
    if (to_string(f) == name) return f;
  }
  throw std::invalid_argument("unknown depth filter '" + name +
                              "' (none, box, joint-bilateral, guided, fgs)");
}

DepthStage::DepthStage(const Calibration& calibration, DepthStageConfig config)
    : calib_(calibration), config_(config) {}

DepthImage DepthStage::filter(const DepthImage& depth, const RgbImage& rgb,
                              MaskImage* filled) const {
  const int w = depth.width(), h = depth.height();
  if (config_.filter == DepthFilter::kNone || depth.empty()) {
    if (filled) *filled = MaskImage::filled(w, h, 0);
    return depth;
  }
  const cv::Mat d = depth_mat(depth);
  const cv::Mat valid = d > 0.0f;
  cv::Mat m;
  valid.convertTo(m, CV_32F, 1.0 / 255.0);

  // Normalised convolution: filter (depth, weight) together, divide. Each filter is linear in its
  // source for a fixed guide, so the ratio is the guide-weighted mean over valid pixels only.
  cv::Mat src;
  cv::merge(std::vector<cv::Mat>{d, m, cv::Mat::zeros(h, w, CV_32F)}, src);
  cv::Mat out;
  const int r = config_.radius;
  const bool guided = !rgb.empty() && rgb.width() == w && rgb.height() == h;
  DepthFilter kind = config_.filter;
  if (!guided) kind = DepthFilter::kBox;
  switch (kind) {
    case DepthFilter::kJointBilateral: {
      cv::ximgproc::jointBilateralFilter(rgb_float(rgb), src, out, 2 * r + 1, config_.sigma_colour,
                                         static_cast<double>(r));
      break;
    }
    case DepthFilter::kGuided: {
      cv::Mat g;
      cv::Mat(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data())).copyTo(g);
      cv::ximgproc::guidedFilter(g, src, out, r, config_.sigma_colour * config_.sigma_colour);
      break;
    }
    case DepthFilter::kFastGlobalSmoother: {
      cv::Mat g;
      cv::Mat(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data())).copyTo(g);
      cv::ximgproc::fastGlobalSmootherFilter(g, src, out, 8.0 * r * r, config_.sigma_colour);
      break;
    }
    default:
      cv::boxFilter(src, out, CV_32F, cv::Size(2 * r + 1, 2 * r + 1));
      break;
  }
  // Holes wider than the guided window: an unguided box estimate over fill_radius.
  const int fr = std::max(config_.fill_radius, r);
  cv::Mat wide;
  cv::boxFilter(src, wide, CV_32F, cv::Size(2 * fr + 1, 2 * fr + 1));
  // Local spread of the valid depths over the fill window: a hole next to two surfaces is
  // never bridged.
  cv::Mat for_min = d.clone();
  for_min.setTo(1e6f, ~valid);
  cv::Mat dmax, dmin;
  const cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * fr + 1, 2 * fr + 1));
  cv::dilate(d, dmax, k);
  cv::erode(for_min, dmin, k);

  std::vector<float> result(depth.size(), 0.0f);
  std::vector<std::uint8_t> fill_mask(depth.size(), 0);
  const auto smooth_k = static_cast<float>(config_.smooth_sigmas);
  const auto min_support = static_cast<float>(config_.min_support);
  for (int y = 0; y < h; ++y) {
    const float* dr = d.ptr<float>(y);
    const auto* o = out.ptr<cv::Vec3f>(y);
    const auto* wd = wide.ptr<cv::Vec3f>(y);
    const float* mx = dmax.ptr<float>(y);
    const float* mn = dmin.ptr<float>(y);
    for (int x = 0; x < w; ++x) {
      const std::size_t i =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
      const float z = dr[x];
      const float wsum = o[x][1];
      const float est = wsum > 1e-6f ? o[x][0] / wsum : 0.0f;
      if (z > 0.0f) {
        const auto lim = smooth_k * static_cast<float>(kinect_sigma_z(z));
        result[i] = (wsum > 1e-6f && std::abs(est - z) < lim) ? est : z;
      } else if (mx[x] > 0.0f) {
        const float wide_sum = wd[x][1];
        const float fill = wsum >= min_support && est > 0.0f ? est
                           : wide_sum >= min_support         ? wd[x][0] / wide_sum
                                                             : 0.0f;
        if (fill > 0.0f && mx[x] - mn[x] < static_cast<float>(spread_limit(config_, fill))) {
          result[i] = fill;
          fill_mask[i] = 1;
        }
      }
    }
  }
  if (filled) *filled = MaskImage(w, h, std::move(fill_mask));
  return DepthImage(w, h, std::move(result));
}

DepthStageResult DepthStage::process(const Frame& frame) const {
  const auto depth = registered_depth(frame, calib_);
  if (!depth) {
    throw InputError(frame.origin().file, "frame has no depth",
                     static_cast<std::int64_t>(frame.origin().index));
  }
  return process(*depth, frame.rgb() ? *frame.rgb() : RgbImage{}, frame.accel());
}

DepthStageResult DepthStage::process(const DepthImage& depth, const RgbImage& rgb,
                                     const std::optional<AccelSample>& accel) const {
  DepthStageResult r;
  r.depth = filter(depth, rgb, &r.filled);
  Intrinsics k = calib_.rgb;
  k.width = depth.width();
  k.height = depth.height();
  r.cloud = depth_to_cloud(r.depth, k);
  if (config_.compute_normals) r.normals = compute_normals(r.cloud, config_.normal_radius);
  if (config_.estimate_gravity) {
    if (accel) {
      if (auto g = gravity_from_accel(*accel)) {
        r.gravity = (calib_.R_CD * *g).normalized();
        r.gravity_source = "accelerometer";
      }
    }
    if (!r.gravity && !r.normals.empty()) {
      r.gravity = gravity_from_dominant_plane(r.cloud, r.normals);
      if (r.gravity) r.gravity_source = "dominant-plane";
    }
  }
  return r;
}

NormalImage compute_normals(const Cloud& cloud, int radius) {
  const int w = cloud.width(), h = cloud.height();
  std::vector<Point3f> n(cloud.size(), Point3f{kNaN, kNaN, kNaN});
  const Point3f* p = cloud.data();
  auto idx = [w](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  auto close = [](const Point3f& a, const Point3f& c) {
    if (!a.valid()) return false;
    const float lim = 4.0f * static_cast<float>(kinect_sigma_z(c.z)) + 0.01f;
    return std::abs(a.z - c.z) < lim;
  };
  // One tangent along an axis: central difference when both sides are on the centre's surface,
  // else the one-sided difference that is.
  auto tangent = [&](const Point3f& c, const Point3f* lo, const Point3f* hi, Eigen::Vector3f& t) {
    const bool l = lo && close(*lo, c), u = hi && close(*hi, c);
    if (l && u) {
      t = {hi->x - lo->x, hi->y - lo->y, hi->z - lo->z};
    } else if (u) {
      t = {hi->x - c.x, hi->y - c.y, hi->z - c.z};
    } else if (l) {
      t = {c.x - lo->x, c.y - lo->y, c.z - lo->z};
    } else {
      return false;
    }
    return true;
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Point3f& c = p[idx(x, y)];
      if (!c.valid()) continue;
      const Point3f* l = x - radius >= 0 ? &p[idx(x - radius, y)] : nullptr;
      const Point3f* r = x + radius < w ? &p[idx(x + radius, y)] : nullptr;
      const Point3f* u = y - radius >= 0 ? &p[idx(x, y - radius)] : nullptr;
      const Point3f* d = y + radius < h ? &p[idx(x, y + radius)] : nullptr;
      Eigen::Vector3f tx, ty;
      if (!tangent(c, l, r, tx) || !tangent(c, u, d, ty)) continue;
      Eigen::Vector3f nn = ty.cross(tx);
      const float len = nn.norm();
      if (len < 1e-12f) continue;
      nn /= len;
      if (nn.dot(Eigen::Vector3f(c.x, c.y, c.z)) > 0) nn = -nn;
      n[idx(x, y)] = {nn.x(), nn.y(), nn.z()};
    }
  }
  return NormalImage(w, h, std::move(n));
}

std::optional<PlaneFit> dominant_plane(const Cloud& cloud, const NormalImage& normals) {
  struct Sample {
    Eigen::Vector3f p, n;
  };
  std::vector<Sample> pts;
  pts.reserve(cloud.size() / 16);
  for (int y = 0; y < cloud.height(); y += 4) {
    for (int x = 0; x < cloud.width(); x += 4) {
      const Point3f& p = cloud.at(x, y);
      const Point3f& n = normals.at(x, y);
      if (!p.valid() || !n.valid()) continue;
      pts.push_back({{p.x, p.y, p.z}, {n.x, n.y, n.z}});
    }
  }
  if (pts.size() < 100) return std::nullopt;
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, pts.size() - 1);
  const float cos_max = std::cos(15.0f * 3.14159265f / 180.0f);
  auto score = [&](const Eigen::Vector3f& n, float off, std::vector<std::size_t>* in) {
    std::size_t count = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float tol = 0.015f + 3.0f * static_cast<float>(kinect_sigma_z(pts[i].p.z()));
      if (std::abs(n.dot(pts[i].p) + off) < tol && n.dot(pts[i].n) > cos_max) {
        ++count;
        if (in) in->push_back(i);
      }
    }
    return count;
  };
  std::size_t best[2] = {0, 0};  // [0] up-facing, [1] any
  Eigen::Vector3f best_n[2];
  float best_off[2] = {0, 0};
  for (int it = 0; it < 120; ++it) {
    const Sample& s = pts[pick(rng)];
    const float off = -s.n.dot(s.p);
    const std::size_t c = score(s.n, off, nullptr);
    const int slot = s.n.y() < -0.3f ? 0 : 1;
    for (int k = slot; k < 2; ++k) {
      if (c > best[k]) {
        best[k] = c;
        best_n[k] = s.n;
        best_off[k] = off;
      }
    }
  }
  const std::size_t min_count = pts.size() / 20;
  const int slot = best[0] >= min_count ? 0 : (best[1] >= min_count ? 1 : -1);
  if (slot < 0) return std::nullopt;
  // Least-squares refinement over the inliers (twice).
  Eigen::Vector3f n = best_n[slot];
  float off = best_off[slot];
  std::size_t count = 0;
  for (int round = 0; round < 2; ++round) {
    std::vector<std::size_t> in;
    count = score(n, off, &in);
    if (in.size() < 3) break;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (auto i : in) mean += pts[i].p.cast<double>();
    mean /= static_cast<double>(in.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (auto i : in) {
      const Eigen::Vector3d d = pts[i].p.cast<double>() - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d nd = es.eigenvectors().col(0);
    if (nd.dot(mean) > 0) nd = -nd;
    n = nd.cast<float>();
    off = static_cast<float>(-nd.dot(mean));
  }
  PlaneFit fit;
  fit.normal = n.cast<double>();
  fit.offset = off;
  fit.inliers = count;
  return fit;
}

std::optional<Eigen::Vector3d> gravity_from_dominant_plane(const Cloud& cloud,
                                                           const NormalImage& normals) {
  const auto plane = dominant_plane(cloud, normals);
  if (!plane) return std::nullopt;
  return -plane->normal;
}

}  // namespace unstack
