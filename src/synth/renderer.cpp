#include "unstack/synth/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>

namespace unstack::synth {

namespace {

using Eigen::Matrix3f;
using Eigen::Vector3f;

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kTile = 16;
constexpr float kCavityOvershoot = 1.0f;  // as in scene.cpp: the cavity reaches above the rim

// One primitive in the depth camera frame D, with what the ray tests need.
struct Prim {
  Shape shape = Shape::kBox;
  int object = 0;  // index into scene.objects
  Matrix3f Rt;     // D to primitive rotation
  Matrix3f R;      // primitive to D
  Vector3f p;      // primitive origin in D
  Vector3f half;
  float wall = 0;
};

struct Hit {
  float t = kInf;
  Vector3f n_local = Vector3f::Zero();
};

// Entry and exit of a ray (o, d in the primitive frame) through a centred box of `half` extents.
bool box_interval(const Vector3f& o, const Vector3f& d, const Vector3f& half, Hit& in, Hit& out) {
  float tn = -kInf, tf = kInf;
  int an = 0, af = 0;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(d[i]) < 1e-12f) {
      if (std::abs(o[i]) > half[i]) return false;
      continue;
    }
    const float inv = 1.0f / d[i];
    float t0 = (-half[i] - o[i]) * inv, t1 = (half[i] - o[i]) * inv;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > tn) {
      tn = t0;
      an = i;
    }
    if (t1 < tf) {
      tf = t1;
      af = i;
    }
    if (tn > tf) return false;
  }
  in.t = tn;
  in.n_local = Vector3f::Zero();
  in.n_local[an] = d[an] > 0 ? -1.0f : 1.0f;
  out.t = tf;
  out.n_local = Vector3f::Zero();
  out.n_local[af] = d[af] > 0 ? 1.0f : -1.0f;
  return true;
}

bool cylinder_interval(const Vector3f& o, const Vector3f& d, float r, float hh, Hit& in, Hit& out) {
  float ts0 = -kInf, ts1 = kInf;
  const float a = d.x() * d.x() + d.y() * d.y();
  const float b = o.x() * d.x() + o.y() * d.y();
  const float c = o.x() * o.x() + o.y() * o.y() - r * r;
  if (a < 1e-14f) {
    if (c > 0) return false;
  } else {
    const float disc = b * b - a * c;
    if (disc < 0) return false;
    const float sq = std::sqrt(disc);
    ts0 = (-b - sq) / a;
    ts1 = (-b + sq) / a;
  }
  float tc0 = -kInf, tc1 = kInf;
  if (std::abs(d.z()) < 1e-12f) {
    if (std::abs(o.z()) > hh) return false;
  } else {
    tc0 = (-hh - o.z()) / d.z();
    tc1 = (hh - o.z()) / d.z();
    if (tc0 > tc1) std::swap(tc0, tc1);
  }
  const float tn = std::max(ts0, tc0), tf = std::min(ts1, tc1);
  if (tn > tf) return false;
  in.t = tn;
  if (ts0 >= tc0) {
    const Vector3f q = o + d * tn;
    in.n_local = Vector3f(q.x(), q.y(), 0) / r;
  } else {
    in.n_local = Vector3f(0, 0, d.z() > 0 ? -1.0f : 1.0f);
  }
  out.t = tf;
  if (ts1 <= tc1) {
    const Vector3f q = o + d * tf;
    out.n_local = Vector3f(q.x(), q.y(), 0) / r;
  } else {
    out.n_local = Vector3f(0, 0, d.z() > 0 ? 1.0f : -1.0f);
  }
  return true;
}

// Half-space hit from the ray origin's height oz above the plane and the direction's dz.
inline bool intersect_plane(float oz, float dz, float tmin, Hit& hit) {
  if (oz <= 0 || dz >= 0) return false;
  hit.t = -oz / dz;
  hit.n_local = Vector3f(0, 0, 1);
  return hit.t > tmin;
}

