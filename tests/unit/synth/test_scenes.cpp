// Generated scenes: determinism, physical plausibility checked geometrically (independently of the
// generator's own separating-axis placement test), and ground truth consistent with simulation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "test_support.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/ground_truth.hpp"

namespace {

using namespace unstack::synth;
using Eigen::Vector2d;
using Eigen::Vector3d;

bool same_scene(const Scene& a, const Scene& b) {
  if (a.objects.size() != b.objects.size() || !(a.links == b.links)) return false;
  if (!a.T_WD.matrix().isApprox(b.T_WD.matrix(), 0.0)) return false;
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    if (a.objects[i].T_WO.matrix() != b.objects[i].T_WO.matrix()) return false;
    if (a.objects[i].dims != b.objects[i].dims) return false;
  }
  return true;
}

TEST(Scenes, SameSeedGivesTheSameScene) {
  for (auto kind : {SceneKind::kStack, SceneKind::kSide, SceneKind::kContain, SceneKind::kMixed}) {
    EXPECT_TRUE(same_scene(generate_scene(77, kind), generate_scene(77, kind))) << to_string(kind);
  }
  EXPECT_FALSE(
      same_scene(generate_scene(77, SceneKind::kMixed), generate_scene(78, SceneKind::kMixed)));
}

// Deterministic points for the geometric checks (not the generator's random stream).
struct Sampler {
  std::uint64_t state = 1;
  double next() { return unit_from_hash(mix64(state++)); }
};

Vector3d gradient(const SceneObject& o, const Vector3d& p) {
  const double h = 1e-5;
  Vector3d g;
  for (int i = 0; i < 3; ++i) {
    Vector3d e = Vector3d::Zero();
    e[i] = h;
    g[i] = (signed_distance(o, p + e) - signed_distance(o, p - e)) / (2 * h);
  }
  return g.normalized();
}

struct Contact {
  int other;
  Vector3d point;
  bool bottom;  // the sample's outward normal points down: the object rests on `other` here
};

struct Geometry {
  std::vector<Vector3d> interior;
  std::vector<Contact> contacts;
};

// Points on the faces of one primitive (its own frame), about `density` per square metre and at
// most `cap` per face. Open shapes get their outer and cavity faces; callers keep the points that
// lie on the object's actual surface.
std::vector<Vector3d> face_samples(const Primitive& part, Sampler& rng, double density, int cap) {
  std::vector<Vector3d> out;
  const Vector3d h = part.size / 2;
  auto count = [&](double area) { return std::clamp(static_cast<int>(area * density), 8, cap); };
  auto box_faces = [&](const Vector3d& half, const Vector3d& centre) {
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const int n = count(4 * half[a] * half[b]);
      for (int sign = -1; sign <= 1; sign += 2) {
        for (int k = 0; k < n; ++k) {
          Vector3d p;
          p[axis] = sign * half[axis];
          p[a] = (2 * rng.next() - 1) * half[a];
          p[b] = (2 * rng.next() - 1) * half[b];
          out.push_back(p + centre);
        }
      }
    }
  };
  auto cylinder_faces = [&](double r, double hh, const Vector3d& centre) {
    const int ns = count(2 * M_PI * r * 2 * hh), nc = count(M_PI * r * r);
    for (int k = 0; k < ns; ++k) {
      const double a = 2 * M_PI * rng.next();
      out.push_back(centre + Vector3d(r * std::cos(a), r * std::sin(a), (2 * rng.next() - 1) * hh));
    }
    for (int sign = -1; sign <= 1; sign += 2) {
      for (int k = 0; k < nc; ++k) {
        const double a = 2 * M_PI * rng.next(), rr = r * std::sqrt(rng.next());
        out.push_back(centre + Vector3d(rr * std::cos(a), rr * std::sin(a), sign * hh));
      }
    }
  };
  const double z0 = -h.z() + part.wall;  // cavity floor of open shapes
  const Vector3d cavity_centre(0, 0, (z0 + h.z()) / 2);
  switch (part.shape) {
    case Shape::kBox:
      box_faces(h, Vector3d::Zero());
      break;
    case Shape::kCylinder:
      cylinder_faces(h.x(), h.z(), Vector3d::Zero());
      break;
    case Shape::kOpenBox:
      box_faces(h, Vector3d::Zero());
      box_faces(Vector3d(h.x() - part.wall, h.y() - part.wall, (h.z() - z0) / 2), cavity_centre);
      break;
    case Shape::kOpenCylinder:
      cylinder_faces(h.x(), h.z(), Vector3d::Zero());
      cylinder_faces(h.x() - part.wall, (h.z() - z0) / 2, cavity_centre);
      break;
    case Shape::kHalfSpace:
      break;
  }
  return out;
}

