// The segmenter: dominant plane, smooth surface patches (union-find over depth- and
// normal-continuous neighbours), then patch merging across convex boundaries (the LCCP criterion
// at patch level) with a group-level check that no concave boundary ends up inside one object.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <optional>
#include <span>
#include <unordered_map>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "colour_fill.hpp"
#include "level_split.hpp"
#include "region_merge.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack {

namespace {

constexpr double kPi = 3.14159265358979323846;

class UnionFind {
 public:
  explicit UnionFind(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  std::uint32_t find(std::uint32_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  bool unite(std::uint32_t a, std::uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
    return true;
  }

 private:
  std::vector<std::uint32_t> parent_;
};

#if defined(__SSE2__)
/// Lanes 0-2 of two vectors (a box's lower and upper corners) into two arrays of 3 floats.
void store_box(__m128 lo, __m128 hi, float* lo3, float* hi3) {
  alignas(16) float l[4], h[4];
  _mm_store_ps(l, lo);
  _mm_store_ps(h, hi);
  for (int k = 0; k < 3; ++k) {
    lo3[k] = l[k];
    hi3[k] = h[k];
  }
}
#endif

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

/// The first index in [from, end) with p[index] != 0, else end; eight bytes at a time over
/// zeros.
int next_nonzero(const std::uint8_t* p, int from, int end) {
  int x = from;
  for (; x + 8 <= end; x += 8) {
    std::uint64_t word = 0;
    std::memcpy(&word, p + x, sizeof word);
    if (word != 0) break;
  }
  while (x < end && p[x] == 0) ++x;
  return x;
}
/// How far (pixels) across unlabelled pixels two patches still count as neighbours.
constexpr int kGap = 4;
/// Two patches whose mean chromaticities (r, g over r + g + b) along their boundary differ by
/// more than this (L1) are two objects (pairs where both pixels are at least
/// SegmenterConfig::growth_chroma_min_level; at least 10 and half of the boundary's pairs).
/// Not yet in SegmenterConfig (a header change rebuilds most of the project); 0 disables.
constexpr double kColourEdge = 0.35;
/// Step 4c: a group is tested as a plane from this many pixels on; borders shorter than
/// kGroupMinPairs pixel pairs are not tested; at most kGroupPasses passes.
constexpr std::size_t kGroupPlanePixels = 100;
constexpr std::size_t kGroupMinPairs = 5;
constexpr int kGroupPasses = 8;

struct PatchStats {
  std::size_t pixels = 0;
  Eigen::Vector3d sum_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_n = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_pp = Eigen::Matrix3d::Zero();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
  [[nodiscard]] Eigen::Vector3d centroid() const { return sum_p / static_cast<double>(pixels); }
  [[nodiscard]] Eigen::Vector3d normal() const {
    const double n = sum_n.norm();
    return n > 0 ? Eigen::Vector3d(sum_n / n) : Eigen::Vector3d::Zero();
  }
  /// The eigenvalues of the points' scatter, ascending, clamped at 0: the first is the squared
  /// RMS distance to the best-fit plane.
  [[nodiscard]] Eigen::Vector3d scatter_eigenvalues() const {
    const Eigen::Vector3d mean = centroid();
    const Eigen::Matrix3d cov = sum_pp / static_cast<double>(pixels) - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov, Eigen::EigenvaluesOnly);
    return es.eigenvalues().cwiseMax(0.0);
  }
  /// Adds another patch's pixels (a group's statistics are the sum of its patches').
  void add(const PatchStats& o) {
    pixels += o.pixels;
    sum_p += o.sum_p;
    sum_n += o.sum_n;
    sum_pp += o.sum_pp;
    lo = lo.cwiseMin(o.lo);
    hi = hi.cwiseMax(o.hi);
  }
};

/// The larger of two point sets' RMS distances to the plane of their union (from the sums:
/// n'C n + (n.(m - m_union))^2 for a set of mean m and scatter C). The larger of the two, not the
/// union's RMS: that one is dominated by the larger set, so a small set off its plane would
/// still fit.
double one_plane_rms(const PatchStats& sa, const PatchStats& sb) {
  const double na = static_cast<double>(sa.pixels), nb = static_cast<double>(sb.pixels);
  const Eigen::Vector3d mu = (sa.sum_p + sb.sum_p) / (na + nb);
  const Eigen::Matrix3d cu = (sa.sum_pp + sb.sum_pp) / (na + nb) - mu * mu.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cu);
  const Eigen::Vector3d nu = es.eigenvectors().col(0);
  auto mean_sq = [&](const PatchStats& st, double pixels) {
    const Eigen::Vector3d m = st.sum_p / pixels;
    const Eigen::Matrix3d cov = st.sum_pp / pixels - m * m.transpose();
    const double off = nu.dot(m - mu);
    return nu.dot(cov * nu) + off * off;
  };
  return std::sqrt(std::max(0.0, std::max(mean_sq(sa, na), mean_sq(sb, nb))));
}

struct Edge {
  std::size_t pairs = 0;       ///< neighbouring pixel pairs across the boundary
  std::size_t continuous = 0;  ///< of which depth-continuous
  /// Sum over the pairs of p(lower patch id) - p(higher patch id): its mean projected on the
  /// patches' normal is the height of a step between two parallel surfaces.
  float across[3] = {0, 0, 0};
  /// The same over the depth-continuous pairs only.
  float across_continuous[3] = {0, 0, 0};
  /// Pairs where both sides have a colour, and the sums of their chromaticities (lower patch id
  /// side first).
  std::uint32_t coloured = 0;
  float chroma[4] = {0, 0, 0, 0};
};

/// Adds 1 per call to map[key], a run of equal keys at a time (one hash look-up per run). Keys
/// are inserted in the same order as by ++map[key] per call (a key is inserted when its first
/// run ends, and no other key is added during that run), so the map iterates in the same order.
class RunCounter {
 public:
  explicit RunCounter(std::unordered_map<std::uint32_t, std::size_t>& map) : map_(map) {}
  RunCounter(const RunCounter&) = delete;
  RunCounter& operator=(const RunCounter&) = delete;
  ~RunCounter() { flush(); }
  void add(std::uint32_t key) {
    if (run_ > 0 && key == key_) {
      ++run_;
      return;
    }
    flush();
    key_ = key;
    run_ = 1;
  }
  void flush() {
    if (run_ > 0) map_[key_] += run_;
    run_ = 0;
  }

 private:
  std::unordered_map<std::uint32_t, std::size_t>& map_;
  std::uint32_t key_ = 0;
  std::size_t run_ = 0;
};

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

}  // namespace

const Region* Segmentation::find(std::uint16_t id) const {
  const auto it = std::lower_bound(regions.begin(), regions.end(), id,
                                   [](const Region& r, std::uint16_t v) { return r.id < v; });
  return it != regions.end() && it->id == id ? &*it : nullptr;
}

std::vector<Region> describe_regions(const LabelImage& labels, const Cloud& cloud) {
  // Dense index by label (labels are 16 bit): no hashing per pixel.
  std::uint16_t max_label = 0;
  for (std::size_t i = 0; i < labels.size(); ++i) max_label = std::max(max_label, labels.data()[i]);
  constexpr std::uint32_t kAbsent = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> index(static_cast<std::size_t>(max_label) + 1, kAbsent);
  std::vector<Region> out;
  struct Sum {
    double x = 0, y = 0, z = 0;
    std::size_t n = 0;
    float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::infinity()};
    float hi[3] = {-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
                   -std::numeric_limits<float>::infinity()};
  };
  std::vector<Sum> sums;
  // A run of one label along a row is accumulated in a local Sum (copied from and back to sums
  // at the run's ends): the same additions in the same order, no load and store per pixel.
  for (int y = 0; y < labels.height(); ++y) {
    const std::uint16_t* row = labels.row(y);
    const Point3f* prow = cloud.row(y);
    const int w = labels.width();
    int x = 0;
    while (x < w) {
      const std::uint16_t l = row[x];
      if (l == 0) {
        ++x;
        continue;
      }
      std::uint32_t k = index[l];
      if (k == kAbsent) {
        k = index[l] = static_cast<std::uint32_t>(out.size());
        Region r;
        r.id = l;
        r.x0 = r.x1 = x;
        r.y0 = r.y1 = y;
        out.push_back(r);
        sums.emplace_back();
      }
      const int x_begin = x;
      Sum s = sums[k];
#if defined(__SSE2__)
      // x and y summed two at a time, the box four at a time: the same operations in the same
      // order as the scalar form below (min_ps(v, lo) is std::min(lo, v) for valid points).
      __m128d sxy = _mm_set_pd(s.y, s.x);
      __m128 lo = _mm_set_ps(0.0f, s.lo[2], s.lo[1], s.lo[0]);
      __m128 hi = _mm_set_ps(0.0f, s.hi[2], s.hi[1], s.hi[0]);
      for (; x < w && row[x] == l; ++x) {
        const Point3f& p = prow[x];
        if (p.valid()) {
          sxy = _mm_add_pd(sxy, _mm_set_pd(static_cast<double>(p.y), static_cast<double>(p.x)));
          s.z += p.z;
          ++s.n;
          const __m128 v = _mm_set_ps(0.0f, p.z, p.y, p.x);
          lo = _mm_min_ps(v, lo);
          hi = _mm_max_ps(v, hi);
        }
      }
      _mm_storel_pd(&s.x, sxy);
      _mm_storeh_pd(&s.y, sxy);
      store_box(lo, hi, s.lo, s.hi);
#else
      for (; x < w && row[x] == l; ++x) {
        const Point3f& p = prow[x];
        if (p.valid()) {
          s.x += p.x;
          s.y += p.y;
          s.z += p.z;
          ++s.n;
          s.lo[0] = std::min(s.lo[0], p.x);
          s.lo[1] = std::min(s.lo[1], p.y);
          s.lo[2] = std::min(s.lo[2], p.z);
          s.hi[0] = std::max(s.hi[0], p.x);
          s.hi[1] = std::max(s.hi[1], p.y);
          s.hi[2] = std::max(s.hi[2], p.z);
        }
      }
#endif
      sums[k] = s;
      Region& r = out[k];
      r.pixels += static_cast<std::size_t>(x - x_begin);
      r.x0 = std::min(r.x0, x_begin);
      r.x1 = std::max(r.x1, x - 1);
      r.y1 = y;
    }
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Sum& s = sums[i];
    if (s.n > 0) {
      out[i].centroid = Eigen::Vector3d(s.x, s.y, s.z) / static_cast<double>(s.n);
      out[i].box_min = Eigen::Vector3d(s.lo[0], s.lo[1], s.lo[2]);
      out[i].box_max = Eigen::Vector3d(s.hi[0], s.hi[1], s.hi[2]);
    } else {
      out[i].box_min = out[i].box_max = Eigen::Vector3d::Zero();
    }
  }
  std::sort(out.begin(), out.end(), [](const Region& a, const Region& b) { return a.id < b.id; });
  return out;
}

namespace {
/// Sums over a patch's pixels (step 2 of segment_core): points, normals, the upper triangle of
/// p p^T (xx, xy, xz, yy, yz, zz), and the bounding box.
struct PatchAcc {
  std::size_t pixels = 0;
  double sp[3] = {0, 0, 0}, sn[3] = {0, 0, 0}, spp[6] = {0, 0, 0, 0, 0, 0};
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
};

/// The sums of the current run of one patch's pixels, in registers. Each sum takes the same
/// additions in the same order (in double precision) as adding to PatchAcc directly; the SSE2
/// form does two of them per instruction, with identical results.
struct RunSums {
  std::size_t pixels = 0;
#if defined(__SSE2__)
  __m128d sp01{}, sp2n0{}, sn12{}, q01{}, q23{}, q45{};
  __m128 lo{}, hi{};
  void load(const PatchAcc& a) {
    pixels = a.pixels;
    sp01 = _mm_set_pd(a.sp[1], a.sp[0]);
    sp2n0 = _mm_set_pd(a.sn[0], a.sp[2]);
    sn12 = _mm_set_pd(a.sn[2], a.sn[1]);
    q01 = _mm_set_pd(a.spp[1], a.spp[0]);
    q23 = _mm_set_pd(a.spp[3], a.spp[2]);
    q45 = _mm_set_pd(a.spp[5], a.spp[4]);
    lo = _mm_set_ps(0.0f, a.lo[2], a.lo[1], a.lo[0]);
    hi = _mm_set_ps(0.0f, a.hi[2], a.hi[1], a.hi[0]);
  }
  void store(PatchAcc& a) const {
    a.pixels = pixels;
    _mm_storel_pd(&a.sp[0], sp01);
    _mm_storeh_pd(&a.sp[1], sp01);
    _mm_storel_pd(&a.sp[2], sp2n0);
    _mm_storeh_pd(&a.sn[0], sp2n0);
    _mm_storel_pd(&a.sn[1], sn12);
    _mm_storeh_pd(&a.sn[2], sn12);
    _mm_storeu_pd(&a.spp[0], q01);
    _mm_storeu_pd(&a.spp[2], q23);
    _mm_storeu_pd(&a.spp[4], q45);
    store_box(lo, hi, a.lo, a.hi);
  }
  void add(const Point3f& p, const Point3f& n) {
    ++pixels;
    const double px = p.x, py = p.y, pz = p.z;
    const __m128d xy = _mm_set_pd(py, px);
    sp01 = _mm_add_pd(sp01, xy);
    sp2n0 = _mm_add_pd(sp2n0, _mm_set_pd(static_cast<double>(n.x), pz));
    sn12 = _mm_add_pd(sn12, _mm_set_pd(static_cast<double>(n.z), static_cast<double>(n.y)));
    q01 = _mm_add_pd(q01, _mm_mul_pd(_mm_set1_pd(px), xy));          // xx, xy
    q23 = _mm_add_pd(q23, _mm_mul_pd(xy, _mm_set_pd(py, pz)));       // xz, yy
    q45 = _mm_add_pd(q45, _mm_mul_pd(_mm_set_pd(pz, py), _mm_set1_pd(pz)));  // yz, zz
    // min_ps(v, lo) is (v < lo ? v : lo), as std::min(lo, v); max likewise.
    const __m128 v = _mm_set_ps(0.0f, p.z, p.y, p.x);
    lo = _mm_min_ps(v, lo);
    hi = _mm_max_ps(v, hi);
  }
#else
  PatchAcc s;
  void load(const PatchAcc& a) {
    s = a;
    pixels = a.pixels;
  }
  void store(PatchAcc& a) const {
    a = s;
    a.pixels = pixels;
  }
  void add(const Point3f& p, const Point3f& n) {
    ++pixels;
    const double px = p.x, py = p.y, pz = p.z;
    s.sp[0] += px;
    s.sp[1] += py;
    s.sp[2] += pz;
    s.sn[0] += n.x;
    s.sn[1] += n.y;
    s.sn[2] += n.z;
    s.spp[0] += px * px;
    s.spp[1] += px * py;
    s.spp[2] += px * pz;
    s.spp[3] += py * py;
    s.spp[4] += py * pz;
    s.spp[5] += pz * pz;
    for (int k = 0; k < 3; ++k) {
      const float v = k == 0 ? p.x : k == 1 ? p.y : p.z;
      s.lo[k] = std::min(s.lo[k], v);
      s.hi[k] = std::max(s.hi[k], v);
    }
  }
#endif
};
}  // namespace

