// Scene building: gravity frame, per-region statistics, image adjacency; polygon helpers.
#include "unstack/support/scene.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace unstack::support {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (a + t * ab - p).norm();
}

bool is_finite(const Point3f& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

/// Quantile q in [0, 1] of `v` (reorders v).
double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const auto k =
      static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace

std::string_view to_string(StructureClass c) noexcept {
  switch (c) {
    case StructureClass::kUnknown:
      return "unknown";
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
  return "unknown";
}

const std::array<Eigen::Vector3d, kDopAxes>& dop_axes() noexcept {
  static const std::array<Eigen::Vector3d, kDopAxes> axes = [] {
    std::array<Eigen::Vector3d, kDopAxes> a{
        Eigen::Vector3d(1, 0, 0),  Eigen::Vector3d(0, 1, 0),  Eigen::Vector3d(0, 0, 1),
        Eigen::Vector3d(1, 1, 0),  Eigen::Vector3d(1, -1, 0), Eigen::Vector3d(1, 0, 1),
        Eigen::Vector3d(1, 0, -1), Eigen::Vector3d(0, 1, 1),  Eigen::Vector3d(0, 1, -1),
        Eigen::Vector3d(1, 1, 1),  Eigen::Vector3d(1, 1, -1), Eigen::Vector3d(1, -1, 1),
        Eigen::Vector3d(-1, 1, 1)};
    for (auto& v : a) v.normalize();
    return a;
  }();
  return axes;
}

std::optional<RegionId> Scene::index_of_label(std::uint16_t label) const noexcept {
  const auto it =
      std::lower_bound(regions.begin(), regions.end(), label,
                       [](const SceneRegion& r, std::uint16_t l) { return r.label < l; });
  if (it == regions.end() || it->label != label) return std::nullopt;
  return static_cast<RegionId>(it - regions.begin());
}

std::vector<std::uint16_t> Scene::labels() const {
  std::vector<std::uint16_t> out;
  out.reserve(regions.size());
  for (const auto& r : regions) out.push_back(r.label);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Polygons

namespace poly {

Polygon2 convex_hull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  Polygon2 hull(2 * pts.size());
  std::size_t k = 0;
  for (const auto& p : pts) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  return hull;
}

double area(const Polygon2& p) noexcept {
  if (p.size() < 3) return 0.0;
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return std::abs(a) / 2.0;
}

Polygon2 intersect(const Polygon2& a, const Polygon2& b) {
  if (a.size() < 3 || b.size() < 3) return {};
  Polygon2 out = a;
  for (std::size_t i = 0; i < b.size() && !out.empty(); ++i) {
    const Eigen::Vector2d& e0 = b[i];
    const Eigen::Vector2d& e1 = b[(i + 1) % b.size()];
    Polygon2 in;
    in.swap(out);
    for (std::size_t j = 0; j < in.size(); ++j) {
      const Eigen::Vector2d& p = in[j];
      const Eigen::Vector2d& q = in[(j + 1) % in.size()];
      const double cp = cross2(e0, e1, p);
      const double cq = cross2(e0, e1, q);
      if (cp >= 0) out.push_back(p);
      if ((cp >= 0) != (cq >= 0)) {
        const double t = cp / (cp - cq);
        out.push_back(p + t * (q - p));
      }
    }
  }
  if (out.size() < 3) return {};
  return out;
}

double signed_distance(const Polygon2& poly, const Eigen::Vector2d& p) noexcept {
  if (poly.empty()) return -kInf;
  if (poly.size() == 1) return -(poly[0] - p).norm();
  double d = kInf;
  bool inside = poly.size() >= 3;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    d = std::min(d, segment_distance(p, a, b));
    if (cross2(a, b, p) < 0) inside = false;
  }
  return inside ? d : -d;
}

double distance(const Polygon2& a, const Polygon2& b) noexcept {
  if (a.empty() || b.empty()) return kInf;
  for (const auto& p : a) {
    if (signed_distance(b, p) >= 0 && b.size() >= 3) return 0.0;
  }
  for (const auto& p : b) {
    if (signed_distance(a, p) >= 0 && a.size() >= 3) return 0.0;
  }
  if (a.size() >= 3 && b.size() >= 3 && !intersect(a, b).empty()) return 0.0;
  double d = kInf;
  for (const auto& p : a) d = std::min(d, -signed_distance(b, p));
  for (const auto& p : b) d = std::min(d, -signed_distance(a, p));
  return std::max(d, 0.0);
}

}  // namespace poly

// ---------------------------------------------------------------------------------------------
// Building

namespace {

/// Unit normal of a set of points (smallest principal axis), oriented towards `towards`.
Eigen::Vector3d plane_normal(const std::vector<Eigen::Vector3d>& pts,
                             const Eigen::Vector3d& towards) {
  if (pts.size() < 3) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Vector3d n = es.eigenvectors().col(0).normalized();
  if (n.dot(towards) < 0) n = -n;
  return n;
}

}  // namespace

Scene build_scene(const LabelImage& labels, const Cloud& cloud, const NormalImage& normals,
                  const std::optional<Eigen::Vector3d>& gravity_C, std::string gravity_source,
                  std::span<const RegionSpec> specs_in, const SceneConfig& config) {
  if (labels.width() != cloud.width() || labels.height() != cloud.height()) {
    throw std::invalid_argument("build_scene: the label image and the cloud differ in size");
  }
  const bool have_normals = !normals.empty();
  if (have_normals && (normals.width() != labels.width() || normals.height() != labels.height())) {
    throw std::invalid_argument("build_scene: the normal image and the label image differ in size");
  }
  std::vector<RegionSpec> specs(specs_in.begin(), specs_in.end());
  std::sort(specs.begin(), specs.end(),
            [](const RegionSpec& a, const RegionSpec& b) { return a.label < b.label; });
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].label == 0) throw std::invalid_argument("build_scene: label 0 is not a region");
    if (i > 0 && specs[i].label == specs[i - 1].label) {
      throw std::invalid_argument("build_scene: label " + std::to_string(specs[i].label) +
                                  " listed twice");
    }
  }
  const std::size_t n = specs.size();
  const int W = labels.width();
  const int H = labels.height();

  Scene scene;
  scene.width = W;
  scene.height = H;
  scene.config = config;
  scene.regions.resize(n);
  // label -> index + 1 (0 = not a region)
  std::vector<std::uint32_t> index_of(65536, 0);
  for (std::size_t i = 0; i < n; ++i) {
    index_of[specs[i].label] = static_cast<std::uint32_t>(i + 1);
    auto& r = scene.regions[i];
    r.label = specs[i].label;
    r.kind = specs[i].kind;
    r.structure = specs[i].structure;
    r.x0 = W;
    r.y0 = H;
    r.x1 = -1;
    r.y1 = -1;
  }

  // Pass 1: pixel counts, boxes, valid pixel lists.
  std::vector<std::vector<std::uint32_t>> valid(n);
  const std::uint16_t* lab = labels.data();
  const Point3f* pts = cloud.data();
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const std::size_t idx =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x);
      const std::uint32_t ri = index_of[lab[idx]];
      if (ri == 0) continue;
      auto& r = scene.regions[ri - 1];
      ++r.pixels;
      r.x0 = std::min(r.x0, x);
      r.y0 = std::min(r.y0, y);
      r.x1 = std::max(r.x1, x);
      r.y1 = std::max(r.y1, y);
      if (is_finite(pts[idx])) valid[ri - 1].push_back(static_cast<std::uint32_t>(idx));
    }
  }
  auto p_C = [&](std::uint32_t idx) {
    const Point3f& p = pts[idx];
    return Eigen::Vector3d(p.x, p.y, p.z);
  };

  // Gravity.
  Eigen::Vector3d up(0, -1, 0);
  if (gravity_C && gravity_C->norm() > 0.5) {
    up = -gravity_C->normalized();
    scene.gravity_source = gravity_source.empty() ? "given" : std::move(gravity_source);
  } else {
    std::size_t best = 0;
    std::optional<Eigen::Vector3d> found;
    for (std::size_t i = 0; i < n; ++i) {
      if (scene.regions[i].kind != RegionKind::kPlane || valid[i].size() < 50) continue;
      if (valid[i].size() <= best) continue;
      std::vector<Eigen::Vector3d> sample;
      const std::size_t step = std::max<std::size_t>(1, valid[i].size() / 500);
      for (std::size_t k = 0; k < valid[i].size(); k += step) sample.push_back(p_C(valid[i][k]));
      const Eigen::Vector3d nrm = plane_normal(sample, Eigen::Vector3d(0, -1, 0));
      if (nrm.y() < -0.5) {  // faces up in the image: a floor or table top
        best = valid[i].size();
        found = nrm;
      }
    }
    if (found) {
      up = *found;
      scene.gravity_source = "plane-region";
    } else {
      scene.gravity_source = "assumed";
    }
  }
  Eigen::Vector3d xg = Eigen::Vector3d::UnitX() - up.x() * up;
  if (xg.norm() < 1e-6) xg = Eigen::Vector3d::UnitZ() - up.z() * up;
  xg.normalize();
  const Eigen::Vector3d yg = up.cross(xg);
  scene.R_GC.row(0) = xg.transpose();
  scene.R_GC.row(1) = yg.transpose();
  scene.R_GC.row(2) = up.transpose();
  scene.ground.up_C = up;

  // Ground: the lowest horizontal plane region, else the lowest points of the scene.
  const double cos_h = std::cos(config.horizontal_plane_deg * M_PI / 180.0);
  double ground_h = kInf;
  for (std::size_t i = 0; i < n; ++i) {
    if (scene.regions[i].kind != RegionKind::kPlane || valid[i].size() < 20) continue;
    std::vector<Eigen::Vector3d> sample;
    const std::size_t step = std::max<std::size_t>(1, valid[i].size() / 500);
    for (std::size_t k = 0; k < valid[i].size(); k += step) sample.push_back(p_C(valid[i][k]));
    const Eigen::Vector3d nrm = plane_normal(sample, up);
    if (nrm.dot(up) < cos_h) continue;
    std::vector<double> h;
    h.reserve(sample.size());
    for (const auto& p : sample) h.push_back(up.dot(p));
    const double med = quantile(h, 0.5);
    if (med < ground_h) {
      ground_h = med;
      scene.ground.region = static_cast<RegionId>(i);
    }
  }
  if (!std::isfinite(ground_h)) {
    std::vector<double> h;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t step = std::max<std::size_t>(1, valid[i].size() / 500);
      for (std::size_t k = 0; k < valid[i].size(); k += step) h.push_back(up.dot(p_C(valid[i][k])));
    }
    ground_h = h.empty() ? 0.0 : quantile(h, config.height_percentile);
  }
  scene.t_GC = Eigen::Vector3d(0, 0, -ground_h);
  scene.ground.camera_height = -ground_h;

  // Per-region statistics.
  const double cos_up = std::cos(config.up_angle_deg * M_PI / 180.0);
  const double sin_side = std::sin(config.up_angle_deg * M_PI / 180.0);
  const NormalImage::value_type* nrm_px = have_normals ? normals.data() : nullptr;
  const std::size_t hull_points = std::max<std::size_t>(config.max_points * 6, 64);
  for (std::size_t i = 0; i < n; ++i) {
    auto& r = scene.regions[i];
    const auto& v = valid[i];
    r.valid_pixels = v.size();
    if (r.pixels == 0) {
      r.x0 = r.y0 = r.x1 = r.y1 = 0;
    }
    if (v.empty()) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d bmin = Eigen::Vector3d::Constant(kInf);
    Eigen::Vector3d bmax = Eigen::Vector3d::Constant(-kInf);
    double depth_sum = 0.0;
    std::vector<double> heights;
    heights.reserve(v.size());
    for (const std::uint32_t idx : v) {
      const Eigen::Vector3d c = p_C(idx);
      const Eigen::Vector3d g = scene.to_gravity(c);
      sum += g;
      bmin = bmin.cwiseMin(g);
      bmax = bmax.cwiseMax(g);
      depth_sum += c.z();
      heights.push_back(g.z());
    }
    r.centroid = sum / static_cast<double>(v.size());
    r.box_min = bmin;
    r.box_max = bmax;
    r.mean_depth = depth_sum / static_cast<double>(v.size());
    r.bottom = quantile(heights, config.height_percentile);
    r.top = std::max(r.bottom, quantile(heights, 1.0 - config.height_percentile));

    // Subsample.
    const std::size_t step =
        (v.size() + config.max_points - 1) / std::max<std::size_t>(1, config.max_points);
    r.points.reserve(config.max_points);
    r.normals.reserve(config.max_points);
    std::size_t up_n = 0, side_n = 0, known = 0;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t k = 0; k < v.size(); k += std::max<std::size_t>(1, step)) {
      const Eigen::Vector3d g = scene.to_gravity(p_C(v[k]));
      r.points.push_back(g.cast<float>());
      Eigen::Vector3f ng(nan, nan, nan);
      if (nrm_px != nullptr) {
        const Point3f& q = nrm_px[v[k]];
        if (is_finite(q)) {
          const Eigen::Vector3d nn = scene.R_GC * Eigen::Vector3d(q.x, q.y, q.z);
          ng = nn.cast<float>();
          ++known;
          if (nn.z() >= cos_up) ++up_n;
          if (std::abs(nn.z()) <= sin_side) ++side_n;
        }
      }
      r.normals.push_back(ng);
    }
    if (known > 0) {
      r.up_share = static_cast<double>(up_n) / static_cast<double>(known);
      r.side_share = static_cast<double>(side_n) / static_cast<double>(known);
    }
    double rad = 0.0;
    for (std::size_t k = 0; k < kDopAxes; ++k) {
      r.dop_min[k] = std::numeric_limits<float>::infinity();
      r.dop_max[k] = -std::numeric_limits<float>::infinity();
    }
    const auto& axes = dop_axes();
    for (const auto& p : r.points) {
      rad = std::max(rad, (p.cast<double>() - r.centroid).norm());
      for (std::size_t k = 0; k < kDopAxes; ++k) {
        const float d = axes[k].cast<float>().dot(p);
        r.dop_min[k] = std::min(r.dop_min[k], d);
        r.dop_max[k] = std::max(r.dop_max[k], d);
      }
    }
    r.radius = rad;

    // Footprints from a larger subsample.
    const double band = std::max(config.band_abs, config.band_rel * (r.top - r.bottom));
    std::vector<Eigen::Vector2d> all, top, base;
    const std::size_t hstep = std::max<std::size_t>(1, (v.size() + hull_points - 1) / hull_points);
    for (std::size_t k = 0; k < v.size(); k += hstep) {
      const Eigen::Vector3d g = scene.to_gravity(p_C(v[k]));
      const Eigen::Vector2d xy = g.head<2>();
      all.push_back(xy);
      if (g.z() >= r.top - band) top.push_back(xy);
      if (g.z() <= r.bottom + band) base.push_back(xy);
    }
    r.footprint = poly::convex_hull(std::move(all));
    r.top_footprint = poly::convex_hull(std::move(top));
    r.base = poly::convex_hull(std::move(base));
    r.footprint_area = poly::area(r.footprint);
    r.support_polygon =
        poly::area(r.top_footprint) >= 0.5 * r.footprint_area ? r.top_footprint : r.footprint;
  }

  // Boundaries and image adjacency.
  scene.contact.assign(n * n, 0);
  scene.depth_gap_sum.assign(n * n, 0.0F);
  scene.depth_gap_abs_sum.assign(n * n, 0.0F);
  scene.depth_gap_count.assign(n * n, 0);
  const int R = std::max(1, config.contact_radius);
  const int dx[4] = {1, -1, 0, 0};
  const int dy[4] = {0, 0, 1, -1};
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const std::size_t idx =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x);
      const std::uint32_t ri = index_of[lab[idx]];
      if (ri == 0) continue;
      bool boundary = false;
      std::uint32_t touched[4] = {0, 0, 0, 0};
      std::size_t touched_px[4] = {0, 0, 0, 0};
      int nt = 0;
      for (int d = 0; d < 4; ++d) {
        const int nx = x + dx[d], ny = y + dy[d];
        if (nx < 0 || ny < 0 || nx >= W || ny >= H) {
          boundary = true;
          continue;
        }
        if (index_of[lab[static_cast<std::size_t>(ny) * static_cast<std::size_t>(W) +
                         static_cast<std::size_t>(nx)]] == ri) {
          continue;
        }
        boundary = true;
        for (int s = 1; s <= R; ++s) {
          const int sx = x + s * dx[d], sy = y + s * dy[d];
          if (sx < 0 || sy < 0 || sx >= W || sy >= H) break;
          const std::size_t sidx = static_cast<std::size_t>(sy) * static_cast<std::size_t>(W) +
                                   static_cast<std::size_t>(sx);
          const std::uint32_t rj = index_of[lab[sidx]];
          if (rj == 0) continue;
          if (rj == ri) break;
          bool seen = false;
          for (int t = 0; t < nt; ++t) seen = seen || touched[t] == rj;
          if (!seen) {
            touched[nt] = rj;
            touched_px[nt] = sidx;
            ++nt;
          }
          break;
        }
      }
      if (!boundary) continue;
      scene.regions[ri - 1].boundary.push_back(static_cast<std::uint32_t>(idx));
      for (int t = 0; t < nt; ++t) {
        const std::size_t pair = (ri - 1) * n + (touched[t] - 1);
        ++scene.contact[pair];
        const Point3f& pa = pts[idx];
        const Point3f& pb = pts[touched_px[t]];
        if (is_finite(pa) && is_finite(pb)) {
          const float g = pb.z - pa.z;
          scene.depth_gap_sum[pair] += g;
          scene.depth_gap_abs_sum[pair] += std::abs(g);
          ++scene.depth_gap_count[pair];
        }
      }
    }
  }
  return scene;
}

