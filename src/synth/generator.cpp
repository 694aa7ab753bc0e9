#include "unstack/synth/generator.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace unstack::synth {

namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
// Overlap below this (metres) counts as touching, not as interpenetration.
constexpr double kTouchTolerance = 0.0005;

Isometry3d translation(double x, double y, double z) {
  Isometry3d t = Isometry3d::Identity();
  t.translation() = Vector3d(x, y, z);
  return t;
}

Isometry3d yaw_pose(double x, double y, double z, double yaw) {
  Isometry3d t = translation(x, y, z);
  t.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

Rgb8 hsv(double h, double s, double v) {
  const double c = v * s;
  const double hp = std::fmod(h, 1.0) * 6.0;
  const double x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) {
    r = c;
    g = x;
  } else if (hp < 2) {
    r = x;
    g = c;
  } else if (hp < 3) {
    g = c;
    b = x;
  } else if (hp < 4) {
    g = x;
    b = c;
  } else if (hp < 5) {
    r = x;
    b = c;
  } else {
    r = c;
    b = x;
  }
  const double m = v - c;
  auto to8 = [](double f) { return static_cast<std::uint8_t>(std::clamp(f * 255.0, 0.0, 255.0)); };
  return {to8(r + m), to8(g + m), to8(b + m)};
}

Material package_material(Rng& rng) {
  Material m;
  const double h = rng.uniform(0, 1);
  const bool dark = rng.chance(0.12);
  m.base = dark ? hsv(h, rng.uniform(0.2, 0.8), rng.uniform(0.08, 0.2))
                : hsv(h, rng.uniform(0.3, 0.95), rng.uniform(0.55, 0.98));
  m.accent = hsv(std::fmod(h + rng.uniform(0.25, 0.75), 1.0), rng.uniform(0.5, 1.0),
                 rng.uniform(0.4, 0.95));
  m.ink = rng.chance(0.7) ? Rgb8{20, 20, 25} : Rgb8{240, 240, 240};
  m.texture_seed = static_cast<std::uint32_t>(rng.bits());
  m.pattern = 1;
  m.ir_reflectivity = dark ? rng.uniform(0.08, 0.3) : rng.uniform(0.65, 1.0);
  m.shiny = rng.chance(0.08);
  return m;
}

SceneObject solid(ObjectKind kind, Shape shape, const Vector3d& dims, double wall,
                  const Material& m) {
  SceneObject o;
  o.kind = kind;
  o.structure = StructureClass::kGraspable;
  o.dims = dims;
  o.material = m;
  Primitive p;
  p.shape = shape;
  p.size = dims;
  p.wall = wall;
  p.T_OP = translation(0, 0, dims.z() / 2);  // object origin: centre of the bottom face
  o.parts.push_back(p);
  return o;
}

struct Obb {
  Vector3d c;
  Matrix3d R;
  Vector3d h;
};

std::vector<Obb> obbs_of(const SceneObject& o) {
  std::vector<Obb> out;
  for (const auto& p : o.parts) {
    if (p.shape == Shape::kHalfSpace) continue;
    const Isometry3d T = o.T_WO * p.T_OP;
    out.push_back({T.translation(), T.linear(), p.size / 2});
  }
  return out;
}

// Separating-axis test: true when the boxes overlap by more than `tol` along every axis.
bool obb_overlap(const Obb& a, const Obb& b, double tol) {
  std::array<Vector3d, 15> axes;
  int n = 0;
  for (int i = 0; i < 3; ++i) axes[n++] = a.R.col(i);
  for (int i = 0; i < 3; ++i) axes[n++] = b.R.col(i);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const Vector3d c = a.R.col(i).cross(b.R.col(j));
      if (c.norm() > 1e-6) axes[n++] = c.normalized();
    }
  }
  const Vector3d d = b.c - a.c;
  for (int k = 0; k < n; ++k) {
    const Vector3d& L = axes[k];
    double ra = 0, rb = 0;
    for (int i = 0; i < 3; ++i) {
      ra += a.h[i] * std::abs(a.R.col(i).dot(L));
      rb += b.h[i] * std::abs(b.R.col(i).dot(L));
    }
    if (std::abs(d.dot(L)) > ra + rb - tol) return false;
  }
  return true;
}

std::array<Vector3d, 8> corners(const Obb& b) {
  std::array<Vector3d, 8> c;
  for (int i = 0; i < 8; ++i) {
    const Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    c[static_cast<std::size_t>(i)] = b.c + b.R * s.cwiseProduct(b.h);
  }
  return c;
}

// A rectangle on a horizontal support face, world xy: centre, yaw, half extents.
struct Face {
  double z = 0;
  Vector2d centre = Vector2d::Zero();
  double yaw = 0;
  Vector2d half = Vector2d::Zero();
  bool round = false;  // a circle of radius half.x() (cans, plates)
  int owner = 0;

