// Per-region features for the structure classifier: one pass over the label image gathering each
// region's pixels, then per-region statistics. See region_features.hpp for the frame conventions.
#include "unstack/classify/region_features.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <tuple>

namespace unstack::classify {

namespace {

constexpr int kNormalBins = 6;
constexpr int kHueBins = 8;  // + one achromatic bin
constexpr int kValueBins = 3;
constexpr int kSiftBins = 8;

// Feature indices (the names below follow the same order).
enum : std::size_t {
  kLogPixels,
  kPixelShare,
  kBoxW,
  kBoxH,
  kBoxFill,
  kBoxCx,
  kBoxCy,
  kTouchesBorder,
  kExtentUp,
  kExtentMajor,
  kExtentMinor,
  kHeightMean,
  kHeightTop,
  kHeightBottom,
  kCameraAboveTop,
  kNormalAbsUp,
  kNormalUp,
  kNormalHist,  // kNormalBins
  kNormalSpread = kNormalHist + kNormalBins,
  kEigMin,
  kEigMid,
  kEigMax,
  kDepthMedian,
  kDepthRelative,
  kDepthRank,
  kDepthSpread,
  kValidShare,
  kHueHist,  // kHueBins + 1
  kValueHist = kHueHist + kHueBins + 1,
  kSaturationMean = kValueHist + kValueBins,
  kSiftDensity,
  kSiftResponse,
  kSiftLogSize,
  kSiftHist,  // kSiftBins
  kEnd = kSiftHist + kSiftBins,
};
static_assert(kEnd == kRegionFeatureCount, "kRegionFeatureCount must match the feature list");

std::array<std::string_view, kRegionFeatureCount> make_names() {
  std::array<std::string_view, kRegionFeatureCount> n{};
  n[kLogPixels] = "log10_pixels";
  n[kPixelShare] = "pixel_share";
  n[kBoxW] = "box2d_width";
  n[kBoxH] = "box2d_height";
  n[kBoxFill] = "box2d_fill";
  n[kBoxCx] = "box2d_centre_x";
  n[kBoxCy] = "box2d_centre_y";
  n[kTouchesBorder] = "touches_border";
  n[kExtentUp] = "extent_up";
  n[kExtentMajor] = "extent_major";
  n[kExtentMinor] = "extent_minor";
  n[kHeightMean] = "height_mean";
  n[kHeightTop] = "height_top";
  n[kHeightBottom] = "height_bottom";
  n[kCameraAboveTop] = "camera_above_top";
  n[kNormalAbsUp] = "normal_abs_up";
  n[kNormalUp] = "normal_up";
  static constexpr std::array<std::string_view, kNormalBins> nh = {
      "normal_up_hist0", "normal_up_hist1", "normal_up_hist2",
      "normal_up_hist3", "normal_up_hist4", "normal_up_hist5"};
  for (int i = 0; i < kNormalBins; ++i) n[kNormalHist + i] = nh[static_cast<std::size_t>(i)];
  n[kNormalSpread] = "normal_spread";
  n[kEigMin] = "shape_sigma_min";
  n[kEigMid] = "shape_sigma_mid";
  n[kEigMax] = "shape_sigma_max";
  n[kDepthMedian] = "depth_median";
  n[kDepthRelative] = "depth_relative";
  n[kDepthRank] = "depth_rank";
  n[kDepthSpread] = "depth_spread";
  n[kValidShare] = "valid_share";
  static constexpr std::array<std::string_view, kHueBins + 1> hh = {
      "hue_hist0", "hue_hist1", "hue_hist2", "hue_hist3", "hue_hist4",
      "hue_hist5", "hue_hist6", "hue_hist7", "achromatic"};
  for (int i = 0; i <= kHueBins; ++i) n[kHueHist + i] = hh[static_cast<std::size_t>(i)];
  static constexpr std::array<std::string_view, kValueBins> vh = {"value_hist0", "value_hist1",
                                                                  "value_hist2"};
  for (int i = 0; i < kValueBins; ++i) n[kValueHist + i] = vh[static_cast<std::size_t>(i)];
  n[kSaturationMean] = "saturation_mean";
  n[kSiftDensity] = "sift_density";
  n[kSiftResponse] = "sift_response";
  n[kSiftLogSize] = "sift_log_size";
  static constexpr std::array<std::string_view, kSiftBins> sh = {
      "sift_orient0", "sift_orient1", "sift_orient2", "sift_orient3",
      "sift_orient4", "sift_orient5", "sift_orient6", "sift_orient7"};
  for (int i = 0; i < kSiftBins; ++i) n[kSiftHist + i] = sh[static_cast<std::size_t>(i)];
  return n;
}

/// The q-quantile (0..1) of `v` (reordered); 0 when empty.
double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const auto k =
      static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

struct Keypoint {
  float x, y, size, response;
  std::array<float, kSiftBins> orient;
};

/// SIFT on the half-resolution grey image; keypoints in full-resolution pixels, sorted so the
/// result does not depend on OpenCV's thread scheduling.
std::vector<Keypoint> sift_keypoints(const RgbImage& rgb) {
  std::vector<Keypoint> out;
  if (rgb.empty()) return out;
  const cv::Mat colour(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data()));
  cv::Mat grey, half;
  cv::cvtColor(colour, grey, cv::COLOR_RGB2GRAY);
  cv::resize(grey, half, cv::Size(rgb.width() / 2, rgb.height() / 2), 0, 0, cv::INTER_AREA);
  static thread_local cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  sift->detectAndCompute(half, cv::noArray(), kps, desc);
  out.reserve(kps.size());
  for (std::size_t i = 0; i < kps.size(); ++i) {
    Keypoint k{};
    k.x = kps[i].pt.x * 2.0f;
    k.y = kps[i].pt.y * 2.0f;
    k.size = kps[i].size * 2.0f;
    k.response = kps[i].response;
    const float* d = desc.ptr<float>(static_cast<int>(i));
    double sum = 0;
    for (int c = 0; c < 16; ++c) {
      for (int o = 0; o < kSiftBins; ++o) {
        k.orient[static_cast<std::size_t>(o)] += d[c * kSiftBins + o];
        sum += d[c * kSiftBins + o];
      }
    }
    if (sum > 0) {
      for (float& v : k.orient) v = static_cast<float>(v / sum);
    }
    out.push_back(k);
  }
  std::sort(out.begin(), out.end(), [](const Keypoint& a, const Keypoint& b) {
    return std::tie(a.y, a.x, a.size, a.response) < std::tie(b.y, b.x, b.size, b.response);
  });
  return out;
}

}  // namespace

