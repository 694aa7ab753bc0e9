// The geometric support model (support/geometric.hpp).
#include "unstack/support/geometric.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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
bool is_vertical_plane(const SceneRegion& r) { return r.is_plane() && r.side_share > r.up_share; }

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

SupportDistribution normalised(const SupportDistribution& o) noexcept {
  double sum = 0;
  for (const double v : o) sum += std::max(v, 0.0);
  if (!(sum > 0)) return SupportDistribution{0, 0, 0, 1};
  SupportDistribution p{};
  for (std::size_t k = 0; k < p.size(); ++k) p[k] = std::max(o[k], 0.0) / sum;
  return p;
}

GeometricSupportModel::GeometricSupportModel(const Scene& scene, GeometricConfig config)
    : scene_(scene), config_(config), info_(scene.size()) {}

const GeometricSupportModel::RegionInfo& GeometricSupportModel::info(RegionId a) {
  RegionInfo& r = info_.at(a);
  if (r.done) return r;
  r.done = true;
  const SceneRegion& A = scene_.region(a);
  // Tilt: median elevation of A's sideways normals (a leaning slab's faces are tilted).
  std::vector<double> elev;
  for (const auto& n : A.normals) {
    if (!std::isfinite(n.z())) continue;
    const double e = std::asin(std::min(1.0, static_cast<double>(std::abs(n.z()))));
    if (e < 0.5) elev.push_back(e);
  }
  if (!elev.empty()) {
    std::nth_element(elev.begin(), elev.begin() + static_cast<std::ptrdiff_t>(elev.size() / 2),
                     elev.end());
    r.tilt = elev[elev.size() / 2] * 180.0 / M_PI;
  }
  if (is_vertical_plane(A)) return r;
  // Visible contacts from below: the gap within tolerance, footprints overlapping, the samples
  // touching. Only the highest such surfaces hold A (an object on a plate also has the table
  // within tolerance under it).
  std::vector<RegionId> cand;
  double top = -std::numeric_limits<double>::infinity();
  for (RegionId c = 0; c < scene_.size(); ++c) {
    if (c == a) continue;
    const SceneRegion& C = scene_.region(c);
    const double tol = contact_tolerance(scene_, a, c) + config_.gap_softness;
    if (std::abs(A.bottom - C.top) > tol || overlap_share(A, C) <= 0.0) continue;
    if (feature(pair_features(scene_, a, c), PairFeature::kMinDistance) > tol) continue;
    cand.push_back(c);
    top = std::max(top, C.top);
  }
  for (const RegionId c : cand) {
    if (scene_.region(c).top >= top - config_.higher_surface) r.supporters.push_back(c);
  }
  // Nothing visible holds A: gravity says something under it does, its contact hidden (table
  // legs behind the top, an object's bottom behind what stands in front). The highest region
  // whose top lies under A's bottom and overlaps its footprint.
  // Not when A lies inside something (a can in a tray: the tray holds it).
  bool inside = false;
  for (RegionId c = 0; c < scene_.size() && r.supporters.empty() && !inside; ++c) {
    const SceneRegion& C = scene_.region(c);
    if (c == a || A.is_plane() || C.is_plane() || C.top - A.bottom <= config_.sunk_low ||
        C.footprint_area <= A.footprint_area) {
      continue;  // a container is an object wider than what it holds, its top above A's bottom
    }
    if (C.box_min.x() > A.box_max.x() || A.box_min.x() > C.box_max.x() ||
        C.box_min.y() > A.box_max.y() || A.box_min.y() > C.box_max.y()) {
      continue;  // footprints apart
    }
    if (feature(pair_features(scene_, a, c), PairFeature::kContainment) >=
        config_.containment_low) {
      inside = true;
    }
  }
  if (r.supporters.empty() && !inside) {
    double best = -std::numeric_limits<double>::infinity();
    std::optional<RegionId> under;
    for (RegionId c = 0; c < scene_.size(); ++c) {
      if (c == a) continue;
      const SceneRegion& C = scene_.region(c);
      if (C.top > A.bottom + contact_tolerance(scene_, a, c) || overlap_share(A, C) <= 0.0) {
        continue;
      }
      if (C.top > best) {
        best = C.top;
        under = c;
      }
    }
    if (under) {
      r.supporters.push_back(*under);
      r.hidden = true;
    }
  }
  // Centre of mass over the hull of what A stands on.
  if (!r.hidden && !r.supporters.empty()) {
    std::vector<Eigen::Vector2d> contact;
    double tol = 0.01;
    for (const RegionId c : r.supporters) {
      const SceneRegion& C = scene_.region(c);
      tol = std::max(tol, contact_tolerance(scene_, a, c));
      Polygon2 part =
          A.footprint.size() >= 3 ? poly::intersect(A.footprint, C.support_polygon) : Polygon2{};
      if (part.empty()) part = C.support_polygon;  // degenerate: what C offers
      contact.insert(contact.end(), part.begin(), part.end());
    }
    const Polygon2 hull = poly::convex_hull(std::move(contact));
    r.com = poly::signed_distance(hull, A.centroid.head<2>()) >= -tol ? 1.0 : 0.4;
  }
  return r;
}