Scene build_scene(const Segmentation& segmentation, const DepthStageResult& depth,
                  const SceneConfig& config) {
  std::vector<RegionSpec> specs;
  specs.reserve(segmentation.regions.size());
  for (const auto& r : segmentation.regions) {
    specs.push_back(RegionSpec{r.id, r.kind, StructureClass::kUnknown});
  }
  const auto& gravity = segmentation.gravity ? segmentation.gravity : depth.gravity;
  const std::string& source =
      segmentation.gravity ? segmentation.gravity_source : depth.gravity_source;
  return build_scene(segmentation.labels, depth.cloud, depth.normals, gravity, source, specs,
                     config);
}

Scene build_scene_from_labels(const LabelImage& labels, const DepthStageResult& depth,
                              std::span<const RegionSpec> given, const SceneConfig& config) {
  std::vector<bool> present(65536, false);
  for (const std::uint16_t l : labels.pixels()) present[l] = true;
  std::vector<RegionSpec> specs;
  for (std::size_t l = 1; l < present.size(); ++l) {
    if (!present[l]) continue;
    RegionSpec s{static_cast<std::uint16_t>(l), RegionKind::kObject, StructureClass::kUnknown};
    for (const auto& g : given) {
      if (g.label == l) s = g;
    }
    specs.push_back(s);
  }
  return build_scene(labels, depth.cloud, depth.normals, depth.gravity, depth.gravity_source, specs,
                     config);
}

