#include "region_merge.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "unstack/depth/depth_stage.hpp"

namespace unstack {

const std::array<const char*, kRegionFeatures>& region_feature_names() {
  static const std::array<const char*, kRegionFeatures> names = {
      "log_pixels_min",   "log_pixels_max",    "boundary_per_size", "contact",
      "depth_step",       "normal_angle_deg",  "one_plane_rms_mm",  "one_plane_rms_ratio",
      "convex_share",     "colour_difference", "boundary_colour",   "boundary_level",
      "level_difference", "top_difference",    "bottom_difference", "centroid_height",
      "stack_gap",        "decided_share",     "planar_rms_max_mm", "height_overlap"};
  return names;
}

namespace segment_detail {
namespace {

constexpr double kPi = 3.14159265358979323846;
/// Pixels whose mean level is below this have no stable chromaticity (growth_chroma_min_level).
constexpr int kChromaSum = 3 * 40;

/// One region's sums.
struct RegionSums {
  double n = 0;  // points with depth
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
  Eigen::Vector3d normals = Eigen::Vector3d::Zero();
  double pixels = 0, level = 0;
  double chroma_n = 0, chroma_r = 0, chroma_g = 0;
  std::vector<float> heights;
};

/// RMS distance to the least-squares plane of points with these sums (0 below 4 points).
double plane_rms(double n, const Eigen::Vector3d& s, const Eigen::Matrix3d& ss) {
  if (n < 4) return 0;
  const Eigen::Vector3d m = s / n;
  const Eigen::Matrix3d cov = ss / n - m * m.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)));
}

/// One boundary's sums.
struct BoundarySums {
  std::uint32_t pairs = 0, with_depth = 0, contact = 0, convex = 0, concave = 0, chroma_n = 0;
  double step = 0, chroma = 0, level = 0;
};

}  // namespace