  // Whether every corner of the object's oriented boxes lies over this face (margin inside).
  // With `bottom_only`, only the corners touching the face (within 1 mm) count: a leaning object
  // may overhang above it.
  [[nodiscard]] bool holds(const SceneObject& o, double margin, bool bottom_only = false) const {
    for (const auto& b : obbs_of(o)) {
      for (const auto& c : corners(b)) {
        if (bottom_only && c.z() > z + 0.001) continue;
        const Vector2d d = c.head<2>() - centre;
        const Vector2d l(std::cos(yaw) * d.x() + std::sin(yaw) * d.y(),
                         -std::sin(yaw) * d.x() + std::cos(yaw) * d.y());
        if (round) {
          if (l.norm() > half.x() - margin) return false;
        } else if (std::abs(l.x()) > half.x() - margin || std::abs(l.y()) > half.y() - margin) {
          return false;
        }
      }
    }
    return true;
  }
  // A uniformly random point of the face, world xy.
  [[nodiscard]] Vector2d sample(Rng& rng) const {
    const Vector2d l(rng.uniform(-half.x(), half.x()), rng.uniform(-half.y(), half.y()));
    return centre + Vector2d(std::cos(yaw) * l.x() - std::sin(yaw) * l.y(),
                             std::sin(yaw) * l.x() + std::cos(yaw) * l.y());
  }
};

// The top face of an upright graspable object resting flat.
std::optional<Face> top_face(const SceneObject& o) {
  if (o.kind == ObjectKind::kBowl || o.kind == ObjectKind::kTray || o.kind == ObjectKind::kHand) {
    return std::nullopt;  // open tops hold things by containment, not on a face
  }
  if (std::abs(o.T_WO.linear()(2, 2) - 1.0) > 1e-9) return std::nullopt;  // tilted
  Face f;
  f.z = o.T_WO.translation().z() + o.dims.z();
  f.centre = o.T_WO.translation().head<2>();
  const Vector3d x = o.T_WO.linear().col(0);
  f.yaw = std::atan2(x.y(), x.x());
  f.half = o.dims.head<2>() / 2;
  f.round = o.parts.front().shape == Shape::kCylinder;
  f.owner = o.id;
  return f;
}

class Builder {
 public:
  explicit Builder(std::uint64_t seed, SceneKind kind) : rng_(seed) {
    scene_.seed = seed;
    scene_.kind = kind;
  }

  Rng& rng() { return rng_; }
  Scene& scene() { return scene_; }

  void build_room() {
    SceneObject floor;
    floor.kind = ObjectKind::kFloor;
    floor.structure = StructureClass::kFloor;
    floor.parts.push_back({Shape::kHalfSpace, Isometry3d::Identity(), Vector3d::Zero(), 0});
    floor.material.pattern = 3;
    floor.material.base =
        hsv(rng_.uniform(0.05, 0.12), rng_.uniform(0.2, 0.5), rng_.uniform(0.35, 0.7));
    floor.material.accent = hsv(rng_.uniform(0, 1), 0.1, rng_.uniform(0.2, 0.5));
    floor.material.texture_seed = static_cast<std::uint32_t>(rng_.bits());
    add(floor);

    table_w_ = rng_.uniform(0.8, 1.4);
    table_d_ = rng_.uniform(0.6, 0.9);
    table_h_ = rng_.uniform(0.62, 0.78);
    wall_gap_ = rng_.chance(0.4) ? rng_.uniform(0.0, 0.004) : rng_.uniform(0.05, 0.5);

    auto wall = [&](const Vector3d& point, const Vector3d& normal_into_room) {
      SceneObject w;
      w.kind = ObjectKind::kWall;
      w.structure = StructureClass::kWall;
      Isometry3d T = Isometry3d::Identity();
      const Vector3d z = normal_into_room.normalized();
      const Vector3d x = Vector3d::UnitZ().cross(z).normalized();
      T.linear().col(0) = x;
      T.linear().col(1) = z.cross(x);
      T.linear().col(2) = z;
      T.translation() = point;
      w.T_WO = T;
      w.parts.push_back({Shape::kHalfSpace, Isometry3d::Identity(), Vector3d::Zero(), 0});
      w.material.pattern = 0;
      w.material.base = hsv(rng_.uniform(0, 1), rng_.uniform(0.0, 0.25), rng_.uniform(0.6, 0.95));
      w.material.texture_seed = static_cast<std::uint32_t>(rng_.bits());
      return add(w);
    };
    back_wall_ = wall(Vector3d(0, table_d_ / 2 + wall_gap_, 0), -Vector3d::UnitY());
    if (rng_.chance(0.5)) {
      const double side = rng_.chance(0.5) ? 1.0 : -1.0;
      wall(Vector3d(side * (table_w_ / 2 + rng_.uniform(0.1, 0.8)), 0, 0),
           -side * Vector3d::UnitX());
    }

    SceneObject t;
    t.kind = ObjectKind::kTable;
    t.structure = StructureClass::kFurniture;
    t.dims = Vector3d(table_w_, table_d_, table_h_);
    const double top = rng_.uniform(0.025, 0.045);
    t.parts.push_back(
        {Shape::kBox, translation(0, 0, table_h_ - top / 2), Vector3d(table_w_, table_d_, top), 0});
    const double leg = rng_.uniform(0.04, 0.07);
    for (int i = 0; i < 4; ++i) {
      const double x = ((i & 1) ? 1 : -1) * (table_w_ / 2 - leg / 2 - 0.03);
      const double y = ((i & 2) ? 1 : -1) * (table_d_ / 2 - leg / 2 - 0.03);
      t.parts.push_back({Shape::kBox, translation(x, y, (table_h_ - top) / 2),
                         Vector3d(leg, leg, table_h_ - top), 0});
    }
    t.material.pattern = 2;
    t.material.base = hsv(rng_.uniform(0.05, 0.11), rng_.uniform(0.3, 0.7), rng_.uniform(0.3, 0.8));
    t.material.accent = t.material.base;
    t.material.texture_seed = static_cast<std::uint32_t>(rng_.bits());
    table_ = add(t);
    link(table_, 1, SupportType::kBelow);
    table_face_.z = table_h_;
    table_face_.half = Vector2d(table_w_ / 2, table_d_ / 2);
    table_face_.owner = table_;
  }

