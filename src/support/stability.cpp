#include "unstack/support/stability.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace unstack::support {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double segment_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

std::string mm(double metres) {
  std::ostringstream s;
  s.precision(1);
  s << std::fixed << metres * 1000.0 << " mm";
  return s.str();
}

}  // namespace

SupportGeometry SupportGeometry::from_relations(std::size_t region_count,
                                                std::span<const SupportRelation> relations) {
  SupportGeometry g;
  g.bodies.resize(region_count);
  for (const SupportRelation& r : relations) {
    if (r.type == SupportType::kNone) continue;
    g.contacts.push_back(ContactPatch{r.supporter, r.supported, {}});
  }
  return g;
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const Eigen::Vector2d& p : points) {  // lower hull
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  const std::size_t lower = k + 1;
  for (std::size_t i = points.size() - 1; i-- > 0;) {  // upper hull
    while (k >= lower && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

double hull_margin(std::span<const Eigen::Vector2d> hull, const Eigen::Vector2d& p) {
  if (hull.empty()) return -std::numeric_limits<double>::infinity();
  if (hull.size() == 1) return -(hull[0] - p).norm();
  if (hull.size() == 2) return -segment_distance(hull[0], hull[1], p);
  bool inside = true;
  double nearest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    if (cross(a, b, p) < 0) inside = false;
    nearest = std::min(nearest, segment_distance(a, b, p));
  }
  return inside ? nearest : -nearest;
}

RestVerdict check_rest(const SupportGeometry& geometry, RegionId object,
                       const std::vector<bool>& present, double margin) {
  const std::size_t n = geometry.bodies.size();
  if (object >= n || present.size() != n) {
    throw std::invalid_argument("check_rest: object " + std::to_string(object) + " or the " +
                                std::to_string(present.size()) + " presence flags do not match " +
                                std::to_string(n) + " bodies");
  }
  const BodyGeometry& body = geometry.bodies[object];
  RestVerdict v;
  if (body.fixed) return v;
  bool any_present = false;
  bool all_with_points = true;
  std::vector<Eigen::Vector2d> points;
  for (const ContactPatch& c : geometry.contacts) {
    if (c.supported != object) continue;
    if (c.supporter >= n) {
      throw std::invalid_argument("check_rest: a contact names region " +
                                  std::to_string(c.supporter) + " of " + std::to_string(n));
    }
    if (!present[c.supporter] || c.supporter == object) continue;
    any_present = true;
    if (c.points.empty()) all_with_points = false;
    points.insert(points.end(), c.points.begin(), c.points.end());
  }
  if (!any_present) {
    v.supported = false;
    v.margin = std::numeric_limits<double>::quiet_NaN();
    v.reason = "nothing left under it";
    return v;
  }
  if (!body.known || !all_with_points) {  // topological fallback
    v.margin = std::numeric_limits<double>::quiet_NaN();
    return v;
  }
  v.geometric = true;
  const std::vector<Eigen::Vector2d> hull = convex_hull(std::move(points));
  v.margin = hull_margin(hull, body.centre_of_mass.head<2>());
  if (v.margin < margin) {
    v.supported = false;
    v.reason = v.margin < 0 ? "centre of mass " + mm(-v.margin) + " outside its support polygon"
                            : "centre of mass only " + mm(v.margin) + " inside its support polygon";
  }
  return v;
}

CentreOfMassStability::CentreOfMassStability(SupportGeometry geometry, std::vector<bool> removable,
                                             double margin)
    : geometry_(std::move(geometry)), removable_(std::move(removable)), margin_(margin) {
  if (removable_.size() != geometry_.bodies.size()) {
    throw std::invalid_argument("CentreOfMassStability: " + std::to_string(removable_.size()) +
                                " removable flags for " +
                                std::to_string(geometry_.bodies.size()) + " bodies");
  }
}

bool CentreOfMassStability::is_supported(RegionId object,
                                         std::span<const RegionId> remaining_supporters) const {
  std::vector<bool> present(geometry_.bodies.size());
  for (std::size_t i = 0; i < present.size(); ++i) present[i] = !removable_[i];
  for (const RegionId s : remaining_supporters) {
    if (s < present.size()) present[s] = true;
  }
  return check_rest(geometry_, object, present, margin_).supported;
}

}  // namespace unstack::support
