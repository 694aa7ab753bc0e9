#include "unstack/depth/depth_stage.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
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

// ---- fast building blocks (own code, no OpenCV) ----

/// Scratch buffers reused across calls on one thread (no allocation per frame after the first).
struct Scratch {
  std::vector<float> a, m, wx, wy, mx, mn, g1, g2, s1, s2, tmp_max, tmp_min, pmax, pmin, smax, smin;
  std::vector<float> zero, inf;
  std::vector<double> ia, im;
  std::vector<std::uint16_t> dx, dy;
};
Scratch& scratch() {
  thread_local Scratch s;
  return s;
}

template <class V>
void ensure(V& v, std::size_t n) {
  if (v.size() < n) v.resize(n);
}

/// Running maximum of `hi` and minimum of `lo` over a (2r+1)^2 window (van Herk / Gil-Werman:
/// about three comparisons per pixel and direction whatever r). Outside the image counts as
/// neutral (0 for the maximum, +inf for the minimum).
void window_max_min(const float* depth, int w, int h, int r, float* out_max, float* out_min,
                    Scratch& s) {
  const int k = 2 * r + 1;
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  constexpr float kInf = std::numeric_limits<float>::infinity();
  ensure(s.tmp_max, n);
  ensure(s.tmp_min, n);
  // Horizontal pass, row by row, on a padded copy.
  const int wp = w + 2 * r;
  const int wpad = ((wp + k - 1) / k) * k;
  std::vector<float>& g1 = s.g1;
  std::vector<float>& g2 = s.g2;
  std::vector<float>& s1 = s.s1;
  std::vector<float>& s2 = s.s2;
  ensure(g1, static_cast<std::size_t>(wpad));
  ensure(g2, static_cast<std::size_t>(wpad));
  ensure(s1, static_cast<std::size_t>(wpad));
  ensure(s2, static_cast<std::size_t>(wpad));
  for (int y = 0; y < h; ++y) {
    const float* rh = depth + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    auto vh = [&](int i) { return i >= r && i < r + w ? rh[i - r] : 0.0f; };
    auto vl = [&](int i) { return i >= r && i < r + w && rh[i - r] > 0.0f ? rh[i - r] : kInf; };
    for (int b = 0; b < wpad; b += k) {
      g1[static_cast<std::size_t>(b)] = vh(b);
      g2[static_cast<std::size_t>(b)] = vl(b);
      for (int i = b + 1; i < b + k; ++i) {
        g1[static_cast<std::size_t>(i)] = std::max(g1[static_cast<std::size_t>(i - 1)], vh(i));
        g2[static_cast<std::size_t>(i)] = std::min(g2[static_cast<std::size_t>(i - 1)], vl(i));
      }
      s1[static_cast<std::size_t>(b + k - 1)] = vh(b + k - 1);
      s2[static_cast<std::size_t>(b + k - 1)] = vl(b + k - 1);
      for (int i = b + k - 2; i >= b; --i) {
        s1[static_cast<std::size_t>(i)] = std::max(s1[static_cast<std::size_t>(i + 1)], vh(i));
        s2[static_cast<std::size_t>(i)] = std::min(s2[static_cast<std::size_t>(i + 1)], vl(i));
      }
    }
    float* oh = s.tmp_max.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    float* ol = s.tmp_min.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    // Window of output x is padded [x, x + 2r].
    for (int x = 0; x < w; ++x) {
      const auto a = static_cast<std::size_t>(x), e = static_cast<std::size_t>(x + 2 * r);
      oh[x] = std::max(s1[a], g1[e]);
      ol[x] = std::min(s2[a], g2[e]);
    }
  }
  // Vertical pass on whole rows (vectorises across x): prefix and suffix within blocks of k rows
  // of the padded column, written to out_max/out_min-sized scratch rows.
  const int hp = h + 2 * r;
  const int hpad = ((hp + k - 1) / k) * k;
  const std::size_t rows = static_cast<std::size_t>(hpad) * static_cast<std::size_t>(w);
  ensure(s.pmax, rows);
  ensure(s.pmin, rows);
  ensure(s.smax, rows);
  ensure(s.smin, rows);
  float* pmax = s.pmax.data();
  float* pmin = s.pmin.data();
  float* smax = s.smax.data();
  float* smin = s.smin.data();
  auto row_of = [&](int i, bool is_max) -> const float* {
    std::vector<float>& zero = s.zero;
    std::vector<float>& inf = s.inf;
    if (i >= r && i < r + h) {
      return (is_max ? s.tmp_max.data() : s.tmp_min.data()) +
             static_cast<std::size_t>(i - r) * static_cast<std::size_t>(w);
    }
    if (zero.size() < static_cast<std::size_t>(w)) {
      zero.assign(static_cast<std::size_t>(w), 0.0f);
      inf.assign(static_cast<std::size_t>(w), kInf);
    }
    return is_max ? zero.data() : inf.data();
  };
  const auto W = static_cast<std::size_t>(w);
  for (int b = 0; b < hpad; b += k) {
    for (int i = b; i < b + k; ++i) {
      const float* vh = row_of(i, true);
      const float* vl = row_of(i, false);
      float* gm = pmax + static_cast<std::size_t>(i) * W;
      float* gn = pmin + static_cast<std::size_t>(i) * W;
      if (i == b) {
        std::copy(vh, vh + w, gm);
        std::copy(vl, vl + w, gn);
      } else {
        const float* pm = gm - W;
        const float* pn = gn - W;
        for (std::size_t x = 0; x < W; ++x) {
          gm[x] = std::max(pm[x], vh[x]);
          gn[x] = std::min(pn[x], vl[x]);
        }
      }
    }
    for (int i = b + k - 1; i >= b; --i) {
      const float* vh = row_of(i, true);
      const float* vl = row_of(i, false);
      float* gm = smax + static_cast<std::size_t>(i) * W;
      float* gn = smin + static_cast<std::size_t>(i) * W;
      if (i == b + k - 1) {
        std::copy(vh, vh + w, gm);
        std::copy(vl, vl + w, gn);
      } else {
        const float* pm = gm + W;
        const float* pn = gn + W;
        for (std::size_t x = 0; x < W; ++x) {
          gm[x] = std::max(pm[x], vh[x]);
          gn[x] = std::min(pn[x], vl[x]);
        }
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    const float* a1 = smax + static_cast<std::size_t>(y) * W;
    const float* a2 = smin + static_cast<std::size_t>(y) * W;
    const float* e1 = pmax + static_cast<std::size_t>(y + 2 * r) * W;
    const float* e2 = pmin + static_cast<std::size_t>(y + 2 * r) * W;
    float* om = out_max + static_cast<std::size_t>(y) * W;
    float* on = out_min + static_cast<std::size_t>(y) * W;
    for (std::size_t x = 0; x < W; ++x) {
      om[x] = std::max(a1[x], e1[x]);
      on[x] = std::min(a2[x], e2[x]);
    }
  }
}


/// Domain-transform recursive filter (Gastal and Oliveira 2011) of the channels a (depth times
/// validity) and m (validity), in place, guided by RGB: `iterations` horizontal + vertical passes
/// with the sigma_H schedule of the paper. The range distance is the L1 RGB difference of
/// neighbours (0..765). The filter is normalised (it keeps constants), so m becomes the
/// guide-weighted share of valid pixels and a / m the guide-weighted mean depth.
void domain_transform(const Rgb8* rgb, int w, int h, double sigma_s, double sigma_r,
                      int iterations, float* a, float* m, Scratch& s) {
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const auto W = static_cast<std::size_t>(w);
  ensure(s.dx, n);
  ensure(s.dy, n);
  ensure(s.wx, n);
  ensure(s.wy, n);
  auto l1 = [](const Rgb8& p, const Rgb8& q) {
    return static_cast<std::uint16_t>(std::abs(int{p.r} - int{q.r}) + std::abs(int{p.g} - int{q.g}) +
                                      std::abs(int{p.b} - int{q.b}));
  };
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
    const Rgb8* row = rgb + y * W;
    std::uint16_t* dxr = s.dx.data() + y * W;
    std::uint16_t* dyr = s.dy.data() + y * W;
    dxr[0] = 0;
    for (std::size_t x = 1; x < W; ++x) dxr[x] = l1(row[x], row[x - 1]);
    if (y == 0) {
      std::fill(dyr, dyr + W, std::uint16_t{0});
    } else {
      const Rgb8* up = row - W;
      for (std::size_t x = 0; x < W; ++x) dyr[x] = l1(row[x], up[x]);
    }
  }
  std::array<float, 766> lut{};
  const int N = std::max(1, iterations);
  for (int it = 0; it < N; ++it) {
    const double sigma_h = sigma_s * std::sqrt(3.0) * std::pow(2.0, N - it - 1) /
                           std::sqrt(std::pow(4.0, N) - 1.0);
    const double base = std::exp(-std::sqrt(2.0) / sigma_h);
    for (std::size_t d = 0; d < lut.size(); ++d) {
      lut[d] = static_cast<float>(std::pow(base, 1.0 + sigma_s / sigma_r * static_cast<double>(d)));
    }
    for (std::size_t i = 0; i < n; ++i) {
      s.wx[i] = lut[s.dx[i]];
      s.wy[i] = lut[s.dy[i]];
    }
    // Horizontal: forward and backward along each row, kRows rows in lockstep so that the
    // recursions (one dependent chain per row) overlap in the pipeline.
    constexpr std::size_t kRows = 8;
    for (std::size_t y0 = 0; y0 < static_cast<std::size_t>(h); y0 += kRows) {
      const std::size_t rows = std::min(kRows, static_cast<std::size_t>(h) - y0);
      float* ab = a + y0 * W;
      float* mb = m + y0 * W;
      const float* wb = s.wx.data() + y0 * W;
      for (std::size_t x = 1; x < W; ++x) {
        for (std::size_t k = 0; k < rows; ++k) {
          const std::size_t i = k * W + x;
          ab[i] += wb[i] * (ab[i - 1] - ab[i]);
          mb[i] += wb[i] * (mb[i - 1] - mb[i]);
        }
      }
      for (std::size_t x = W - 1; x-- > 0;) {
        for (std::size_t k = 0; k < rows; ++k) {
          const std::size_t i = k * W + x;
          ab[i] += wb[i + 1] * (ab[i + 1] - ab[i]);
          mb[i] += wb[i + 1] * (mb[i + 1] - mb[i]);
        }
      }
    }
    // Vertical: whole rows at a time (vectorises across x).
    for (std::size_t y = 1; y < static_cast<std::size_t>(h); ++y) {
      float* ar = a + y * W;
      float* mr = m + y * W;
      const float* ap = ar - W;
      const float* mp = mr - W;
      const float* wr = s.wy.data() + y * W;
      for (std::size_t x = 0; x < W; ++x) {
        ar[x] += wr[x] * (ap[x] - ar[x]);
        mr[x] += wr[x] * (mp[x] - mr[x]);
      }
    }
    for (std::size_t y = static_cast<std::size_t>(h) - 1; y-- > 0;) {
      float* ar = a + y * W;
      float* mr = m + y * W;
      const float* an = ar + W;
      const float* mn = mr + W;
      const float* wr = s.wy.data() + (y + 1) * W;
      for (std::size_t x = 0; x < W; ++x) {
        ar[x] += wr[x] * (an[x] - ar[x]);
        mr[x] += wr[x] * (mn[x] - mr[x]);
      }
    }
  }
}

/// Integral images (w+1) x (h+1) of a and m, double precision.
void integrals(const float* a, const float* m, int w, int h, Scratch& s) {
  const auto W1 = static_cast<std::size_t>(w) + 1;
  const std::size_t n1 = W1 * (static_cast<std::size_t>(h) + 1);
  ensure(s.ia, n1);
  ensure(s.im, n1);
  std::fill(s.ia.begin(), s.ia.begin() + static_cast<std::ptrdiff_t>(W1), 0.0);
  std::fill(s.im.begin(), s.im.begin() + static_cast<std::ptrdiff_t>(W1), 0.0);
  for (std::size_t y = 0; y < static_cast<std::size_t>(h); ++y) {
    const float* ar = a + y * (W1 - 1);
    const float* mr = m + y * (W1 - 1);
    double* ia = s.ia.data() + (y + 1) * W1;
    double* im = s.im.data() + (y + 1) * W1;
    const double* pa = ia - W1;
    const double* pm = im - W1;
    double ra = 0, rm = 0;
    ia[0] = im[0] = 0;
    for (std::size_t x = 0; x < W1 - 1; ++x) {
      ra += ar[x];
      rm += mr[x];
      ia[x + 1] = pa[x + 1] + ra;
      im[x + 1] = pm[x + 1] + rm;
    }
  }
}

/// Box sums of the integral images over [x-r, x+r] x [y-r, y+r] clipped to the image; returns the
/// clipped area.
int box_sums(const Scratch& s, int w, int h, int x, int y, int r, double& sa, double& sm) {
  const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
  const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
  const auto W1 = static_cast<std::size_t>(w) + 1;
  auto at = [&](const std::vector<double>& v, int xx, int yy) {
    return v[static_cast<std::size_t>(yy) * W1 + static_cast<std::size_t>(xx)];
  };
  sa = at(s.ia, x1, y1) - at(s.ia, x0, y1) - at(s.ia, x1, y0) + at(s.ia, x0, y0);
  sm = at(s.im, x1, y1) - at(s.im, x0, y1) - at(s.im, x1, y0) + at(s.im, x0, y0);
  return (x1 - x0) * (y1 - y0);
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
    case DepthFilter::kDomainTransform:
      return "domain-transform";
  }
  return "?";
}

