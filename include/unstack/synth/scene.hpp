// The synthetic scene model: room parts, furniture and graspable objects built from analytic
// primitives, and the support relations recorded while the scene was constructed.
//
// Frames: the world frame W has z up (against gravity), the floor is the plane z = 0, metres. Each
// object has a pose T_WO (object to world); its parts carry T_OP (part to object). A primitive's
// own frame P is centred on its bounding box with z along its axis (boxes: z = height, cylinders:
// z = axis). The depth camera frame D is x right, y down, z forward (calibration.hpp).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "unstack/core/image.hpp"
#include "unstack/core/structure.hpp"
#include "unstack/support/relations.hpp"

namespace unstack::synth {

/// Analytic solid shapes. Open shapes are hollow with an open top: walls and floor `wall` thick.
enum class Shape : std::uint8_t {
  kBox,           ///< size = full extents (x, y, z)
  kCylinder,      ///< size = (2r, 2r, height), axis along z
  kOpenBox,       ///< a tray or basket: a box with its top face removed and a cavity inside
  kOpenCylinder,  ///< a bowl or cup: a cylinder with its top removed and a cavity inside
  kHalfSpace,     ///< solid below the plane z = 0 of its frame (floor, wall); size unused
};

struct Primitive {
  Shape shape = Shape::kBox;
  Eigen::Isometry3d T_OP = Eigen::Isometry3d::Identity();  ///< part frame to object frame
  Eigen::Vector3d size = Eigen::Vector3d::Zero();          ///< metres, see Shape
  double wall = 0.0;                                       ///< metres, open shapes only
};

/// The project-wide structure class (core/structure.hpp), re-exported here.
using StructureClass = unstack::StructureClass;

enum class ObjectKind : std::uint8_t {
  kFloor,
  kWall,
  kTable,
  kBox,
  kBook,
  kCan,
  kBowl,
  kTray,
  kPlate,
  kHand
};

/// How an object's surface looks to the RGB camera and to the IR projector.
struct Material {
  Rgb8 base{200, 200, 200};
  Rgb8 accent{40, 40, 40};
  Rgb8 ink{20, 20, 20};
  std::uint32_t texture_seed = 0;
  /// 0 plain (walls), 1 printed package (text blocks, stripes, logo), 2 wood, 3 floor tiles,
  /// 4 metal can (bands + label), 5 skin.
  int pattern = 0;
  double ir_reflectivity = 1.0;  ///< 0..1: low values (dark, absorbing surfaces) lose IR returns
  bool shiny = false;            ///< specular: returns drop out where the surface faces the sensor
};

struct SceneObject {
  int id = 0;  ///< 1.. = index + 1; also the instance label
  ObjectKind kind = ObjectKind::kBox;
  StructureClass structure = StructureClass::kGraspable;
  Eigen::Isometry3d T_WO = Eigen::Isometry3d::Identity();
  /// The object's outer extents in its own frame (metres); for planes zero.
  Eigen::Vector3d dims = Eigen::Vector3d::Zero();
  std::vector<Primitive> parts;
  Material material;
  /// False while the object is absent from a frame of a sequence (not rendered, no relations).
  bool present = true;
};

/// Support classes of an ordered pair (A, B): how B supports A. The one enum the whole project
/// uses (support/relations.hpp); the ground-truth JSON's numeric codes are support_code() below.
using support::SupportType;
using support::to_string;
/// The ground-truth JSON's code for a support class: 0 none, 1 below, 2 side, 3 contain.
[[nodiscard]] int support_code(SupportType t) noexcept;

/// "`supporter` supports `supported`": recorded by the construction, never inferred.
struct SupportLink {
  int supported = 0;  ///< object id
  int supporter = 0;  ///< object id
  SupportType type = SupportType::kBelow;
  friend bool operator==(const SupportLink&, const SupportLink&) = default;
};

enum class SceneKind : std::uint8_t { kStack, kSide, kContain, kMixed, kSequence };

struct Scene {
  std::uint64_t seed = 0;
  SceneKind kind = SceneKind::kMixed;
  std::vector<SceneObject> objects;  ///< objects[i].id == i + 1
  std::vector<SupportLink> links;
  Eigen::Isometry3d T_WD = Eigen::Isometry3d::Identity();  ///< depth camera pose in the world

  [[nodiscard]] const SceneObject& object(int id) const { return objects.at(id - 1); }
  [[nodiscard]] SceneObject& object(int id) { return objects.at(id - 1); }
  /// Links between present objects only.
  [[nodiscard]] std::vector<SupportLink> active_links() const;
};

const char* to_string(Shape s);
const char* to_string(StructureClass s);
const char* to_string(ObjectKind k);
const char* to_string(SceneKind k);
/// Parses "stack", "side", "contain", "mixed", "sequence"; nothing otherwise.
std::optional<SceneKind> parse_scene_kind(const std::string& name);

/// Signed distance (metres, negative inside) from a world point to one part of an object. Exact
/// for boxes, cylinders and half-spaces; for open shapes max(outer, -cavity), a bound that is exact
/// near the surface.
double signed_distance(const SceneObject& object, const Primitive& part,
                       const Eigen::Vector3d& p_W);
/// Signed distance to the whole object (minimum over its parts).
double signed_distance(const SceneObject& object, const Eigen::Vector3d& p_W);

/// Deterministic random numbers whose values do not depend on the standard library: std::mt19937_64
/// (specified bit for bit) with our own mapping to ranges, since std::uniform_*_distribution and
/// std::normal_distribution are implementation-defined.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  std::uint64_t bits() { return engine_(); }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi);
  /// Uniform integer in [0, n), n > 0.
  int index(int n);
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  /// Standard normal (Box-Muller).
  double normal();

 private:
  std::mt19937_64 engine_;
};

/// A 64-bit mix (splitmix64 finaliser): stateless per-pixel randomness for the renderer.
[[nodiscard]] inline std::uint64_t mix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
/// Uniform in [0, 1) from a hash value.
[[nodiscard]] inline double unit_from_hash(std::uint64_t h) noexcept {
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

}  // namespace unstack::synth