// Interior samples at least 1 mm deep, and surface points of `o` lying within 1.5 mm of another
// object's solid. A contact is "bottom" when this object's surface faces down there and the
// other's faces up: `o` rests on the other object at that point.
Geometry analyse(const Scene& s, const SceneObject& o, Sampler& rng) {
  Geometry g;
  for (const auto& part : o.parts) {
    const Eigen::Isometry3d T = o.T_WO * part.T_OP;
    for (int k = 0; k < 600; ++k) {
      const Vector3d l((rng.next() - 0.5) * part.size.x(), (rng.next() - 0.5) * part.size.y(),
                       (rng.next() - 0.5) * part.size.z());
      const Vector3d p = T * l;
      if (signed_distance(o, p) < -0.001) g.interior.push_back(p);
    }
    for (const Vector3d& l : face_samples(part, rng, 40000.0, 2500)) {
      const Vector3d p = T * l;
      if (std::abs(signed_distance(o, p)) > 1e-7) continue;
      const Vector3d n = gradient(o, p);
      const Vector3d q = p + n * 0.0015;
      for (const auto& other : s.objects) {
        if (other.id == o.id || !other.present || other.kind == ObjectKind::kHand) continue;
        if (signed_distance(other, q) < 0) {
          const bool bottom = n.z() < -0.5 && gradient(other, q).z() > 0.5;
          g.contacts.push_back({other.id, p, bottom});
        }
      }
    }
  }
  return g;
}