  int add(SceneObject o) {
    o.id = static_cast<int>(scene_.objects.size()) + 1;
    scene_.objects.push_back(std::move(o));
    return scene_.objects.back().id;
  }
  void link(int supported, int supporter, SupportType t) {
    scene_.links.push_back({supported, supporter, t});
  }

  // Whether `o` may be placed: no overlap with any object (the container `inside` excepted).
  [[nodiscard]] bool free_at(const SceneObject& o, int inside = 0, int ignore = 0) const {
    const auto mine = obbs_of(o);
    for (const auto& other : scene_.objects) {
      if (other.id == inside || other.id == ignore || other.id == o.id) continue;
      if (other.kind == ObjectKind::kHand) continue;
      for (const auto& p : other.parts) {
        if (p.shape != Shape::kHalfSpace) continue;
        const Isometry3d inv = (other.T_WO * p.T_OP).inverse();
        for (const auto& b : mine) {
          for (const auto& c : corners(b)) {
            if ((inv * c).z() < -kTouchTolerance) return false;
          }
        }
      }
      for (const auto& a : mine) {
        for (const auto& b : obbs_of(other)) {
          if (obb_overlap(a, b, kTouchTolerance)) return false;
        }
      }
    }
    return true;
  }

  // A random graspable of `kind` with dimensions drawn from its range.
  SceneObject random_object(ObjectKind kind) {
    Material m = package_material(rng_);
    switch (kind) {
      case ObjectKind::kBox: {
        // Aspect ratios from cubes to tall and flat packages.
        const double a = rng_.uniform(0.05, 0.24), b = rng_.uniform(0.05, 0.18);
        const double c = rng_.chance(0.3) ? rng_.uniform(0.15, 0.26) : rng_.uniform(0.04, 0.14);
        return solid(kind, Shape::kBox, Vector3d(a, b, c), 0, m);
      }
      case ObjectKind::kBook:
        return solid(kind, Shape::kBox,
                     Vector3d(rng_.uniform(0.14, 0.25), rng_.uniform(0.10, 0.18),
                              rng_.uniform(0.012, 0.045)),
                     0, m);
      case ObjectKind::kCan: {
        const double r = rng_.uniform(0.028, 0.045);
        m.pattern = 4;
        m.shiny = rng_.chance(0.5);
        return solid(kind, Shape::kCylinder, Vector3d(2 * r, 2 * r, rng_.uniform(0.07, 0.16)), 0,
                     m);
      }
      case ObjectKind::kBowl: {
        const double r = rng_.uniform(0.065, 0.1);
        m.pattern = rng_.chance(0.5) ? 0 : 1;
        return solid(kind, Shape::kOpenCylinder, Vector3d(2 * r, 2 * r, rng_.uniform(0.05, 0.085)),
                     rng_.uniform(0.004, 0.007), m);
      }
      case ObjectKind::kTray:
        return solid(
            kind, Shape::kOpenBox,
            Vector3d(rng_.uniform(0.17, 0.3), rng_.uniform(0.13, 0.22), rng_.uniform(0.04, 0.08)),
            rng_.uniform(0.005, 0.008), m);
      case ObjectKind::kPlate: {
        const double r = rng_.uniform(0.085, 0.12);
        m.pattern = 0;
        m.shiny = rng_.chance(0.3);
        return solid(kind, Shape::kCylinder, Vector3d(2 * r, 2 * r, rng_.uniform(0.012, 0.02)), 0,
                     m);
      }
      default:
        break;
    }
    return solid(ObjectKind::kBox, Shape::kBox, Vector3d(0.1, 0.1, 0.1), 0, m);
  }

  // Places `o` upright at a random position and yaw on `face` (tries times); returns its id or 0.
  int place_on(SceneObject o, const Face& face, int tries = 30, double margin = 0.005) {
    for (int i = 0; i < tries; ++i) {
      const Vector2d xy = face.sample(rng_);
      o.T_WO = yaw_pose(xy.x(), xy.y(), face.z, rng_.uniform(-kPi, kPi));
      if (!face.holds(o, margin) || !free_at(o)) continue;
      const int id = add(o);
      link(id, face.owner, SupportType::kBelow);
      return id;
    }
    return 0;
  }

