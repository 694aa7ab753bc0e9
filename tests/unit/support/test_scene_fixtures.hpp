// Hand-built geometry for the scene, feature, geometric-model and fusion tests: a tiny ray caster
// over axis-aligned boxes and spheres seen by a pinhole camera above and in front of a table, so
// every quantity has a known value. World frame W: z up, the table top is z = 0, metres.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include "unstack/support/scene.hpp"

namespace unstack::support::testing {

struct Solid {
  enum class Type { kBox, kSphere } type = Type::kBox;
  std::uint16_t label = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();  ///< box corner / sphere centre
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();  ///< box corner / (radius, -, -)
};

class ToyWorld {
 public:
  /// A table (label 1, a plane) covering the view, top at z = 0.
  ToyWorld() { box(1, {-3, -3, -0.02}, {3, 3, 0}); }

  ToyWorld& box(std::uint16_t label, Eigen::Vector3d lo, Eigen::Vector3d hi) {
    solids_.push_back(Solid{Solid::Type::kBox, label, lo, hi});
    return *this;
  }
  ToyWorld& sphere(std::uint16_t label, Eigen::Vector3d centre, double radius) {
    solids_.push_back(Solid{Solid::Type::kSphere, label, centre, Eigen::Vector3d(radius, 0, 0)});
    return *this;
  }
  /// An open-topped tray: floor and four walls `wall` thick, one label.
  ToyWorld& tray(std::uint16_t label, Eigen::Vector3d lo, Eigen::Vector3d hi, double wall) {
    box(label, lo, {hi.x(), hi.y(), lo.z() + wall});
    box(label, lo, {lo.x() + wall, hi.y(), hi.z()});
    box(label, {hi.x() - wall, lo.y(), lo.z()}, hi);
    box(label, lo, {hi.x(), lo.y() + wall, hi.z()});
    box(label, {lo.x(), hi.y() - wall, lo.z()}, hi);
    return *this;
  }

  /// Camera at `eye` looking at `at` (no roll), 240 x 180 pixels, f = 220 px (times `scale`).
  struct View {
    LabelImage labels;
    Cloud cloud;
    NormalImage normals;
    Eigen::Vector3d gravity_C;
    Eigen::Matrix3d R_WC;  ///< camera to world rotation
  };
  [[nodiscard]] View render(Eigen::Vector3d eye = {0, -0.9, 1.0}, Eigen::Vector3d at = {0, 0, 0.05},
                            double scale = 1) const {
    const int W = static_cast<int>(240 * scale + 0.5), H = static_cast<int>(180 * scale + 0.5);
    const double f = 220.0 * scale, cx = (W - 1) / 2.0, cy = (H - 1) / 2.0;
    const Eigen::Vector3d zc = (at - eye).normalized();
    const Eigen::Vector3d xc = zc.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d yc = zc.cross(xc);
    Eigen::Matrix3d R_WC;
    R_WC.col(0) = xc;
    R_WC.col(1) = yc;
    R_WC.col(2) = zc;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<std::uint16_t> lab(static_cast<std::size_t>(W * H), 0);
    std::vector<Point3f> pts(static_cast<std::size_t>(W * H), Point3f{nan, nan, nan});
    std::vector<Point3f> nrm(static_cast<std::size_t>(W * H), Point3f{nan, nan, nan});
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector3d d_C((u - cx) / f, (v - cy) / f, 1.0);
        const Eigen::Vector3d d = R_WC * d_C;
        double best = std::numeric_limits<double>::infinity();
        Eigen::Vector3d n_W = Eigen::Vector3d::Zero();
        std::uint16_t l = 0;
        for (const auto& s : solids_) {
          Eigen::Vector3d n;
          const double t = hit(s, eye, d, n);
          if (t > 0 && t < best) {
            best = t;
            n_W = n;
            l = s.label;
          }
        }
        if (l == 0) continue;
        const std::size_t i = static_cast<std::size_t>(v * W + u);
        const Eigen::Vector3d p_C = d_C * best;  // d_C has z = 1: best is the depth
        const Eigen::Vector3d n_C = R_WC.transpose() * n_W;
        lab[i] = l;
        pts[i] = Point3f{static_cast<float>(p_C.x()), static_cast<float>(p_C.y()),
                         static_cast<float>(p_C.z())};
        nrm[i] = Point3f{static_cast<float>(n_C.x()), static_cast<float>(n_C.y()),
                         static_cast<float>(n_C.z())};
      }
    }
    View out{LabelImage(W, H, std::move(lab)), Cloud(W, H, std::move(pts)),
             NormalImage(W, H, std::move(nrm)), R_WC.transpose() * Eigen::Vector3d(0, 0, -1), R_WC};
    return out;
  }

  /// The scene of a render: label 1 is the table (plane), every other label an object.
  [[nodiscard]] Scene scene(const View& view, SceneConfig config = {}) const {
    std::vector<RegionSpec> specs;
    std::vector<bool> seen(65536, false);
    for (const std::uint16_t l : view.labels.pixels()) {
      if (l == 0 || seen[l]) continue;
      seen[l] = true;
      specs.push_back(RegionSpec{l, l == 1 ? RegionKind::kPlane : RegionKind::kObject,
                                 l == 1 ? StructureClass::kFurniture : StructureClass::kGraspable});
    }
    return build_scene(view.labels, view.cloud, view.normals, view.gravity_C, "test", specs,
                       config);
  }
  [[nodiscard]] Scene scene(SceneConfig config = {}) const { return scene(render(), config); }

 private:
  /// Ray parameter of the first hit (d need not be unit; t is in units of |d|), <= 0 for none.
  static double hit(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                    Eigen::Vector3d& n) {
    if (s.type == Solid::Type::kSphere) {
      const Eigen::Vector3d oc = o - s.lo;
      const double r = s.hi.x();
      const double a = d.squaredNorm(), b = 2 * oc.dot(d), c = oc.squaredNorm() - r * r;
      const double disc = b * b - 4 * a * c;
      if (disc < 0) return -1;
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      n = (o + t * d - s.lo).normalized();
      return t;
    }
    double t0 = -std::numeric_limits<double>::infinity(),
           t1 = std::numeric_limits<double>::infinity();
    int axis = -1;
    double sign = 0;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-12) {
        if (o[k] < s.lo[k] || o[k] > s.hi[k]) return -1;
        continue;
      }
      double ta = (s.lo[k] - o[k]) / d[k], tb = (s.hi[k] - o[k]) / d[k];
      double sg = -1;
      if (ta > tb) {
        std::swap(ta, tb);
        sg = 1;
      }
      if (ta > t0) {
        t0 = ta;
        axis = k;
        sign = sg;
      }
      t1 = std::min(t1, tb);
    }
    if (t0 > t1 || t0 <= 0 || axis < 0) return -1;
    n = Eigen::Vector3d::Zero();
    n[axis] = sign;
    return t0;
  }

  std::vector<Solid> solids_;
};

}  // namespace unstack::support::testing