double cross(const Vector2d& o, const Vector2d& a, const Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Whether q lies in the convex hull of pts (within tol metres).
bool in_hull(std::vector<Vector2d> pts, const Vector2d& q, double tol) {
  if (pts.size() < 3) return false;
  std::sort(pts.begin(), pts.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  std::vector<Vector2d> h(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 0) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  if (h.size() < 3) return false;
  for (std::size_t i = 0; i < h.size(); ++i) {
    const Vector2d& a = h[i];
    const Vector2d& b = h[(i + 1) % h.size()];
    const double dist = cross(a, b, q) / (b - a).norm();
    if (dist < -tol) return false;
  }
  return true;
}

// Checks one scene; returns the problems found (empty = plausible).
std::vector<std::string> plausibility(const Scene& s) {
  std::vector<std::string> bad;
  Sampler rng;
  const auto links = s.active_links();
  for (const auto& o : s.objects) {
    if (!o.present ||
        (o.structure != StructureClass::kGraspable && o.structure != StructureClass::kFurniture)) {
      continue;
    }
    const std::string who = std::string(to_string(o.kind)) + " " + std::to_string(o.id);
    const Geometry g = analyse(s, o, rng);
    // No interpenetration: no point 1 mm inside this object is 1 mm inside another.
    for (const auto& other : s.objects) {
      if (other.id == o.id || !other.present || other.kind == ObjectKind::kHand) continue;
      for (const auto& p : g.interior) {
        if (signed_distance(other, p) < -0.001) {
          bad.push_back(who + " interpenetrates object " + std::to_string(other.id));
          break;
        }
      }
    }
    // Supported: bottom contacts exist, and either the centre of mass is over them, or the object
    // leans on a recorded side supporter it touches.
    Vector3d com = Vector3d::Zero();
    for (const auto& p : g.interior) com += p;
    com /= static_cast<double>(std::max<std::size_t>(g.interior.size(), 1));
    std::vector<Vector2d> base;
    std::set<int> bottom_partners, partners;
    for (const auto& c : g.contacts) {
      partners.insert(c.other);
      if (c.bottom) {
        base.push_back(c.point.head<2>());
        bottom_partners.insert(c.other);
      }
    }
    if (base.empty()) bad.push_back(who + " rests on nothing");
    const bool stable = in_hull(base, com.head<2>(), 0.002);
    bool leans = false;
    for (const auto& l : links) {
      if (l.supported == o.id && l.type == SupportType::kSide) leans = true;
    }
    if (!stable && !leans) bad.push_back(who + " has its centre of mass outside its base");
    if (stable && leans) bad.push_back(who + " is recorded as leaning but stands by itself");
    // Recorded relations are real contacts; every resting contact is recorded.
    for (const auto& l : links) {
      if (l.supported != o.id) continue;
      const bool touching = l.type == SupportType::kSide ? partners.count(l.supporter) != 0
                                                         : bottom_partners.count(l.supporter) != 0;
      if (!touching) {
        bad.push_back(who + " does not touch its recorded supporter " +
                      std::to_string(l.supporter));
      }
    }
    for (int p : bottom_partners) {
      if (support_class(links, o.id, p) == SupportType::kNone) {
        bad.push_back(who + " rests on " + std::to_string(p) + " without a recorded link");
      }
    }
  }
  return bad;
}

// 60 seeds per kind: no interpenetration, every object at rest, links match the contacts.
TEST(Scenes, GeneratedScenesArePhysicallyPlausible) {
  // Under a sanitizer (time_scale() > 1) the generator still builds all 240 scenes, and the
  // checker (this test's own sampling of every surface: nearly all of its time, 23 s in Release
  // and over 40 minutes under ASan + UBSan, the suite's long pole) looks at every 20th seed of
  // each kind; the counts below scale with the scenes checked. The Release suite checks every
  // scene.
  const std::uint64_t every = unstack::testing::time_scale() > 1.0 ? 20 : 1;
  std::map<SupportType, int> seen;
  int two_supporters = 0, several_levels = 0, checked = 0;
  for (auto kind : {SceneKind::kStack, SceneKind::kSide, SceneKind::kContain, SceneKind::kMixed}) {
    for (std::uint64_t seed = 0; seed < 60; ++seed) {
      const Scene s = generate_scene(seed, kind);
      if (seed % every != 0) continue;
      ++checked;
      for (const auto& problem : plausibility(s)) {
        ADD_FAILURE() << to_string(kind) << " seed " << seed << ": " << problem;
      }
      std::map<int, int> below_count;
      for (const auto& l : s.links) {
        ++seen[l.type];
        if (l.type == SupportType::kBelow) ++below_count[l.supported];
      }
      for (const auto& [id, n] : below_count) two_supporters += n >= 2 ? 1 : 0;
      for (const auto& o : s.objects) {
        if (o.structure != StructureClass::kGraspable) continue;
        const SupportPlan p = support_plan(s.links, o.id);
        // Support on several levels: a dependent whose supporters within the tree lie on
        // different levels, so the plan drops an edge.
        for (int d : p.dependents) {
          const auto kept = std::count_if(p.tree.begin(), p.tree.end(),
                                          [&](const TreeEdge& e) { return e.child == d; });
          const auto all = std::count_if(s.links.begin(), s.links.end(), [&](const SupportLink& l) {
            return l.supported == d &&
                   (l.supporter == o.id || std::find(p.dependents.begin(), p.dependents.end(),
                                                     l.supporter) != p.dependents.end());
          });
          if (kept < all) ++several_levels;
        }
      }
    }
  }
  const double share = checked / 240.0;
  EXPECT_GT(seen[SupportType::kBelow], 200 * share);
  EXPECT_GT(seen[SupportType::kSide], 40 * share);
  EXPECT_GT(seen[SupportType::kContain], 40 * share);
  EXPECT_GT(two_supporters, 20 * share);
  EXPECT_GT(several_levels, 10 * share);
}

// The checker itself finds a floating object, an interpenetration and an unrecorded support.
TEST(Scenes, PlausibilityCheckCatchesBrokenScenes) {
  const Scene good = generate_scene(3, SceneKind::kStack);
  ASSERT_TRUE(plausibility(good).empty());
  int top = 0;  // an object on top of another graspable
  for (const auto& l : good.links) {
    if (good.object(l.supporter).structure == StructureClass::kGraspable &&
        l.type == SupportType::kBelow) {
      top = l.supported;
    }
  }
  ASSERT_NE(top, 0);
  auto has = [](const std::vector<std::string>& v, const std::string& what) {
    return std::any_of(v.begin(), v.end(),
                       [&](const std::string& s) { return s.find(what) != std::string::npos; });
  };
  Scene lifted = good;
  lifted.object(top).T_WO.translation().z() += 0.005;
  EXPECT_TRUE(has(plausibility(lifted), "rests on nothing"));
  Scene sunk = good;
  sunk.object(top).T_WO.translation().z() -= 0.01;
  EXPECT_TRUE(has(plausibility(sunk), "interpenetrates"));
  Scene unlinked = good;
  unlinked.links.erase(std::remove_if(unlinked.links.begin(), unlinked.links.end(),
                                      [&](const SupportLink& l) { return l.supported == top; }),
                       unlinked.links.end());
  EXPECT_TRUE(has(plausibility(unlinked), "without a recorded link"));
}

// For every graspable target of many scenes, the plan is feasible under simulated removal, and a
// greedy simulation that knows nothing of the tree removes the same objects.
TEST(Scenes, PlansAgreeWithSimulatedRemoval) {
  int plans = 0, nontrivial = 0;
  for (std::uint64_t seed = 100; seed < 160; ++seed) {
    for (auto kind :
         {SceneKind::kStack, SceneKind::kSide, SceneKind::kContain, SceneKind::kMixed}) {
      const Scene s = generate_scene(seed, kind);
      std::vector<double> top(s.objects.size() + 1, 0.0);
      for (const auto& o : s.objects) {
        double z = 0;
        for (int k = 0; k < 8; ++k) {
          const Vector3d c((k & 1 ? 0.5 : -0.5) * o.dims.x(), (k & 2 ? 0.5 : -0.5) * o.dims.y(),
                           (k & 4) ? o.dims.z() : 0.0);
          z = std::max(z, (o.T_WO * c).z());
        }
        top[static_cast<std::size_t>(o.id)] = z;
      }
      for (const auto& o : s.objects) {
        if (o.structure != StructureClass::kGraspable) continue;
        const SupportPlan p = support_plan(s.links, o.id);
        ++plans;
        if (p.removal_order.size() > 1) ++nontrivial;
        EXPECT_EQ(check_removal_order(s.links, o.id, p.removal_order), "")
            << "seed " << seed << " target " << o.id;
        auto greedy = simulate_removal(s.links, o.id, top);
        EXPECT_EQ(check_removal_order(s.links, o.id, greedy), "");
        std::sort(greedy.begin(), greedy.end());
        auto mine = p.removal_order;
        std::sort(mine.begin(), mine.end());
        EXPECT_EQ(greedy, mine) << "seed " << seed << " target " << o.id;
      }
    }
  }
  EXPECT_GT(plans, 1000);
  EXPECT_GT(nontrivial, 150);
}

TEST(Scenes, SequenceAppliesItsEvents) {
  const SceneSequence seq = generate_sequence(5, SceneKind::kSequence, 40);
  ASSERT_GE(seq.events.size(), 3u);
  for (const auto& e : seq.events) {
    const Scene before = seq.at(e.frame - 1), after = seq.at(e.frame);
    const auto& b = before.object(e.object);
    const auto& a = after.object(e.object);
    switch (e.type) {
      case SequenceEvent::Type::kRemove:
        EXPECT_TRUE(b.present && !a.present);
        break;
      case SequenceEvent::Type::kAdd:
        EXPECT_TRUE(!b.present && a.present);
        break;
      case SequenceEvent::Type::kMove:
        EXPECT_FALSE(b.T_WO.isApprox(a.T_WO));
        break;
      case SequenceEvent::Type::kHandEnter:
        EXPECT_TRUE(!b.present && a.present);
        break;
      case SequenceEvent::Type::kHandLeave:
        EXPECT_TRUE(b.present && !a.present);
        break;
    }
  }
  // Every frame of the sequence is itself plausible (the hand excepted, it is held).
  for (int i = 0; i < seq.frames; i += 5) {
    for (const auto& problem : plausibility(seq.at(i))) ADD_FAILURE() << "frame " << i << problem;
  }
  // Camera jitter: small, and different per frame.
  const auto d = (seq.at(1).T_WD.translation() - seq.at(2).T_WD.translation()).norm();
  EXPECT_GT(d, 1e-5);
  EXPECT_LT(d, 0.01);
}

TEST(Scenes, SplitBySeedIsFixed) {
  EXPECT_EQ(split_of_seed(0), Split::kTrain);
  EXPECT_EQ(split_of_seed(7), Split::kTrain);
  EXPECT_EQ(split_of_seed(18), Split::kValidation);
  EXPECT_EQ(split_of_seed(1239), Split::kTest);
}

}  // namespace