// First hit with t > tmin of a solid (not a half-space), the ray (o, d) in the primitive frame.
bool intersect_local(const Prim& P, const Vector3f& o, const Vector3f& d, float tmin, Hit& hit) {
  Hit in, out;
  switch (P.shape) {
    case Shape::kHalfSpace:
      return false;  // handled above
    case Shape::kBox:
      if (!box_interval(o, d, P.half, in, out) || in.t <= tmin) return false;
      hit = in;
      return true;
    case Shape::kCylinder:
      if (!cylinder_interval(o, d, P.half.x(), P.half.z(), in, out) || in.t <= tmin) return false;
      hit = in;
      return true;
    case Shape::kOpenBox:
    case Shape::kOpenCylinder: {
      const bool round = P.shape == Shape::kOpenCylinder;
      if (!(round ? cylinder_interval(o, d, P.half.x(), P.half.z(), in, out)
                  : box_interval(o, d, P.half, in, out))) {
        return false;
      }
      if (out.t <= tmin) return false;
      const float z0 = -P.half.z() + P.wall, z1 = P.half.z() + kCavityOvershoot;
      const Vector3f oc = o - Vector3f(0, 0, (z0 + z1) / 2);
      Hit cin, cout;
      const Vector3f ch(P.half.x() - P.wall, P.half.y() - P.wall, (z1 - z0) / 2);
      const bool cav = round ? cylinder_interval(oc, d, ch.x(), ch.z(), cin, cout)
                             : box_interval(oc, d, ch, cin, cout);
      // Where the ray enters the shell: the outer surface unless that point lies in the cavity
      // (the open top), then the cavity's far side (inner wall or floor), seen from inside.
      float t = in.t;
      Vector3f n = in.n_local;
      if (cav && cin.t <= in.t && in.t <= cout.t) {
        t = cout.t;
        n = -cout.n_local;
      }
      if (t <= tmin) {
        // The ray starts inside the cavity (a shadow ray from an inner surface).
        if (cav && cin.t <= tmin && tmin < cout.t) {
          t = cout.t;
          n = -cout.n_local;
        } else {
          return false;
        }
      }
      if (t >= out.t) return false;
      hit.t = t;
      hit.n_local = n;
      return true;
    }
  }
  return false;
}

// First hit with t > tmin of a ray starting outside the solid; false when none.
bool intersect(const Prim& P, const Vector3f& o_D, const Vector3f& d_D, float tmin, Hit& hit) {
  if (P.shape == Shape::kHalfSpace) {  // only the height above the plane matters
    return intersect_plane(P.Rt.row(2).dot(o_D - P.p), P.Rt.row(2).dot(d_D), tmin, hit);
  }
  return intersect_local(P, P.Rt * (o_D - P.p), P.Rt * d_D, tmin, hit);
}

// The screen rectangle (inclusive) of a primitive seen from a camera at (R_VD, t_VD) with
// intrinsics k; whole image when any corner is behind or too near the camera, or for planes.
// `near` receives a lower bound of the primitive's depth along the view's optical axis.
std::array<int, 4> screen_box(const Prim& P, const Matrix3f& R_VD, const Vector3f& t_VD,
                              const Intrinsics& k, float& near) {
  const std::array<int, 4> full{0, k.width - 1, 0, k.height - 1};
  near = 0.0f;
  if (P.shape == Shape::kHalfSpace) return full;
  near = kInf;
  float u0 = kInf, u1 = -kInf, v0 = kInf, v1 = -kInf;
  for (int i = 0; i < 8; ++i) {
    const Vector3f s((i & 1) ? 1.f : -1.f, (i & 2) ? 1.f : -1.f, (i & 4) ? 1.f : -1.f);
    const Vector3f c = R_VD * (P.p + P.R * s.cwiseProduct(P.half)) + t_VD;
    near = std::min(near, c.z());
    if (c.z() < 0.05f) {
      near = 0.0f;
      return full;
    }
    const float u = static_cast<float>(k.fx) * c.x() / c.z() + static_cast<float>(k.cx);
    const float v = static_cast<float>(k.fy) * c.y() / c.z() + static_cast<float>(k.cy);
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  auto clampi = [](float x, int hi) {
    return static_cast<int>(std::clamp(x, -1.0f, static_cast<float>(hi + 1)));
  };
  return {clampi(std::floor(u0) - 1, k.width - 1), clampi(std::ceil(u1) + 1, k.width - 1),
          clampi(std::floor(v0) - 1, k.height - 1), clampi(std::ceil(v1) + 1, k.height - 1)};
}

// Per 16x16 tile, the primitives whose screen rectangle overlaps it: the half-spaces first (cheap,
// and they bound the depth), then the solids sorted by their depth
// lower bound (so a cast can skip those behind the nearest hit so far).
struct TileBins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<std::vector<int>> bins;
  std::vector<float> near;  // per primitive

  TileBins(const std::vector<Prim>& prims, const Matrix3f& R_VD, const Vector3f& t_VD,
           const Intrinsics& k) {
    tiles_x = (k.width + kTile - 1) / kTile;
    tiles_y = (k.height + kTile - 1) / kTile;
    bins.resize(static_cast<std::size_t>(tiles_x * tiles_y));
    near.resize(prims.size());
    std::vector<int> order(prims.size());
    for (std::size_t i = 0; i < prims.size(); ++i) order[i] = static_cast<int>(i);
    boxes.resize(prims.size());
    for (std::size_t i = 0; i < prims.size(); ++i) {
      boxes[i] = screen_box(prims[i], R_VD, t_VD, k, near[i]);
    }
    auto key = [&](int i) {
      const bool plane = prims[static_cast<std::size_t>(i)].shape == Shape::kHalfSpace;
      return std::make_pair(!plane, near[static_cast<std::size_t>(i)]);
    };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
    for (int oi : order) {
      const std::size_t i = static_cast<std::size_t>(oi);
      const auto& b = boxes[i];
      if (b[1] < 0 || b[0] >= k.width || b[3] < 0 || b[2] >= k.height) continue;
      const int tx0 = std::max(b[0], 0) / kTile, tx1 = std::min(b[1], k.width - 1) / kTile;
      const int ty0 = std::max(b[2], 0) / kTile, ty1 = std::min(b[3], k.height - 1) / kTile;
      for (int ty = ty0; ty <= ty1; ++ty) {
        for (int tx = tx0; tx <= tx1; ++tx) {
          bins[static_cast<std::size_t>(ty * tiles_x + tx)].push_back(static_cast<int>(i));
        }
      }
    }
    // Flattened (one array and offsets) for the pixel loops.
    offsets.resize(bins.size() + 1);
    offsets[0] = 0;
    for (std::size_t b = 0; b < bins.size(); ++b) {
      offsets[b + 1] = offsets[b] + static_cast<int>(bins[b].size());
      flat.insert(flat.end(), bins[b].begin(), bins[b].end());
    }
  }
  [[nodiscard]] std::span<const int> at(int u, int v) const {
    const auto b = static_cast<std::size_t>((v / kTile) * tiles_x + u / kTile);
    return {flat.data() + offsets[b], flat.data() + offsets[b + 1]};
  }
  std::vector<int> offsets, flat;
  std::vector<std::array<int, 4>> boxes;  // per primitive, its screen rectangle (inclusive)
  // Whether pixel (u, v) lies within `margin` pixels of primitive i's screen rectangle: when not,
  // no ray through (near) that pixel can reach the primitive (the rectangle is conservative).
  [[nodiscard]] bool covers(std::size_t i, int u, int v, int margin) const {
    const auto& b = boxes[i];
    return u >= b[0] - margin && u <= b[1] + margin && v >= b[2] - margin && v <= b[3] + margin;
  }
};

