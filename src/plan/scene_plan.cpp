#include "unstack/plan/scene_plan.hpp"

#include <algorithm>
#include <cmath>

namespace unstack::plan {
namespace {

using support::RegionId;
using support::SceneRegion;
using support::StructureClass;

/// Maps the planner's dense indices to scene indices.
class SubsetClassifier final : public support::PairClassifier {
 public:
  SubsetClassifier(support::PairClassifier& inner, const std::vector<RegionId>& members)
      : inner_(inner), members_(members) {}
  support::PairResult classify(RegionId a, RegionId b) override {
    return inner_.classify(members_.at(a), members_.at(b));
  }

 private:
  support::PairClassifier& inner_;
  const std::vector<RegionId>& members_;
};

bool boxes_near(const SceneRegion& a, const SceneRegion& b, double d) {
  for (int k = 0; k < 3; ++k) {
    if (a.box_min[k] > b.box_max[k] + d || b.box_min[k] > a.box_max[k] + d) return false;
  }
  return true;
}

}  // namespace

bool takes_part(const SceneRegion& r) noexcept {
  return r.kind == RegionKind::kObject &&
         (r.structure == StructureClass::kGraspable || r.structure == StructureClass::kUnknown);
}

bool is_fixed(const SceneRegion& r) noexcept {
  return r.kind == RegionKind::kPlane || r.structure == StructureClass::kFurniture ||
         r.structure == StructureClass::kFloor || r.structure == StructureClass::kWall;
}

support::SupportGeometry scene_geometry(const support::Scene& scene,
                                        const std::vector<RegionId>& order,
                                        const ContactOptions& o) {
  const std::size_t n = scene.size();
  if (order.size() != n) throw std::invalid_argument("scene_geometry: order must list every region");
  std::vector<RegionId> pos(n, n);
  for (RegionId k = 0; k < n; ++k) {
    if (order[k] >= n || pos[order[k]] != n) {
      throw std::invalid_argument("scene_geometry: order must list every region once");
    }
    pos[order[k]] = k;
  }
  support::SupportGeometry g;
  g.bodies.resize(n);
  g.labels.resize(n);
  for (RegionId i = 0; i < n; ++i) {
    const SceneRegion& r = scene.region(i);
    support::BodyGeometry& b = g.bodies[pos[i]];
    b.centre_of_mass = r.centroid;
    b.known = r.valid_pixels > 0;
    b.fixed = is_fixed(r);
    g.labels[pos[i]] = r.label;
  }
  for (RegionId a = 0; a < n; ++a) {
    const SceneRegion& A = scene.region(a);
    if (is_fixed(A) || A.valid_pixels == 0) continue;
    for (RegionId b = 0; b < n; ++b) {
      const SceneRegion& B = scene.region(b);
      if (a == b || B.valid_pixels == 0) continue;
      support::ContactPatch c{pos[b], pos[a], {}};
      const support::Polygon2& holder = B.is_plane() ? B.footprint : B.support_polygon;
      if (std::abs(A.bottom - B.top) <= o.gap && A.bottom >= B.bottom) {
        // The whole footprint, not the visible base band: the base of an object is mostly hidden
        // from the camera, its footprint is not.
        support::Polygon2 clip = support::poly::intersect(A.footprint, holder);
        if (!clip.empty()) {
          c.points = std::move(clip);
          g.contacts.push_back(std::move(c));
          continue;
        }
      }
      // Side support comes from beside: not from an object resting on A's top.
      if (B.is_plane() || B.bottom >= A.top - o.gap || !boxes_near(A, B, o.side_distance)) continue;
      const double low = A.bottom + o.side_low * A.height();
      const double d2 = o.side_distance * o.side_distance;
      for (const Eigen::Vector3f& p : A.points) {
        if (p.z() < low) continue;
        for (const Eigen::Vector3f& q : B.points) {
          if ((p - q).squaredNorm() < d2) {
            c.points.emplace_back(p.x(), p.y());
            break;
          }
        }
      }
      if (c.points.size() >= 2) g.contacts.push_back(std::move(c));
    }
  }
  return g;
}

FramePlan plan_scene(const support::Scene& scene, std::uint16_t target_label,
                     support::PairClassifier& classifier, const PlanOptions& options) {
  if (scene.size() == 0) {
    throw PlanError(PlanError::Kind::kEmptyScene, "the scene is empty: no regions to plan over");
  }
  const auto target = scene.index_of_label(target_label);
  if (!target) {
    throw PlanError(PlanError::Kind::kUnknownTarget,
                    "target " + std::to_string(target_label) + " is not one of the " +
                        std::to_string(scene.size()) + " regions of the frame");
  }
  std::vector<RegionId> members;
  std::vector<RegionId> others;
  for (RegionId i = 0; i < scene.size(); ++i) {
    (i == *target || takes_part(scene.region(i)) ? members : others).push_back(i);
  }
  std::vector<RegionId> order = members;
  order.insert(order.end(), others.begin(), others.end());
  std::vector<std::uint16_t> labels;
  for (const RegionId i : members) labels.push_back(scene.region(i).label);
  SubsetClassifier subset(classifier, members);
  const support::SupportGeometry geometry = scene_geometry(scene, order);
  return plan_frame(labels, target_label, subset, options, &geometry);
}

}  // namespace unstack::plan