const std::array<std::string_view, kRegionFeatureCount>& region_feature_names() {
  static const auto names = make_names();
  return names;
}

struct RegionFeatureExtractor::Impl {
  const DepthStageResult* depth = nullptr;
  int w = 0, h = 0;
  Eigen::Vector3d up, e1, e2;
  double ground = 0, z05 = 0, z50 = 0, z95 = 0;
  cv::Mat hsv;
  std::vector<Keypoint> keypoints;
};

RegionFeatureExtractor::RegionFeatureExtractor(const DepthStageResult& depth, const RgbImage& rgb)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.depth = &depth;
  const Cloud& cloud = depth.cloud;
  m.w = cloud.width();
  m.h = cloud.height();
  if (!rgb.empty() && (rgb.width() != m.w || rgb.height() != m.h)) {
    throw std::invalid_argument("region_features: the cloud and the RGB image differ in size");
  }
  m.up = depth.gravity ? Eigen::Vector3d(-depth.gravity->normalized()) : Eigen::Vector3d(0, -1, 0);
  // Two horizontal axes completing `up`.
  m.e1 = (std::abs(m.up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
             .cross(m.up)
             .normalized();
  m.e2 = m.up.cross(m.e1);
  // Frame statistics: lowest visible surface along up, depth quantiles (every 4th pixel).
  std::vector<double> frame_u, frame_z;
  for (int y = 0; y < m.h; y += 4) {
    const Point3f* prow = cloud.row(y);
    for (int x = 0; x < m.w; x += 4) {
      if (!prow[x].valid()) continue;
      const Eigen::Vector3d p(prow[x].x, prow[x].y, prow[x].z);
      frame_u.push_back(m.up.dot(p));
      frame_z.push_back(p.z());
    }
  }
  m.ground = quantile(frame_u, 0.01);
  m.z05 = quantile(frame_z, 0.05);
  m.z50 = quantile(frame_z, 0.5);
  m.z95 = quantile(frame_z, 0.95);
  if (!rgb.empty()) {
    const cv::Mat colour(m.h, m.w, CV_8UC3, const_cast<Rgb8*>(rgb.data()));
    cv::cvtColor(colour, m.hsv, cv::COLOR_RGB2HSV);  // H 0..179, S and V 0..255
  }
  m.keypoints = sift_keypoints(rgb);
}

RegionFeatureExtractor::~RegionFeatureExtractor() = default;

std::vector<RegionFeatures> region_features(const LabelImage& labels,
                                            std::span<const Region> regions,
                                            const DepthStageResult& depth, const RgbImage& rgb) {
  return RegionFeatureExtractor(depth, rgb).features(labels, regions);
}

std::vector<RegionFeatures> RegionFeatureExtractor::features(
    const LabelImage& labels, std::span<const Region> regions) const {
  const Impl& m = *impl_;
  const int w = m.w, h = m.h;
  if (labels.width() != w || labels.height() != h) {
    throw std::invalid_argument("region_features: the labels and the cloud differ in size");
  }
  const DepthStageResult& depth = *m.depth;
  const Cloud& cloud = depth.cloud;
  const bool have_normals = depth.normals.width() == w && depth.normals.height() == h;
  const Eigen::Vector3d& up = m.up;
  const Eigen::Vector3d& e1 = m.e1;
  const Eigen::Vector3d& e2 = m.e2;
  const double ground = m.ground, z05 = m.z05, z50 = m.z50, z95 = m.z95;
  const cv::Mat& hsv = m.hsv;

  // Region index per label value, and each region's pixels.
  std::vector<int> index(65536, -1);
  for (std::size_t i = 0; i < regions.size(); ++i) index[regions[i].id] = static_cast<int>(i);
  std::vector<std::vector<int>> pixels(regions.size());
  for (int y = 0; y < h; ++y) {
    const std::uint16_t* lrow = labels.row(y);
    for (int x = 0; x < w; ++x) {
      const int r = index[lrow[x]];
      if (lrow[x] != 0 && r >= 0) pixels[static_cast<std::size_t>(r)].push_back(y * w + x);
    }
  }
  std::vector<std::vector<const Keypoint*>> region_kps(regions.size());
  for (const Keypoint& k : m.keypoints) {
    const int x = std::clamp(static_cast<int>(std::lround(k.x)), 0, w - 1);
    const int y = std::clamp(static_cast<int>(std::lround(k.y)), 0, h - 1);
    const std::uint16_t l = labels.at(x, y);
    if (l != 0 && index[l] >= 0) region_kps[static_cast<std::size_t>(index[l])].push_back(&k);
  }

  std::vector<RegionFeatures> out(regions.size());
  std::vector<double> us, zs, a1, a2;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    const Region& reg = regions[r];
    RegionFeatures& f = out[r];
    f.fill(0.0f);
    const std::vector<int>& px = pixels[r];
    const auto n = static_cast<double>(px.size());
    if (px.empty()) continue;
    const double bw = reg.x1 - reg.x0 + 1, bh = reg.y1 - reg.y0 + 1;
    f[kLogPixels] = static_cast<float>(std::log10(n));
    f[kPixelShare] = static_cast<float>(n / (static_cast<double>(w) * h));
    f[kBoxW] = static_cast<float>(bw / w);
    f[kBoxH] = static_cast<float>(bh / h);
    f[kBoxFill] = static_cast<float>(n / (bw * bh));
    f[kBoxCx] = static_cast<float>((reg.x0 + reg.x1) * 0.5 / w);
    f[kBoxCy] = static_cast<float>((reg.y0 + reg.y1) * 0.5 / h);
    f[kTouchesBorder] =
        (reg.x0 <= 1 || reg.y0 <= 1 || reg.x1 >= w - 2 || reg.y1 >= h - 2) ? 1.0f : 0.0f;

    // Geometry of the valid points.
    us.clear();
    zs.clear();
    a1.clear();
    a2.clear();
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sq = Eigen::Matrix3d::Zero();
    Eigen::Vector3d nsum = Eigen::Vector3d::Zero();
    double nabs = 0, nup = 0;
    std::array<double, kNormalBins> nhist{};
    std::size_t nn = 0;
    std::array<double, kHueBins + 1> hue{};
    std::array<double, kValueBins> val{};
    double sat = 0;
    for (const int i : px) {
      const int x = i % w, y = i / w;
      const Point3f& p = cloud.at(x, y);
      if (p.valid()) {
        const Eigen::Vector3d v(p.x, p.y, p.z);
        sum += v;
        sq += v * v.transpose();
        us.push_back(up.dot(v));
        zs.push_back(v.z());
        if (have_normals) {
          const Point3f& q = depth.normals.at(x, y);
          if (q.valid()) {
            const Eigen::Vector3d nv(q.x, q.y, q.z);
            const double c = std::clamp(up.dot(nv), -1.0, 1.0);
            nsum += nv;
            nabs += std::abs(c);
            nup += c;
            const int b =
                std::min(kNormalBins - 1, static_cast<int>((c + 1.0) * 0.5 * kNormalBins));
            nhist[static_cast<std::size_t>(b)] += 1;
            ++nn;
          }
        }
      }
      if (!hsv.empty()) {
        const cv::Vec3b c = hsv.at<cv::Vec3b>(y, x);
        const double s = c[1] / 255.0, v = c[2] / 255.0;
        sat += s;
        if (s < 0.15 || v < 0.12) {
          hue[kHueBins] += 1;
        } else {
          hue[static_cast<std::size_t>(std::min(kHueBins - 1, c[0] * kHueBins / 180))] += 1;
        }
        val[static_cast<std::size_t>(std::min(kValueBins - 1, static_cast<int>(v * kValueBins)))] +=
            1;
      }
    }
    const auto nv = static_cast<double>(us.size());
    f[kValidShare] = static_cast<float>(nv / n);
    if (nv >= 3) {
      const Eigen::Vector3d mean = sum / nv;
      const Eigen::Matrix3d cov = sq / nv - mean * mean.transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov, Eigen::EigenvaluesOnly);
      const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);  // ascending
      f[kEigMin] = static_cast<float>(std::sqrt(ev[0]));
      f[kEigMid] = static_cast<float>(std::sqrt(ev[1]));
      f[kEigMax] = static_cast<float>(std::sqrt(ev[2]));
      // Horizontal principal axes.
      Eigen::Matrix2d hc;
      hc << e1.dot(cov * e1), e1.dot(cov * e2), e2.dot(cov * e1), e2.dot(cov * e2);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> hs(hc);
      const Eigen::Vector2d major = hs.eigenvectors().col(1);
      const Eigen::Vector3d ax = major.x() * e1 + major.y() * e2;
      const Eigen::Vector3d ay = up.cross(ax);
      for (const int i : px) {
        const Point3f& p = cloud.at(i % w, i / w);
        if (!p.valid()) continue;
        const Eigen::Vector3d v(p.x, p.y, p.z);
        a1.push_back(ax.dot(v));
        a2.push_back(ay.dot(v));
      }
      const double u05 = quantile(us, 0.05), u95 = quantile(us, 0.95);
      f[kExtentUp] = static_cast<float>(u95 - u05);
      f[kExtentMajor] = static_cast<float>(quantile(a1, 0.95) - quantile(a1, 0.05));
      f[kExtentMinor] = static_cast<float>(quantile(a2, 0.95) - quantile(a2, 0.05));
      f[kHeightMean] = static_cast<float>(up.dot(mean) - ground);
      f[kHeightTop] = static_cast<float>(u95 - ground);
      f[kHeightBottom] = static_cast<float>(u05 - ground);
      f[kCameraAboveTop] = static_cast<float>(-u95);
      const double zm = quantile(zs, 0.5);
      f[kDepthMedian] = static_cast<float>(zm);
      f[kDepthRelative] = static_cast<float>(z50 > 0 ? zm / z50 : 1.0);
      f[kDepthRank] = static_cast<float>(z95 > z05 ? (zm - z05) / (z95 - z05) : 0.5);
      f[kDepthSpread] = static_cast<float>(quantile(zs, 0.95) - quantile(zs, 0.05));
    }
    if (nn > 0) {
      const auto k = static_cast<double>(nn);
      f[kNormalAbsUp] = static_cast<float>(nabs / k);
      f[kNormalUp] = static_cast<float>(nup / k);
      for (int b = 0; b < kNormalBins; ++b) {
        f[kNormalHist + b] = static_cast<float>(nhist[static_cast<std::size_t>(b)] / k);
      }
      f[kNormalSpread] = static_cast<float>(1.0 - nsum.norm() / k);
    }
    if (!hsv.empty()) {
      for (int b = 0; b <= kHueBins; ++b) {
        f[kHueHist + b] = static_cast<float>(hue[static_cast<std::size_t>(b)] / n);
      }
      for (int b = 0; b < kValueBins; ++b) {
        f[kValueHist + b] = static_cast<float>(val[static_cast<std::size_t>(b)] / n);
      }
      f[kSaturationMean] = static_cast<float>(sat / n);
    }
    const std::vector<const Keypoint*>& kps = region_kps[r];
    f[kSiftDensity] = static_cast<float>(1000.0 * static_cast<double>(kps.size()) / n);
    if (!kps.empty()) {
      double resp = 0, lsize = 0;
      std::array<double, kSiftBins> hist{};
      for (const Keypoint* k : kps) {
        resp += k->response;
        lsize += std::log(std::max(k->size, 1e-3f));
        for (int b = 0; b < kSiftBins; ++b) {
          hist[static_cast<std::size_t>(b)] += k->orient[static_cast<std::size_t>(b)];
        }
      }
      const auto m = static_cast<double>(kps.size());
      f[kSiftResponse] = static_cast<float>(resp / m);
      f[kSiftLogSize] = static_cast<float>(lsize / m);
      for (int b = 0; b < kSiftBins; ++b) {
        f[kSiftHist + b] = static_cast<float>(hist[static_cast<std::size_t>(b)] / m);
      }
    }
  }
  return out;
}

}  // namespace unstack::classify