namespace {
/// Whether two faces, A's plane (through pa, normal na) ending at pa and B's (pb, nb) starting at
/// pb further along the same image line, continue across the gap between them into one convex
/// corner: the corner of a box whose edge the occluder hides. Along the line from pa's pixel to
/// pb's, the inverse depth of each plane is linear in the image coordinate. The visible surface
/// of a convex object is the farther of its faces' planes, so at pa B's plane lies in front of A
/// (or within tol of it) and at pb A's plane lies in front of B: the planes cross in the gap.
/// Both faces must face the camera along the whole gap.
bool convex_corner_between(const Eigen::Vector3d& pa, const Eigen::Vector3d& na,
                           const Eigen::Vector3d& pb, const Eigen::Vector3d& nb, double tol) {
  if (pa.z() <= 0 || pb.z() <= 0) return false;
  const Eigen::Vector3d ra = pa / pa.z(), rb = pb / pb.z();
  const double da = na.dot(pa), db = nb.dot(pb);  // negative for faces seen from the camera
  if (da >= 0 || db >= 0) return false;
  // Both planes in front of the camera at both ends (the gap's rays lie between ra and rb).
  const double a0 = na.dot(ra), a1 = na.dot(rb), b0 = nb.dot(ra), b1 = nb.dot(rb);
  if (a0 >= 0 || a1 >= 0 || b0 >= 0 || b1 >= 0) return false;
  const double zb_at_a = db / b0;  // B's plane on pa's ray
  const double za_at_b = da / a1;  // A's plane on pb's ray
  return zb_at_a < pa.z() + tol && za_at_b < pb.z() + tol;
}

/// Step 8 of segment_core (docs/SEGMENTATION.md, step 9): one object seen on both sides of an
/// occluder. Along every row and column, an object region B whose run starts right after a gap
/// of pixels in front of B's surface (at least 3 of them an object region's: the occluder; the
/// rest unlabelled, or without depth like its shadow), preceded by another object region A, is a
/// gap crossing between A and B, consistent when A's end point lies on B's surface continued
/// across the gap and B's start on A's. Pairs with at least occluded_min_lines consistent
/// crossings, at least half of their crossings, and fewer than 5 adjacent pixel pairs of their
/// own are one object (the larger one's label). A crossing is also consistent when the two faces
/// meet at a convex corner hidden by the occluder (session 22: convex_corner_between, the gap in
/// front of both planes, normals at least occluded_corner_deg apart); a pair that needs such
/// crossings to pass joins only when the two regions' tops are at one height.
void join_across_occluders(const SegmenterConfig& c, std::vector<std::uint16_t>& labels,
                           const std::vector<std::uint8_t>& is_object, const Point3f* P,
                           const Point3f* N, int w, int h,
                           const std::optional<Eigen::Vector3d>& gravity) {
  if (c.occluded_max_gap <= 0 || N == nullptr) return;
  const std::size_t L = is_object.size();
  if (L < 3) return;
  struct Run {
    std::uint16_t label;
    int begin, end;  // positions along the line, end inclusive
  };
  struct Bridge {
    std::uint32_t lines = 0, consistent = 0, corner = 0;
  };
  std::unordered_map<std::uint32_t, Bridge> bridges;
  // Keys of pairs of object regions adjacent along a line, one per adjacency (counted only for
  // the few pairs that pass the bridge test).
  std::vector<std::uint32_t> touching;
  auto key = [](std::uint16_t a, std::uint16_t b) {
    return a < b ? (std::uint32_t{a} << 16) | b : (std::uint32_t{b} << 16) | a;
  };
  const double cos_max = std::cos(c.occluded_angle_deg * kPi / 180.0);
  const double corner_max_cos =
      c.occluded_corner_deg > 0 ? std::cos(c.occluded_corner_deg * kPi / 180.0) : 1.0;
  // The point and mean normal of a run's end (first = its start) a few pixels inward.
  auto end_of = [&](const Run& r, bool first, std::size_t origin, std::size_t stride,
                    Eigen::Vector3d& p, Eigen::Vector3d& nrm) {
    const int len = r.end - r.begin + 1;
    if (len < 4) return false;
    const int dir = first ? 1 : -1;
    const int at0 = first ? r.begin : r.end;
    const std::size_t i0 = origin + stride * static_cast<std::size_t>(at0 + 2 * dir);
    if (!P[i0].valid()) return false;
    p = Eigen::Vector3d(P[i0].x, P[i0].y, P[i0].z);
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    for (int k = 2; k < std::min(len, 10); ++k) {
      const std::size_t i = origin + stride * static_cast<std::size_t>(at0 + k * dir);
      if (N[i].valid()) s += Eigen::Vector3d(N[i].x, N[i].y, N[i].z);
    }
    if (s.norm() < 1e-6) return false;
    nrm = s.normalized();
    return true;
  };
  // Whether the gap's pixels (positions begin to end - 1 along the line) lie in front of both
  // faces' planes continued across it (the nearer of the two on each pixel's ray), nine in ten of
  // those with depth: the occluder hides the corner, and is not A's own surface going on behind
  // a hole (A's run ends there too) with B's plane rising behind it.
  auto corner_hidden = [&](int begin, int end, std::size_t origin, std::size_t stride,
                           const Eigen::Vector3d& pa, const Eigen::Vector3d& na,
                           const Eigen::Vector3d& pb, const Eigen::Vector3d& nb, double margin) {
    const double da = na.dot(pa), db = nb.dot(pb);
    std::size_t valid = 0, ahead = 0;
    for (int t = begin; t < end; ++t) {
      const std::size_t i = origin + stride * static_cast<std::size_t>(t);
      if (!P[i].valid()) continue;
      ++valid;
      const Eigen::Vector3d ray(P[i].x / P[i].z, P[i].y / P[i].z, 1.0);
      const double ka = na.dot(ray), kb = nb.dot(ray);
      if (ka >= 0 || kb >= 0) continue;
      if (P[i].z < std::min(da / ka, db / kb) - margin) ++ahead;
    }
    return valid > 0 && 10 * ahead >= 9 * valid;
  };
  // The runs of one line (a row or a column) in order; adjacent runs of two object regions count
  // as a shared boundary.
  auto add_run = [&](std::vector<Run>& line, std::uint16_t l, int begin, int end) {
    if (!line.empty() && l && line.back().label && is_object[l] && is_object[line.back().label]) {
      touching.push_back(key(l, line.back().label));
    }
    line.push_back({l, begin, end});
  };
  auto bridge_line = [&](const std::vector<Run>& runs, std::size_t origin, std::size_t stride) {
    for (std::size_t j = 1; j < runs.size(); ++j) {
      const Run& rb = runs[j];
      if (!is_object[rb.label]) continue;
      // The look back from B ends at a run beyond reach, at a run of B itself, and at a plane
      // (the table, a wall): a plane is not an occluder, and A is an object region.
      auto ends_search = [&](const Run& r) {
        return rb.begin - r.end - 1 > c.occluded_max_pixels || r.label == rb.label ||
               (r.label && !is_object[r.label]);
      };
      // A cheap look back first: some other object region two or more runs back, with nothing
      // that ends the search in between (the table before B is the common case).
      bool candidate = false;
      for (std::size_t k = j - 1; k-- > 0;) {
        if (ends_search(runs[k + 1])) break;
        const std::uint16_t la = runs[k].label;
        if (la && is_object[la] && la != rb.label) {
          candidate = true;
          break;
        }
      }
      if (!candidate) continue;
      Eigen::Vector3d pb, nb;
      if (!end_of(rb, true, origin, stride, pb, nb)) continue;
      const double margin = 0.01 + 3.0 * kinect_sigma_z(pb.z());
      // Depth of B's surface (the plane through pb with normal nb) on pixel i's ray.
      auto surface_z = [&](std::size_t i) {
        const Eigen::Vector3d ray(P[i].x / P[i].z, P[i].y / P[i].z, 1.0);
        const double den = nb.dot(ray);
        return std::abs(den) < 1e-3 ? -1.0 : nb.dot(pb) / den;
      };
      std::size_t front = 0, front_object = 0, invalid = 0;
      for (std::size_t k = j; k-- > 0;) {
        const Run& r = runs[k];
        if (ends_search(r)) break;
        const int rlen = r.end - r.begin + 1;
        const bool neutral = r.label == 0 && rlen <= 3;
        std::size_t valid = 0, ahead = 0;
        for (int t = r.begin; t <= r.end; ++t) {
          const std::size_t i = origin + stride * static_cast<std::size_t>(t);
          if (!P[i].valid()) continue;
          ++valid;
          const double z = surface_z(i);
          if (z > 0 && P[i].z < z - margin) ++ahead;
          // More than a tenth of the run is not in front: it cannot be an occluder any more.
          if (!neutral && 10 * (valid - ahead) > static_cast<std::size_t>(rlen)) break;
        }
        const bool in_front = valid > 0 && 10 * ahead >= 9 * valid;
        if (in_front || valid == 0 || neutral) {
          front += ahead;
          if (r.label && is_object[r.label]) front_object += ahead;
          invalid += static_cast<std::size_t>(rlen) - valid;
          continue;
        }
        // The first run not in front: A, if an object region other than B behind a real gap.
        if (!is_object[r.label] || front_object < 3 || invalid > 2 * front) break;
        Eigen::Vector3d pa, na;
        if (!end_of(r, false, origin, stride, pa, na)) break;
        if ((pa - pb).norm() > c.occluded_max_gap) break;
        Bridge& br = bridges[key(r.label, rb.label)];
        ++br.lines;
        const double gap = (pa - pb).norm();
        const double tol = 0.008 + 2.0 * kinect_sigma_z(std::max(pa.z(), pb.z())) + 0.1 * gap;
        if (na.dot(nb) > cos_max && std::abs(na.dot(pb - pa)) < tol &&
            std::abs(nb.dot(pa - pb)) < tol) {
          ++br.consistent;
        } else if (corner_max_cos < 1.0 && std::abs(na.dot(nb)) < corner_max_cos &&
                   convex_corner_between(pa, na, pb, nb, tol) &&
                   corner_hidden(r.end + 1, rb.begin, origin, stride, pa, na, pb, nb, margin)) {
          ++br.consistent;
          ++br.corner;
        }
        break;
      }
    }
  };
  // Rows as they are read; columns gathered in the same row-major pass (reading the labels down
  // each column separately costs a cache line per pixel).
  // Reused across calls on one thread (no allocation per frame after the first).
  thread_local std::vector<std::vector<Run>> columns;
  columns.resize(static_cast<std::size_t>(w));
  for (auto& col : columns) col.clear();
  // The run open in each column: its label and first row (label 0 from row 0 to begin with).
  std::vector<std::uint16_t> open_label(static_cast<std::size_t>(w), 0);
  std::vector<int> open_begin(static_cast<std::size_t>(w), 0);
  std::vector<Run> row;
  for (int y = 0; y < h; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    row.clear();
    const std::uint16_t* lrow = labels.data() + o;
    std::uint16_t* open_l = open_label.data();
    int row_begin = 0;
    for (int x = 0; x < w; ++x) {
      // 16 pixels that continue both their row's run and their columns' runs: nothing to do
      // (the common case inside regions; fixed-size memcmp compiles to vector compares).
      while (x > 0 && x + 16 <= w && std::memcmp(lrow + x, open_l + x, 32) == 0 &&
             std::memcmp(lrow + x - 1, lrow + x, 32) == 0) {
        x += 16;
      }
      if (x >= w) break;
      const std::uint16_t l = lrow[x];
      if (x > 0 && l != lrow[x - 1]) {
        add_run(row, lrow[x - 1], row_begin, x - 1);
        row_begin = x;
      }
      if (l == open_l[x]) continue;
      if (y > 0) {
        add_run(columns[static_cast<std::size_t>(x)], open_l[x],
                open_begin[static_cast<std::size_t>(x)], y - 1);
      }
      open_l[x] = l;
      open_begin[static_cast<std::size_t>(x)] = y;
    }
    add_run(row, lrow[w - 1], row_begin, w - 1);
    bridge_line(row, o, 1);
  }
  for (int x = 0; x < w; ++x) {
    auto& col = columns[static_cast<std::size_t>(x)];
    add_run(col, open_label[static_cast<std::size_t>(x)], open_begin[static_cast<std::size_t>(x)],
            h - 1);
    bridge_line(col, static_cast<std::size_t>(x), static_cast<std::size_t>(w));
  }
  // Faces that meet at a hidden corner are the sides of one box only when their tops are at one
  // height (against gravity; the 99th percentile of each region's heights). Two objects on
  // either side of an occluder can have faces that meet at a convex corner behind it too
  // (synth:124's box and book, tops 16 mm apart). Scans the frame, but only for the rare pair
  // that needs its corner lines.
  auto same_top = [&](const Eigen::Vector3d& g, std::uint16_t a, std::uint16_t b) {
    std::vector<float> ha, hb;
    const Eigen::Vector3f up = -g.cast<float>();
    for (std::size_t i = 0; i < labels.size(); ++i) {
      if ((labels[i] != a && labels[i] != b) || !P[i].valid()) continue;
      const float ht = up.dot(Eigen::Vector3f(P[i].x, P[i].y, P[i].z));
      (labels[i] == a ? ha : hb).push_back(ht);
    }
    if (ha.empty() || hb.empty()) return false;
    const double ta = segment_detail::quantile(ha, 0.99);
    const double tb = segment_detail::quantile(hb, 0.99);
    return std::abs(ta - tb) < c.occluded_corner_top;
  };
  UnionFind join(L);
  bool any = false;
  for (const auto& [k, br] : bridges) {
    if (br.consistent < static_cast<std::uint32_t>(c.occluded_min_lines) ||
        2 * br.consistent < br.lines) {
      continue;
    }
    if (std::count(touching.begin(), touching.end(), k) >= 5) continue;
    const auto a = static_cast<std::uint16_t>(k >> 16), b = static_cast<std::uint16_t>(k & 0xffffu);
    const std::uint32_t flat = br.consistent - br.corner;
    if ((flat < static_cast<std::uint32_t>(c.occluded_min_lines) || 2 * flat < br.lines) &&
        !(gravity && same_top(*gravity, a, b))) {
      continue;
    }
    join.unite(a, b);
    any = true;
  }
  if (!any) return;
  for (auto& l : labels) l = static_cast<std::uint16_t>(join.find(l));
}
}  // namespace

namespace {
Segmentation segment_core(const SegmenterConfig& c, const DepthStageResult& d, const RgbImage& rgb,
                          std::size_t frame_valid_pixels, EdgeSamples* samples = nullptr,
                          RegionSamples* region_samples = nullptr);
}  // namespace

Segmenter::Segmenter(const Calibration& calibration, SegmenterConfig config)
    : calib_(calibration), config_(config), depth_(calibration, config.depth) {}

Segmentation Segmenter::segment(const Frame& frame) const {
  const DepthStageResult d = depth_.process(frame);
  return segment(d, frame.rgb() ? *frame.rgb() : RgbImage{});
}

Segmentation Segmenter::segment(const DepthStageResult& d, const RgbImage& rgb) const {
  return segment_core(config_, d, rgb, 0);
}

RegionSamples Segmenter::region_samples(const Frame& frame) const {
  const DepthStageResult d = depth_.process(frame);
  RegionSamples samples;
  (void)segment_core(config_, d, frame.rgb() ? *frame.rgb() : RgbImage{}, 0, nullptr, &samples);
  return samples;
}

EdgeSamples Segmenter::edge_samples(const Frame& frame) const {
  const DepthStageResult d = depth_.process(frame);
  EdgeSamples samples;
  samples.width = d.cloud.width();
  samples.height = d.cloud.height();
  (void)segment_core(config_, d, frame.rgb() ? *frame.rgb() : RgbImage{}, 0, &samples);
  return samples;
}