// Per primitive, the ray origin of one view in the primitive frame (and its height above a
// half-space): the same for every pixel of the view.
struct ViewOrigins {
  std::vector<Vector3f> o;
  std::vector<float> oz;
  ViewOrigins(const std::vector<Prim>& prims, const Vector3f& o_D) {
    o.resize(prims.size());
    oz.resize(prims.size());
    for (std::size_t i = 0; i < prims.size(); ++i) {
      const Prim& P = prims[i];
      if (P.shape == Shape::kHalfSpace) {
        oz[i] = P.Rt.row(2).dot(o_D - P.p);
      } else {
        o[i] = P.Rt * (o_D - P.p);
      }
    }
  }
};

struct Nearest {
  float t = kInf;
  int prim = -1;
  Vector3f n_local;
};

// Nearest hit among the candidates. `near` are the depth lower bounds of the view whose rays these
// are (ray parameter = depth along that view's axis), so the sorted solids can stop early.
Nearest cast(const std::vector<Prim>& prims, const TileBins& bins, int u, int v,
             const ViewOrigins& origins, const Vector3f& d) {
  const std::vector<float>& near = bins.near;
  Nearest best;
  Hit h;
  for (int i : bins.at(u, v)) {
    const auto ui = static_cast<std::size_t>(i);
    const Prim& P = prims[ui];
    bool hit = false;
    if (P.shape == Shape::kHalfSpace) {
      hit = intersect_plane(origins.oz[ui], P.Rt.row(2).dot(d), 1e-6f, h);
    } else {
      if (near[ui] >= best.t || !bins.covers(ui, u, v, 1)) continue;
      hit = intersect_local(P, origins.o[ui], P.Rt * d, 1e-6f, h);
    }
    if (hit && h.t < best.t) {
      best.t = h.t;
      best.prim = i;
      best.n_local = h.n_local;
    }
  }
  return best;
}

// --- procedural textures -------------------------------------------------------------------