  // Group: a stack of `levels` objects, each resting on the one below.
  void stack(int levels) {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    SceneObject base = random_object(rng_.chance(0.8) ? ObjectKind::kBox : ObjectKind::kBook);
    base.dims.x() = std::max(base.dims.x(), 0.12);
    base.dims.y() = std::max(base.dims.y(), 0.10);
    base.dims.z() = std::min(base.dims.z(), 0.14);
    base = solid(base.kind, Shape::kBox, base.dims, 0, base.material);
    int below = place_on(base, table_face_);
    for (int level = 1; level < levels && below != 0; ++level) {
      const auto face = top_face(scene_.object(below));
      if (!face) break;
      static constexpr std::array<ObjectKind, 6> kOnTop = {ObjectKind::kBox,   ObjectKind::kBook,
                                                           ObjectKind::kCan,   ObjectKind::kBox,
                                                           ObjectKind::kPlate, ObjectKind::kBowl};
      int placed = 0;
      for (int attempt = 0; attempt < 8 && placed == 0; ++attempt) {
        SceneObject o = random_object(kOnTop[static_cast<std::size_t>(rng_.index(6))]);
        // Smaller than its supporter, so the centre of mass is well inside the support face.
        const double shrink = rng_.uniform(0.45, 0.9);
        const double lim = std::min(face->half.x(), face->half.y()) * 2 * shrink;
        if (o.parts.front().shape == Shape::kBox) {
          o.dims.x() = std::min(o.dims.x(), face->half.x() * 2 * shrink);
          o.dims.y() = std::min(o.dims.y(), face->half.y() * 2 * shrink);
        } else {
          o.dims.x() = o.dims.y() = std::min(o.dims.x(), lim);
        }
        o.dims.z() = std::min(o.dims.z(), 0.14);
        o = solid(o.kind, o.parts.front().shape, o.dims, o.parts.front().wall, o.material);
        placed = place_on(o, *face, 20);
      }
      below = placed;
    }
    if (scene_.objects.size() - n0 < 2) rollback(n0, l0);
  }

  // Group: a flat object bridging two equally high boxes (support from two objects at once).
  void bridge() {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    const double h = rng_.uniform(0.04, 0.14);
    const double gap = rng_.uniform(0.03, 0.09);
    const Material m = package_material(rng_);
    const SceneObject a =
        solid(ObjectKind::kBox, Shape::kBox,
              Vector3d(rng_.uniform(0.05, 0.1), rng_.uniform(0.07, 0.14), h), 0, m);
    const SceneObject b = solid(ObjectKind::kBox, Shape::kBox,
                                Vector3d(rng_.uniform(0.05, 0.1), rng_.uniform(0.07, 0.14), h), 0,
                                package_material(rng_));
    SceneObject top = random_object(ObjectKind::kBook);
    for (int i = 0; i < 30; ++i) {
      const Vector2d c = table_face_.sample(rng_);
      const double yaw = rng_.uniform(-kPi, kPi);
      const Vector2d ax(std::cos(yaw), std::sin(yaw));
      SceneObject A = a, B = b;
      const double da = gap / 2 + a.dims.x() / 2, db = gap / 2 + b.dims.x() / 2;
      A.T_WO = yaw_pose(c.x() - ax.x() * da, c.y() - ax.y() * da, table_h_, yaw);
      B.T_WO = yaw_pose(c.x() + ax.x() * db, c.y() + ax.y() * db, table_h_, yaw);
      // The top spans the gap and reaches at least 60 % onto each box: the centre of mass is over
      // the convex hull of the two contact faces.
      SceneObject T = top;
      T.dims.x() = gap + 0.6 * (a.dims.x() + b.dims.x()) +
                   rng_.uniform(0.0, 0.4) * (a.dims.x() + b.dims.x());
      T = solid(T.kind, Shape::kBox, T.dims, 0, T.material);
      const double off = (db - da) / 2 * rng_.uniform(0.0, 0.5);
      T.T_WO = yaw_pose(c.x() + ax.x() * off, c.y() + ax.y() * off, table_h_ + h, yaw);
      if (!table_face_.holds(A, 0.005) || !table_face_.holds(B, 0.005) ||
          !table_face_.holds(T, 0.005)) {
        continue;
      }
      if (!free_at(A)) continue;
      const int ia = add(A);
      link(ia, table_, SupportType::kBelow);
      if (!free_at(B)) {
        rollback(n0, l0);
        continue;
      }
      const int ib = add(B);
      link(ib, table_, SupportType::kBelow);
      if (!free_at(T)) {
        rollback(n0, l0);
        continue;
      }
      const int it = add(T);
      link(it, ia, SupportType::kBelow);
      link(it, ib, SupportType::kBelow);
      return;
    }
  }