namespace {

/// The segmentation of one depth stage result. `frame_valid_pixels` (when nonzero) is the valid
/// pixel count of the whole frame when `d` is a crop of it, for the plane_share test.
Segmentation segment_core(const SegmenterConfig& c, const DepthStageResult& d, const RgbImage& rgb,
                          std::size_t frame_valid_pixels, EdgeSamples* samples,
                          RegionSamples* region_samples) {
  const int w = d.cloud.width(), h = d.cloud.height();
  const std::size_t n = d.cloud.size();
  const Point3f* P = d.cloud.data();
  const Point3f* N = d.normals.empty() ? nullptr : d.normals.data();
  auto at = [w](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  auto depth_ok = [&](const Point3f& a, const Point3f& b) {
    const double z = std::min(a.z, b.z);
    return std::abs(a.z - b.z) < c.depth_abs + c.depth_rel * z * z;
  };
  auto has_normal = [&](std::size_t i) { return N != nullptr && N[i].valid(); };

  // 1. The dominant plane: pixels on it (distance and normal) in large connected pieces.
  std::vector<std::uint8_t> on_plane(n, 0);
  std::vector<std::uint8_t> usable(n, 0);
  if (N != nullptr) {
    for (std::size_t i = 0; i < n; ++i) {
      usable[i] = static_cast<std::uint8_t>(P[i].valid() & N[i].valid());
    }
  }
  std::optional<PlaneFit> plane;
  if (d.plane) {
    plane = d.plane;
  } else if (N) {
    plane = dominant_plane(d.cloud, d.normals);
  }
  if (plane) {
    const auto cos_max = static_cast<float>(std::cos(c.plane_angle_deg * kPi / 180.0));
    const auto pnx = static_cast<float>(plane->normal.x());
    const auto pny = static_cast<float>(plane->normal.y());
    const auto pnz = static_cast<float>(plane->normal.z());
    const auto off = static_cast<float>(plane->offset);
    const auto dist0 = static_cast<float>(c.plane_distance);
    for (std::size_t i = 0; i < n; ++i) {
      if (!usable[i]) continue;
      const float dist = pnx * P[i].x + pny * P[i].y + pnz * P[i].z + off;
      const float dot = pnx * N[i].x + pny * N[i].y + pnz * N[i].z;
      const float dz = P[i].z - 0.4f;
      const float sigma = 0.0012f + 0.0019f * dz * dz;
      on_plane[i] = std::abs(dist) < dist0 + 2.0f * sigma && dot > cos_max ? 1 : 0;
    }
  }

  // 1b. Flat objects lying on the plane (a plate, a book, a tray's floor seen from above) have the
  //     plane's normal and are within its distance tolerance: pieces of the plane raised above
  //     the pixels around them by a step are not plane. Candidates are plane pixels higher than
  //     raised_height + sigma_z; a connected piece of them is cut out when its border stands
  //     above the plane pixels next to it (across up to kRaisedGap pixels of rim) by more than
  //     step_height + sigma_z on average. A gently tilted or bent table rises without a step.
  if (plane && c.raised_height > 0) {
    const auto pnx = static_cast<float>(plane->normal.x());
    const auto pny = static_cast<float>(plane->normal.y());
    const auto pnz = static_cast<float>(plane->normal.z());
    const auto off = static_cast<float>(plane->offset);
    auto height = [&](std::size_t i) { return pnx * P[i].x + pny * P[i].y + pnz * P[i].z + off; };
    auto sigma = [&](std::size_t i) {
      const float dz = P[i].z - 0.4f;
      return 0.0012f + 0.0019f * dz * dz;
    };
    const auto h0 = static_cast<float>(c.raised_height);
    const auto st = static_cast<float>(c.step_height);
    // 0 = not a candidate, 1 = candidate not yet visited, 2+ = visited.
    std::vector<std::uint8_t> cand(n, 0);
    std::size_t ncand = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (on_plane[i] && height(i) > h0 + sigma(i)) {
        cand[i] = 1;
        ++ncand;
      }
    }
    if (ncand > 0) {
      constexpr int kRaisedGap = 6;
      std::vector<std::uint32_t> comp;
      for (std::size_t s0 = 0; s0 < n; ++s0) {
        // The next candidate not yet visited (memchr: most of the frame is not a candidate).
        const void* next = std::memchr(cand.data() + s0, 1, n - s0);
        if (next == nullptr) break;
        s0 = static_cast<std::size_t>(static_cast<const std::uint8_t*>(next) - cand.data());
        comp.clear();
        comp.push_back(static_cast<std::uint32_t>(s0));
        cand[s0] = 2;
        for (std::size_t q = 0; q < comp.size(); ++q) {
          const std::size_t i = comp[q];
          const int x = static_cast<int>(i % static_cast<std::size_t>(w)), y = static_cast<int>(i / static_cast<std::size_t>(w));
          auto visit = [&](std::size_t j) {
            if (cand[j] == 1 && depth_ok(P[i], P[j])) {
              cand[j] = 2;
              comp.push_back(static_cast<std::uint32_t>(j));
            }
          };
          if (x > 0) visit(i - 1);
          if (x + 1 < w) visit(i + 1);
          if (y > 0) visit(i - static_cast<std::size_t>(w));
          if (y + 1 < h) visit(i + static_cast<std::size_t>(w));
        }
        if (comp.size() < c.min_patch_pixels) continue;
        double sum_step = 0, sum_h = 0, sum_sigma = 0;
        std::size_t pairs = 0;
        for (const std::uint32_t i : comp) {
          const int x = static_cast<int>(i % static_cast<std::size_t>(w)), y = static_cast<int>(i / static_cast<std::size_t>(w));
          const float hi = height(i);
          sum_h += hi;
          sum_sigma += sigma(i);
          const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
          for (int k = 0; k < 4; ++k) {
            for (int r = 1; r <= kRaisedGap; ++r) {
              const int xx = x + dx[k] * r, yy = y + dy[k] * r;
              if (xx < 0 || yy < 0 || xx >= w || yy >= h) break;
              const std::size_t j = at(xx, yy);
              if (cand[j] != 0) break;  // the same piece (or another raised one)
              if (!on_plane[j]) continue;  // a rim or a hole between them
              sum_step += hi - height(j);
              ++pairs;
              break;
            }
          }
        }
        const double m_sigma = sum_sigma / static_cast<double>(comp.size());
        const double raised =
            pairs >= 10 ? sum_step / static_cast<double>(pairs) : sum_h / static_cast<double>(comp.size());
        if (raised > st + m_sigma) {
          for (const std::uint32_t i : comp) on_plane[i] = 0;
        }
      }
    }
  }

  // 2. Smooth patches over the remaining pixels: one raster pass of union-find (each pixel joins
  //    its left and upper neighbours; roots are the smallest index, so one forward pass
  //    flattens the forest).
  const auto cos_smooth = static_cast<float>(std::cos(c.smooth_angle_deg * kPi / 180.0));
  const auto cos_crease = static_cast<float>(std::cos(c.crease_angle_deg * kPi / 180.0));
  const auto dabs = static_cast<float>(c.depth_abs);
  const auto drel = static_cast<float>(c.depth_rel);
  auto depth_okf = [&](const Point3f& a, const Point3f& b) {
    const float z = std::min(a.z, b.z);
    return std::abs(a.z - b.z) < dabs + drel * z * z;
  };
  auto dotf = [&](std::size_t i, std::size_t j) {
    return N[i].x * N[j].x + N[i].y * N[j].y + N[i].z * N[j].z;
  };
  const int B = c.crease_baseline;
  std::vector<std::uint32_t> parent(n);
  auto find = [&](std::uint32_t a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  // Raster union-find: pixel j (parent[j] == j) joins its left and upper neighbours where
  // `left` and `up` say so; the root is the smaller index.
  auto link = [&](std::size_t j, bool left, bool up) {
    if (left) parent[j] = find(static_cast<std::uint32_t>(j - 1));
    if (up) {
      const std::uint32_t ru = find(static_cast<std::uint32_t>(j - static_cast<std::size_t>(w)));
      if (!left) {
        parent[j] = ru;
      } else if (ru != parent[j]) {
        const std::uint32_t lo = std::min(ru, parent[j]), hi = std::max(ru, parent[j]);
        parent[hi] = lo;
        parent[j] = lo;
      }
    }
  };
  for (int y = 0; y < h; ++y) {
    const bool wide_v = y - 1 - B >= 0 && y + B < h;
    for (int x = 0; x < w; ++x) {
      const std::size_t j = at(x, y);
      parent[j] = static_cast<std::uint32_t>(j);
      if (!usable[j]) continue;
      // `i` is the earlier neighbour, `step` its offset; a crease is looked for on a wider
      // baseline (crease_baseline pixels either side) because the normals turn gradually across
      // a fold and adjacent pixels alone would let a patch leak round it.
      auto joins = [&](std::size_t i, std::size_t step, bool wide_ok) {
        if (!usable[i] || on_plane[i] != on_plane[j]) return false;
        if (!depth_okf(P[i], P[j])) return false;
        if (!on_plane[j]) {
          if (dotf(i, j) < cos_smooth) return false;
          if (wide_ok) {
            const std::size_t a = i - step * static_cast<std::size_t>(B);
            const std::size_t b = j + step * static_cast<std::size_t>(B);
            if (usable[a] && usable[b] && dotf(a, b) < cos_crease) return false;
          }
        }
        return true;
      };
      const bool left = x > 0 && joins(j - 1, 1, x - 1 - B >= 0 && x + B < w);
      const bool up = y > 0 && joins(j - static_cast<std::size_t>(w), static_cast<std::size_t>(w), wide_v);
      link(j, left, up);
    }
  }
  for (std::size_t i = 0; i < n; ++i) parent[i] = parent[parent[i]];
  // Compact patch ids (in raster order of first pixel) and statistics.
  std::vector<std::uint32_t> patch(n, kNone);
  std::vector<PatchAcc> acc;
  std::vector<std::uint8_t> patch_plane;
  // The sums of the current run of pixels of one patch are kept in registers (loaded from and
  // stored back to acc when the patch changes): the same additions in the same order as
  // accumulating in acc directly, without a load and store per sum and pixel.
  std::uint32_t cur = kNone;
  RunSums run;
  for (std::size_t i = 0; i < n; ++i) {
    if (!usable[i]) continue;
    const std::uint32_t r = parent[i];
    std::uint32_t p;
    if (r == i) {
      p = static_cast<std::uint32_t>(acc.size());
      acc.emplace_back();
      patch_plane.push_back(on_plane[i]);
    } else {
      p = patch[r];
    }
    patch[i] = p;
    if (p != cur) {
      if (cur != kNone) run.store(acc[cur]);
      cur = p;
      run.load(acc[p]);
    }
    run.add(P[i], N[i]);
  }
  if (cur != kNone) run.store(acc[cur]);
  std::size_t np = acc.size();
  std::vector<PatchStats> stats;
  // Room for step 2b's orphan patches (at most one per orphan_patch_pixels pixels): adding them
  // must not move the statistics of tens of thousands of patches (megabytes, new pages).
  const std::size_t orphan_room = c.orphan_patch_pixels > 0 ? n / c.orphan_patch_pixels + 1 : 0;
  stats.reserve(np + orphan_room);
  stats.resize(np);
  patch_plane.reserve(np + orphan_room);
  for (std::size_t p = 0; p < np; ++p) {
    const PatchAcc& a = acc[p];
    PatchStats& s = stats[p];
    s.pixels = a.pixels;
    s.sum_p = Eigen::Vector3d(a.sp[0], a.sp[1], a.sp[2]);
    s.sum_n = Eigen::Vector3d(a.sn[0], a.sn[1], a.sn[2]);
    s.sum_pp << a.spp[0], a.spp[1], a.spp[2], a.spp[1], a.spp[3], a.spp[4], a.spp[2], a.spp[4],
        a.spp[5];
    s.lo = Eigen::Vector3d(a.lo[0], a.lo[1], a.lo[2]);
    s.hi = Eigen::Vector3d(a.hi[0], a.hi[1], a.hi[2]);
  }
  // Noise leaves many tiny patches between the real surfaces; their pixels go to the nearest
  // large patch by breadth-first growth over depth-continuous neighbours (never across a depth
  // jump), so the large patches become neighbours and the merge step sees real boundaries. The
  // statistics stay those of the core pixels. Only pixels with a claimable neighbour seed the
  // queue (the others never claim anything); entries are packed (x, y).
  // Chromaticity (r, g over r + g + b, 0..255) of the RGB guide, where bright enough to be
  // stable: growth does not cross a colour edge between two such pixels (an orange plate on a
  // blue box, whose 1.5 cm rim the depth alone does not separate from the box at 1 m).
  // With growth_chroma_first the growth first claims only the pixels of the claimer's colour:
  // the band of such pixels between two patches (a yellow plate's side band over a pale blue
  // box, 0.18 apart, synth:13) goes to the patch of its colour, not half to each.
  std::vector<std::uint16_t> chroma;
  const bool use_colour = c.growth_chroma > 0 && !rgb.empty() && rgb.width() == w && rgb.height() == h;
  constexpr std::uint16_t kDark = 0xffff, kUnknown = 0xfffe;
  // Computed when first needed: growth visits a small share of the frame.
  if (use_colour) chroma.assign(n, kUnknown);
  const Rgb8* C = use_colour ? rgb.data() : nullptr;
  const int dark = 3 * c.growth_chroma_min_level;
  auto chroma_of = [&](std::size_t i) {
    if (chroma[i] == kUnknown) {
      const int sum = C[i].r + C[i].g + C[i].b;
      if (sum < dark) {
        chroma[i] = kDark;
      } else {
        const float k = 255.0f / static_cast<float>(sum);
        const int r = static_cast<int>(static_cast<float>(C[i].r) * k);
        const int g = static_cast<int>(static_cast<float>(C[i].g) * k);
        chroma[i] = static_cast<std::uint16_t>((std::min(r, 253) << 8) | g);
      }
    }
    return chroma[i];
  };
  // The tolerance of the pass (growth_chroma_first, then growth_chroma); dark pixels match any
  // colour except in the first pass.
  int chroma_max = 0;
  bool first_pass = false;
  // chroma[] of a claimed pixel too dark to have a colour becomes its claimer's, so dark
  // pixels (print, shadow) do not bridge two colours.
  auto same_colour = [&](std::size_t i, std::size_t j) {
    if (!use_colour) return true;
    const std::uint16_t a = chroma_of(i), b = chroma_of(j);
    if (a == kDark || b == kDark) return !first_pass;
    return std::abs((a >> 8) - (b >> 8)) + std::abs((a & 0xff) - (b & 0xff)) <= chroma_max;
  };
  {
    // open[j]: a pixel the growth may claim (no patch, a point). A pixel with no open
    // neighbour cannot seed the queue, so only pixels next to one are tested in full.
    std::vector<std::uint8_t> tiny(np);
    for (std::size_t p = 0; p < np; ++p) tiny[p] = stats[p].pixels < c.min_patch_pixels ? 1 : 0;
    std::vector<std::uint8_t> open(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint32_t p = patch[i];
      if (p != kNone && tiny[p]) patch[i] = p = kNone;
      open[i] = p == kNone && P[i].valid() ? 1 : 0;
    }
    auto claimable = [&](std::size_t i, std::size_t j) {
      return patch[j] == kNone && P[j].valid() && on_plane[j] == on_plane[i] &&
             depth_okf(P[i], P[j]) && same_colour(i, j);
    };
    std::vector<std::uint32_t> queue;
    queue.reserve(n / 4);
    const std::vector<std::uint8_t> none(static_cast<std::size_t>(w), 0);
    std::vector<std::uint8_t> near(static_cast<std::size_t>(w), 0);
    // Two passes (growth_chroma_first): pixels of the claimer's colour first, then the rest.
    const bool colour_first = use_colour && c.growth_chroma_first > 0;
    for (int pass = colour_first ? 0 : 1; pass < 2; ++pass) {
      first_pass = pass == 0;
      chroma_max = static_cast<int>((first_pass ? c.growth_chroma_first : c.growth_chroma) * 255.0);
      queue.clear();
      for (int y = 0; y < h; ++y) {
        // near[x]: an open pixel left of, right of, above or below (x, y).
        const std::uint8_t* o = open.data() + at(0, y);
        const std::uint8_t* up = y > 0 ? o - w : none.data();
        const std::uint8_t* down = y + 1 < h ? o + w : none.data();
        for (int x = 1; x + 1 < w; ++x) {
          near[static_cast<std::size_t>(x)] =
              static_cast<std::uint8_t>(o[x - 1] | o[x + 1] | up[x] | down[x]);
        }
        near[0] = static_cast<std::uint8_t>((w > 1 ? o[1] : 0) | up[0] | down[0]);
        if (w > 1) {
          near[static_cast<std::size_t>(w - 1)] =
              static_cast<std::uint8_t>(o[w - 2] | up[w - 1] | down[w - 1]);
        }
        for (int x = 0; x < w; ++x) {
          x = next_nonzero(near.data(), x, w);  // most pixels have no open neighbour
          if (x == w) break;
          const std::size_t i = at(x, y);
          if (patch[i] == kNone) continue;
          if ((x > 0 && claimable(i, i - 1)) || (x + 1 < w && claimable(i, i + 1)) ||
              (y > 0 && claimable(i, i - static_cast<std::size_t>(w))) ||
              (y + 1 < h && claimable(i, i + static_cast<std::size_t>(w)))) {
            queue.push_back(static_cast<std::uint32_t>(x) | (static_cast<std::uint32_t>(y) << 16));
          }
        }
      }
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const int x = static_cast<int>(queue[q] & 0xffffu);
        const int y = static_cast<int>(queue[q] >> 16);
        const std::size_t i = at(x, y);
        auto grow = [&](std::size_t j, int xx, int yy) {
          if (!claimable(i, j)) return;
          patch[j] = patch[i];
          open[j] = 0;
          if (use_colour && chroma_of(j) == kDark) chroma[j] = chroma_of(i);
          queue.push_back(static_cast<std::uint32_t>(xx) | (static_cast<std::uint32_t>(yy) << 16));
        };
        if (x > 0) grow(i - 1, x - 1, y);
        if (x + 1 < w) grow(i + 1, x + 1, y);
        if (y > 0) grow(i - static_cast<std::size_t>(w), x, y - 1);
        if (y + 1 < h) grow(i + static_cast<std::size_t>(w), x, y + 1);
      }
    }
  }
  // 2b. Orphans: valid pixels the growth left without a patch (the curved side of a small can,
  //     whose normals turn too fast for a patch of min_patch_pixels, behind a colour edge from
  //     its lid) that form a depth-continuous piece of at least orphan_patch_pixels are a patch
  //     of their own, with the statistics of all their pixels (normals where there are some).
  if (c.orphan_patch_pixels > 0) {
    // Union-find over the orphans alone (their entries of `parent` are reset as they are met in
    // raster order; other pixels' entries are not read).
    auto orphan = [&](std::size_t i) { return patch[i] == kNone && P[i].valid(); };
    std::vector<std::uint32_t> orphans;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const std::size_t j = at(x, y);
        if (!orphan(j)) continue;
        orphans.push_back(static_cast<std::uint32_t>(j));
        parent[j] = static_cast<std::uint32_t>(j);
        auto joins = [&](std::size_t i) {
          return orphan(i) && on_plane[i] == on_plane[j] && depth_okf(P[i], P[j]);
        };
        const bool left = x > 0 && joins(j - 1);
        const bool up = y > 0 && joins(j - static_cast<std::size_t>(w));
        link(j, left, up);
      }
    }
    // A root is its piece's smallest index, so its first pixel in raster order: once every
    // root is known, the root's entry of `parent` can hold the piece's slot, written before any
    // other pixel of the piece reads it.
    std::vector<std::uint32_t> root(orphans.size());
    for (std::size_t k = 0; k < orphans.size(); ++k) root[k] = find(orphans[k]);
    std::vector<std::uint32_t> size;
    for (std::size_t k = 0; k < orphans.size(); ++k) {
      if (orphans[k] == root[k]) {
        parent[root[k]] = static_cast<std::uint32_t>(size.size());
        size.push_back(0);
      }
      ++size[parent[root[k]]];
    }
    // The pieces of orphan_patch_pixels or more, their statistics; then those that stand clear
    // of the dominant plane become patches (the band of pixels along an object's foot, between
    // a can and the table, is none).
    std::vector<std::uint32_t> piece(size.size(), kNone);
    std::vector<PatchStats> pieces;
    std::vector<std::uint32_t> first;  // a pixel of each piece
    for (std::size_t k = 0; k < orphans.size(); ++k) {
      const std::uint32_t sl = parent[root[k]];
      if (size[sl] < c.orphan_patch_pixels) continue;
      if (piece[sl] == kNone) {
        piece[sl] = static_cast<std::uint32_t>(pieces.size());
        pieces.emplace_back();
        first.push_back(orphans[k]);
      }
      const std::size_t i = orphans[k];
      PatchStats& st = pieces[piece[sl]];
      const Eigen::Vector3d q(P[i].x, P[i].y, P[i].z);
      ++st.pixels;
      st.sum_p += q;
      st.sum_pp += q * q.transpose();
      st.lo = st.lo.cwiseMin(q);
      st.hi = st.hi.cwiseMax(q);
      if (has_normal(i)) st.sum_n += Eigen::Vector3d(N[i].x, N[i].y, N[i].z);
    }
    std::vector<std::uint32_t> id(pieces.size(), kNone);
    for (std::size_t q = 0; q < pieces.size(); ++q) {
      if (plane &&
          plane->normal.dot(pieces[q].centroid()) + plane->offset < c.orphan_patch_height) {
        continue;
      }
      id[q] = static_cast<std::uint32_t>(stats.size());
      stats.push_back(pieces[q]);
      patch_plane.push_back(on_plane[first[q]]);
    }
    for (std::size_t k = 0; k < orphans.size(); ++k) {
      const std::uint32_t q = piece[parent[root[k]]];
      if (q == kNone || id[q] == kNone) continue;
      patch[orphans[k]] = id[q];
    }
    np = stats.size();
  }

  // 3. The patch adjacency graph.
  std::unordered_map<std::uint64_t, Edge> edges;
  edges.reserve(np * 4);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = at(x, y);
      if (patch[i] == kNone) continue;
      // The nearest labelled pixel within kGap to the right and below: patches separated by a
      // thin band without normals (a rim, a fold) are still neighbours.
      auto visit = [&](std::size_t step, int room) {
        for (int k = 1; k <= std::min(kGap, room); ++k) {
          const std::size_t j = i + step * static_cast<std::size_t>(k);
          if (patch[j] == kNone) continue;
          if (patch[j] == patch[i]) return;
          Edge& e = edges[edge_key(patch[i], patch[j])];
          ++e.pairs;
          const float sgn = patch[i] < patch[j] ? 1.0f : -1.0f;
          e.across[0] += sgn * (P[i].x - P[j].x);
          e.across[1] += sgn * (P[i].y - P[j].y);
          e.across[2] += sgn * (P[i].z - P[j].z);
          const double z = std::min(P[i].z, P[j].z);
          if (std::abs(P[i].z - P[j].z) < k * (c.depth_abs + c.depth_rel * z * z)) {
            ++e.continuous;
            e.across_continuous[0] += sgn * (P[i].x - P[j].x);
            e.across_continuous[1] += sgn * (P[i].y - P[j].y);
            e.across_continuous[2] += sgn * (P[i].z - P[j].z);
          }
          if (use_colour) {
            const std::uint16_t ci = chroma_of(i), cj = chroma_of(j);
            if (ci != kDark && cj != kDark) {
              const std::uint16_t lo = patch[i] < patch[j] ? ci : cj, hi = patch[i] < patch[j] ? cj : ci;
              ++e.coloured;
              e.chroma[0] += static_cast<float>(lo >> 8);
              e.chroma[1] += static_cast<float>(lo & 0xff);
              e.chroma[2] += static_cast<float>(hi >> 8);
              e.chroma[3] += static_cast<float>(hi & 0xff);
            }
          }
          return;
        }
      };
      visit(1, w - 1 - x);
      visit(static_cast<std::size_t>(w), h - 1 - y);
    }
  }

  // planar: the plane fit's residual is small (steps and folds); face: also at least
  // planar_min_width pixels wide (folds only). A strip of pixels lies on a line, which fits any
  // plane: the width is that of a rectangle with the patch's pixel count and its aspect ratio,
  // sqrt(pixels x L / W) with L / W = sqrt(lambda_max / lambda_mid) of its 3D scatter.
  // The plane-fit tolerance at depth z (planar_rms + 1.5 sigma_z): for a patch, for a group
  // (step 4c), and scaled by fold_fit / group_fold_fit for two of them (one_plane below).
  auto plane_tolerance = [&](double z) { return c.planar_rms + 1.5 * kinect_sigma_z(z); };
  std::vector<std::uint8_t> planar(np, 0), face(np, 0), wide(np, 0);
  // A patch's RMS distance to its plane over plane_tolerance (a feature of the learned veto).
  std::vector<double> rms_ratio(np, 0.0);
  for (std::uint32_t p = 0; p < np; ++p) {
    const PatchStats& st = stats[p];
    if (st.pixels < c.min_patch_pixels) continue;
    const Eigen::Vector3d ev = st.scatter_eigenvalues();
    const double rms = std::sqrt(ev(0)), tolerance = plane_tolerance(st.centroid().z());
    planar[p] = rms < tolerance ? 1 : 0;
    rms_ratio[p] = rms / tolerance;
    const double width =
        ev(2) > 0.0 ? std::sqrt(static_cast<double>(st.pixels) * std::sqrt(ev(1) / ev(2))) : 0.0;
    wide[p] = width >= c.planar_min_width ? 1 : 0;
    face[p] = planar[p] && wide[p] ? 1 : 0;
  }

  // 4. Merge patches into objects. Each edge is classified once: mergeable (convex or flat and
  //    depth-continuous), concave (never inside one object), or neither.
  const auto colour_edge = static_cast<float>(kColourEdge);
  const double cos_flat = std::cos(c.flat_angle_deg * kPi / 180.0);
  // The contact coplanar pieces need (step 4's partial-contact rule and step 4c); 0 in the
  // config: occlusion_contact, as for any other boundary.
  const double coplanar_contact = c.coplanar_contact > 0 ? c.coplanar_contact : c.occlusion_contact;
  const double concave_tol = std::sin(c.concave_tolerance_deg * kPi / 180.0);
  struct Candidate {
    std::uint32_t a, b;
    double strength;
  };
  std::vector<Candidate> merges;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> concave;
  // Each edge's verdict by the rules: concave (never inside one object) and whether its contact
  // allows a merge; the learned veto (edge_model) may overturn the first before the verdicts
  // become the concave list and the merge candidates.
  struct Verdict {
    std::uint32_t a, b;
    bool tiny, concave, contact_ok;
    double strength;
  };
  std::vector<Verdict> verdicts;
  verdicts.reserve(edges.size());
  // The veto and its training samples read these measures of every edge between two patches of
  // min_patch_pixels or more (EdgeFeatures, in edge_model.hpp's order), one per such verdict.
  const bool learned = c.edge_model != nullptr || samples != nullptr;
  std::vector<EdgeFeatures> features;
  // Two planar patches that both fit the plane of their union are pieces of one face, not the
  // two sides of a fold: a face cut into patches by noise (synth:55's box: 26-181 pixels,
  // normals 11-29 degrees apart) reads as slightly concave there. The test: the larger of the two
  // patches' RMS distances to the union's plane (one_plane_rms) below fold_fit x (planar_rms +
  // 1.5 sigma_z). `fit` is fold_fit for patches, group_fold_fit for the groups of step 4c.
  auto fits_at = [&](double rms, double z, double fit) { return rms < fit * plane_tolerance(z); };
  auto one_plane = [&](const PatchStats& sa, const PatchStats& sb, double fit) {
    return fit > 0 &&
           fits_at(one_plane_rms(sa, sb), std::min(sa.centroid().z(), sb.centroid().z()), fit);
  };
  for (const auto& [key, e] : edges) {
    const auto a = static_cast<std::uint32_t>(key >> 32);
    const auto b = static_cast<std::uint32_t>(key & 0xffffffffu);
    if (patch_plane[a] || patch_plane[b]) continue;
    const PatchStats& sa = stats[a];
    const PatchStats& sb = stats[b];
    const bool tiny = sa.pixels < c.min_patch_pixels || sb.pixels < c.min_patch_pixels;
    const double contact = static_cast<double>(e.continuous) / static_cast<double>(e.pairs);
    const Eigen::Vector3d na = sa.normal(), nb = sb.normal();
    const Eigen::Vector3d dcen = sa.centroid() - sb.centroid();
    const double dn = dcen.norm();
    const double convexity = dn > 1e-9 ? (na - nb).dot(dcen / dn) : 0.0;
    const bool flat = na.dot(nb) > cos_flat;
    // The union's RMS (one_plane_rms) at most once per edge: the fold_fit test and the learned
    // veto's features both read it.
    const double z_near = std::min(sa.centroid().z(), sb.centroid().z());
    std::optional<double> union_rms;
    auto rms_of_union = [&] {
      if (!union_rms) union_rms = one_plane_rms(sa, sb);
      return *union_rms;
    };
    // Whether the two planar patches fit one plane (fold_fit), computed at most once per edge:
    // the fold, parallel-face and colour tests below each ask.
    int fits = -1;
    auto fit_one_plane = [&] {
      if (fits < 0) {
        fits =
            planar[a] && planar[b] && c.fold_fit > 0 && fits_at(rms_of_union(), z_near, c.fold_fit)
                ? 1
                : 0;
      }
      return fits == 1;
    };
    // A concave fold separates objects only when one side is planar (a box face, a table, a
    // book); a concavity between two curved patches is the inside of one object (a bowl, a mug).
    // The same criterion on the boundary itself: the mean offset between the pixels on either
    // side (a few millimetres across the fold) instead of the centroids, which for large or
    // irregular patches can lie anywhere. Concave by either is concave. (The same measure over
    // the depth-continuous pairs only is the partial-contact rule's, below.)
    auto convexity_along = [&](const Eigen::Vector3d& offset) {
      const double len = offset.norm();
      return len > 1e-9 ? (na - nb).dot(offset / len) : 0.0;
    };
    const Eigen::Vector3d across(e.across[0], e.across[1], e.across[2]);
    const double local = convexity_along(across);
    bool is_concave = !flat && (convexity < -concave_tol || local < -concave_tol) &&
                      (face[a] || face[b]) && !fit_one_plane();
    // Two parallel planar patches offset along their normal meet at a step (a book lying on a
    // box, a box on a wider box, a lower box beside a higher one): the step between them is the
    // boundary of two objects, like a concave fold.
    double step_ratio = 0;  // the step over its threshold (a feature of the learned veto)
    if (flat && planar[a] && planar[b] && e.pairs > 0) {
      const Eigen::Vector3d nm = (na + nb).normalized();
      const double step = std::abs(nm.dot(across)) / static_cast<double>(e.pairs);
      const double threshold = c.step_height + kinect_sigma_z(z_near);
      step_ratio = step / threshold;
      if (step > threshold) is_concave = true;
    }
    // Two parallel faces that do not fit one plane by the same test are two surfaces too, also
    // where the step along the boundary is below step_height: flush stacked fronts a few
    // millimetres apart or turned by a few degrees (docs/SEGMENTATION.md, "Parallel faces and
    // faces in pieces", session 15). Faces of one object cut by noise fit their union's plane.
    if (c.parallel_face_pixels > 0 && c.fold_fit > 0 && flat && face[a] && face[b] &&
        sa.pixels >= c.parallel_face_pixels && sb.pixels >= c.parallel_face_pixels &&
        !fit_one_plane()) {
      is_concave = true;
    }
    // The mean chromaticities' difference (L1) across the boundary, over the pairs where both
    // pixels have a colour; -1 below 10 such pairs.
    float dc = -1.0f;
    if (e.coloured >= 10) {
      const float m = 1.0f / (255.0f * static_cast<float>(e.coloured));
      dc = std::abs(e.chroma[0] - e.chroma[2]) * m + std::abs(e.chroma[1] - e.chroma[3]) * m;
    }
    // A colour edge: the mean chromaticities on either side of the boundary (pairs where both
    // pixels have a colour, at least half of them) differ by more than colour_edge (L1): two
    // objects, like a concave fold (a yellow book leaning on a purple box at 1.4 m, where the
    // faces fragment and the folds are not found).
    if (colour_edge > 0 && e.coloured >= 10 && 2 * e.coloured >= e.pairs) {
      // Not across a clear convex fold, depth-continuous along at least occlusion_contact of it
      // (both convexity measures above convex_clear): that is an edge of one object whose faces
      // differ in colour (a printed box's front and side, a can's label and lid); two objects
      // in contact rarely meet at one (a thin book lying flush on a box's front edge does:
      // docs/SEGMENTATION.md, "Colour edges at convex folds").
      const bool clear_fold = c.colour_spares_convex_folds && contact >= c.occlusion_contact &&
                              convexity > c.convex_clear && local > c.convex_clear;
      // Nor between two parallel planar patches that fit one plane, depth-continuous along at
      // least occlusion_contact of the boundary: one printed face (a book's cover with a band of
      // another colour; session 15).
      const bool one_face =
          c.colour_spares_one_plane && flat && contact >= c.occlusion_contact && fit_one_plane();
      if (dc > colour_edge && !clear_fold && !one_face) is_concave = true;
    }
    const Eigen::Vector3d across_continuous(e.across_continuous[0], e.across_continuous[1],
                                            e.across_continuous[2]);
    if (learned && !tiny) {
      const auto pairs = static_cast<double>(e.pairs);
      const auto small = static_cast<double>(std::min(sa.pixels, sb.pixels));
      const auto large = static_cast<double>(std::max(sa.pixels, sb.pixels));
      const double angle = std::acos(std::clamp(na.dot(nb), -1.0, 1.0)) * 180.0 / kPi;
      features.push_back(
          {static_cast<float>(angle), static_cast<float>(pairs), static_cast<float>(contact),
           static_cast<float>(convexity), static_cast<float>(local),
           static_cast<float>(convexity_along(across_continuous)), flat ? 1.0f : 0.0f,
           fit_one_plane() ? 1.0f : 0.0f,
           static_cast<float>(rms_of_union() / plane_tolerance(z_near)),
           static_cast<float>(rms_ratio[a]), static_cast<float>(rms_ratio[b]),
           static_cast<float>(step_ratio), dc, static_cast<float>(z_near),
           static_cast<float>(planar[a] + planar[b]), static_cast<float>(face[a] + face[b]),
           static_cast<float>(static_cast<double>(e.coloured) / std::max(1.0, pairs)),
           static_cast<float>(std::log(small)), static_cast<float>(std::log(large))});
    }
    bool contact_ok = e.continuous >= 2 && contact >= c.min_contact;
    // Partly discontinuous and not clearly convex: an occlusion boundary, not a fold. Along a
    // boundary continuous for at least continuous_fold_contact of it, the convexity along it is
    // measured where it is continuous (elsewhere the offset is the depth jump, not the fold).
    // Pieces of one face (parallel, planar, one plane) need only coplanar_contact: an object
    // seen in front of another is not in its plane.
    if (contact_ok && !tiny && contact < c.occlusion_contact &&
        !(flat && contact >= coplanar_contact && fit_one_plane())) {
      const double along = c.continuous_fold_contact > 0 && contact >= c.continuous_fold_contact
                               ? convexity_along(across_continuous)
                               : local;
      if (!(convexity > c.convex_clear && along > c.convex_clear)) contact_ok = false;
    }
    // Tiny patches (crease bands, noise) attach first, then strong contacts.
    verdicts.push_back({a, b, tiny, is_concave, contact_ok,
                        (tiny ? 1e9 : 0.0) + static_cast<double>(e.continuous)});
  }
  // The training samples (Segmenter::edge_samples): the patches and the measures, before any
  // veto.
  if (samples != nullptr) {
    samples->patch.assign(patch.begin(), patch.end());
    samples->edges.clear();
    std::size_t k = 0;
    for (const Verdict& v : verdicts) {
      if (!v.tiny) samples->edges.push_back({v.a, v.b, features[k++]});
    }
  }
  // The learned veto: where the forest finds the two patches one object's (P above edge_same)
  // the edge is not concave, and where it finds them two objects' (P below edge_different) it
  // is (docs/SEGMENTATION.md, "A learned veto on the edge rules").
  if (c.edge_model != nullptr && !features.empty()) {
    const std::vector<float> same = c.edge_model->predict(features);
    std::size_t k = 0;
    for (Verdict& v : verdicts) {
      if (v.tiny) continue;
      const double p = same[k++];
      if (p > c.edge_same) v.concave = false;
      if (p < c.edge_different) v.concave = true;
    }
  }
  for (const Verdict& v : verdicts) {
    if (v.concave && !v.tiny) concave.emplace_back(v.a, v.b);
    if (v.contact_ok && (v.tiny || !v.concave)) merges.push_back({v.a, v.b, v.strength});
  }
  std::sort(merges.begin(), merges.end(),
            [](const Candidate& x, const Candidate& y) { return x.strength > y.strength; });
  // Groups with their member patches; a merge is refused when a concave edge would join them.
  UnionFind groups(np);
  std::vector<std::vector<std::uint32_t>> concave_of(np);
  for (const auto& [a, b] : concave) {
    concave_of[a].push_back(b);
    concave_of[b].push_back(a);
  }
  std::vector<std::vector<std::uint32_t>> members(np);
  for (std::uint32_t p = 0; p < np; ++p) members[p] = {p};
  for (const Candidate& m : merges) {
    std::uint32_t ga = groups.find(m.a), gb = groups.find(m.b);
    if (ga == gb) continue;
    const bool tiny =
        stats[m.a].pixels < c.min_patch_pixels || stats[m.b].pixels < c.min_patch_pixels;
    if (!tiny) {
      bool conflict = false;
      const auto& small = members[ga].size() < members[gb].size() ? members[ga] : members[gb];
      const std::uint32_t other = members[ga].size() < members[gb].size() ? gb : ga;
      for (std::uint32_t p : small) {
        for (std::uint32_t q : concave_of[p]) {
          if (groups.find(q) == other) {
            conflict = true;
            break;
          }
        }
        if (conflict) break;
      }
      if (conflict) continue;
    }
    groups.unite(ga, gb);
    const std::uint32_t g = groups.find(ga);
    const std::uint32_t o = g == ga ? gb : ga;
    members[g].insert(members[g].end(), members[o].begin(), members[o].end());
    members[o].clear();
    members[o].shrink_to_fit();
  }

  // 4b. A group made of strips only (no patch planar_min_width wide: a band of the fold between
  //     an object and the table, cut off from the object by a concave link between a strip and
  //     its face) that borders the dominant plane and exactly one object group (one with a wide
  //     patch), depth-continuously, joins that object; otherwise it would stay a phantom object
  //     along the object's foot. A strip group bordering no object (a thin object on the
  //     table), two (a band between two objects) or not the plane (a thin object lying on
  //     another) stays as it is.
  if (c.planar_min_width > 0 && c.join_strip_groups) {
    std::vector<std::uint8_t> gwide(np, 0), gtable(np, 0);
    for (std::uint32_t p = 0; p < np; ++p) {
      const std::uint32_t g = groups.find(p);
      if (wide[p]) gwide[g] = 1;
      if (patch_plane[p]) gtable[g] = 1;
    }
    constexpr std::uint32_t kMany = kNone - 1;
    std::vector<std::uint32_t> only(np, kNone);  // the one object group bordering a strip group
    std::vector<std::uint8_t> on_plane(np, 0);   // a strip group bordering the dominant plane
    auto note = [&](std::uint32_t g, std::uint32_t o) {
      if (gwide[g] || gtable[g]) return;
      if (gtable[o]) {
        on_plane[g] = 1;
      } else if (!gwide[o]) {
        return;  // another strip group: not an object
      } else if (only[g] == kNone) {
        only[g] = o;
      } else if (only[g] != o) {
        only[g] = kMany;
      }
    };
    for (const auto& [key, e] : edges) {
      if (e.continuous < 2) continue;
      const std::uint32_t ga = groups.find(static_cast<std::uint32_t>(key >> 32));
      const std::uint32_t gb = groups.find(static_cast<std::uint32_t>(key & 0xffffffffu));
      if (ga == gb) continue;
      note(ga, gb);
      note(gb, ga);
    }
    for (std::uint32_t g = 0; g < np; ++g) {
      if (on_plane[g] && only[g] != kNone && only[g] != kMany) groups.unite(g, only[g]);
    }
  }

  // 4c. Faces in pieces: a planar face cut into several groups by false folds between its noise
  //     patches (a speckled box front, a leaning book, a wall; the per-patch tests above see
  //     10-800 pixel pieces whose normals differ by 10-20 degrees). Two adjacent groups are
  //     joined when, as wholes or as their patches along the shared boundary, both are planar
  //     (RMS to their own plane below planar_rms + 1.5 sigma_z, at least kGroupPlanePixels), within
  //     flat_angle_deg of each other and fit one plane at group_fold_fit, and the boundary is
  //     depth-continuous along at least coplanar_contact of it. Largest boundaries first, each
  //     group at most once a pass, until a pass joins none (docs/SEGMENTATION.md, "Parallel faces
  //     and faces in pieces").
  if (c.group_fold_fit > 0) {
    auto planar_whole = [&](const PatchStats& st) {
      return st.pixels >= kGroupPlanePixels &&
             std::sqrt(st.scatter_eigenvalues()(0)) < plane_tolerance(st.centroid().z());
    };
    auto coplanar = [&](const PatchStats& x, const PatchStats& y) {
      return planar_whole(x) && planar_whole(y) && x.normal().dot(y.normal()) > cos_flat &&
             one_plane(x, y, c.group_fold_fit);
    };
    struct Border {
      std::size_t pairs = 0, continuous = 0;
      std::vector<std::uint32_t> side[2];  ///< patches along it, of the lower and higher group id
    };
    for (int pass = 0; pass < kGroupPasses; ++pass) {
      std::vector<PatchStats> gs(np);
      for (std::uint32_t p = 0; p < np; ++p) {
        if (!patch_plane[p]) gs[groups.find(p)].add(stats[p]);
      }
      std::unordered_map<std::uint64_t, Border> borders;
      for (const auto& [key, e] : edges) {
        const auto a = static_cast<std::uint32_t>(key >> 32);
        const auto b = static_cast<std::uint32_t>(key & 0xffffffffu);
        if (patch_plane[a] || patch_plane[b]) continue;
        const std::uint32_t ga = groups.find(a), gb = groups.find(b);
        if (ga == gb) continue;
        Border& br = borders[edge_key(std::min(ga, gb), std::max(ga, gb))];
        br.pairs += e.pairs;
        br.continuous += e.continuous;
        if (e.continuous >= 2) {
          br.side[ga < gb ? 0 : 1].push_back(a);
          br.side[ga < gb ? 1 : 0].push_back(b);
        }
      }
      auto sum_of = [&](std::vector<std::uint32_t>& v) {
        std::sort(v.begin(), v.end());
        v.erase(std::unique(v.begin(), v.end()), v.end());
        PatchStats t;
        for (const std::uint32_t p : v) t.add(stats[p]);
        return t;
      };
      std::vector<std::tuple<std::size_t, std::uint32_t, std::uint32_t>> joins;
      for (auto& [key, br] : borders) {
        if (br.pairs < kGroupMinPairs ||
            static_cast<double>(br.continuous) < coplanar_contact * static_cast<double>(br.pairs)) {
          continue;
        }
        const auto ga = static_cast<std::uint32_t>(key >> 32);
        const auto gb = static_cast<std::uint32_t>(key & 0xffffffffu);
        if (coplanar(gs[ga], gs[gb]) || coplanar(sum_of(br.side[0]), sum_of(br.side[1]))) {
          joins.emplace_back(br.pairs, ga, gb);
        }
      }
      if (joins.empty()) break;
      std::sort(joins.begin(), joins.end(), std::greater<>());
      std::vector<std::uint8_t> joined(np, 0);
      for (const auto& [pairs, ga, gb] : joins) {
        if (joined[ga] || joined[gb]) continue;
        joined[ga] = joined[gb] = 1;
        groups.unite(ga, gb);
      }
    }
  }

  // 5. Groups to regions: size, plane classification, small groups dropped.
  std::size_t valid_pixels = 0;
  for (std::size_t i = 0; i < n; ++i) valid_pixels += usable[i];
  if (frame_valid_pixels > 0) valid_pixels = frame_valid_pixels;
  std::vector<PatchStats> gstats(np);
  std::vector<std::uint8_t> gplane(np, 0);
  for (std::uint32_t p = 0; p < np; ++p) {
    const std::uint32_t g = groups.find(p);
    gstats[g].add(stats[p]);
    if (patch_plane[p]) gplane[g] = 1;
  }
  // Pixels per group as labelled: core pixels plus the noise pixels the growth gave it. A small
  // object (a plate, a narrow cup) is mostly such pixels: its core patches alone can be below
  // min_region_pixels although the object is not.
  std::vector<std::size_t> glabelled(np, 0);
  {
    std::vector<std::size_t> plabelled(np, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (patch[i] != kNone) ++plabelled[patch[i]];
    }
    for (std::uint32_t p = 0; p < np; ++p) glabelled[groups.find(p)] += plabelled[p];
  }
  struct Out {
    std::uint32_t group;
    bool plane;
    std::size_t pixels;
    Eigen::Vector3d normal;
  };
  std::vector<Out> outs, small;
  std::size_t largest_plane = 0;
  for (std::uint32_t g = 0; g < np; ++g) {
    if (gplane[g]) largest_plane = std::max(largest_plane, gstats[g].pixels);
  }
  for (std::uint32_t g = 0; g < np; ++g) {
    const PatchStats& s = gstats[g];
    if (s.pixels == 0) continue;
    // A small piece of the dominant plane cut off from the table (the floor of a bowl, a flat
    // lid level with the table) is an object surface, not a plane.
    bool is_plane = gplane[g] != 0 &&
                    static_cast<double>(s.pixels) >= 0.05 * static_cast<double>(largest_plane);
    Eigen::Vector3d normal = s.normal();
    if (!is_plane && s.pixels >= c.min_region_pixels) {
      // A large planar group (a wall, another table) is a plane too.
      const Eigen::Vector3d mean = s.centroid();
      const Eigen::Matrix3d cov =
          s.sum_pp / static_cast<double>(s.pixels) - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
      const double rms = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
      const double extent = (s.hi - s.lo).norm();
      const bool big =
          extent > c.plane_extent ||
          static_cast<double>(s.pixels) > c.plane_share * static_cast<double>(valid_pixels);
      if (big && rms < c.plane_rms + 2.0 * kinect_sigma_z(mean.z())) {
        is_plane = true;
        normal = es.eigenvectors().col(0);
        if (normal.dot(mean) > 0) normal = -normal;
      }
    }
    if (glabelled[g] < c.min_region_pixels && !is_plane) {
      if (glabelled[g] >= c.region_fill_floor) small.push_back({g, false, glabelled[g], normal});
      continue;
    }
    outs.push_back({g, is_plane, glabelled[g], normal});
  }
  const std::size_t max_regions = 65535;
  // Labels of the groups in `list` (list[k] is label k + 1) on the RGB grid.
  auto label_groups = [&](const std::vector<Out>& list) {
    std::vector<std::uint16_t> group_label(np, 0);
    for (std::size_t k = 0; k < list.size() && k < max_regions; ++k) {
      group_label[list[k].group] = static_cast<std::uint16_t>(k + 1);
    }
    std::vector<std::uint16_t> patch_label(np, 0);
    for (std::uint32_t p = 0; p < np; ++p) patch_label[p] = group_label[groups.find(p)];
    std::vector<std::uint16_t> out(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (patch[i] != kNone) out[i] = patch_label[patch[i]];
    }
    return out;
  };
  // 6. Valid pixels left without a label (no normal, dropped bits) take a depth-continuous
  //    neighbour's label: fill_passes passes of growth (each reads the labels of the previous
  //    pass), so borders are complete but nothing spreads far. Only the interior pixels
  //    unlabelled at the start are visited.
  auto fill = [&](std::vector<std::uint16_t>& labels) {
    std::vector<std::uint32_t> open;
    for (int y = 1; y + 1 < h; ++y) {
      for (int x = 1; x + 1 < w; ++x) {
        const std::size_t i = at(x, y);
        if (labels[i] == 0 && P[i].valid()) open.push_back(static_cast<std::uint32_t>(i));
      }
    }
    std::vector<std::pair<std::uint32_t, std::uint16_t>> next;
    for (int pass = 0; pass < c.fill_passes && !open.empty(); ++pass) {
      next.clear();
      std::size_t keep = 0;
      for (const std::uint32_t idx : open) {
        const std::size_t i = idx;
        std::uint16_t got = 0;
        for (std::size_t j :
             {i - 1u, i + 1u, i - static_cast<std::size_t>(w), i + static_cast<std::size_t>(w)}) {
          if (labels[j] != 0 && depth_ok(P[i], P[j])) {
            got = labels[j];
            break;
          }
        }
        if (got) {
          next.emplace_back(idx, got);
        } else {
          open[keep++] = idx;
        }
      }
      open.resize(keep);
      for (const auto& [i, l] : next) labels[i] = l;
    }
  };
  // A group below min_region_pixels as labelled but with at least region_fill_floor pixels is
  // counted again after the fill, beside the others: a small object whose rim has no normals
  // (a can of 250 pixels, a box seen in part) is a region when the fill completes it to
  // min_region_pixels. The trial's labels are discarded; the kept groups join the regions.
  if (!small.empty()) {
    std::vector<Out> trial = outs;
    trial.insert(trial.end(), small.begin(), small.end());
    std::vector<std::uint16_t> tl = label_groups(trial);
    fill(tl);
    std::vector<std::size_t> count(trial.size() + 1, 0);
    for (const std::uint16_t l : tl) ++count[l];
    const std::size_t first_small = outs.size() + 1;  // small[k]'s label in the trial
    for (std::size_t k = 0; k < small.size(); ++k) {
      const std::size_t id = first_small + k;
      if (id <= max_regions && count[id] >= c.min_region_pixels) outs.push_back(small[k]);
    }
  }
  std::sort(outs.begin(), outs.end(), [](const Out& a, const Out& b) {
    if (a.plane != b.plane) return a.plane;
    return a.pixels > b.pixels;
  });
  std::vector<std::uint16_t> labels = label_groups(outs);
  fill(labels);

  // 7. An object region enclosed by another (at least enclosed_share of its boundary, depth
  //    jumps and holes included, touches that one object) is part of it: the inside of a bowl
  //    or a mug seen over its near rim.
  std::vector<std::uint16_t> label_map(outs.size() + 1);
  std::iota(label_map.begin(), label_map.end(), std::uint16_t{0});
  {
    // Boundary pair counts (l, m) -> pairs, and pairs where l is farther than m: dense L x L
    // tables (L = regions + 1, small in practice), a hash map beyond kDense.
    const std::size_t L = outs.size() + 1;
    constexpr std::size_t kDense = 1024;
    const bool dense = L <= kDense;
    // Also the pairs where the two touch (both valid and depth-continuous), for interiors in
    // pieces.
    std::vector<std::uint32_t> border_d(dense ? L * L : 0), behind_d(dense ? L * L : 0),
        touch_d(dense ? L * L : 0);
    std::unordered_map<std::uint32_t, std::size_t> border_m, behind_m, touch_m;
    auto add = [&](std::uint16_t a, std::uint16_t b, bool is_behind, bool is_touch) {
      if (dense) {
        ++border_d[a * L + b];
        if (is_behind) ++behind_d[a * L + b];
        if (is_touch) ++touch_d[a * L + b];
      } else {
        ++border_m[(std::uint32_t{a} << 16) | b];
        if (is_behind) ++behind_m[(std::uint32_t{a} << 16) | b];
        if (is_touch) ++touch_m[(std::uint32_t{a} << 16) | b];
      }
    };
    auto touch_of = [&](std::uint16_t a, std::uint16_t b) -> std::size_t {
      if (dense) return touch_d[a * L + b];
      const auto it = touch_m.find((std::uint32_t{a} << 16) | b);
      return it == touch_m.end() ? 0 : it->second;
    };
    auto border_of = [&](std::uint16_t a, std::uint16_t b) -> std::size_t {
      if (dense) return border_d[a * L + b];
      const auto it = border_m.find((std::uint32_t{a} << 16) | b);
      return it == border_m.end() ? 0 : it->second;
    };
    auto behind_of = [&](std::uint16_t a, std::uint16_t b) -> std::size_t {
      if (dense) return behind_d[a * L + b];
      const auto it = behind_m.find((std::uint32_t{a} << 16) | b);
      return it == behind_m.end() ? 0 : it->second;
    };
    // The same across small unlabelled gaps (pairs bridged over them).
    std::unordered_map<std::uint32_t, std::size_t> gap_border, gap_behind;
    auto add_gap = [&](std::uint16_t a, std::uint16_t b, bool is_behind) {
      ++gap_border[(std::uint32_t{a} << 16) | b];
      if (is_behind) ++gap_behind[(std::uint32_t{a} << 16) | b];
    };
    auto gap_of = [](const std::unordered_map<std::uint32_t, std::size_t>& t, std::uint16_t a,
                     std::uint16_t b) -> std::size_t {
      const auto it = t.find((std::uint32_t{a} << 16) | b);
      return it == t.end() ? 0 : it->second;
    };
    std::vector<std::size_t> total(outs.size() + 1, 0);
    // Pixel bounding box per label (updated at run ends only), for the container test.
    std::vector<int> bx0(L, w), bx1(L, -1), by0(L, h), by1(L, -1);
    auto extend = [&](std::uint16_t q, int x, int y) {
      bx0[q] = std::min(bx0[q], x);
      bx1[q] = std::max(bx1[q], x);
      by0[q] = std::min(by0[q], y);
      by1[q] = std::max(by1[q], y);
    };
    for (int y = 0; y < h; ++y) {
      extend(labels[at(0, y)], 0, y);
      extend(labels[at(w - 1, y)], w - 1, y);
      for (int x = 0; x < w; ++x) {
        const std::size_t i = at(x, y);
        const std::uint16_t l = labels[i];
        // Inside a region (right and lower neighbours the same label): no boundary pair, no
        // bridge, no box update; everything below would do nothing.
        if (x + 1 < w && y + 1 < h && labels[i + 1] == l &&
            labels[i + static_cast<std::size_t>(w)] == l) {
          continue;
        }
        if (x + 1 < w && labels[i + 1] != l) {
          extend(l, x, y);
          extend(labels[i + 1], x + 1, y);
        }
        auto count = [&](std::size_t j) {
          const std::uint16_t a = l, b = labels[j];
          if (a == b) return;
          const bool both = a && b && P[i].valid() && P[j].valid();
          const bool jump = both && !depth_ok(P[i], P[j]);
          const bool touch = both && !jump;
          if (a) {
            ++total[a];
            add(a, b, jump && P[i].z > P[j].z, touch);
          }
          if (b) {
            ++total[b];
            add(b, a, jump && P[j].z > P[i].z, touch);
          }
        };
        if (x + 1 < w) count(i + 1);
        if (y + 1 < h) count(i + static_cast<std::size_t>(w));
        // Across a band of up to kGap unlabelled pixels (the shadow or dropout along a rim), for
        // the container test: the next labelled pixel right and below.
        if (l == 0 || !P[i].valid()) continue;
        auto bridge = [&](std::size_t step, int room) {
          if (room < 1 || labels[i + step] != 0) return;
          for (int k = 2; k <= std::min(kGap + 1, room); ++k) {
            const std::size_t j = i + step * static_cast<std::size_t>(k);
            const std::uint16_t b = labels[j];
            if (b == 0) continue;
            if (b == l || !P[j].valid()) return;
            const bool jump = !depth_ok(P[i], P[j]);
            add_gap(l, b, jump && P[i].z > P[j].z);
            add_gap(b, l, jump && P[j].z > P[i].z);
            return;
          }
        };
        bridge(1, w - 1 - x);
        bridge(static_cast<std::size_t>(w), h - 1 - y);
      }
    }
    // Geometry in the dominant plane's frame: height above it, u along the viewing direction
    // projected onto it, v across.
    Eigen::Vector3f gn = Eigen::Vector3f::Zero(), gu = Eigen::Vector3f::Zero(),
                    gv = Eigen::Vector3f::Zero();
    float goff = 0;
    if (plane) {
      gn = plane->normal.cast<float>();
      goff = static_cast<float>(plane->offset);
      gu = Eigen::Vector3f(0, 0, 1) - gn.z() * gn;
      if (gu.norm() < 1e-3f) gu = Eigen::Vector3f(0, 1, 0) - gn.y() * gn;
      gu.normalize();
      gv = gn.cross(gu);
    }
    auto quantile = [](std::vector<float>& v, double q) {
      const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
      return v[k];
    };
    // Concave seen from the camera (the surface recedes at its middle: normals lean towards the
    // centroid), as the inside of a container is; a face or a convex object is not. Mean of
    // (p - centroid) . n / |p - centroid| over the pixels of label q (and those merged into it)
    // within the box x0..x1, y0..y1; centroid `cen`.
    auto concavity_of = [&](std::uint16_t q, const Eigen::Vector3f& cen, int x0, int x1, int y0,
                            int y1) {
      double sdot = 0, sdist = 0;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const std::size_t i = at(x, y);
          if (label_map[labels[i]] != q || !P[i].valid() || !has_normal(i)) continue;
          const Eigen::Vector3f dp = Eigen::Vector3f(P[i].x, P[i].y, P[i].z) - cen;
          sdot += dp.dot(Eigen::Vector3f(N[i].x, N[i].y, N[i].z));
          sdist += dp.norm();
        }
      }
      return sdist > 0 ? sdot / sdist : 0.0;
    };
    // The same for one label alone (its own box and centroid).
    auto concavity_alone = [&](std::uint16_t q) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      std::size_t k = 0;
      for (int y = by0[q]; y <= by1[q]; ++y) {
        for (int x = bx0[q]; x <= bx1[q]; ++x) {
          const std::size_t i = at(x, y);
          if (label_map[labels[i]] != q || !P[i].valid()) continue;
          sum += Eigen::Vector3d(P[i].x, P[i].y, P[i].z);
          ++k;
        }
      }
      if (k == 0) return 0.0;
      return concavity_of(q, (sum / static_cast<double>(k)).cast<float>(), bx0[q], bx1[q], by0[q],
                          by1[q]);
    };
    auto inside_container = [&](std::uint16_t inner, std::uint16_t outer) {
      std::vector<float> ih, iu, iv, oh, ou, ov;
      Eigen::Vector3d isum = Eigen::Vector3d::Zero();
      // Labels merged into inner / outer so far keep their own boxes: scan the union of all.
      int x0 = w, x1 = -1, y0 = h, y1 = -1;
      for (std::size_t q = 1; q < L; ++q) {
        if (label_map[q] != inner && label_map[q] != outer) continue;
        x0 = std::min(x0, bx0[q]);
        x1 = std::max(x1, bx1[q]);
        y0 = std::min(y0, by0[q]);
        y1 = std::max(y1, by1[q]);
      }
      auto scan = [&](auto&& f) {
        for (int y = y0; y <= y1; ++y) {
          for (int x = x0; x <= x1; ++x) f(at(x, y));
        }
      };
      scan([&](std::size_t i) {
        const std::uint16_t q = label_map[labels[i]];
        if ((q != inner && q != outer) || !P[i].valid()) return;
        const Eigen::Vector3f pt(P[i].x, P[i].y, P[i].z);
        const float ht = gn.dot(pt) + goff, pu = gu.dot(pt), pv = gv.dot(pt);
        if (q == inner) {
          isum += pt.cast<double>();
          ih.push_back(ht);
          iu.push_back(pu);
          iv.push_back(pv);
        } else {
          oh.push_back(ht);
          ou.push_back(pu);
          ov.push_back(pv);
        }
      });
      if (ih.size() < c.min_region_pixels || oh.size() < c.min_region_pixels) return false;
      const Eigen::Vector3f icen = (isum / static_cast<double>(ih.size())).cast<float>();
      if (concavity_of(inner, icen, x0, x1, y0, y1) > -c.interior_concavity) return false;
      const auto margin = static_cast<float>(c.interior_margin);
      const float rim = quantile(oh, 0.99);
      if (quantile(ih, 0.9) > rim + margin) return false;
      // The footprint of the outer object: its lateral extent, and along the view from its near
      // end over at least its width (the far side is hidden). `away` is the unit direction in
      // (u, v) taken as "along the view"; the perpendicular is lateral.
      auto share_inside = [&](float au, float av) {
        auto along = [&](float pu, float pv) { return pu * au + pv * av; };
        auto across = [&](float pu, float pv) { return pv * au - pu * av; };
        std::vector<float> oa(ou.size()), ob(ou.size()), ib(iu.size());
        for (std::size_t k = 0; k < ou.size(); ++k) {
          oa[k] = along(ou[k], ov[k]);
          ob[k] = across(ou[k], ov[k]);
        }
        for (std::size_t k = 0; k < iu.size(); ++k) ib[k] = across(iu[k], iv[k]);
        const float b0 = quantile(ob, 0.01), b1 = quantile(ob, 0.99);
        const float a0 = quantile(oa, c.interior_near_quantile);
        std::vector<float> ibc = ib;
        const float inner_width = quantile(ibc, 0.99) - quantile(ibc, 0.01);
        const float width = std::max(
            b1 - b0, std::min(inner_width, static_cast<float>(c.interior_width_slack) * (b1 - b0)));
        const float a1 = std::max(quantile(oa, 0.99), a0 + width);
        std::size_t in = 0;
        for (std::size_t k = 0; k < iu.size(); ++k) {
          const float a = along(iu[k], iv[k]);
          in +=
              a >= a0 - margin && a <= a1 + margin && ib[k] >= b0 - margin && ib[k] <= b1 + margin;
        }
        return static_cast<double>(in) / static_cast<double>(iu.size());
      };
      // In the camera's frame (u, v), and else in the outer region's own: its principal axis on
      // the plane lateral, the perpendicular pointing away from the camera. A box-shaped
      // container turned to the view has its inside behind its front wall, not behind it along u.
      if (share_inside(1.0f, 0.0f) >= c.interior_inside) return true;
      if (!c.interior_oriented_footprint) return false;
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (std::size_t k = 0; k < ou.size(); ++k) mean += Eigen::Vector2d(ou[k], ov[k]);
      mean /= static_cast<double>(ou.size());
      Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
      for (std::size_t k = 0; k < ou.size(); ++k) {
        const Eigen::Vector2d dp = Eigen::Vector2d(ou[k], ov[k]) - mean;
        scatter += dp * dp.transpose();
      }
      // away = the perpendicular of the principal axis (the larger eigenvector) with a positive
      // u, used within 45 degrees of u, and beyond only when the outer region is a wall (the
      // larger variance at least 10 times the smaller): turned that far, two faces of a box
      // (synth:16's, variance ratio 3.5, 57 degrees) have no front for an inside to lie behind.
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(scatter);
      const Eigen::Vector2d axis = es.eigenvectors().col(1);
      float au = static_cast<float>(-axis.y()), av = static_cast<float>(axis.x());
      if (au < 0) {
        au = -au;
        av = -av;
      }
      const Eigen::Vector2d var = es.eigenvalues();
      if (au < std::sqrt(0.5f) && var(1) < 10.0 * var(0)) return false;
      return share_inside(au, av) >= c.interior_inside;
    };
    // An interior in pieces: l (not convex) together with the non-convex object regions it
    // touches, transitively, then with each one it touches alone. Those of the union that passes
    // are mapped to `outer` (the caller maps l); otherwise nothing changes.
    auto inside_with_pieces = [&](std::uint16_t l, std::uint16_t outer) {
      if (concavity_alone(l) > c.interior_concavity) return false;
      auto touches = [&](std::uint16_t a, std::uint16_t b) {
        const std::size_t t = touch_of(a, b);
        return t > 0 &&
               static_cast<double>(t) >=
                   c.interior_piece_touch * static_cast<double>(std::min(total[a], total[b]));
      };
      auto candidate = [&](std::uint16_t n) {
        return n != outer && !outs[n - 1u].plane && label_map[n] == n &&
               concavity_alone(n) <= c.interior_concavity;
      };
      std::vector<std::uint16_t> group{l};
      for (std::size_t k = 0; k < group.size(); ++k) {
        for (std::uint16_t n = 1; n <= outs.size(); ++n) {
          if (touches(group[k], n) && std::find(group.begin(), group.end(), n) == group.end() &&
              candidate(n)) {
            group.push_back(n);
          }
        }
      }
      auto try_union = [&](std::span<const std::uint16_t> pieces) {
        for (const std::uint16_t q : pieces) label_map[q] = l;
        const bool ok = inside_container(l, outer);
        for (const std::uint16_t q : pieces) label_map[q] = ok ? outer : q;
        return ok;
      };
      if (group.size() < 2) return false;
      const std::span<const std::uint16_t> others(group.data() + 1, group.size() - 1);
      if (try_union(others)) return true;
      if (others.size() < 2) return false;
      for (std::size_t k = 0; k < others.size(); ++k) {
        if (touches(l, others[k]) && try_union(others.subspan(k, 1))) return true;
      }
      return false;
    };
    // Smallest first, so a region enclosed in an enclosed region ends in the outermost one.
    std::vector<std::uint16_t> order;
    for (std::size_t k = 0; k < outs.size(); ++k) {
      if (!outs[k].plane) order.push_back(static_cast<std::uint16_t>(k + 1));
    }
    std::sort(order.begin(), order.end(), [&](std::uint16_t a, std::uint16_t b) {
      return outs[a - 1u].pixels < outs[b - 1u].pixels;
    });
    for (std::uint16_t l : order) {
      if (total[l] == 0 || label_map[l] != l) continue;
      for (std::uint16_t m = 1; m <= outs.size(); ++m) {
        const std::size_t shared = border_of(l, m);
        if (outs[m - 1u].plane || (shared == 0 && gap_of(gap_border, l, m) == 0)) continue;
        // The inside of an open container seen over its near rim: l is behind m along most of a
        // substantial shared boundary, lies below m's rim (height above the dominant plane) and
        // within m's footprint. Two separate objects cannot share a footprint, and an object
        // occluded by m is seen above m's top or beside it, so they stay apart.
        const std::size_t shared_gap = shared + gap_of(gap_border, l, m);
        const std::size_t behind_gap = behind_of(l, m) + gap_of(gap_behind, l, m);
        if (plane && 2 * behind_gap >= shared_gap &&
            static_cast<double>(shared_gap) >= c.interior_share * static_cast<double>(total[l])) {
          if (inside_container(l, m) || (c.interior_pieces && inside_with_pieces(l, m))) {
            label_map[l] = m;
            break;
          }
        }
        if (outs[m - 1u].pixels <= outs[l - 1u].pixels) continue;
        // Seen over the encloser's rim: most of the shared boundary is a jump with l behind. A
        // box standing on a box is in front of (or in contact with) the one below, never behind.
        const std::size_t behind_pairs = behind_of(l, m);
        if (static_cast<double>(shared) >= c.enclosed_share * static_cast<double>(total[l]) &&
            2 * behind_pairs >= shared) {
          label_map[l] = m;
          break;
        }
      }
    }
    for (auto& l : label_map) {
      while (label_map[l] != l) l = label_map[l];
    }
    for (auto& l : labels) l = label_map[l];
  }

  // 8. One object seen on both sides of an occluder: its parts are joined.
  {
    std::vector<std::uint8_t> is_object(outs.size() + 1, 0);
    for (std::size_t k = 0; k < outs.size(); ++k) is_object[k + 1] = outs[k].plane ? 0 : 1;
    join_across_occluders(c, labels, is_object, P, N, w, h, d.gravity);

    // 9. The learned region merge (docs/SEGMENTATION.md, step 10): adjacent object regions the
    // region model calls one object.
    if (c.region_model != nullptr || region_samples != nullptr) {
      const std::vector<segment_detail::RegionPair> pairs =
          segment_detail::region_pairs(c, labels, is_object, P, N, rgb, d.gravity, w, h);
      if (region_samples != nullptr) {
        region_samples->width = w;
        region_samples->height = h;
        region_samples->patch.assign(labels.begin(), labels.end());
        for (const auto& rp : pairs) region_samples->edges.push_back({rp.a, rp.b, rp.features});
      } else if (!pairs.empty()) {
        std::vector<RegionFeatures> rows;
        rows.reserve(pairs.size());
        for (const auto& rp : pairs) rows.push_back(rp.features);
        const std::vector<float> same = c.region_model->predict(rows);
        UnionFind merge(is_object.size());
        bool any = false;
        for (std::size_t k = 0; k < pairs.size(); ++k) {
          if (same[k] > c.region_same) any |= merge.unite(pairs[k].a, pairs[k].b);
        }
        if (any) {
          for (auto& l : labels) l = static_cast<std::uint16_t>(merge.find(l));
        }
      }
    }

    // 10. Two objects stacked with flush fronts are cut apart (docs/SEGMENTATION.md, step 12).
    // New labels are object regions after the existing ones.
    const std::size_t cut =
        segment_detail::level_split(c, labels, is_object, P, N, rgb, w, h, d.gravity);
    for (std::size_t k = 0; k < cut; ++k) outs.push_back({0, false, 0, Eigen::Vector3d::Zero()});

    // 11. Surfaces without depth by colour (docs/SEGMENTATION.md, step 11).
    segment_detail::colour_fill(c, labels, P, rgb, w, h);
  }

  Segmentation seg;
  seg.labels = LabelImage(w, h, std::move(labels));
  seg.regions = describe_regions(seg.labels, d.cloud);
  for (Region& r : seg.regions) {
    const Out& o = outs[r.id - 1u];
    r.kind = o.plane ? RegionKind::kPlane : RegionKind::kObject;
    if (o.plane) r.normal = o.normal;
  }
  seg.gravity = d.gravity;
  seg.gravity_source = d.gravity_source;
  seg.plane = plane;
  seg.depth = d.depth;
  return seg;
}

}  // namespace

}  // namespace unstack