// A cheap 32-bit integer hash (lowbias32 finaliser) of a lattice point: textures only.
inline std::uint32_t hash3(std::uint32_t seed, std::int32_t a, std::int32_t b) {
  std::uint32_t h = static_cast<std::uint32_t>(a) * 0x8DA6B343u ^
                    static_cast<std::uint32_t>(b) * 0xD8163841u ^ seed * 0xCB1AB31Fu;
  h ^= h >> 16;
  h *= 0x7FEB352Du;
  h ^= h >> 15;
  h *= 0x846CA68Bu;
  h ^= h >> 16;
  return h;
}
inline float h01(std::uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// Smooth value noise in [0, 1) with unit lattice.
float value_noise(std::uint32_t seed, float x, float y) {
  const float fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = h01(hash3(seed, ix, iy)), b = h01(hash3(seed, ix + 1, iy));
  const float c = h01(hash3(seed, ix, iy + 1)), d = h01(hash3(seed, ix + 1, iy + 1));
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

Vector3f rgbf(const Rgb8& c) { return Vector3f(c.r, c.g, c.b) * (1.0f / 255.0f); }

// The artwork layout of one package face (metres), drawn from the face's texture seed.
struct PackageLayout {
  std::uint32_t seed = 0;
  float band0 = 0, band_w = 0, lu = 0, lv = 0, lr = 0, lh = 0;
  explicit PackageLayout(std::uint32_t s = 0) : seed(s) {
    band0 = 0.02f + 0.08f * h01(hash3(s, 1, 0));
    band_w = 0.008f + 0.03f * h01(hash3(s, 2, 0));
    lu = 0.03f + 0.06f * h01(hash3(s, 3, 0));
    lv = 0.03f + 0.1f * h01(hash3(s, 4, 0));
    lr = 0.012f + 0.02f * h01(hash3(s, 5, 0));
    lh = 0.006f + 0.008f * h01(hash3(s, 6, 0));
  }
};

// Printed-package artwork on one face, (u, v) in metres from the face's corner.
Vector3f package(const Material& m, const PackageLayout& L, float u, float v) {
  const std::uint32_t seed = L.seed;
  Vector3f col = rgbf(m.base);
  if (v > L.band0 && v < L.band0 + L.band_w) col = rgbf(m.accent);
  // Diagonal stripes in one corner region.
  if (u < 0.05f && v > 0.1f && std::fmod(u + v, 0.012f) < 0.005f) col = rgbf(m.accent);
  // A round logo.
  const float du = u - L.lu, dv = v - L.lv, r2 = du * du + dv * dv;
  if (r2 < L.lr * L.lr) {
    col = r2 < 0.3025f * L.lr * L.lr ? rgbf(m.base) * 0.5f + rgbf(m.ink) * 0.5f : rgbf(m.accent);
  }
  // Text lines: words of glyph blocks, each glyph a random 3x5 bit pattern.
  const float lh = L.lh;
  const float pitch = lh * 1.7f;
  const auto line = static_cast<std::int32_t>(std::floor(v / pitch));
  const float in_line = v - static_cast<float>(line) * pitch;
  if (in_line < lh && line >= 0 && (hash3(seed, 7, line) & 3u) != 0) {
    const float cw = lh * 0.7f;
    const auto ch = static_cast<std::int32_t>(std::floor(u / cw));
    const std::uint32_t g = hash3(seed, line, ch);
    const bool space = (g & 7u) == 0 || ch < 1;
    if (!space) {
      const int gx =
          std::clamp(static_cast<int>((u - static_cast<float>(ch) * cw) / cw * 4.0f), 0, 3);
      const int gy = std::clamp(static_cast<int>(in_line / lh * 5.0f), 0, 4);
      if (gx < 3 && ((g >> (3 + gy * 3 + gx)) & 1u) != 0) col = rgbf(m.ink);
    }
  }
  // Paper grain: one random value per 2.5 mm cell.
  const float n = h01(hash3(seed ^ 0x55u, static_cast<std::int32_t>(std::floor(u * 400.0f)),
                            static_cast<std::int32_t>(std::floor(v * 400.0f))));
  return col * (0.93f + 0.14f * n);
}

// `cache` holds the last package layout used: neighbouring pixels mostly share a face.
Vector3f texture(const Material& m, int face, float u, float v, PackageLayout& cache) {
  const std::uint32_t seed = m.texture_seed ^ (static_cast<std::uint32_t>(face) * 0x9E3779B9u);
  auto layout = [&]() -> const PackageLayout& {
    if (cache.seed != seed) cache = PackageLayout(seed);
    return cache;
  };
  switch (m.pattern) {
    case 1:
      return package(m, layout(), u, v);
    case 2: {  // wood
      const float grain = value_noise(seed, u * 8.0f, v * 80.0f);
      const float ring = 0.5f + 0.5f * std::sin((v * 90.0f + grain * 6.0f));
      const float fine = h01(hash3(seed, static_cast<std::int32_t>(std::floor(u * 300.f)),
                                   static_cast<std::int32_t>(std::floor(v * 300.f))));
      return rgbf(m.base) * (0.75f + 0.3f * ring + 0.1f * fine);
    }
    case 3: {  // floor tiles with grout
      const float s = 0.3f;
      const float fu = u / s - std::floor(u / s), fv = v / s - std::floor(v / s);
      if (fu < 0.03f || fv < 0.03f) return rgbf(m.accent);
      const auto tu = static_cast<std::int32_t>(std::floor(u / s));
      const auto tv = static_cast<std::int32_t>(std::floor(v / s));
      const float shade = 0.85f + 0.2f * h01(hash3(seed, tu, tv));
      return rgbf(m.base) * shade * (0.9f + 0.2f * value_noise(seed, u * 60.f, v * 60.f));
    }
    case 4: {  // can: metal rims, a printed label in the middle
      if (face == 0) return package(m, layout(), u, v);
      return Vector3f(0.75f, 0.75f, 0.78f) *
             (0.9f + 0.1f * value_noise(seed, u * 200.f, v * 200.f));
    }
    case 5:
      return rgbf(m.base) * (0.92f + 0.12f * value_noise(seed, u * 150.f, v * 150.f));
    default:
      return rgbf(m.base) * (0.95f + 0.08f * value_noise(seed, u * 30.f, v * 30.f));
  }
}

// Face index and (u, v) surface coordinates (metres) of a local hit point on a primitive.
void surface_coords(const Prim& P, const Vector3f& q, const Vector3f& n, int& face, float& u,
                    float& v) {
  switch (P.shape) {
    case Shape::kHalfSpace:
      face = 0;
      u = q.x();
      v = q.y();
      return;
    case Shape::kCylinder:
    case Shape::kOpenCylinder:
      if (std::abs(n.z()) > 0.5f) {
        face = n.z() > 0 ? 1 : 2;
        u = q.x() + P.half.x();
        v = q.y() + P.half.y();
      } else {
        face = 0;  // the side: unrolled
        u = (std::atan2(q.y(), q.x()) + 3.14159265f) * P.half.x();
        v = P.half.z() - q.z();
      }
      return;
    default: {
      const Vector3f a = n.cwiseAbs();
      if (a.z() >= a.x() && a.z() >= a.y()) {
        face = n.z() > 0 ? 1 : 2;
        u = q.x() + P.half.x();
        v = q.y() + P.half.y();
      } else if (a.x() >= a.y()) {
        face = n.x() > 0 ? 3 : 4;
        u = q.y() + P.half.y();
        v = P.half.z() - q.z();
      } else {
        face = n.y() > 0 ? 5 : 6;
        u = q.x() + P.half.x();
        v = P.half.z() - q.z();
      }
    }
  }
}

// Approximately standard normal from one hash (Irwin-Hall of four 16-bit uniforms), for RGB noise.
inline float cheap_normal(std::uint64_t h) {
  float s = 0;
  for (int i = 0; i < 4; ++i)
    s += static_cast<float>((h >> (16 * i)) & 0xFFFFu) * (1.0f / 65536.0f);
  return (s - 2.0f) * 1.7320508f;
}

// Exactly standard normal (Box-Muller) from one 64-bit hash, for depth noise.
inline float normal_from_hash(std::uint64_t h) {
  const float u1 = (static_cast<float>(h >> 40) + 0.5f) * 0x1.0p-24f;
  const float u2 = static_cast<float>(h & 0xFFFFFFu) * 0x1.0p-24f;
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.2831853f * u2);
}

}  // namespace