  // A book leaning on the vertical face of `leaned_on` (an upright box, or a wall), standing on
  // `face`. `face_point` is the foot of the contact face (world), `inward` its horizontal normal
  // pointing into the supporter, `height` the face's height above `face.z`, `width` its extent.
  int lean(const Face& face, int leaned_on, const Vector3d& face_point, const Vector3d& inward,
           double height, double width) {
    SceneObject book = random_object(ObjectKind::kBook);
    // Book standing on its long edge: local x thickness, y width along the face, z height.
    double t = book.dims.z(), w = std::min(book.dims.y(), width - 0.01);
    double hb = book.dims.x();
    if (w < 0.05) return 0;
    const double theta = rng_.uniform(0.0, 1.0);
    for (int i = 0; i < 12; ++i) {
      hb = std::min(hb, 0.92 * height);
      if (hb < 0.06) return 0;
      const double min_theta = std::atan2(t, hb) + 0.09;  // centre of mass beyond the pivot edge
      const double th = min_theta + theta * 0.25;
      if (hb * std::cos(th) < height - 0.004) {
        book = solid(ObjectKind::kBook, Shape::kBox, Vector3d(t, w, hb), 0, book.material);
        const double ox = -(t / 2 * std::cos(th) + hb * std::sin(th));
        const double oz = face.z + t / 2 * std::sin(th);
        const double slide = rng_.uniform(-0.5, 0.5) * (width - w - 0.01);
        Isometry3d F = Isometry3d::Identity();
        const Vector3d x = inward.normalized();
        F.linear().col(0) = x;
        F.linear().col(1) = Vector3d::UnitZ().cross(x);
        F.linear().col(2) = Vector3d::UnitZ();
        F.translation() = Vector3d(face_point.x(), face_point.y(), face.z);
        Isometry3d L = translation(ox, slide, oz - face.z);
        L.linear() = Eigen::AngleAxisd(th, Vector3d::UnitY()).toRotationMatrix();
        book.T_WO = F * L;
        if (face.holds(book, 0.003, true) && free_at(book)) {
          const int id = add(book);
          link(id, face.owner, SupportType::kBelow);
          link(id, leaned_on, SupportType::kSide);
          return id;
        }
      }
      hb *= 0.85;
    }
    return 0;
  }

  // Group: a tall box with a book leaning on one of its side faces.
  void lean_on_box() {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    SceneObject b = random_object(ObjectKind::kBox);
    b.dims.z() = rng_.uniform(0.12, 0.26);
    b.dims.y() = std::max(b.dims.y(), 0.1);
    b = solid(ObjectKind::kBox, Shape::kBox, b.dims, 0, b.material);
    const int id = place_on(b, table_face_);
    if (id == 0) return;
    if (lean_on_side(id, table_face_) == 0) rollback(n0, l0);
  }

  // A book leaning on a random side face of the upright box `id`, standing on `face`.
  int lean_on_side(int id, const Face& face) {
    const SceneObject& box = scene_.object(id);
    const int side = rng_.index(4);
    const Vector3d ax = box.T_WO.linear().col(side % 2 == 0 ? 0 : 1) * (side < 2 ? 1.0 : -1.0);
    const double half_n = box.dims[side % 2] / 2, width = box.dims[1 - side % 2];
    const Vector3d foot = box.T_WO.translation() + ax * half_n;
    const double height = box.T_WO.translation().z() + box.dims.z() - face.z;
    return lean(face, id, foot, -ax, height, width);
  }

  // Group: a book on the table leaning on the back wall (only when the table touches the wall).
  void lean_on_wall() {
    if (wall_gap_ > 0.005) return;
    Face strip = table_face_;
    const Vector3d foot(rng_.uniform(-table_w_ / 2 + 0.15, table_w_ / 2 - 0.15),
                        table_d_ / 2 + wall_gap_, 0);
    lean(strip, back_wall_, foot, Vector3d::UnitY(), 0.6, 0.3);
  }

  // Group: support on several levels: a book stands on a base box and leans on a box on that base.
  void multilevel() {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    SceneObject base =
        solid(ObjectKind::kBox, Shape::kBox,
              Vector3d(rng_.uniform(0.2, 0.32), rng_.uniform(0.14, 0.22), rng_.uniform(0.04, 0.1)),
              0, package_material(rng_));
    const int ib = place_on(base, table_face_);
    if (ib == 0) return;
    const Face f = *top_face(scene_.object(ib));
    // The upper box at the +x end of the base, the book leaning on its -x face.
    SceneObject up =
        solid(ObjectKind::kBox, Shape::kBox,
              Vector3d(rng_.uniform(0.05, 0.09), f.half.y() * 2 * rng_.uniform(0.6, 0.9),
                       rng_.uniform(0.1, 0.18)),
              0, package_material(rng_));
    const Vector3d ax(std::cos(f.yaw), std::sin(f.yaw), 0);
    const double off = f.half.x() - up.dims.x() / 2 - 0.005;
    up.T_WO = yaw_pose(f.centre.x() + ax.x() * off, f.centre.y() + ax.y() * off, f.z, f.yaw);
    if (!f.holds(up, 0.002) || !free_at(up)) {
      rollback(n0, l0);
      return;
    }
    const int iu = add(up);
    link(iu, ib, SupportType::kBelow);
    const SceneObject& u = scene_.object(iu);
    const Vector3d foot = u.T_WO.translation() - ax * (u.dims.x() / 2);
    if (lean(f, iu, foot, ax, u.dims.z(), u.dims.y()) == 0) rollback(n0, l0);
  }