namespace unstack {

namespace {

/// The whole frame segmented again; regions of `previous` that no changed pixel touches keep
/// their pixels and ids, new regions take the id of a touched previous region with IoU >= 0.5 or
/// fresh ids.
Segmentation incremental_full(const Segmentation& fresh_in, const Cloud& cloud,
                              const Segmentation& previous, const MaskImage& changed) {
  Segmentation fresh = fresh_in;
  const int w = fresh.labels.width(), h = fresh.labels.height();
  if (previous.labels.width() != w || previous.labels.height() != h || changed.width() != w ||
      changed.height() != h) {
    return fresh;  // a different grid: nothing can be kept
  }
  const std::size_t n = fresh.labels.size();
  const std::uint16_t* prev = previous.labels.data();
  const std::uint16_t* now = fresh.labels.data();
  const std::uint8_t* ch = changed.data();
  std::uint16_t max_id = 0;
  for (const Region& r : previous.regions) max_id = std::max(max_id, r.id);
  // Previous regions touched by the change.
  std::vector<std::uint8_t> touched(65536, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (ch[i] && prev[i]) touched[prev[i]] = 1;
  }
  std::vector<std::uint16_t> out(n, 0);
  std::vector<std::uint8_t> used(65536, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (prev[i] && !touched[prev[i]]) {
      out[i] = prev[i];
      used[prev[i]] = 1;
    }
  }
  // New regions (outside kept pixels): overlap with touched previous regions for id reuse.
  std::unordered_map<std::uint32_t, std::size_t> inter;
  std::vector<std::size_t> area_new(65536, 0), area_prev(65536, 0);
  {
    RunCounter inter_run(inter);
    for (std::size_t i = 0; i < n; ++i) {
      if (out[i]) continue;
      if (now[i]) ++area_new[now[i]];
      if (prev[i] && touched[prev[i]]) ++area_prev[prev[i]];
      if (now[i] && prev[i] && touched[prev[i]]) {
        inter_run.add((std::uint32_t{now[i]} << 16) | prev[i]);
      }
    }
  }
  std::vector<std::uint16_t> remap(65536, 0);
  std::vector<std::pair<double, std::uint32_t>> matches;
  for (const auto& [key, k] : inter) {
    const auto a = static_cast<std::uint16_t>(key >> 16),
               b = static_cast<std::uint16_t>(key & 0xffff);
    const double iou = static_cast<double>(k) / static_cast<double>(area_new[a] + area_prev[b] - k);
    if (iou >= 0.5) matches.emplace_back(iou, key);
  }
  std::sort(matches.rbegin(), matches.rend());
  for (const auto& [iou, key] : matches) {
    const auto a = static_cast<std::uint16_t>(key >> 16),
               b = static_cast<std::uint16_t>(key & 0xffff);
    if (remap[a] || used[b]) continue;
    remap[a] = b;
    used[b] = 1;
  }
  for (const Region& r : fresh.regions) {
    if (remap[r.id] || area_new[r.id] == 0) continue;
    if (max_id == 65535) break;
    remap[r.id] = ++max_id;
  }
  std::vector<RegionKind> kind(65536, RegionKind::kObject);
  std::vector<Eigen::Vector3d> normal(65536, Eigen::Vector3d::Zero());
  for (const Region& r : previous.regions) {
    kind[r.id] = r.kind;
    normal[r.id] = r.normal;
  }
  for (const Region& r : fresh.regions) {
    if (remap[r.id]) {
      kind[remap[r.id]] = r.kind;
      normal[remap[r.id]] = r.normal;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!out[i] && now[i]) out[i] = remap[now[i]];
  }
  Segmentation seg;
  seg.labels = LabelImage(w, h, std::move(out));
  seg.regions = describe_regions(seg.labels, cloud);
  for (Region& r : seg.regions) {
    r.kind = kind[r.id];
    r.normal = normal[r.id];
  }
  seg.gravity = fresh.gravity;
  seg.gravity_source = fresh.gravity_source;
  seg.plane = fresh.plane;
  seg.depth = fresh.depth;
  return seg;
}

}  // namespace

Segmentation Segmenter::segment_incremental(const Frame& frame, const Segmentation& previous,
                                            const MaskImage& changed) const {
  const int w = previous.labels.width(), h = previous.labels.height();
  const bool same_grid = !previous.labels.empty() && changed.width() == w &&
                         changed.height() == h && previous.depth.width() == w &&
                         previous.depth.height() == h;
  // The change's bounding box.
  int bx0 = w, by0 = h, bx1 = -1, by1 = -1;
  if (same_grid) {
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* row = changed.row(y);
      const auto* hit = std::find_if(row, row + w, [](std::uint8_t v) { return v != 0; });
      if (hit == row + w) continue;
      int last = w - 1;
      while (row[last] == 0) --last;
      bx0 = std::min(bx0, static_cast<int>(hit - row));
      bx1 = std::max(bx1, last);
      by0 = std::min(by0, y);
      by1 = y;
    }
    if (bx1 < 0) return previous;  // nothing changed: the previous segmentation stands
  }
  const auto depth = registered_depth(frame, calib_);
  if (!depth) {
    throw InputError(frame.origin().file, "frame has no depth",
                     static_cast<std::int64_t>(frame.origin().index));
  }
  const RgbImage rgb = frame.rgb() ? *frame.rgb() : RgbImage{};
  const SegmenterConfig& c = config_;
  // Pasted window (the change, grown to the previous object regions it changes by at least
  // incremental_region_share, plus margin) and the crop seen by the segmenter (plus context). A
  // region only partly inside the window would keep its previous labels outside it and take the
  // window's inside it: an object cut in two.
  int qx0 = bx0, qy0 = by0, qx1 = bx1, qy1 = by1;
  if (same_grid && c.incremental_region_share > 0) {
    std::size_t ids = 1;
    for (const Region& r : previous.regions) ids = std::max<std::size_t>(ids, r.id + 1u);
    std::vector<std::uint32_t> hits(ids, 0);
    for (int y = by0; y <= by1; ++y) {
      const std::uint8_t* mr = changed.row(y);
      const std::uint16_t* lr = previous.labels.row(y);
      for (int x = bx0; x <= bx1; ++x) {
        if (mr[x] && lr[x] < ids) ++hits[lr[x]];
      }
    }
    for (const Region& r : previous.regions) {
      if (r.kind != RegionKind::kObject || hits[r.id] == 0 ||
          static_cast<double>(hits[r.id]) <
              c.incremental_region_share * static_cast<double>(r.pixels)) {
        continue;
      }
      qx0 = std::min(qx0, r.x0);
      qy0 = std::min(qy0, r.y0);
      qx1 = std::max(qx1, r.x1);
      qy1 = std::max(qy1, r.y1);
    }
  }
  const int m = std::max(0, c.incremental_margin), ctx = std::max(0, c.incremental_context);
  const int px0 = std::max(0, qx0 - m), py0 = std::max(0, qy0 - m);
  const int px1 = std::min(w - 1, qx1 + m), py1 = std::min(h - 1, qy1 + m);
  const int cx0 = std::max(0, px0 - ctx), cy0 = std::max(0, py0 - ctx);
  const int cx1 = std::min(w - 1, px1 + ctx), cy1 = std::min(h - 1, py1 + ctx);
  const int cw = cx1 - cx0 + 1, chh = cy1 - cy0 + 1;
  const bool small = same_grid && depth->width() == w && depth->height() == h &&
                     (rgb.empty() || (rgb.width() == w && rgb.height() == h)) &&
                     static_cast<double>(cw) * chh <=
                         c.incremental_max_share * static_cast<double>(w) * h;
  if (!small) {
    const DepthStageResult d = depth_.process(*depth, rgb, frame.accel());
    const Segmentation fresh = segment(d, rgb);
    if (!same_grid || fresh.labels.width() != w || fresh.labels.height() != h) return fresh;
    return incremental_full(fresh, d.cloud, previous, changed);
  }