bool GeometricSupportModel::rests_on(RegionId a, RegionId b) {
  if (a == b) return false;
  const auto& s = info(a).supporters;
  return std::find(s.begin(), s.end(), b) != s.end();
}

double GeometricSupportModel::tilt_deg(RegionId a) { return info(a).tilt; }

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

  // Below: A stands on B (visible contact, or B the surface under A when no contact is visible),
  // their footprints overlap, A's centre of mass is over what it stands on.
  const double gap = feature(f, PairFeature::kVerticalGap);
  const double s_gap = soft_within(std::abs(gap) - tol, soft);
  double below = 0.0;
  const RegionInfo& ia = info(a);
  if (rests_on(a, b)) {
    below = (ia.hidden ? config_.hidden_contact : s_gap) *
            ramp(overlap_share(A, B), 0.0, config_.overlap_full) * ia.com;
  }

  // Side: lateral contact with A's upper part only, A tilted and its top leaning towards B,
  // neither resting on the other. On a wall the contact may be a few cm off (lost returns).
  double side = 0.0;
  const bool b_wall = is_vertical_plane(B);
  if (!B.is_plane() || b_wall) {
    const double reach = b_wall ? config_.wall_reach : 0.0;
    const double s_touch = soft_within(feature(f, PairFeature::kMinDistance) - tol - reach, soft);
    const double s_high =
        b_wall ? 1.0
               : ramp(feature(f, PairFeature::kContactHeight), config_.lean_low, config_.lean_high);
    const double s_tilt = ramp(info(a).tilt, config_.tilt_low, config_.tilt_high);
    if (s_touch > 1e-3 && s_high > 0 && s_tilt > 0 && !rests_on(b, a) && !rests_on(a, b)) {
      const Eigen::Vector2d d = (B.centroid - A.centroid).head<2>();
      double s_dir = b_wall ? 1.0 : 0.0;
      if (!b_wall && d.norm() > 0.01) {
        const double towards = lean_vector(A, scene_.config).dot(d.normalized());
        s_dir = ramp(towards, 0.0, config_.lean_offset);
      }
      side = s_touch * s_high * s_dir * s_tilt;
    }
  }

  // Contain: A mostly inside B's hull, B an object wider than A.
  double contain = 0.0;
  if (!B.is_plane()) {
    contain = ramp(feature(f, PairFeature::kContainment), config_.containment_low,
                   config_.containment_high) *
              (B.footprint_area > A.footprint_area ? 1.0 : 0.2) *
              ramp(B.top - A.bottom, config_.sunk_low, config_.sunk_high);
    below *= 1.0 - contain;  // resting on a container's inner floor is containment
  }

  const double none = (1.0 - below) * (1.0 - side) * (1.0 - contain);
  const double sum = below + side + contain + none;
  if (sum <= 0) return p;
  p = {below / sum, side / sum, contain / sum, none / sum};
  return p;
}

}  // namespace unstack::support