  // Group: an open container (tray or bowl) with one to three objects inside.
  void container() {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    const SceneObject c = random_object(rng_.chance(0.5) ? ObjectKind::kTray : ObjectKind::kBowl);
    const int ic = place_on(c, table_face_);
    if (ic == 0) return;
    const SceneObject& C = scene_.object(ic);
    const double wall = C.parts.front().wall;
    Face inner;
    inner.z = C.T_WO.translation().z() + wall;
    inner.centre = C.T_WO.translation().head<2>();
    const Vector3d x = C.T_WO.linear().col(0);
    inner.yaw = std::atan2(x.y(), x.x());
    inner.half = C.dims.head<2>() / 2 - Vector2d(wall, wall);
    inner.round = C.kind == ObjectKind::kBowl;
    inner.owner = ic;
    // By value: add() below grows scene_.objects, which leaves C dangling (AddressSanitizer:
    // heap-use-after-free on the second object put in a container).
    const double container_height = C.dims.z();
    const int n = 1 + rng_.index(3);
    int placed = 0;
    for (int k = 0; k < n; ++k) {
      for (int attempt = 0; attempt < 6; ++attempt) {
        SceneObject o = random_object(rng_.chance(0.5) ? ObjectKind::kCan : ObjectKind::kBox);
        const double lim = std::min(inner.half.x(), inner.half.y()) * rng_.uniform(0.5, 1.2);
        o.dims.x() = std::min(o.dims.x(), lim);
        o.dims.y() =
            o.parts.front().shape == Shape::kCylinder ? o.dims.x() : std::min(o.dims.y(), lim);
        o.dims.z() = std::min(o.dims.z(), container_height * rng_.uniform(0.6, 2.0));
        o = solid(o.kind, o.parts.front().shape, o.dims, 0, o.material);
        bool ok = false;
        for (int i = 0; i < 20 && !ok; ++i) {
          const Vector2d xy = inner.sample(rng_);
          o.T_WO = yaw_pose(xy.x(), xy.y(), inner.z, rng_.uniform(-kPi, kPi));
          ok = inner.holds(o, 0.003) && free_at(o, ic);
        }
        if (ok) {
          const int id = add(o);
          link(id, ic, SupportType::kContain);
          ++placed;
          break;
        }
      }
    }
    if (placed == 0) rollback(n0, l0);
  }

  // Group: two upright objects that touch (or nearly) side by side without supporting each other.
  void touching_pair() {
    const std::size_t n0 = scene_.objects.size(), l0 = scene_.links.size();
    SceneObject a = random_object(ObjectKind::kBox);
    const int ia = place_on(a, table_face_);
    if (ia == 0) return;
    const SceneObject& A = scene_.object(ia);
    SceneObject b = random_object(rng_.chance(0.6) ? ObjectKind::kBox : ObjectKind::kCan);
    const Vector3d ax = A.T_WO.linear().col(0) * (rng_.chance(0.5) ? 1.0 : -1.0);
    const double gap = rng_.chance(0.6) ? 0.0 : rng_.uniform(0.002, 0.03);
    const double d = A.dims.x() / 2 + b.dims.x() / 2 + gap;
    const double slide = rng_.uniform(-0.4, 0.4) * A.dims.y();
    const Vector3d ay = A.T_WO.linear().col(1);
    const Vector3d p = A.T_WO.translation() + ax * d + ay * slide;
    b.T_WO = A.T_WO;
    b.T_WO.translation() = Vector3d(p.x(), p.y(), table_h_);
    if (table_face_.holds(b, 0.005) && free_at(b)) {
      const int ib = add(b);
      link(ib, table_, SupportType::kBelow);
    } else {
      rollback(n0, l0);
    }
  }

  void free_object() {
    static constexpr std::array<ObjectKind, 6> kKinds = {ObjectKind::kBox, ObjectKind::kBook,
                                                         ObjectKind::kCan, ObjectKind::kPlate,
                                                         ObjectKind::kBox, ObjectKind::kCan};
    place_on(random_object(kKinds[static_cast<std::size_t>(rng_.index(6))]), table_face_);
  }

  void rollback(std::size_t n_objects, std::size_t n_links) {
    scene_.objects.resize(n_objects);
    scene_.links.resize(n_links);
  }

  void place_camera() {
    const double dist = rng_.uniform(0.7, 1.25);
    const double up = rng_.uniform(0.45, 0.8);
    const double az = rng_.uniform(-0.35, 0.35);
    const Vector3d look(rng_.uniform(-0.08, 0.08), rng_.uniform(-0.05, 0.1), table_h_);
    const Vector3d pos = look + Vector3d(dist * std::sin(az), -dist * std::cos(az), up);
    const Vector3d z = (look - pos).normalized();
    const Vector3d x = z.cross(Vector3d::UnitZ()).normalized();
    const Vector3d y = z.cross(x);
    Matrix3d R;
    R.col(0) = x;
    R.col(1) = y;
    R.col(2) = z;
    const Matrix3d roll =
        Eigen::AngleAxisd(rng_.uniform(-0.05, 0.05), Vector3d::UnitZ()).toRotationMatrix();
    scene_.T_WD = Isometry3d::Identity();
    scene_.T_WD.linear() = R * roll;
    scene_.T_WD.translation() = pos;
  }

  [[nodiscard]] const Face& table_face() const { return table_face_; }
  [[nodiscard]] int table() const { return table_; }
  [[nodiscard]] double table_height() const { return table_h_; }