  // 1. Depth stage and segmentation of the crop, with the previous frame's dominant plane and
  //    gravity (a crop sees too little to find them reliably).
  const auto W = static_cast<std::size_t>(w);
  const auto CW = static_cast<std::size_t>(cw);
  std::vector<float> dcrop(CW * static_cast<std::size_t>(chh));
  std::vector<Rgb8> rcrop(rgb.empty() ? 0 : dcrop.size());
  for (int y = 0; y < chh; ++y) {
    const float* src = depth->row(cy0 + y) + cx0;
    std::copy(src, src + cw, dcrop.begin() + static_cast<std::ptrdiff_t>(y * cw));
    if (!rgb.empty()) {
      const Rgb8* rs = rgb.row(cy0 + y) + cx0;
      std::copy(rs, rs + cw, rcrop.begin() + static_cast<std::ptrdiff_t>(y * cw));
    }
  }
  const RgbImage rgb_crop = rgb.empty() ? RgbImage{} : RgbImage(cw, chh, std::move(rcrop));
  DepthStageResult d = depth_.process_crop(DepthImage(cw, chh, std::move(dcrop)), rgb_crop, cx0, cy0);
  const Region* table = nullptr;
  std::size_t frame_valid = 0;
  for (const Region& r : previous.regions) {
    frame_valid += r.pixels;
    if (r.kind == RegionKind::kPlane && (!table || r.pixels > table->pixels)) table = &r;
  }
  // The plane the previous labels were computed against. Only a segmentation that does not
  // carry it falls back to its largest plane region, which may be a wall.
  if (previous.plane) {
    d.plane = previous.plane;
  } else if (table && table->normal.squaredNorm() > 0.5) {
    PlaneFit fit;
    fit.normal = table->normal;
    fit.offset = -table->normal.dot(table->centroid);
    d.plane = fit;
  } else if (!d.normals.empty()) {
    d.plane = dominant_plane(d.cloud, d.normals);
  }
  d.gravity = previous.gravity;
  d.gravity_source = previous.gravity_source;
  const Segmentation sc = segment_core(c, d, rgb_crop, frame_valid);