DepthFilter parse_depth_filter(const std::string& name) {
  for (DepthFilter f : {DepthFilter::kNone, DepthFilter::kBox, DepthFilter::kJointBilateral,
                        DepthFilter::kGuided, DepthFilter::kFastGlobalSmoother,
                        DepthFilter::kDomainTransform}) {
    if (to_string(f) == name) return f;
  }
  throw std::invalid_argument("unknown depth filter '" + name +
                              "' (none, box, joint-bilateral, guided, fgs, domain-transform)");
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
  Scratch& s = scratch();
  const std::size_t n = depth.size();
  const auto W = static_cast<std::size_t>(w);
  const float* d = depth.data();
  ensure(s.a, n);
  ensure(s.m, n);
  float* ga = s.a.data();  // guided sum of depth x validity
  float* gm = s.m.data();  // guided sum of validity
  for (std::size_t i = 0; i < n; ++i) {
    const bool v = d[i] > 0.0f;
    ga[i] = v ? d[i] : 0.0f;
    gm[i] = v ? 1.0f : 0.0f;
  }
  // The unguided box estimate over fill_radius (holes the guided window cannot reach) comes from
  // integral images of (depth x validity, validity), read only at holes.
  integrals(ga, gm, w, h, s);

  // Normalised convolution: filter (depth x validity, validity) together, divide. Each filter is
  // linear in its source for a fixed guide, so the ratio is the guide-weighted mean over valid
  // pixels only.
  const int r = config_.radius;
  const bool guided = !rgb.empty() && rgb.width() == w && rgb.height() == h;
  DepthFilter kind = config_.filter;
  if (!guided) kind = DepthFilter::kBox;
  switch (kind) {
    case DepthFilter::kDomainTransform:
      domain_transform(rgb.data(), w, h, config_.dt_sigma_space, config_.dt_sigma_colour,
                       config_.dt_iterations, ga, gm, s);
      break;
    case DepthFilter::kJointBilateral:
    case DepthFilter::kGuided:
    case DepthFilter::kFastGlobalSmoother: {
      const cv::Mat dm(h, w, CV_32FC1, ga), mm(h, w, CV_32FC1, gm);
      cv::Mat src, out;
      cv::merge(std::vector<cv::Mat>{dm, mm, cv::Mat::zeros(h, w, CV_32F)}, src);
      cv::Mat g;
      cv::Mat(rgb.height(), rgb.width(), CV_8UC3, const_cast<Rgb8*>(rgb.data())).copyTo(g);
      if (kind == DepthFilter::kJointBilateral) {
        cv::Mat gf;
        g.convertTo(gf, CV_32FC3);
        cv::ximgproc::jointBilateralFilter(gf, src, out, 2 * r + 1, config_.sigma_colour,
                                           static_cast<double>(r));
      } else if (kind == DepthFilter::kGuided) {
        cv::ximgproc::guidedFilter(g, src, out, r, config_.sigma_colour * config_.sigma_colour);
      } else {
        cv::ximgproc::fastGlobalSmootherFilter(g, src, out, 8.0 * r * r, config_.sigma_colour);
      }
      for (int y = 0; y < h; ++y) {
        const auto* o = out.ptr<cv::Vec3f>(y);
        for (int x = 0; x < w; ++x) {
          ga[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] = o[x][0];
          gm[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] = o[x][1];
        }
      }
      break;
    }
    default:  // box over radius r, from the integral images
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          double sa = 0, sm = 0;
          const int area = box_sums(s, w, h, x, y, r, sa, sm);
          ga[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] =
              static_cast<float>(sa / area);
          gm[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)] =
              static_cast<float>(sm / area);
        }
      }
      break;
  }
  // Local spread of the valid depths over the fill window (running max and min, van Herk): a
  // hole next to two surfaces is never bridged.
  const int fr = std::max(config_.fill_radius, r);
  ensure(s.mx, n);
  ensure(s.mn, n);
  window_max_min(d, w, h, fr, s.mx.data(), s.mn.data(), s);

  std::vector<float> result(n, 0.0f);
  std::vector<std::uint8_t> fill_mask(n, 0);
  const auto smooth_k = static_cast<float>(config_.smooth_sigmas);
  const auto min_support = static_cast<float>(config_.min_support);
  const auto sp_abs = static_cast<float>(config_.spread_abs);
  const auto sp_rel = static_cast<float>(config_.spread_rel);
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * W;
    for (int x = 0; x < w; ++x) {
      const std::size_t i = o + static_cast<std::size_t>(x);
      const float z = d[i];
      const float wsum = gm[i];
      const float est = wsum > 1e-6f ? ga[i] / wsum : 0.0f;
      if (z > 0.0f) {
        const float dz = z - 0.4f;
        const float lim = smooth_k * (0.0012f + 0.0019f * dz * dz);
        result[i] = (wsum > 1e-6f && std::abs(est - z) < lim) ? est : z;
      } else if (s.mx[i] > 0.0f) {
        float fill = 0.0f;
        if (wsum >= min_support && est > 0.0f) {
          fill = est;
        } else {
          double sa = 0, sm = 0;
          const int area = box_sums(s, w, h, x, y, fr, sa, sm);
          if (sm >= static_cast<double>(min_support) * area) fill = static_cast<float>(sa / sm);
        }
        if (fill > 0.0f && s.mx[i] - s.mn[i] < sp_abs + sp_rel * fill * fill) {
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
  }
  // The dominant plane serves both gravity (when there is no accelerometer) and the segmenter.
  if (!r.normals.empty()) {
    r.plane = dominant_plane(r.cloud, r.normals);
    if (config_.estimate_gravity && !r.gravity && r.plane) {
      r.gravity = -r.plane->normal;
      r.gravity_source = "dominant-plane";
    }
  }
  return r;
}

DepthStageResult DepthStage::process_crop(const DepthImage& depth, const RgbImage& rgb, int x0,
                                          int y0) const {
  DepthStageResult r;
  r.depth = filter(depth, rgb, &r.filled);
  Intrinsics k = calib_.rgb;
  k.cx -= x0;
  k.cy -= y0;
  k.width = depth.width();
  k.height = depth.height();
  r.cloud = depth_to_cloud(r.depth, k);
  if (config_.compute_normals) r.normals = compute_normals(r.cloud, config_.normal_radius);
  return r;
}

NormalImage compute_normals(const Cloud& cloud, int radius) {
  const int w = cloud.width(), h = cloud.height();
  std::vector<Point3f> n(cloud.size(), Point3f{kNaN, kNaN, kNaN});
  const Point3f* p = cloud.data();
  const auto W = static_cast<std::ptrdiff_t>(w);
  const std::ptrdiff_t R = radius, RW = radius * W;
  for (int y = 0; y < h; ++y) {
    const bool has_u = y - radius >= 0, has_d = y + radius < h;
    const Point3f* row = p + y * W;
    Point3f* out = n.data() + y * W;
    for (int x = 0; x < w; ++x) {
      const Point3f& c = row[x];
      if (!(c.z > 0.0f)) continue;  // NaN or no point
      const float dz = c.z - 0.4f;
      const float lim = 4.0f * (0.0012f + 0.0019f * dz * dz) + 0.01f;
      // `close`: a neighbour with a point on the centre's surface (NaN compares false).
      auto close = [&](const Point3f& a) { return std::abs(a.z - c.z) < lim; };
      // One tangent along an axis: central difference when both sides are on the centre's
      // surface, else the one-sided difference that is.
      auto tangent = [&](const Point3f* lo, const Point3f* hi, float t[3]) {
        const bool l = lo && close(*lo), u = hi && close(*hi);
        const Point3f& a = l ? *lo : c;
        const Point3f& b = u ? *hi : c;
        if (!l && !u) return false;
        t[0] = b.x - a.x;
        t[1] = b.y - a.y;
        t[2] = b.z - a.z;
        return true;
      };
      const Point3f* cp = row + x;
      float tx[3], ty[3];
      if (!tangent(x - radius >= 0 ? cp - R : nullptr, x + radius < w ? cp + R : nullptr, tx) ||
          !tangent(has_u ? cp - RW : nullptr, has_d ? cp + RW : nullptr, ty)) {
        continue;
      }
      // ty x tx
      float nx = ty[1] * tx[2] - ty[2] * tx[1];
      float ny = ty[2] * tx[0] - ty[0] * tx[2];
      float nz = ty[0] * tx[1] - ty[1] * tx[0];
      const float len2 = nx * nx + ny * ny + nz * nz;
      if (!(len2 > 1e-24f)) continue;
      float inv = 1.0f / std::sqrt(len2);
      if (nx * c.x + ny * c.y + nz * c.z > 0) inv = -inv;
      out[x] = {nx * inv, ny * inv, nz * inv};
    }
  }
  return NormalImage(w, h, std::move(n));
}

std::optional<PlaneFit> dominant_plane(const Cloud& cloud, const NormalImage& normals) {
  // Structure of arrays with the tolerance precomputed: the candidate scoring loop vectorises.
  std::vector<float> px, py, pz, nx, ny, nz, tol;
  const std::size_t cap = cloud.size() / 16 + 1;
  for (auto* v : {&px, &py, &pz, &nx, &ny, &nz, &tol}) v->reserve(cap);
  for (int y = 0; y < cloud.height(); y += 4) {
    for (int x = 0; x < cloud.width(); x += 4) {
      const Point3f& p = cloud.at(x, y);
      const Point3f& n = normals.at(x, y);
      if (!p.valid() || !n.valid()) continue;
      px.push_back(p.x);
      py.push_back(p.y);
      pz.push_back(p.z);
      nx.push_back(n.x);
      ny.push_back(n.y);
      nz.push_back(n.z);
      tol.push_back(0.015f + 3.0f * static_cast<float>(kinect_sigma_z(p.z)));
    }
  }
  const std::size_t count_all = px.size();
  if (count_all < 100) return std::nullopt;
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, count_all - 1);
  const float cos_max = std::cos(15.0f * 3.14159265f / 180.0f);
  auto inlier = [&](const Eigen::Vector3f& n, float off, std::size_t i) {
    const float dist = n.x() * px[i] + n.y() * py[i] + n.z() * pz[i] + off;
    const float dot = n.x() * nx[i] + n.y() * ny[i] + n.z() * nz[i];
    return std::abs(dist) < tol[i] && dot > cos_max;
  };
  // Candidates are scored on every second sample (every 8th pixel in x and y), branch-free.
  auto score = [&](const Eigen::Vector3f& n, float off) {
    int count = 0;
    const float a = n.x(), b = n.y(), c = n.z();
    for (std::size_t i = 0; i < count_all; i += 2) {
      const float dist = a * px[i] + b * py[i] + c * pz[i] + off;
      const float dot = a * nx[i] + b * ny[i] + c * nz[i];
      count += static_cast<int>(std::abs(dist) < tol[i]) & static_cast<int>(dot > cos_max);
    }
    return static_cast<std::size_t>(count) * 2;
  };
  std::size_t best[2] = {0, 0};  // [0] up-facing, [1] any
  Eigen::Vector3f best_n[2];
  float best_off[2] = {0, 0};
  for (int it = 0; it < 120; ++it) {
    const std::size_t k = pick(rng);
    const Eigen::Vector3f sn(nx[k], ny[k], nz[k]);
    const float off = -(sn.x() * px[k] + sn.y() * py[k] + sn.z() * pz[k]);
    const std::size_t c = score(sn, off);
    const int slot = sn.y() < -0.3f ? 0 : 1;
    for (int q = slot; q < 2; ++q) {
      if (c > best[q]) {
        best[q] = c;
        best_n[q] = sn;
        best_off[q] = off;
      }
    }
  }
  const std::size_t min_count = count_all / 20;
  const int slot = best[0] >= min_count ? 0 : (best[1] >= min_count ? 1 : -1);
  if (slot < 0) return std::nullopt;
  // Least-squares refinement over the inliers (twice).
  Eigen::Vector3f n = best_n[slot];
  float off = best_off[slot];
  std::size_t count = 0;
  for (int round = 0; round < 2; ++round) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum_pp = Eigen::Matrix3d::Zero();
    count = 0;
    for (std::size_t i = 0; i < count_all; ++i) {
      if (!inlier(n, off, i)) continue;
      const Eigen::Vector3d v(px[i], py[i], pz[i]);
      sum += v;
      sum_pp += v * v.transpose();
      ++count;
    }
    if (count < 3) break;
    const Eigen::Vector3d mean = sum / static_cast<double>(count);
    const Eigen::Matrix3d cov = sum_pp / static_cast<double>(count) - mean * mean.transpose();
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
