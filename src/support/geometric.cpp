// The geometric support model (support/geometric.hpp).
#include "unstack/support/geometric.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace unstack::support {
namespace {

double ramp(double v, double lo, double hi) {
  if (hi <= lo) return v >= hi ? 1.0 : 0.0;
  return std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
}

double soft_within(double excess, double softness) {
  const double e = std::max(excess, 0.0) / softness;
  return std::exp(-0.5 * e * e);
}

/// A plane that is not horizontal (a wall) rests on nothing and leans on nothing.
bool is_vertical_plane(const SceneRegion& r) {
  return r.is_plane() && r.side_share > r.up_share;
}

/// Footprint overlap of a over b's support polygon, as a share of the smaller of the two; for a
/// degenerate footprint of a, whether its centroid lies over b.
double overlap_share(const SceneRegion& a, const SceneRegion& b) {
  const double aa = a.footprint_area;
  const double ab = poly::area(b.support_polygon);
  if (aa <= 0 || ab <= 0) {
    return poly::signed_distance(b.support_polygon, a.centroid.head<2>()) >= 0 ? 1.0 : 0.0;
  }
  return poly::area(poly::intersect(a.footprint, b.support_polygon)) / std::min(aa, ab);
}

/// Horizontal offset of a region's top band from its base (mean of the points in each band).
Eigen::Vector2d lean_vector(const SceneRegion& r, const SceneConfig& c) {
  const double band = std::max(c.band_abs, c.band_rel * (r.top - r.bottom));
  Eigen::Vector2d top = Eigen::Vector2d::Zero(), base = Eigen::Vector2d::Zero();
  std::size_t nt = 0, nb = 0;
  for (const auto& p : r.points) {
    if (p.z() >= r.top - band) {
      top += p.head<2>().cast<double>();
      ++nt;
    }
    if (p.z() <= r.bottom + band) {
      base += p.head<2>().cast<double>();
      ++nb;
    }
  }
  if (nt == 0 || nb == 0) return Eigen::Vector2d::Zero();
  return top / static_cast<double>(nt) - base / static_cast<double>(nb);
}

}  // namespace

PairResult most_probable(const SupportDistribution& p) noexcept {
  std::size_t best = 0;
  for (std::size_t k = 1; k < p.size(); ++k) {
    if (p[k] > p[best]) best = k;
  }
  return PairResult{static_cast<SupportType>(best), p[best]};
}

GeometricSupportModel::GeometricSupportModel(const Scene& scene, GeometricConfig config)
    : scene_(scene), config_(config), com_cache_(scene.size(), -1.0) {}

bool GeometricSupportModel::rests_on(RegionId a, RegionId b) const {
  const SceneRegion& A = scene_.region(a);
  const SceneRegion& B = scene_.region(b);
  if (a == b || is_vertical_plane(A)) return false;
  const double tol = contact_tolerance(scene_, a, b);
  if (std::abs(A.bottom - B.top) > tol + config_.gap_softness) return false;
  return overlap_share(A, B) > 0.0;
}

double GeometricSupportModel::centre_of_mass_score(RegionId a) {
  if (com_cache_[a] >= 0) return com_cache_[a];
  const SceneRegion& A = scene_.region(a);
  std::vector<Eigen::Vector2d> contact;
  bool any = false;
  double tol = 0.01;
  for (RegionId c = 0; c < scene_.size(); ++c) {
    if (!rests_on(a, c)) continue;
    any = true;
    tol = std::max(tol, contact_tolerance(scene_, a, c));
    const SceneRegion& C = scene_.region(c);
    Polygon2 part = A.footprint.size() >= 3 ? poly::intersect(A.footprint, C.support_polygon)
                                            : Polygon2{};
    if (part.empty()) part = C.support_polygon;  // degenerate: what C offers
    contact.insert(contact.end(), part.begin(), part.end());
  }
  double score = 1.0;
  if (any) {
    const Polygon2 hull = poly::convex_hull(std::move(contact));
    score = poly::signed_distance(hull, A.centroid.head<2>()) >= -tol ? 1.0 : 0.4;
  }
  com_cache_[a] = score;
  return score;
}

SupportDistribution GeometricSupportModel::distribution(RegionId a, RegionId b) {
  return distribution(a, b, pair_features(scene_, a, b));
}

SupportDistribution GeometricSupportModel::distribution(RegionId a, RegionId b,
                                                        const PairFeatures& f) {
  if (a >= scene_.size() || b >= scene_.size()) {
    throw std::out_of_range("GeometricSupportModel: region index out of range");
  }
  if (a == b) throw std::invalid_argument("GeometricSupportModel: a region paired with itself");
  const SceneRegion& A = scene_.region(a);
  const SceneRegion& B = scene_.region(b);
  SupportDistribution p{0, 0, 0, 1};
  if (is_vertical_plane(A)) return p;
  const double tol = contact_tolerance(scene_, a, b);
  const double soft = config_.gap_softness;

  // Below: contact in height, footprints overlapping, centre of mass over what A stands on.
  const double gap = feature(f, PairFeature::kVerticalGap);
  const double s_gap = soft_within(std::abs(gap) - tol, soft);
  double below = 0.0;
  if (s_gap > 1e-3) {
    below = s_gap * ramp(overlap_share(A, B), 0.0, config_.overlap_full) *
            centre_of_mass_score(a);
  }

  // Side: lateral contact with A's upper part only, A's top leaning towards B, not resting on B.
  double side = 0.0;
  if (!is_vertical_plane(B) || B.is_plane()) {
    const double s_touch = soft_within(feature(f, PairFeature::kMinDistance) - tol, soft);
    const double s_high = ramp(feature(f, PairFeature::kContactHeight), config_.lean_low,
                               config_.lean_high);
    // What rests on A does not hold A from the side.
    if (s_touch > 1e-3 && s_high > 0 && !(B.is_plane() && !is_vertical_plane(B)) &&
        !rests_on(b, a)) {
      const Eigen::Vector2d d = (B.centroid - A.centroid).head<2>();
      double s_dir = 0.0;
      if (d.norm() > 0.01) {
        const double towards = lean_vector(A, scene_.config).dot(d.normalized());
        s_dir = ramp(towards, 0.0, config_.lean_offset);
      }
      side = s_touch * s_high * s_dir * (1.0 - s_gap);
    }
  }

  // Contain: A mostly inside B's hull, B an object wider than A.
  double contain = 0.0;
  if (!B.is_plane()) {
    contain = ramp(feature(f, PairFeature::kContainment), config_.containment_low,
                   config_.containment_high) *
              (B.footprint_area > A.footprint_area ? 1.0 : 0.2);
  }

  const double none = (1.0 - below) * (1.0 - side) * (1.0 - contain);
  const double sum = below + side + contain + none;
  if (sum <= 0) return p;
  p = {below / sum, side / sum, contain / sum, none / sum};
  return p;
}

}  // namespace unstack::support