  // 2. Ids: a crop region takes the id of the previous region covering most of its unchanged
  //    pixels (over the whole crop), when enough of it is unchanged; else a fresh id.
  const std::uint16_t* prev = previous.labels.data();
  const std::uint8_t* ch = changed.data();
  std::uint16_t max_id = 0;
  for (const Region& r : previous.regions) max_id = std::max(max_id, r.id);
  const std::size_t nc = sc.regions.empty() ? 1 : sc.regions.back().id + 1u;
  // Id tables sized by the ids in use (previous labels and fresh ids), not 65536 entries.
  std::uint16_t max_label = max_id;
  for (std::size_t i = 0; i < previous.labels.size(); ++i) {
    max_label = std::max(max_label, prev[i]);
  }
  const std::size_t ids = std::min<std::size_t>(65536, std::size_t{max_label} + nc + 2);
  std::vector<std::size_t> total(nc, 0), unchanged(nc, 0), unchanged_labelled(nc, 0);
  std::unordered_map<std::uint32_t, std::size_t> overlap;  // crop id << 16 | previous id
  std::unordered_map<std::uint32_t, std::size_t> inter;    // the same over all pixels
  std::vector<std::size_t> prev_area(ids, 0);             // previous pixels in the crop
  {
    RunCounter overlap_run(overlap), inter_run(inter);
    for (int y = 0; y < chh; ++y) {
      const std::uint16_t* lr = sc.labels.row(y);
      const std::size_t o = static_cast<std::size_t>(cy0 + y) * W + static_cast<std::size_t>(cx0);
      for (int x = 0; x < cw; ++x) {
        const std::uint16_t l = lr[x];
        ++prev_area[prev[o + static_cast<std::size_t>(x)]];
        if (!l) continue;
        ++total[l];
        const std::size_t i = o + static_cast<std::size_t>(x);
        if (prev[i]) inter_run.add((std::uint32_t{l} << 16) | prev[i]);
        if (ch[i]) continue;
        ++unchanged[l];
        if (prev[i]) {
          ++unchanged_labelled[l];
          overlap_run.add((std::uint32_t{l} << 16) | prev[i]);
        }
      }
    }
  }
  std::vector<std::uint16_t> best(nc, 0);
  std::vector<std::size_t> best_count(nc, 0);
  for (const auto& [key, k] : overlap) {
    const auto l = static_cast<std::uint16_t>(key >> 16);
    if (k > best_count[l]) {
      best_count[l] = k;
      best[l] = static_cast<std::uint16_t>(key & 0xffffu);
    }
  }
  std::vector<RegionKind> kind(ids, RegionKind::kObject);
  std::vector<Eigen::Vector3d> normal(ids, Eigen::Vector3d::Zero());
  for (const Region& r : previous.regions) {
    kind[r.id] = r.kind;
    normal[r.id] = r.normal;
  }
  // A crop region that continues no unchanged region may still be a changed region seen again
  // (IoU >= 0.5 with it inside the crop): it keeps that id.
  std::vector<std::uint16_t> again(nc, 0);
  {
    std::vector<std::pair<double, std::uint32_t>> matches;
    for (const auto& [key, k] : inter) {
      const auto l = static_cast<std::uint16_t>(key >> 16);
      const auto p = static_cast<std::uint16_t>(key & 0xffffu);
      const double iou =
          static_cast<double>(k) / static_cast<double>(total[l] + prev_area[p] - k);
      if (iou >= 0.5) matches.emplace_back(iou, key);
    }
    std::sort(matches.rbegin(), matches.rend());
    std::vector<std::uint8_t> used(ids, 0);
    for (const auto& [iou, key] : matches) {
      const auto l = static_cast<std::uint16_t>(key >> 16);
      const auto p = static_cast<std::uint16_t>(key & 0xffffu);
      if (again[l] || used[p]) continue;
      again[l] = p;
      used[p] = 1;
    }
  }
  std::vector<std::uint16_t> remap(nc, 0);
  for (const Region& r : sc.regions) {
    const std::uint16_t l = r.id;
    const std::uint16_t p = best[l];
    // A crop plane continuing a previous plane needs half of its unchanged pixels on it; an
    // object continuing an unchanged object needs at least 30 % of its pixels unchanged, and a
    // crop object may continue a previous plane only when mostly unchanged (a wall seen whole
    // in the frame but cut by the window).
    const double share_unchanged =
        total[l] ? static_cast<double>(unchanged[l]) / static_cast<double>(total[l]) : 0.0;
    // Dominated: the previous region covers at least half of the unchanged pixels that had a
    // previous label (pixels unlabelled before, a shadow or a dropped border, say nothing).
    const bool dominated = p != 0 && 2 * best_count[l] >= unchanged_labelled[l];
    const bool crop_plane = r.kind == RegionKind::kPlane;
    const bool prev_plane = kind[p] == RegionKind::kPlane;
    bool keep = false;
    if (dominated) {
      if (crop_plane) {
        keep = prev_plane || share_unchanged >= 0.5;
      } else {
        keep = prev_plane ? share_unchanged >= 0.5 : share_unchanged >= 0.3;
      }
    }
    if (keep) {
      remap[l] = p;
    } else if (again[l]) {
      remap[l] = again[l];
    } else if (max_id < 65535) {
      remap[l] = ++max_id;
      kind[remap[l]] = r.kind;
      normal[remap[l]] = r.normal;
    }
  }