double quantile(std::vector<float>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

std::vector<RegionPair> region_pairs(const SegmenterConfig& c,
                                     const std::vector<std::uint16_t>& labels,
                                     const std::vector<std::uint8_t>& is_object, const Point3f* P,
                                     const Point3f* N, const RgbImage& rgb,
                                     const std::optional<Eigen::Vector3d>& gravity, int w, int h) {
  const std::size_t L = is_object.size();
  const std::size_t n = labels.size();
  const bool colour = !rgb.empty() && rgb.width() == w && rgb.height() == h;
  const Rgb8* C = colour ? rgb.data() : nullptr;
  const Eigen::Vector3d up = gravity ? Eigen::Vector3d(-*gravity) : Eigen::Vector3d(0, -1, 0);
  auto object = [&](std::uint16_t l) { return l != 0 && l < L && is_object[l] != 0; };

  // The boundaries first: most frames have few object regions side by side, and a region's
  // sums are needed only when it has one.
  std::unordered_map<std::uint32_t, BoundarySums> bounds;
  auto visit = [&](std::size_t i, std::size_t j) {
    const std::uint16_t a = labels[i], b = labels[j];
    if (a == b || !object(a) || !object(b)) return;
    BoundarySums& e = bounds[a < b ? (std::uint32_t{a} << 16) | b : (std::uint32_t{b} << 16) | a];
    ++e.pairs;
    if (P[i].valid() && P[j].valid()) {
      ++e.with_depth;
      const double z = 0.5 * (P[i].z + P[j].z);
      const double dz = std::abs(static_cast<double>(P[i].z) - P[j].z);
      e.step += std::min(dz / kinect_sigma_z(z), 20.0);
      if (dz < c.depth_abs + c.depth_rel * z * z) ++e.contact;
      if (N != nullptr && N[i].valid() && N[j].valid()) {
        const Eigen::Vector3f d(P[i].x - P[j].x, P[i].y - P[j].y, P[i].z - P[j].z);
        const Eigen::Vector3f dn(N[i].x - N[j].x, N[i].y - N[j].y, N[i].z - N[j].z);
        const float k = dn.dot(d);
        if (k > 1e-4f) {
          ++e.convex;
        } else if (k < -1e-4f) {
          ++e.concave;
        }
      }
    }
    if (C != nullptr) {
      const double si = C[i].r + C[i].g + C[i].b + 1e-3, sj = C[j].r + C[j].g + C[j].b + 1e-3;
      e.level += std::abs(si - sj) / (si + sj);
      if (si > kChromaSum && sj > kChromaSum) {
        ++e.chroma_n;
        e.chroma += std::abs(C[i].r / si - C[j].r / sj) + std::abs(C[i].g / si - C[j].g / sj);
      }
    }
  };
  const std::uint16_t* lab = labels.data();
  const auto W = static_cast<std::size_t>(w);
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * W;
    const bool below = y + 1 < h;
    for (int x = 0; x < w; ++x) {
      // 16 pixels of one label, the same below: no boundary (the common case; fixed-size memcmp
      // compiles to vector compares).
      while (below && x + 17 <= w && std::memcmp(lab + o + x, lab + o + x + 1, 32) == 0 &&
             std::memcmp(lab + o + x, lab + o + W + x, 32) == 0) {
        x += 16;
      }
      if (x >= w) break;
      const std::size_t i = o + static_cast<std::size_t>(x);
      if (x + 1 < w && lab[i] != lab[i + 1]) visit(i, i + 1);
      if (below && lab[i] != lab[i + W]) visit(i, i + W);
    }
  }
  std::vector<std::uint8_t> wanted(L, 0);
  bool any = false;
  for (const auto& [key, e] : bounds) {
    if (e.pairs < 5) continue;
    wanted[key >> 16] = wanted[key & 0xffffu] = 1;
    any = true;
  }
  if (!any) return {};

  std::vector<RegionSums> sums(L);
  const Eigen::Vector3f upf = up.cast<float>();
  // Runs of one label along a row are summed in locals first (summing into the region's sums
  // pixel by pixel waits on its own stores), points relative to the run's first one.
  for (std::size_t i = 0; i < n;) {
    const std::uint16_t l = labels[i];
    const std::size_t row_end = (i / W + 1) * W;
    std::size_t end = i + 1;
    // 16 labels at a time while they repeat the one before (vector compares).
    while (end + 16 <= row_end && std::memcmp(lab + end, lab + end - 1, 32) == 0) end += 16;
    while (end < row_end && lab[end] == l) ++end;
    if (l >= L || !wanted[l]) {
      i = end;
      continue;
    }
    RegionSums& r = sums[l];
    r.pixels += static_cast<double>(end - i);
    if (C != nullptr) {
      double level = 0, chroma_n = 0, chroma_r = 0, chroma_g = 0;
      for (std::size_t k = i; k < end; ++k) {
        const float s = static_cast<float>(C[k].r + C[k].g + C[k].b) + 1e-3f;
        level += s;
        if (s > kChromaSum) {
          ++chroma_n;
          chroma_r += C[k].r / s;
          chroma_g += C[k].g / s;
        }
      }
      r.level += level / 3.0;
      r.chroma_n += chroma_n;
      r.chroma_r += chroma_r;
      r.chroma_g += chroma_g;
    }
    float n0 = 0, sx = 0, sy = 0, sz = 0, xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0;
    float nx = 0, ny = 0, nz = 0;
    Eigen::Vector3f origin = Eigen::Vector3f::Zero();
    bool have_origin = false;
    for (std::size_t k = i; k < end; ++k) {
      if (!P[k].valid()) continue;
      const Eigen::Vector3f p(P[k].x, P[k].y, P[k].z);
      if (!have_origin) {
        origin = p;
        have_origin = true;
      }
      const Eigen::Vector3f q = p - origin;
      ++n0;
      sx += q.x(), sy += q.y(), sz += q.z();
      xx += q.x() * q.x(), xy += q.x() * q.y(), xz += q.x() * q.z();
      yy += q.y() * q.y(), yz += q.y() * q.z(), zz += q.z() * q.z();
      r.heights.push_back(upf.dot(p));
      if (N != nullptr && N[k].valid()) nx += N[k].x, ny += N[k].y, nz += N[k].z;
    }
    if (n0 > 0) {
      // Back to the camera origin: sum p = sum q + n o, sum p p^T = sum q q^T + (sum q) o^T +
      // o (sum q)^T + n o o^T.
      const Eigen::Vector3d o = origin.cast<double>();
      const Eigen::Vector3d sq(sx, sy, sz);
      Eigen::Matrix3d qq;
      qq << xx, xy, xz, xy, yy, yz, xz, yz, zz;
      r.n += n0;
      r.s += sq + n0 * o;
      r.ss += qq + sq * o.transpose() + o * sq.transpose() + n0 * o * o.transpose();
      r.normals += Eigen::Vector3d(nx, ny, nz);
    }
    i = end;
  }
  struct Shape {
    double rms = 0, top = 0, bottom = 0, centroid = 0;
  };
  std::vector<Shape> shape(L);
  for (std::size_t l = 0; l < L; ++l) {
    if (!wanted[l]) continue;
    RegionSums& r = sums[l];
    shape[l].rms = plane_rms(r.n, r.s, r.ss);
    shape[l].top = quantile(r.heights, 0.99);
    shape[l].bottom = quantile(r.heights, 0.01);
    shape[l].centroid = r.n > 0 ? up.dot(r.s / r.n) : 0.0;
  }

  std::vector<RegionPair> out;
  for (const auto& [key, e] : bounds) {
    if (e.pairs < 5) continue;
    const auto a = static_cast<std::uint16_t>(key >> 16);
    const auto b = static_cast<std::uint16_t>(key & 0xffffu);
    const RegionSums &A = sums[a], &B = sums[b];
    const Shape &sa = shape[a], &sb = shape[b];
    const double na = std::max(A.n, 1.0), nb = std::max(B.n, 1.0);
    const double small = std::min(na, nb), large = std::max(na, nb);
    const double union_rms = plane_rms(A.n + B.n, A.s + B.s, A.ss + B.ss);
    const double own_rms = std::max(sa.rms, sb.rms);
    double angle = 90.0;
    if (A.normals.norm() > 1e-9 && B.normals.norm() > 1e-9) {
      const double d = std::clamp(A.normals.normalized().dot(B.normals.normalized()), -1.0, 1.0);
      angle = std::acos(d) * 180.0 / kPi;
    }
    const double colour_diff = A.chroma_n > 0 && B.chroma_n > 0
                                   ? std::abs(A.chroma_r / A.chroma_n - B.chroma_r / B.chroma_n) +
                                         std::abs(A.chroma_g / A.chroma_n - B.chroma_g / B.chroma_n)
                                   : -1.0;
    const double la = A.pixels > 0 ? A.level / A.pixels : 0,
                 lb = B.pixels > 0 ? B.level / B.pixels : 0;
    const std::uint32_t decided = e.convex + e.concave;
    const double pairs = e.pairs, depth_pairs = std::max<double>(e.with_depth, 1.0);
    // The higher region (by centroid) over the lower: the gap between the one's bottom and the
    // other's top (negative where they overlap in height).
    const double stack_gap = sa.centroid > sb.centroid ? sa.bottom - sb.top : sb.bottom - sa.top;
    RegionPair rp;
    rp.a = a;
    rp.b = b;
    rp.features = {static_cast<float>(std::log(small)),
                   static_cast<float>(std::log(large)),
                   static_cast<float>(pairs / std::sqrt(small)),
                   static_cast<float>(e.contact / depth_pairs),
                   static_cast<float>(e.step / depth_pairs),
                   static_cast<float>(angle),
                   static_cast<float>(union_rms * 1000.0),
                   static_cast<float>(union_rms / std::max(own_rms, 0.001)),
                   static_cast<float>(decided ? static_cast<double>(e.convex) / decided : 0.5),
                   static_cast<float>(colour_diff),
                   static_cast<float>(e.chroma_n ? e.chroma / e.chroma_n : -1.0),
                   static_cast<float>(C != nullptr ? e.level / pairs : -1.0),
                   static_cast<float>(std::abs(la - lb) / (la + lb + 1.0)),
                   static_cast<float>(std::abs(sa.top - sb.top)),
                   static_cast<float>(std::abs(sa.bottom - sb.bottom)),
                   static_cast<float>(std::abs(sa.centroid - sb.centroid)),
                   static_cast<float>(stack_gap),
                   static_cast<float>(decided / pairs),
                   static_cast<float>(own_rms * 1000.0),
                   static_cast<float>(std::min(sa.top, sb.top) - std::max(sa.bottom, sb.bottom))};
    out.push_back(rp);
  }
  // A fixed order (the map's is not): the model's input and the merges do not depend on it, but
  // the training samples' order does.
  std::sort(out.begin(), out.end(), [](const RegionPair& x, const RegionPair& y) {
    return x.a != y.a ? x.a < y.a : x.b < y.b;
  });
  return out;
}

}  // namespace segment_detail
}  // namespace unstack
