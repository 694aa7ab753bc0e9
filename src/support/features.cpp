// Pairwise support features (docs/FEATURES.md).
#include "unstack/support/features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace unstack::support {
namespace {

constexpr double kStabilityTolerance = 0.01;  // metres
constexpr double kFarPair = 0.10;             // metres, see the min distance below

float cap(double v, double c = kDistanceCap) {
  if (!std::isfinite(v)) return static_cast<float>(v > 0 ? c : -c);
  return static_cast<float>(std::clamp(v, -c, c));
}

double box_distance(const Eigen::Vector3f& p, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double v = p[k];
    const double e = v < lo[k] ? lo[k] - v : (v > hi[k] ? v - hi[k] : 0.0);
    d2 += e * e;
  }
  return std::sqrt(d2);
}

/// Distance between the axis-aligned boxes of two regions (0 when they overlap).
double box_box_distance(const SceneRegion& a, const SceneRegion& b) {
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double e = std::max({a.box_min[k] - b.box_max[k], b.box_min[k] - a.box_max[k], 0.0});
    d2 += e * e;
  }
  return std::sqrt(d2);
}

/// Whether the horizontal extents of two regions' boxes overlap (grown by `eps`).
bool boxes_overlap_xy(const SceneRegion& a, const SceneRegion& b, double eps) {
  for (int k = 0; k < 2; ++k) {
    if (a.box_min[k] > b.box_max[k] + eps || b.box_min[k] > a.box_max[k] + eps) return false;
  }
  return true;
}

bool inside_dop(const SceneRegion& b, const Eigen::Vector3f& p, float eps) {
  const auto& axes = dop_axes();
  for (std::size_t k = 0; k < kDopAxes; ++k) {
    const float d = axes[k].cast<float>().dot(p);
    if (d < b.dop_min[k] - eps || d > b.dop_max[k] + eps) return false;
  }
  return true;
}

}  // namespace

const std::array<std::string_view, kPairFeatureCount>& pair_feature_names() noexcept {
  static const std::array<std::string_view, kPairFeatureCount> names{
      "vertical_gap",
      "horizontal_support_share",
      "bordering",
      "log_size_ratio_2d",
      "centroid_dist_horizontal",
      "centroid_dist_vertical",
      "height_a",
      "height_b",
      "footprint_share",
      "azimuth_cos",
      "azimuth_sin",
      "up_share_b",
      "side_share_b",
      "proximity",
      "min_distance",
      "boundary_ratio",
      "depth_boundary",
      "depth_boundary_signed",
      "containment",
      "relative_stability",
      "com_over_b_top",
      "contact_height",
      "vertical_overlap",
      "horizontal_gap",
      "b_is_plane",
  };
  return names;
}

double contact_tolerance(const Scene& scene, RegionId a, RegionId b) {
  const double z = 0.5 * (scene.region(a).mean_depth + scene.region(b).mean_depth);
  return 0.01 + 3.0 * kinect_sigma_z(z);
}

double surface_distance(const Scene& scene, RegionId /*a*/, RegionId b, const PairFeatures& f) {
  const double sampled = feature(f, PairFeature::kMinDistance);
  if (!scene.region(b).is_plane()) return sampled;
  const double h = std::max(0.0, static_cast<double>(feature(f, PairFeature::kHorizontalGap)));
  const double v = std::max(0.0, static_cast<double>(feature(f, PairFeature::kVerticalGap)));
  return std::min(sampled, std::hypot(h, v));
}

bool is_stable(const SceneRegion& region) {
  if (region.is_plane()) return true;
  if (region.base.empty()) return false;
  return poly::signed_distance(region.base, region.centroid.head<2>()) >= -kStabilityTolerance;
}