  // 3. Paste the window into the previous labels and depth.
  std::vector<std::uint16_t> out(previous.labels.data(), previous.labels.data() + previous.labels.size());
  std::vector<float> dout(previous.depth.data(), previous.depth.data() + previous.depth.size());
  // Previous regions that no changed pixel touches keep their pixels exactly.
  std::vector<std::uint8_t> touched(ids, 0);
  for (int y = by0; y <= by1; ++y) {
    const std::size_t o = static_cast<std::size_t>(y) * W;
    for (int x = bx0; x <= bx1; ++x) {
      const std::size_t i = o + static_cast<std::size_t>(x);
      if (ch[i]) touched[prev[i]] = 1;
    }
  }
  touched[0] = 1;
  std::vector<std::uint8_t> affected(ids, 0);
  // Statistics change only through the replaced pixels: per id, the pixels and point sums
  // removed (previous label and depth) and added (new label and depth), the box of the added
  // ones, and whether a removed one lay on the previous 2D or 3D box (then the box is recomputed).
  struct Delta {
    std::ptrdiff_t pixels = 0;
    double sum[3] = {0, 0, 0};
    bool recompute = false;
    int x0 = std::numeric_limits<int>::max(), y0 = std::numeric_limits<int>::max(), x1 = -1,
        y1 = -1;
    float lo[3] = {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
                   std::numeric_limits<float>::infinity()};
    float hi[3] = {-std::numeric_limits<float>::infinity(),
                   -std::numeric_limits<float>::infinity(),
                   -std::numeric_limits<float>::infinity()};
  };
  std::vector<Delta> delta(ids);
  std::vector<const Region*> prev_region(ids, nullptr);
  for (const Region& r : previous.regions) {
    if (r.id < ids) prev_region[r.id] = &r;
  }
  const auto ifx = static_cast<float>(1.0 / calib_.rgb.fx), ify = static_cast<float>(1.0 / calib_.rgb.fy);
  const auto kcx = static_cast<float>(calib_.rgb.cx), kcy = static_cast<float>(calib_.rgb.cy);
  for (int y = py0; y <= py1; ++y) {
    const std::uint16_t* lr = sc.labels.row(y - cy0) + (px0 - cx0);
    const float* dr = d.depth.row(y - cy0) + (px0 - cx0);
    const std::size_t o = static_cast<std::size_t>(y) * W;
    const float ry = (static_cast<float>(y) - kcy) * ify;
    for (int x = px0; x <= px1; ++x) {
      const std::size_t i = o + static_cast<std::size_t>(x);
      const std::uint16_t old_l = out[i];
      if (!touched[old_l]) continue;
      affected[old_l] = 1;
      const std::uint16_t l = lr[x - px0];
      const std::uint16_t new_l = l ? remap[l] : std::uint16_t{0};
      out[i] = new_l;
      affected[new_l] = 1;
      const float rx = (static_cast<float>(x) - kcx) * ifx;
      if (old_l) {
        Delta& e = delta[old_l];
        const float z = dout[i];
        const Region* r = prev_region[old_l];
        if (!(z > 0.0f) || !r) {
          e.recompute = true;
        } else {
          const float pt[3] = {rx * z, ry * z, z};
          --e.pixels;
          for (int k = 0; k < 3; ++k) {
            e.sum[k] -= pt[k];
            if (pt[k] <= static_cast<float>(r->box_min[k]) || pt[k] >= static_cast<float>(r->box_max[k])) {
              e.recompute = true;
            }
          }
          if (x == r->x0 || x == r->x1 || y == r->y0 || y == r->y1) e.recompute = true;
        }
      }
      const float zn = dr[x - px0];
      dout[i] = zn;
      if (new_l) {
        Delta& e = delta[new_l];
        if (!(zn > 0.0f)) {
          e.recompute = true;
        } else {
          const float pt[3] = {rx * zn, ry * zn, zn};
          ++e.pixels;
          for (int k = 0; k < 3; ++k) {
            e.sum[k] += pt[k];
            e.lo[k] = std::min(e.lo[k], pt[k]);
            e.hi[k] = std::max(e.hi[k], pt[k]);
          }
          e.x0 = std::min(e.x0, x);
          e.x1 = std::max(e.x1, x);
          e.y0 = std::min(e.y0, y);
          e.y1 = std::max(e.y1, y);
        }
      }
    }
  }
  affected[0] = 0;
  // Affected regions whose statistics follow from the delta need no pass over their pixels.
  std::vector<Region> updated;
  std::vector<std::uint8_t> by_delta(ids, 0);
  for (std::size_t id = 1; id < ids; ++id) {
    if (!affected[id]) continue;
    const Region* r = prev_region[id];
    const Delta& e = delta[id];
    if (!r || e.recompute) continue;
    const std::ptrdiff_t np = static_cast<std::ptrdiff_t>(r->pixels) + e.pixels;
    affected[id] = 0;
    by_delta[id] = 1;
    if (np <= 0) continue;  // gone
    Region u = *r;
    u.pixels = static_cast<std::size_t>(np);
    u.centroid = (r->centroid * static_cast<double>(r->pixels) +
                  Eigen::Vector3d(e.sum[0], e.sum[1], e.sum[2])) /
                 static_cast<double>(np);
    if (e.x1 >= 0) {
      u.x0 = std::min(u.x0, e.x0);
      u.x1 = std::max(u.x1, e.x1);
      u.y0 = std::min(u.y0, e.y0);
      u.y1 = std::max(u.y1, e.y1);
      for (int k = 0; k < 3; ++k) {
        u.box_min[k] = std::min(u.box_min[k], static_cast<double>(e.lo[k]));
        u.box_max[k] = std::max(u.box_max[k], static_cast<double>(e.hi[k]));
      }
    }
    u.kind = kind[id];
    u.normal = normal[id];
    updated.push_back(u);
  }