 private:
  Rng rng_;
  Scene scene_;
  double table_w_ = 1, table_d_ = 0.7, table_h_ = 0.7, wall_gap_ = 0.1;
  int table_ = 0, back_wall_ = 0;
  Face table_face_;
};

void populate(Builder& b, SceneKind kind) {
  Rng& r = b.rng();
  auto repeat = [&](int n, auto&& f) {
    for (int i = 0; i < n; ++i) f();
  };
  switch (kind) {
    case SceneKind::kStack:
      repeat(1 + r.index(2), [&] { b.stack(2 + r.index(3)); });
      repeat(r.index(2) + 1, [&] { b.bridge(); });
      repeat(r.index(3), [&] { b.free_object(); });
      break;
    case SceneKind::kSide:
      repeat(1 + r.index(2), [&] { b.lean_on_box(); });
      b.multilevel();
      b.lean_on_wall();
      repeat(r.index(2), [&] { b.touching_pair(); });
      repeat(r.index(2), [&] { b.free_object(); });
      break;
    case SceneKind::kContain:
      repeat(1 + r.index(2), [&] { b.container(); });
      repeat(r.index(2), [&] { b.stack(2); });
      repeat(1 + r.index(2), [&] { b.free_object(); });
      break;
    case SceneKind::kMixed:
    case SceneKind::kSequence:
      b.stack(2 + r.index(3));
      if (r.chance(0.6)) b.bridge();
      if (r.chance(0.6)) b.lean_on_box();
      if (r.chance(0.5)) b.multilevel();
      if (r.chance(0.6)) b.container();
      if (r.chance(0.7)) b.touching_pair();
      b.lean_on_wall();
      repeat(r.index(3), [&] { b.free_object(); });
      break;
  }
}

}  // namespace

Scene generate_scene(std::uint64_t seed, SceneKind kind) {
  Builder b(mix64(seed) ^ (static_cast<std::uint64_t>(kind) << 56), kind);
  b.build_room();
  populate(b, kind);
  b.place_camera();
  Scene s = std::move(b.scene());
  s.seed = seed;
  return s;
}

const char* to_string(SequenceEvent::Type t) {
  switch (t) {
    case SequenceEvent::Type::kRemove:
      return "remove";
    case SequenceEvent::Type::kAdd:
      return "add";
    case SequenceEvent::Type::kMove:
      return "move";
    case SequenceEvent::Type::kHandEnter:
      return "hand_enter";
    case SequenceEvent::Type::kHandLeave:
      return "hand_leave";
  }
  return "?";
}

Split split_of_seed(std::uint64_t seed) noexcept {
  const auto r = seed % 10;
  return r < 8 ? Split::kTrain : (r == 8 ? Split::kValidation : Split::kTest);
}

const char* to_string(Split s) {
  switch (s) {
    case Split::kTrain:
      return "train";
    case Split::kValidation:
      return "validation";
    case Split::kTest:
      return "test";
  }
  return "?";
}

namespace {

// Graspables resting only on the table from below, with nothing on or against them.
std::vector<int> table_leaves(const Scene& s, int table) {
  std::vector<int> out;
  for (const auto& o : s.objects) {
    if (o.structure != StructureClass::kGraspable || !o.present) continue;
    bool on_table_only = true, bears = false;
    for (const auto& l : s.links) {
      if (l.supported == o.id && !(l.supporter == table && l.type == SupportType::kBelow)) {
        on_table_only = false;
      }
      if (l.supporter == o.id) bears = true;
    }
    if (on_table_only && !bears) out.push_back(o.id);
  }
  return out;
}

}  // namespace

