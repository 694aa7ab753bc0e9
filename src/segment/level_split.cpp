#include "level_split.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "region_merge.hpp"

namespace unstack::segment_detail {

namespace {

constexpr double kBin = 0.005;      // height bins, metres
constexpr double kMinRange = 0.03;  // a region lower than this is not cut
constexpr double kMaxRange = 3.0;   // nor one taller than this (no stack; bounds the bins)
constexpr double kVertical = 0.35;  // |n . up| at most: a vertical face (about 20 degrees)
constexpr std::size_t kMinVertical = 100;
constexpr double kMinSide = 0.15;       // each side of the cut: this share of the face pixels
constexpr double kBand = 0.015;         // the bands below and above the cut, metres
constexpr std::size_t kMinBand = 20;    // face pixels in each band
constexpr float kOccluderStep = 0.02f;  // a neighbour nearer by this is an occluder, metres
constexpr double kTop = 0.9;            // |n . up| above: a horizontal face
constexpr double kTopClear = 0.01;      // metres

}  // namespace

std::size_t level_split(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                        std::vector<std::uint8_t>& is_object, const Point3f* P, const Point3f* N,
                        const RgbImage& rgb, int w, int h,
                        const std::optional<Eigen::Vector3d>& gravity) {
  if (c.level_split_colour <= 0 || N == nullptr || rgb.empty() || rgb.width() != w ||
      rgb.height() != h || is_object.size() < 2) {
    return 0;
  }
  const Rgb8* C = rgb.data();
  const auto W = static_cast<std::size_t>(w);
  const std::size_t n = labels.size();
  const std::size_t nl = is_object.size();
  // The pixels of every object label, in raster order (a counting sort). Both passes go by runs
  // of one label (a row crosses few regions): a count or position kept in a register, not a
  // load and store of the same table entry per pixel.
  std::vector<std::uint32_t> start(nl + 1, 0);
  auto counted = [&](std::uint16_t l) { return l < nl && is_object[l]; };
  for (std::size_t i = 0; i < n;) {
    const std::uint16_t l = labels[i];
    std::size_t j = i + 1;
    while (j < n && labels[j] == l) ++j;
    if (counted(l)) start[l + 1u] += static_cast<std::uint32_t>(j - i);
    i = j;
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::uint32_t> order(start[nl]);
  {
    std::vector<std::uint32_t> at(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n;) {
      const std::uint16_t l = labels[i];
      std::size_t j = i + 1;
      while (j < n && labels[j] == l) ++j;
      if (counted(l)) {
        std::uint32_t* out = order.data() + at[l];
        for (std::size_t k = i; k < j; ++k) *out++ = static_cast<std::uint32_t>(k);
        at[l] += static_cast<std::uint32_t>(j - i);
      }
      i = j;
    }
  }
  const Eigen::Vector3d up = gravity ? Eigen::Vector3d(-*gravity) : Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d ex0 =
      std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d ex = (ex0 - up * up.dot(ex0)).normalized();
  const Eigen::Vector3d ey = up.cross(ex);
  auto point = [&](std::size_t i) { return Eigen::Vector3d(P[i].x, P[i].y, P[i].z); };
  // Height along `up` (NaN without depth: compares false against any cut).
  auto height = [&](std::size_t i) {
    return P[i].valid() ? up.dot(point(i)) : std::numeric_limits<double>::quiet_NaN();
  };

  std::size_t added = 0;
  std::vector<std::uint32_t> face;
  std::vector<std::array<double, 64>> hist;
  std::vector<float> below, above;
  for (std::size_t l = 1; l < nl; ++l) {
    if (!is_object[l] || start[l + 1] - start[l] < kMinVertical) continue;
    const auto first = order.begin() + start[l], last = order.begin() + start[l + 1];
    double hmin = std::numeric_limits<double>::infinity(), hmax = -hmin;
    for (auto it = first; it != last; ++it) {
      if (!P[*it].valid()) continue;
      const double v = up.dot(point(*it));
      hmin = std::min(hmin, v);
      hmax = std::max(hmax, v);
    }
    if (!(hmax - hmin >= kMinRange && hmax - hmin <= kMaxRange)) continue;
    // The vertical-face pixels and the region's main horizontal axis through them.
    face.clear();
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (auto it = first; it != last; ++it) {
      const std::uint32_t i = *it;
      if (!P[i].valid() || !N[i].valid()) continue;
      if (std::abs(up.dot(Eigen::Vector3d(N[i].x, N[i].y, N[i].z))) > kVertical) continue;
      face.push_back(i);
      const Eigen::Vector3d p = point(i);
      const Eigen::Vector2d q(p.dot(ex), p.dot(ey));
      mean += q;
      cov += q * q.transpose();
    }
    if (face.size() < kMinVertical) continue;
    const auto nf = static_cast<double>(face.size());
    mean /= nf;
    cov = cov / nf - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
    const Eigen::Vector2d axis2 = eig.eigenvectors().col(1);
    const Eigen::Vector3d axis = (axis2.x() * ex + axis2.y() * ey).normalized();
    // The cut: the height where the colours of the faces below and above differ most.
    const int nb = static_cast<int>((hmax - hmin) / kBin) + 1;
    auto bin_of = [&](std::uint32_t i) {
      return std::clamp(static_cast<int>((height(i) - hmin) / kBin), 0, nb - 1);
    };
    hist.assign(static_cast<std::size_t>(nb) + 1, std::array<double, 64>{});
    for (const std::uint32_t i : face) {
      const Rgb8 px = C[i];
      const int k = (px.r >> 6) * 16 + (px.g >> 6) * 4 + (px.b >> 6);
      hist[static_cast<std::size_t>(bin_of(i)) + 1][static_cast<std::size_t>(k)] += 1;
    }
    for (int b = 0; b < nb; ++b) {  // cumulative: hist[b] = the face pixels below bin b
      for (std::size_t k = 0; k < 64; ++k) hist[static_cast<std::size_t>(b) + 1][k] += hist[b][k];
    }
    const std::array<double, 64>& all = hist[static_cast<std::size_t>(nb)];
    int cut = -1;
    double best = -1;
    for (int b = 3; b < nb - 2; ++b) {
      const std::array<double, 64>& lo = hist[static_cast<std::size_t>(b)];
      const double nlo = std::accumulate(lo.begin(), lo.end(), 0.0), nhi = nf - nlo;
      if (nlo < kMinSide * nf || nhi < kMinSide * nf) continue;
      double bc = 0;
      for (std::size_t k = 0; k < 64; ++k) bc += std::sqrt(lo[k] / nlo * (all[k] - lo[k]) / nhi);
      if (1 - bc > best) {
        best = 1 - bc;
        cut = b;
      }
    }
    if (cut < 0 || best < c.level_split_colour) continue;
    const double hcut = hmin + cut * kBin;
    // The outline's extent along the axis in the bands below and above the cut.
    below.clear();
    above.clear();
    for (const std::uint32_t i : face) {
      const double dh = height(i) - hcut;
      if (dh < 0 && dh > -kBand) below.push_back(static_cast<float>(point(i).dot(axis)));
      if (dh > 0 && dh < kBand) above.push_back(static_cast<float>(point(i).dot(axis)));
    }
    if (below.size() <= kMinBand || above.size() <= kMinBand) continue;
    const double step = std::max(std::abs(quantile(above, 0.05) - quantile(below, 0.05)),
                                 std::abs(quantile(above, 0.95) - quantile(below, 0.95)));
    if (step <= c.level_split_extent) continue;
    // Not behind an occluder: few boundary pixels next to a nearer object region.
    std::size_t boundary = 0, occluded = 0;
    for (auto it = first; it != last; ++it) {
      const std::uint32_t i = *it;
      const int x = static_cast<int>(i % W), y = static_cast<int>(i / W);
      const std::size_t js[4] = {x > 0 ? i - 1 : n, x + 1 < w ? i + 1 : n, y > 0 ? i - W : n,
                                 y + 1 < h ? i + W : n};
      bool edge = false, behind = false;
      for (const std::size_t j : js) {
        if (j == n || labels[j] == l) continue;
        edge = true;
        if (labels[j] == 0 || labels[j] >= is_object.size() || !is_object[labels[j]]) continue;
        if (P[i].valid() && P[j].valid() && P[j].z < P[i].z - kOccluderStep) behind = true;
      }
      boundary += edge ? 1 : 0;
      occluded += behind ? 1 : 0;
    }
    if (static_cast<double>(occluded) > c.level_split_occluded * static_cast<double>(boundary)) {
      continue;
    }
    if (is_object.size() >= 65536) break;
    const auto fresh = static_cast<std::uint16_t>(is_object.size());
    // The lower object's top face lies at the cut's height: a horizontal pixel goes up only
    // from kTopClear above it.
    for (auto it = first; it != last; ++it) {
      const std::uint32_t i = *it;
      const bool top =
          N[i].valid() && std::abs(up.dot(Eigen::Vector3d(N[i].x, N[i].y, N[i].z))) > kTop;
      if (height(i) > hcut + (top ? kTopClear : 0.0)) labels[i] = fresh;  // NaN (no depth): stays
    }
    is_object.push_back(1);
    ++added;
  }
  return added;
}

}  // namespace unstack::segment_detail