PairFeatures pair_features(const Scene& scene, RegionId ai, RegionId bi) {
  if (ai >= scene.size() || bi >= scene.size()) {
    throw std::out_of_range("pair_features: region index out of range");
  }
  if (ai == bi) throw std::invalid_argument("pair_features: a region paired with itself");
  const SceneRegion& A = scene.regions[ai];
  const SceneRegion& B = scene.regions[bi];
  const std::size_t n = scene.size();
  PairFeatures f{};
  auto set = [&f](PairFeature k, double v) {
    f[static_cast<std::size_t>(k)] = static_cast<float>(v);
  };
  constexpr double kHeightCap = 3.0;

  const double tol = contact_tolerance(scene, ai, bi);

  // Silberman et al.
  set(PairFeature::kVerticalGap, cap(A.bottom - B.top, kHeightCap));
  const double a_area = A.footprint_area;
  const bool overlap_xy = boxes_overlap_xy(A, B, 1e-6);
  if (!overlap_xy) {
    // Footprints lie inside the boxes: no overlap possible.
  } else if (a_area > 0) {
    set(PairFeature::kHorizontalSupportShare,
        std::clamp(poly::area(poly::intersect(A.footprint, B.support_polygon)) / a_area, 0.0, 1.0));
    set(PairFeature::kFootprintShare,
        std::clamp(poly::area(poly::intersect(A.footprint, B.footprint)) / a_area, 0.0, 1.0));
  } else {
    // A degenerate footprint (a wall, a few points): whether its centroid lies over B.
    const Eigen::Vector2d c = A.centroid.head<2>();
    set(PairFeature::kHorizontalSupportShare,
        poly::signed_distance(B.support_polygon, c) >= 0 ? 1.0 : 0.0);
    set(PairFeature::kFootprintShare, poly::signed_distance(B.footprint, c) >= 0 ? 1.0 : 0.0);
  }
  const std::uint32_t ab_contact = scene.contact[ai * n + bi];
  const std::uint32_t ba_contact = scene.contact[bi * n + ai];
  set(PairFeature::kBordering, (ab_contact + ba_contact) > 0 ? 1.0 : 0.0);
  set(PairFeature::kLogSizeRatio2d,
      std::log(static_cast<double>(std::max<std::size_t>(A.pixels, 1)) /
               static_cast<double>(std::max<std::size_t>(B.pixels, 1))));
  const Eigen::Vector3d dc = A.centroid - B.centroid;
  const double dh = dc.head<2>().norm();
  set(PairFeature::kCentroidDistHorizontal, cap(dh, kHeightCap));
  set(PairFeature::kCentroidDistVertical, cap(dc.z(), kHeightCap));
  set(PairFeature::kHeightA, cap(A.bottom, kHeightCap));
  set(PairFeature::kHeightB, cap(B.bottom, kHeightCap));
  // Azimuth of A as seen from B against the camera's horizontal viewing direction.
  Eigen::Vector2d view = (scene.R_GC * Eigen::Vector3d::UnitZ()).head<2>();
  if (view.norm() < 1e-6) view = Eigen::Vector2d(0, 1);
  view.normalize();
  if (dh > 1e-3) {
    const Eigen::Vector2d d = dc.head<2>() / dh;
    set(PairFeature::kAzimuthCos, view.dot(d));
    set(PairFeature::kAzimuthSin, view.x() * d.y() - view.y() * d.x());
  }
  set(PairFeature::kUpShareB, B.up_share);
  set(PairFeature::kSideShareB, B.side_share);

  // The paper's five.
  const double rr = A.radius + B.radius;
  set(PairFeature::kProximity, rr > 0 ? std::min(dc.norm() / rr, 100.0) : 100.0);

  // Min distance between the samples, and where A touches B. Pairs whose 3D boxes are more than
  // kFarPair apart get the box distance (a lower bound). Otherwise only B's points within A's box
  // grown by (box distance + kFarPair) can be nearest, so the search over them is exact whenever
  // it finds a distance within that margin; else it falls back to all of B's points.
  const double box_gap = box_box_distance(A, B);
  double best = std::numeric_limits<double>::infinity();
  double contact_h = 1.0;
  std::size_t contact_n = 0;
  const double a_height = std::max(A.top - A.bottom, 0.01);
  if (box_gap > kFarPair || A.points.empty() || B.points.empty()) {
    best = box_gap;
  } else {
    const double margin = box_gap + kFarPair;
    const Eigen::Vector3f lo = (A.box_min.array() - margin).matrix().cast<float>();
    const Eigen::Vector3f hi = (A.box_max.array() + margin).matrix().cast<float>();
    thread_local std::vector<Eigen::Vector3f> near;
    near.clear();
    for (const auto& q : B.points) {
      if ((q.array() >= lo.array()).all() && (q.array() <= hi.array()).all()) near.push_back(q);
    }
    auto search = [&](const std::vector<Eigen::Vector3f>& cand, Eigen::Vector3d cmin,
                      Eigen::Vector3d cmax) {
      best = std::numeric_limits<double>::infinity();
      contact_h = 1.0;
      contact_n = 0;
      for (const auto& p : A.points) {
        const double lb = box_distance(p, cmin, cmax);
        if (lb > std::max(best, tol)) continue;
        float m2 = std::numeric_limits<float>::infinity();
        for (const auto& q : cand) m2 = std::min(m2, (p - q).squaredNorm());
        const double m = std::sqrt(static_cast<double>(m2));
        best = std::min(best, m);
        if (m <= tol) {
          contact_h = std::min(contact_h, std::clamp((p.z() - A.bottom) / a_height, 0.0, 1.0));
          ++contact_n;
        }
      }
    };
    if (!near.empty()) {
      Eigen::Vector3d cmin = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      Eigen::Vector3d cmax = -cmin;
      for (const auto& q : near) {
        cmin = cmin.cwiseMin(q.cast<double>());
        cmax = cmax.cwiseMax(q.cast<double>());
      }
      search(near, cmin, cmax);
    }
    if (!(best <= margin)) search(B.points, B.box_min, B.box_max);
  }
  set(PairFeature::kMinDistance, cap(best));
  set(PairFeature::kContactHeight, contact_n > 0 ? contact_h : -1.0);

  const std::size_t a_boundary = A.boundary.size();
  set(PairFeature::kBoundaryRatio,
      a_boundary > 0 ? static_cast<double>(ab_contact) / static_cast<double>(a_boundary) : 0.0);
  const std::uint32_t gap_n = scene.depth_gap_count[ai * n + bi];
  if (gap_n > 0) {
    set(PairFeature::kDepthBoundary,
        cap(scene.depth_gap_abs_sum[ai * n + bi] / static_cast<double>(gap_n), kNoBoundaryDepth));
    set(PairFeature::kDepthBoundarySigned,
        cap(scene.depth_gap_sum[ai * n + bi] / static_cast<double>(gap_n), kNoBoundaryDepth));
  } else {
    set(PairFeature::kDepthBoundary, kNoBoundaryDepth);
    set(PairFeature::kDepthBoundarySigned, 0.0);
  }

  // Containment: A's points inside B's hull (the 26-DOP cut by B's footprint prism).
  std::size_t inside = 0;
  const float eps = static_cast<float>(0.5 * tol);
  if (!A.points.empty() && !B.points.empty() && box_gap <= eps) {
    for (const auto& p : A.points) {
      if (!inside_dop(B, p, eps)) continue;
      if (B.footprint.size() >= 3 &&
          poly::signed_distance(B.footprint, p.head<2>().cast<double>()) < -eps) {
        continue;
      }
      ++inside;
    }
    set(PairFeature::kContainment,
        static_cast<double>(inside) / static_cast<double>(A.points.size()));
  }
  const bool sa = is_stable(A);
  const bool sb = is_stable(B);
  set(PairFeature::kRelativeStability, (sb && !sa) ? 1.0 : ((sa && !sb) ? -1.0 : 0.0));

  // Ours.
  set(PairFeature::kComOverBTop,
      B.support_polygon.empty()
          ? -static_cast<double>(kDistanceCap)
          : cap(poly::signed_distance(B.support_polygon, A.centroid.head<2>())));
  const double ov = std::min(A.top, B.top) - std::max(A.bottom, B.bottom);
  set(PairFeature::kVerticalOverlap, std::clamp(ov / std::max(A.top - A.bottom, 1e-3), 0.0, 1.0));
  // Horizontal gap: exact for footprints whose boxes are within kFarPair, else the distance of
  // their boxes in (x, y) (a lower bound), like the min distance.
  double dx = std::max({A.box_min.x() - B.box_max.x(), B.box_min.x() - A.box_max.x(), 0.0});
  double dy = std::max({A.box_min.y() - B.box_max.y(), B.box_min.y() - A.box_max.y(), 0.0});
  const double xy_gap = std::hypot(dx, dy);
  set(PairFeature::kHorizontalGap,
      cap(xy_gap > kFarPair ? xy_gap : poly::distance(A.footprint, B.footprint)));
  set(PairFeature::kBIsPlane, B.is_plane() ? 1.0 : 0.0);
  return f;
}

}  // namespace unstack::support