SceneSequence generate_sequence(std::uint64_t seed, SceneKind kind, int frames) {
  SceneSequence seq;
  seq.frames = std::max(frames, 1);
  if (kind != SceneKind::kSequence) {
    seq.scene = generate_scene(seed, kind);
    return seq;
  }
  Builder b(mix64(seed) ^ (static_cast<std::uint64_t>(kind) << 56), kind);
  b.build_room();
  populate(b, kind);
  Rng& r = b.rng();
  const int n = seq.frames;
  // Removal first (a leaf on the table), so it does not depend on what is added later.
  std::vector<int> leaves = table_leaves(b.scene(), b.table());
  if (!leaves.empty()) {
    const int id = leaves[static_cast<std::size_t>(r.index(static_cast<int>(leaves.size())))];
    seq.events.push_back({n / 4, SequenceEvent::Type::kRemove, id, Isometry3d::Identity()});
    leaves.erase(std::find(leaves.begin(), leaves.end(), id));
  }
  // An object that appears (placed now, absent before its frame).
  const int added = b.place_on(b.random_object(r.chance(0.5) ? ObjectKind::kBox : ObjectKind::kCan),
                               b.table_face());
  if (added != 0) {
    b.scene().object(added).present = false;
    seq.events.push_back({n / 2, SequenceEvent::Type::kAdd, added, Isometry3d::Identity()});
  }
  // A move: a leaf slides to a free place on the table.
  if (!leaves.empty()) {
    const int id = leaves[static_cast<std::size_t>(r.index(static_cast<int>(leaves.size())))];
    SceneObject moved = b.scene().object(id);
    for (int i = 0; i < 40; ++i) {
      const Vector2d xy = b.table_face().sample(r);
      moved.T_WO = yaw_pose(xy.x(), xy.y(), b.table_height(), r.uniform(-kPi, kPi));
      if (b.table_face().holds(moved, 0.005) && b.free_at(moved, 0, id)) {
        seq.events.push_back({(3 * n) / 4, SequenceEvent::Type::kMove, id, moved.T_WO});
        break;
      }
    }
  }
  // A hand and forearm passing above the objects, from the right of the table towards its middle.
  double top = b.table_height();
  for (const auto& o : b.scene().objects) {
    if (o.structure == StructureClass::kGraspable) {
      for (const auto& bx : obbs_of(o)) {
        for (const auto& c : corners(bx)) top = std::max(top, c.z());
      }
    }
  }
  SceneObject hand;
  hand.kind = ObjectKind::kHand;
  hand.structure = StructureClass::kOther;
  hand.present = false;
  hand.material.pattern = 5;
  hand.material.base = hsv(r.uniform(0.03, 0.09), r.uniform(0.3, 0.6), r.uniform(0.45, 0.9));
  hand.material.texture_seed = static_cast<std::uint32_t>(r.bits());
  hand.dims = Vector3d(0.5, 0.1, 0.05);
  // Object frame: x along the forearm, from the fingertips (x = 0) back to the elbow (x = 0.5).
  hand.parts.push_back({Shape::kBox, translation(0.09, 0, 0), Vector3d(0.18, 0.09, 0.03), 0});
  Primitive arm{Shape::kCylinder, translation(0.34, 0, 0.01), Vector3d(0.08, 0.08, 0.32), 0};
  arm.T_OP.linear() = Eigen::AngleAxisd(kPi / 2, Vector3d::UnitY()).toRotationMatrix();
  hand.parts.push_back(arm);
  hand.T_WO = yaw_pose(0, 0, top + 0.12, r.uniform(-0.6, 0.2));
  seq.hand_id = b.add(hand);
  seq.hand_from = Vector3d(0.75, -0.1, top + 0.12);
  seq.hand_to = Vector3d(r.uniform(-0.1, 0.15), r.uniform(-0.1, 0.1), top + 0.12);
  const int enter = n / 3, leave = std::min(n - 1, n / 3 + std::max(2, n / 4));
  seq.events.push_back(
      {enter, SequenceEvent::Type::kHandEnter, seq.hand_id, Isometry3d::Identity()});
  seq.events.push_back(
      {leave, SequenceEvent::Type::kHandLeave, seq.hand_id, Isometry3d::Identity()});
  std::stable_sort(
      seq.events.begin(), seq.events.end(),
      [](const SequenceEvent& a, const SequenceEvent& c) { return a.frame < c.frame; });
  b.place_camera();
  seq.jitter_rotation = 0.0015;
  seq.jitter_translation = 0.001;
  seq.scene = std::move(b.scene());
  seq.scene.seed = seed;
  return seq;
}

Scene SceneSequence::at(int i) const {
  Scene s = scene;
  int enter = -1, leave = -1;
  for (const auto& e : events) {
    if (e.type == SequenceEvent::Type::kHandEnter) enter = e.frame;
    if (e.type == SequenceEvent::Type::kHandLeave) leave = e.frame;
    if (e.frame > i) continue;
    SceneObject& o = s.object(e.object);
    switch (e.type) {
      case SequenceEvent::Type::kRemove:
        o.present = false;
        break;
      case SequenceEvent::Type::kAdd:
        o.present = true;
        break;
      case SequenceEvent::Type::kMove:
        o.T_WO = e.T_WO;
        break;
      case SequenceEvent::Type::kHandEnter:
        o.present = true;
        break;
      case SequenceEvent::Type::kHandLeave:
        o.present = false;
        break;
    }
  }
  if (hand_id != 0 && s.object(hand_id).present && leave > enter) {
    SceneObject& h = s.object(hand_id);
    const double a = static_cast<double>(i - enter) / static_cast<double>(leave - enter);
    // Reach in, then withdraw: the hand is deepest half-way.
    const double u = a < 0.5 ? 2 * a : 2 * (1 - a);
    const Vector3d p = hand_from + (hand_to - hand_from) * u;
    const Vector3d dir = (hand_from - hand_to).normalized();
    h.T_WO = yaw_pose(p.x(), p.y(), p.z(), std::atan2(dir.y(), dir.x()));
  }
  if (jitter_rotation > 0 || jitter_translation > 0) {
    Rng r(mix64(scene.seed ^ (0xC0FFEEull + static_cast<std::uint64_t>(i) * 0x9E37ull)));
    const Vector3d w(r.normal(), r.normal(), r.normal());
    const Vector3d t(r.normal(), r.normal(), r.normal());
    Isometry3d J = Isometry3d::Identity();
    J.linear() = Eigen::AngleAxisd(w.norm() * jitter_rotation, w.normalized()).toRotationMatrix();
    J.translation() = t * jitter_translation;
    s.T_WD = scene.T_WD * J;
  }
  return s;
}

}  // namespace unstack::synth