  // 4. Region statistics: unaffected regions are copied, affected ones recomputed over the
  //    union of their previous boxes and the window.
  int ux0 = px0, uy0 = py0, ux1 = px1, uy1 = py1;
  for (const Region& r : previous.regions) {
    if (!affected[r.id]) continue;
    ux0 = std::min(ux0, r.x0);
    uy0 = std::min(uy0, r.y0);
    ux1 = std::max(ux1, r.x1);
    uy1 = std::max(uy1, r.y1);
  }
  Segmentation seg;
  seg.labels = LabelImage(w, h, std::move(out));
  seg.depth = DepthImage(w, h, std::move(dout));
  {
    std::vector<std::uint16_t> sub;
    std::vector<float> subd;
    const int sw = ux1 - ux0 + 1, sh = uy1 - uy0 + 1;
    sub.reserve(static_cast<std::size_t>(sw) * static_cast<std::size_t>(sh));
    subd.reserve(sub.capacity());
    for (int y = uy0; y <= uy1; ++y) {
      const std::uint16_t* lr = seg.labels.row(y) + ux0;
      const float* dr = seg.depth.row(y) + ux0;
      for (int x = 0; x < sw; ++x) {
        const bool a = affected[lr[x]] != 0;
        sub.push_back(a ? lr[x] : std::uint16_t{0});
        subd.push_back(a ? dr[x] : 0.0f);
      }
    }
    Intrinsics k = calib_.rgb;
    k.cx -= ux0;
    k.cy -= uy0;
    k.width = sw;
    k.height = sh;
    std::vector<Region> fresh =
        describe_regions(LabelImage(sw, sh, std::move(sub)), depth_to_cloud(DepthImage(sw, sh, std::move(subd)), k));
    for (Region& r : fresh) {
      r.x0 += ux0;
      r.x1 += ux0;
      r.y0 += uy0;
      r.y1 += uy0;
      r.kind = kind[r.id];
      r.normal = normal[r.id];
    }
    for (const Region& r : previous.regions) {
      if (!affected[r.id] && !by_delta[r.id]) fresh.push_back(r);
    }
    fresh.insert(fresh.end(), updated.begin(), updated.end());
    std::sort(fresh.begin(), fresh.end(),
              [](const Region& a, const Region& b) { return a.id < b.id; });
    seg.regions = std::move(fresh);
  }
  seg.gravity = previous.gravity;
  seg.gravity_source = previous.gravity_source;
  seg.plane = previous.plane;
  return seg;
}

}  // namespace unstack