KinectRenderer::KinectRenderer(const Calibration& calibration, RenderOptions options)
    : calib_(calibration), opts_(options) {
  const Eigen::Vector3d rgb_centre_D = -calib_.R_CD.transpose() * calib_.t_CD;
  Eigen::Vector3d side =
      rgb_centre_D.norm() > 1e-9 ? rgb_centre_D.normalized() : Eigen::Vector3d(-1, 0, 0);
  projector_D_ = (side * opts_.projector_baseline).cast<float>();
  const auto& kd = calib_.depth;
  depth_rays_.resize(static_cast<std::size_t>(kd.width * kd.height));
  for (int v = 0; v < kd.height; ++v) {
    for (int u = 0; u < kd.width; ++u) {
      depth_rays_[static_cast<std::size_t>(v * kd.width + u)] = Vector3f(
          static_cast<float>((u - kd.cx) / kd.fx), static_cast<float>((v - kd.cy) / kd.fy), 1.0f);
    }
  }
  depth_dirs_.resize(depth_rays_.size());
  for (std::size_t i = 0; i < depth_rays_.size(); ++i) depth_dirs_[i] = depth_rays_[i].normalized();
  const auto& kc = calib_.rgb;
  const Matrix3f R_DC = calib_.R_CD.transpose().cast<float>();
  rgb_rays_.resize(static_cast<std::size_t>(kc.width * kc.height));
  for (int v = 0; v < kc.height; ++v) {
    for (int u = 0; u < kc.width; ++u) {
      rgb_rays_[static_cast<std::size_t>(v * kc.width + u)] =
          R_DC * Vector3f(static_cast<float>((u - kc.cx) / kc.fx),
                          static_cast<float>((v - kc.cy) / kc.fy), 1.0f);
    }
  }
}