Scene compose_side_by_side(std::span<const Scene* const> parts, double spacing) {
  if (parts.empty()) return {};
  Scene out = *parts.front();
  out.regions.clear();
  std::size_t n = 0;
  for (const auto* p : parts) n += p->size();
  out.contact.assign(n * n, 0);
  out.depth_gap_sum.assign(n * n, 0);
  out.depth_gap_abs_sum.assign(n * n, 0);
  out.depth_gap_count.assign(n * n, 0);
  std::size_t base = 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const Scene& s = *parts[k];
    const Eigen::Vector3d d(static_cast<double>(k) * spacing, 0, 0);
    for (SceneRegion r : s.regions) {
      r.label = static_cast<std::uint16_t>(k * 100 + r.label);
      r.centroid += d;
      r.box_min += d;
      r.box_max += d;
      for (auto& p : r.points) p += d.cast<float>();
      for (auto* poly : {&r.footprint, &r.top_footprint, &r.base, &r.support_polygon}) {
        for (auto& v : *poly) v += d.head<2>();
      }
      for (std::size_t a = 0; a < kDopAxes; ++a) {
        const float off = static_cast<float>(dop_axes()[a].dot(d));
        r.dop_min[a] += off;
        r.dop_max[a] += off;
      }
      r.boundary.clear();
      out.regions.push_back(std::move(r));
    }
    const std::size_t m = s.size();
    for (std::size_t a = 0; a < m; ++a) {
      for (std::size_t b = 0; b < m; ++b) {
        out.contact[(base + a) * n + base + b] = s.contact[a * m + b];
        out.depth_gap_sum[(base + a) * n + base + b] = s.depth_gap_sum[a * m + b];
        out.depth_gap_abs_sum[(base + a) * n + base + b] = s.depth_gap_abs_sum[a * m + b];
        out.depth_gap_count[(base + a) * n + base + b] = s.depth_gap_count[a * m + b];
      }
    }
    base += m;
  }
  return out;
}


Scene subset(const Scene& scene, std::span<const RegionId> keep) {
  Scene out = scene;
  out.regions.clear();
  const std::size_t n0 = scene.size(), n1 = keep.size();
  out.contact.assign(n1 * n1, 0);
  out.depth_gap_sum.assign(n1 * n1, 0);
  out.depth_gap_abs_sum.assign(n1 * n1, 0);
  out.depth_gap_count.assign(n1 * n1, 0);
  for (std::size_t a = 0; a < n1; ++a) {
    out.regions.push_back(scene.regions.at(keep[a]));
    for (std::size_t b = 0; b < n1; ++b) {
      const std::size_t from = keep[a] * n0 + keep[b], to = a * n1 + b;
      out.contact[to] = scene.contact[from];
      out.depth_gap_sum[to] = scene.depth_gap_sum[from];
      out.depth_gap_abs_sum[to] = scene.depth_gap_abs_sum[from];
      out.depth_gap_count[to] = scene.depth_gap_count[from];
    }
  }
  return out;
}

}  // namespace unstack::support
