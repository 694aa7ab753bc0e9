#include "unstack/synth/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace unstack::synth {

std::vector<SupportLink> Scene::active_links() const {
  std::vector<SupportLink> out;
  for (const auto& l : links) {
    if (object(l.supported).present && object(l.supporter).present) out.push_back(l);
  }
  return out;
}

const char* to_string(Shape s) {
  switch (s) {
    case Shape::kBox:
      return "box";
    case Shape::kCylinder:
      return "cylinder";
    case Shape::kOpenBox:
      return "open_box";
    case Shape::kOpenCylinder:
      return "open_cylinder";
    case Shape::kHalfSpace:
      return "half_space";
  }
  return "?";
}

const char* to_string(StructureClass s) {
  switch (s) {
    case StructureClass::kFloor:
      return "floor";
    case StructureClass::kWall:
      return "wall";
    case StructureClass::kFurniture:
      return "furniture";
    case StructureClass::kGraspable:
      return "graspable";
    case StructureClass::kOther:
      return "other";
  }
  return "?";
}

const char* to_string(ObjectKind k) {
  switch (k) {
    case ObjectKind::kFloor:
      return "floor";
    case ObjectKind::kWall:
      return "wall";
    case ObjectKind::kTable:
      return "table";
    case ObjectKind::kBox:
      return "box";
    case ObjectKind::kBook:
      return "book";
    case ObjectKind::kCan:
      return "can";
    case ObjectKind::kBowl:
      return "bowl";
    case ObjectKind::kTray:
      return "tray";
    case ObjectKind::kPlate:
      return "plate";
    case ObjectKind::kHand:
      return "hand";
  }
  return "?";
}

int support_code(SupportType t) noexcept {
  switch (t) {
    case SupportType::kNone:
      return 0;
    case SupportType::kBelow:
      return 1;
    case SupportType::kSide:
      return 2;
    case SupportType::kContain:
      return 3;
  }
  return 0;
}

const char* to_string(SceneKind k) {
  switch (k) {
    case SceneKind::kStack:
      return "stack";
    case SceneKind::kSide:
      return "side";
    case SceneKind::kContain:
      return "contain";
    case SceneKind::kMixed:
      return "mixed";
    case SceneKind::kSequence:
      return "sequence";
  }
  return "?";
}

std::optional<SceneKind> parse_scene_kind(const std::string& name) {
  for (auto k : {SceneKind::kStack, SceneKind::kSide, SceneKind::kContain, SceneKind::kMixed,
                 SceneKind::kSequence}) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

namespace {

double sd_box(const Eigen::Vector3d& p, const Eigen::Vector3d& half) {
  const Eigen::Vector3d q = p.cwiseAbs() - half;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double sd_cylinder(const Eigen::Vector3d& p, double r, double half_h) {
  const double dx = std::hypot(p.x(), p.y()) - r;
  const double dz = std::abs(p.z()) - half_h;
  return std::min(std::max(dx, dz), 0.0) + std::hypot(std::max(dx, 0.0), std::max(dz, 0.0));
}

// The cavity of an open shape reaches from the inner floor to far above the rim.
constexpr double kCavityOvershoot = 1.0;

}  // namespace

double signed_distance(const SceneObject& object, const Primitive& part,
                       const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p = (object.T_WO * part.T_OP).inverse() * p_W;
  const Eigen::Vector3d half = part.size / 2;
  switch (part.shape) {
    case Shape::kBox:
      return sd_box(p, half);
    case Shape::kCylinder:
      return sd_cylinder(p, half.x(), half.z());
    case Shape::kOpenBox: {
      const double outer = sd_box(p, half);
      const double z0 = -half.z() + part.wall, z1 = half.z() + kCavityOvershoot;
      const Eigen::Vector3d c(0, 0, (z0 + z1) / 2);
      const Eigen::Vector3d ch(half.x() - part.wall, half.y() - part.wall, (z1 - z0) / 2);
      return std::max(outer, -sd_box(p - c, ch));
    }
    case Shape::kOpenCylinder: {
      const double outer = sd_cylinder(p, half.x(), half.z());
      const double z0 = -half.z() + part.wall, z1 = half.z() + kCavityOvershoot;
      const Eigen::Vector3d c(0, 0, (z0 + z1) / 2);
      return std::max(outer, -sd_cylinder(p - c, half.x() - part.wall, (z1 - z0) / 2));
    }
    case Shape::kHalfSpace:
      return p.z();
  }
  return std::numeric_limits<double>::infinity();
}

double signed_distance(const SceneObject& object, const Eigen::Vector3d& p_W) {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& part : object.parts) d = std::min(d, signed_distance(object, part, p_W));
  return d;
}

double Rng::uniform(double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(engine_() >> 11) * 0x1.0p-53);
}

int Rng::index(int n) {
  // Multiply-shift on the top 32 bits: bias below 2^-32 * n, irrelevant here, and portable.
  return static_cast<int>(((engine_() >> 32) * static_cast<std::uint64_t>(n)) >> 32);
}

double Rng::normal() {
  double u1 = uniform(0.0, 1.0);
  const double u2 = uniform(0.0, 1.0);
  if (u1 < 1e-300) u1 = 1e-300;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace unstack::synth