RenderedFrame KinectRenderer::render(const Scene& scene, std::uint64_t noise_seed) const {
  const Eigen::Isometry3d T_DW = scene.T_WD.inverse();
  std::vector<Prim> prims;
  for (std::size_t oi = 0; oi < scene.objects.size(); ++oi) {
    const SceneObject& o = scene.objects[oi];
    if (!o.present) continue;
    for (const auto& part : o.parts) {
      const Eigen::Isometry3d T = T_DW * o.T_WO * part.T_OP;
      Prim P;
      P.shape = part.shape;
      P.object = static_cast<int>(oi);
      P.R = T.linear().cast<float>();
      P.Rt = P.R.transpose();
      P.p = T.translation().cast<float>();
      P.half = (part.size / 2).cast<float>();
      P.wall = static_cast<float>(part.wall);
      prims.push_back(P);
    }
  }
  const Intrinsics& kd = calib_.depth;
  const Intrinsics& kc = calib_.rgb;
  const Matrix3f I = Matrix3f::Identity();
  const TileBins depth_bins(prims, I, Vector3f::Zero(), kd);
  const TileBins proj_bins(prims, I, -projector_D_, kd);
  const Matrix3f R_CD = calib_.R_CD.cast<float>();
  const Vector3f t_CD = calib_.t_CD.cast<float>();
  const TileBins rgb_bins(prims, R_CD, t_CD, kc);
  const Vector3f rgb_origin_D = -(R_CD.transpose() * t_CD);
  const ViewOrigins depth_origins(prims, Vector3f::Zero());
  const ViewOrigins rgb_origins(prims, rgb_origin_D);
  const Vector3f light_D = (T_DW.linear() * opts_.light_W).cast<float>().normalized();

  // --- depth camera: nearest surface, projector visibility, then the sensor's errors ---
  const std::size_t nd = static_cast<std::size_t>(kd.width * kd.height);
  std::vector<float> ideal(nd, 0.0f);
  std::vector<std::uint16_t> dlabel(nd, 0);
  // Per pixel: the probability that the return is lost for a reason of the surface itself
  // (grazing view, weak or absorbed signal, specular glare); 2 = in the projector's shadow.
  std::vector<float> surface_drop(nd, 0.0f);
  const float pfx = static_cast<float>(kd.fx), pfy = static_cast<float>(kd.fy);
  const float pcx = static_cast<float>(kd.cx), pcy = static_cast<float>(kd.cy);
  for (int v = 0; v < kd.height; ++v) {
    for (int u = 0; u < kd.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * kd.width + u);
      const Vector3f& d = depth_rays_[i];
      const Nearest hit = cast(prims, depth_bins, u, v, depth_origins, d);
      if (hit.prim < 0) continue;
      const Prim& P = prims[static_cast<std::size_t>(hit.prim)];
      const SceneObject& o = scene.objects[static_cast<std::size_t>(P.object)];
      const Vector3f X = d * hit.t;
      const Vector3f n = P.R * hit.n_local;
      ideal[i] = X.z();
      dlabel[i] = static_cast<std::uint16_t>(o.id);
      const float c = std::abs(n.dot(depth_dirs_[i]));
      Vector3f to_proj = projector_D_ - X;
      const float dist_proj = to_proj.norm();
      to_proj /= dist_proj;
      const float cos_proj = n.dot(to_proj);
      {
        // Grazing incidence: the projected pattern is smeared beyond recognition.
        float p = c < 0.12f ? 1.0f : (c < 0.3f ? (0.3f - c) / 0.18f * 0.7f : 0.0f);
        // Weak return: far away or lit at a slant by the projector; dark (IR-absorbing) surfaces.
        const float s = std::max(cos_proj, 0.0f) / (X.z() * X.z());
        // (The divisions only where the ramps are not at zero: most pixels skip them.)
        if (s < 0.07f) p = std::max(p, std::clamp((0.07f - s) / 0.05f, 0.0f, 1.0f));
        const auto refl = static_cast<float>(o.material.ir_reflectivity);
        if (refl < 0.35f) p = std::max(p, std::clamp((0.35f - refl) / 0.3f, 0.0f, 1.0f) * 0.85f);
        // Specular surfaces facing the sensor saturate.
        if (o.material.shiny && c > 0.93f) p = std::max(p, 0.85f);
        surface_drop[i] = p;
      }
      if (opts_.shadows) {
        bool blocked = cos_proj <= 0.0f;
        if (!blocked) {
          const Vector3f Xp = X - projector_D_;
          const int pu = static_cast<int>(pfx * Xp.x() / Xp.z() + pcx + 0.5f);
          const int pv = static_cast<int>(pfy * Xp.y() / Xp.z() + pcy + 0.5f);
          if (pu >= 0 && pv >= 0 && pu < kd.width && pv < kd.height) {
            const Vector3f start = X + n * 0.0005f;
            const Vector3f dir = projector_D_ - start;
            Hit h;
            // Half-spaces (room walls, floor) cannot come between the projector and a point in
            // the room; solids further from the projector than the point cannot either.
            for (int k : proj_bins.at(pu, pv)) {
              const Prim& B = prims[static_cast<std::size_t>(k)];
              if (B.shape == Shape::kHalfSpace) continue;
              if (proj_bins.near[static_cast<std::size_t>(k)] > Xp.z()) break;
              // (pu, pv) is X's projection rounded, and start is within a pixel of X on screen.
              if (!proj_bins.covers(static_cast<std::size_t>(k), pu, pv, 3)) continue;
              if (intersect(B, start, dir, 1e-5f, h) && h.t < 1.0f) {
                blocked = true;
                break;
              }
            }
          }
        }
        if (blocked) surface_drop[i] = 2.0f;
      }
    }
  }

  // Axial noise is spatially correlated, as the Kinect's disparity comes from a correlation window:
  // unit Gaussians on a lattice every kNoiseCell pixels, bilinearly interpolated and renormalised
  // (divided by the weights' norm) so that every pixel's noise is exactly N(0, 1).
  constexpr int kNoiseCell = 4;
  const int gw = kd.width / kNoiseCell + 2, gh = kd.height / kNoiseCell + 2;
  std::vector<float> lattice(static_cast<std::size_t>(gw * gh));
  for (std::size_t k = 0; k < lattice.size(); ++k) {
    lattice[k] = normal_from_hash(mix64(noise_seed ^ (0xD1B54A32D192ED03ull * (k + 1))));
  }
  // The bilinear weights and their norm depend only on the pixel's place within its cell.
  struct NoiseWeights {
    float w00, w10, w01, w11, norm;
  };
  std::array<NoiseWeights, kNoiseCell * kNoiseCell> noise_w{};
  for (int sy = 0; sy < kNoiseCell; ++sy) {
    for (int sx = 0; sx < kNoiseCell; ++sx) {
      const float gx = static_cast<float>(sx) / kNoiseCell,
                  gy = static_cast<float>(sy) / kNoiseCell;
      const float fx = gx, fy = gy;
      NoiseWeights& w = noise_w[static_cast<std::size_t>(sy * kNoiseCell + sx)];
      w.w00 = (1 - fx) * (1 - fy);
      w.w10 = fx * (1 - fy);
      w.w01 = (1 - fx) * fy;
      w.w11 = fx * fy;
      w.norm = std::sqrt(w.w00 * w.w00 + w.w10 * w.w10 + w.w01 * w.w01 + w.w11 * w.w11);
    }
  }
  std::vector<std::uint16_t> raw(nd, 2047);
  // DisparityModel::to_raw without its per-call checks: the valid raw values are found once.
  const auto& model = calib_.disparity;
  std::array<bool, 2048> valid_raw{};
  for (int k = 0; k < 2047; ++k) valid_raw[static_cast<std::size_t>(k)] = model.to_metres(k) > 0;
  const double ma = model.a, mb = model.b;
  for (int v = 0; v < kd.height; ++v) {
    for (int u = 0; u < kd.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * kd.width + u);
      const float z = ideal[i];
      if (z <= 0.0f || surface_drop[i] > 1.5f) continue;
      const std::uint64_t h = mix64(noise_seed ^ (0x9E3779B97F4A7C15ull * (i + 1)));
      if (opts_.dropouts) {
        const double r = unit_from_hash(h);
        double p = surface_drop[i];
        // Depth discontinuities: the correlation window straddles two surfaces.
        bool edge = false;
        const int nb[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
        for (const auto& q : nb) {
          const int x = u + q[0], y = v + q[1];
          if (x < 0 || y < 0 || x >= kd.width || y >= kd.height) continue;
          const float zn = ideal[static_cast<std::size_t>(y * kd.width + x)];
          if (zn <= 0.0f || std::abs(zn - z) > 0.03f * z) edge = true;
        }
        if (edge) p = std::max(p, 0.25);
        if (r < p) continue;
      }
      double zn = z;
      if (opts_.depth_noise) {
        const int ix = u / kNoiseCell, iy = v / kNoiseCell;
        const NoiseWeights& w =
            noise_w[static_cast<std::size_t>((v % kNoiseCell) * kNoiseCell + u % kNoiseCell)];
        const float* g = &lattice[static_cast<std::size_t>(iy * gw + ix)];
        const float n = (w.w00 * g[0] + w.w10 * g[1] + w.w01 * g[gw] + w.w11 * g[gw + 1]) / w.norm;
        zn += axial_sigma(z) * n;
      }
      if (zn <= 0.0) continue;
      const double rv = std::floor(mb - ma / zn + 0.5);
      if (rv >= 0.0 && rv < 2047.0 && valid_raw[static_cast<std::size_t>(rv)]) {
        raw[i] = static_cast<std::uint16_t>(rv);
      }
    }
  }

  // --- RGB camera: colour and labels ---
  const std::size_t nc = static_cast<std::size_t>(kc.width * kc.height);
  std::vector<Rgb8> rgb(nc);
  std::vector<std::uint16_t> labels(nc, 0);
  PackageLayout layout_cache(0xFFFFFFFFu);
  for (int v = 0; v < kc.height; ++v) {
    for (int u = 0; u < kc.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * kc.width + u);
      const Vector3f& d = rgb_rays_[i];
      const Nearest hit = cast(prims, rgb_bins, u, v, rgb_origins, d);
      Vector3f col(0.05f, 0.05f, 0.05f);
      if (hit.prim >= 0) {
        const Prim& P = prims[static_cast<std::size_t>(hit.prim)];
        const SceneObject& o = scene.objects[static_cast<std::size_t>(P.object)];
        labels[i] = static_cast<std::uint16_t>(o.id);
        const Vector3f q = P.Rt * (rgb_origin_D + d * hit.t - P.p);
        int face = 0;
        float su = 0, sv = 0;
        surface_coords(P, q, hit.n_local, face, su, sv);
        const Vector3f albedo = texture(o.material, face, su, sv, layout_cache);
        const Vector3f n = P.R * hit.n_local;
        const float lambert = std::max(n.dot(light_D), 0.0f);
        col = albedo * (0.38f + 0.62f * lambert);
        if (o.material.shiny) {
          const Vector3f view = -d.normalized();
          const Vector3f half = (view + light_D).normalized();
          const float s = std::max(n.dot(half), 0.0f);
          const float s2 = s * s, s4 = s2 * s2, s8 = s4 * s4, s16 = s8 * s8;
          col += Vector3f::Constant(0.5f * s16 * s16);
        }
        // Soft distance falloff of the room light.
        col *= 1.08f - 0.06f * std::min(hit.t, 4.0f);
      }
      if (opts_.rgb_noise) {
        const std::uint64_t h = mix64(noise_seed ^ (0x8CB92BA72F3D8DD7ull * (i + 1)));
        const float sigma = 2.2f / 255.0f;
        col +=
            Vector3f(cheap_normal(h), cheap_normal(mix64(h)), cheap_normal(mix64(h + 1))) * sigma;
      }
      auto to8 = [](float f) {
        return static_cast<std::uint8_t>(std::clamp(f * 255.0f + 0.5f, 0.0f, 255.0f));
      };
      rgb[i] = {to8(col.x()), to8(col.y()), to8(col.z())};
    }
  }

  RenderedFrame out;
  out.raw = DisparityImage(kd.width, kd.height, std::move(raw));
  out.ideal_depth = DepthImage(kd.width, kd.height, std::move(ideal));
  out.depth_labels = LabelImage(kd.width, kd.height, std::move(dlabel));
  out.rgb = RgbImage(kc.width, kc.height, std::move(rgb));
  out.labels = LabelImage(kc.width, kc.height, std::move(labels));
  return out;
}

AccelSample accel_for(const Eigen::Isometry3d& T_WD, double host_time) {
  const Eigen::Vector3d g_D = T_WD.linear().transpose() * Eigen::Vector3d(0, 0, -1);
  AccelSample a;
  a.x = static_cast<std::int16_t>(std::lround(819.0 * g_D.x()));
  a.y = static_cast<std::int16_t>(std::lround(819.0 * g_D.y()));
  a.z = static_cast<std::int16_t>(std::lround(819.0 * g_D.z()));
  a.host_time = host_time;
  return a;
}

}  // namespace unstack::synth
