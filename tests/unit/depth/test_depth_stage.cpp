// The depth stage: filling never bridges two surfaces, normals and gravity on known geometry, and
// the filter comparison on OSD frames with known-valid pixels blanked out.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/depth/depth_stage.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {
namespace {

Intrinsics vga() { return Intrinsics{525.0, 525.0, 319.5, 239.5, 640, 480}; }

/// Left half a wall at 1.0 m, right half at 1.3 m, grey RGB with the edge visible in colour.
void step_scene(std::vector<float>& depth, std::vector<Rgb8>& rgb) {
  depth.assign(640 * 480, 0.0f);
  rgb.assign(640 * 480, Rgb8{});
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const bool left = x < 320;
      depth[static_cast<std::size_t>(y * 640 + x)] = left ? 1.0f : 1.3f;
      rgb[static_cast<std::size_t>(y * 640 + x)] = left ? Rgb8{200, 60, 60} : Rgb8{60, 60, 200};
    }
  }
}

// A hole straddling a depth edge is filled only with values on one of the two surfaces.
TEST(DepthStage, FillingNeverBridgesADepthEdge) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step_scene(depth, rgb);
  for (int y = 200; y < 210; ++y) {
    for (int x = 314; x < 326; ++x) depth[static_cast<std::size_t>(y * 640 + x)] = 0.0f;
  }
  for (DepthFilter f : {DepthFilter::kBox, DepthFilter::kJointBilateral, DepthFilter::kGuided,
                        DepthFilter::kFastGlobalSmoother, DepthFilter::kDomainTransform}) {
    DepthStageConfig c;
    c.filter = f;
    const DepthStage stage(Calibration::registered(vga(), "test"), c);
    const DepthImage out = stage.filter(DepthImage(640, 480, depth), RgbImage(640, 480, rgb));
    for (int y = 195; y < 215; ++y) {
      for (int x = 300; x < 340; ++x) {
        const float z = out.at(x, y);
        if (z == 0.0f) continue;
        EXPECT_TRUE(std::abs(z - 1.0f) < 0.01f || std::abs(z - 1.3f) < 0.01f)
            << to_string(f) << " invented " << z << " m at " << x << "," << y;
      }
    }
  }
}

// A small hole inside one surface is filled with that surface's depth.
TEST(DepthStage, FillsAHoleInsideOneSurface) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step_scene(depth, rgb);
  for (int y = 100; y < 104; ++y) {
    for (int x = 100; x < 104; ++x) depth[static_cast<std::size_t>(y * 640 + x)] = 0.0f;
  }
  const DepthStage stage(Calibration::registered(vga(), "test"));
  MaskImage filled;
  const DepthImage out =
      stage.filter(DepthImage(640, 480, depth), RgbImage(640, 480, rgb), &filled);
  EXPECT_NEAR(out.at(101, 101), 1.0f, 1e-4f);
  EXPECT_EQ(filled.at(101, 101), 1);
  EXPECT_EQ(filled.at(50, 50), 0);
}

/// Whether the box filter's own window (radius, clipped to the image) holds at least min_support
/// valid pixels around (x, y): such a hole takes the box estimate before any other rule.
bool box_supports(const std::vector<float>& d, int w, int h, int x, int y,
                  const DepthStageConfig& c) {
  int valid = 0, area = 0;
  for (int yy = std::max(0, y - c.radius); yy < std::min(h, y + c.radius + 1); ++yy) {
    for (int xx = std::max(0, x - c.radius); xx < std::min(w, x + c.radius + 1); ++xx) {
      ++area;
      valid += d[static_cast<std::size_t>(yy * w + xx)] > 0.0f ? 1 : 0;
    }
  }
  return static_cast<float>(valid) / static_cast<float>(area) >= static_cast<float>(c.min_support);
}

/// The fill of the holes the guided window cannot reach, as DepthStageConfig documents it: the
/// mean of the valid depths over the (2 fill_radius + 1)^2 window clipped to the image, in the
/// filter's fixed point (0.1 mm), where they are at least min_support of the window and span
/// less than spread_abs + spread_rel z^2; else no depth.
float reference_fallback_fill(const std::vector<float>& d, int w, int h, int x, int y,
                              const DepthStageConfig& c) {
  const int r = c.fill_radius;
  std::uint32_t sum = 0, count = 0;
  float hi = 0.0f, lo = std::numeric_limits<float>::infinity();
  const int x0 = std::max(0, x - r), x1 = std::min(w, x + r + 1);
  const int y0 = std::max(0, y - r), y1 = std::min(h, y + r + 1);
  for (int yy = y0; yy < y1; ++yy) {
    for (int xx = x0; xx < x1; ++xx) {
      const float z = d[static_cast<std::size_t>(yy * w + xx)];
      if (!(z > 0.0f)) continue;
      sum += static_cast<std::uint32_t>(static_cast<double>(z) * 1e4 + 0.5);
      ++count;
      hi = std::max(hi, z);
      lo = std::min(lo, z);
    }
  }
  const int area = (x1 - x0) * (y1 - y0);
  if (count == 0 || !(count >= static_cast<double>(static_cast<float>(c.min_support)) * area)) {
    return 0.0f;
  }
  const auto fill = static_cast<float>(static_cast<double>(sum) / 1e4 / count);
  const bool flat = hi - lo < static_cast<float>(c.spread_abs) +
                                  static_cast<float>(c.spread_rel) * fill * fill;
  return flat ? fill : 0.0f;
}

// Holes the guided filter cannot reach take the unguided box estimate: summed directly when they
// are few, from running column sums when they are many, from the integral images after the box
// filter. On a black-and-white checkerboard the domain transform joins no two pixels, so every
// hole is such a hole; a sloped plane with a 10 cm step (holes near it stay empty). Every hole
// is compared with the rule computed here pixel by pixel, in both regimes of the count.
TEST(DepthStage, HolesBeyondTheGuidedWindowTakeTheBoxMeanOfTheFillWindow) {
  constexpr int w = 640, h = 480;
  std::vector<Rgb8> rgb(static_cast<std::size_t>(w * h));
  std::vector<float> plane(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const auto i = static_cast<std::size_t>(y * w + x);
      rgb[i] = (x + y) % 2 == 0 ? Rgb8{0, 0, 0} : Rgb8{255, 255, 255};
      plane[i] = 1.0f + 0.0005f * static_cast<float>(x) + 0.0003f * static_cast<float>(y) +
                 (x >= 400 ? 0.1f : 0.0f);
    }
  }
  std::mt19937 rng(7);
  struct Case {
    const char* name;
    double share;  // of pixels made holes at random
    bool block;    // and a 40 x 30 hole across the step
  };
  for (const Case& k : {Case{"few holes", 0.002, false}, Case{"many holes", 0.25, true}}) {
    std::vector<float> depth = plane;
    std::bernoulli_distribution hole(k.share);
    for (float& z : depth) {
      if (hole(rng)) z = 0.0f;
    }
    if (k.block) {
      for (int y = 200; y < 230; ++y) {
        for (int x = 380; x < 420; ++x) depth[static_cast<std::size_t>(y * w + x)] = 0.0f;
      }
    }
    std::size_t holes = 0, filled_holes = 0;
    for (const DepthFilter f : {DepthFilter::kDomainTransform, DepthFilter::kBox}) {
      DepthStageConfig c;
      c.filter = f;
      c.speckle_radius = 0;  // the speckle rule (next test) would fill some holes left here
      const DepthStage stage(Calibration::registered(vga(), "test"), c);
      const DepthImage out = stage.filter(DepthImage(w, h, depth), RgbImage(w, h, rgb));
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          if (depth[static_cast<std::size_t>(y * w + x)] > 0.0f) continue;
          // The box filter's own window (radius) first: holes it supports are not compared.
          if (f == DepthFilter::kBox && box_supports(depth, w, h, x, y, c)) continue;
          const float want = reference_fallback_fill(depth, w, h, x, y, c);
          ++holes;
          filled_holes += want > 0.0f ? 1 : 0;
          ASSERT_NEAR(out.at(x, y), want, 1e-6f)
              << k.name << ", " << to_string(f) << ", hole at " << x << "," << y;
        }
      }
    }
    // Both outcomes occur: filled on the plane, left empty across the step.
    EXPECT_GT(filled_holes, holes / 2) << k.name;
    EXPECT_LT(filled_holes, holes) << k.name;
  }
}

/// The speckle rule as DepthStageConfig documents it, for a hole neither other rule fills: over
/// the (2 speckle_radius + 1)^2 window (inside the image), every quadrant around the hole holds a
/// valid depth and the valid depths span less than spread_abs + spread_rel z^2; the fill is their
/// mean (the box filter's estimate over the same window, when the box filter runs with radius
/// speckle_radius). Else no depth.
float reference_speckle_fill(const std::vector<float>& d, int w, int h, int x, int y,
                             const DepthStageConfig& c) {
  const int r = c.speckle_radius;
  if (x - r < 0 || y - r < 0 || x + r >= w || y + r >= h) return 0.0f;
  bool quadrant[4] = {false, false, false, false};
  double sum = 0;
  int count = 0;
  float hi = 0.0f, lo = std::numeric_limits<float>::infinity();
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const float z = d[static_cast<std::size_t>((y + dy) * w + x + dx)];
      if (!(z > 0.0f)) continue;
      if (dx > 0 && dy >= 0) quadrant[0] = true;
      if (dx <= 0 && dy > 0) quadrant[1] = true;
      if (dx < 0 && dy <= 0) quadrant[2] = true;
      if (dx >= 0 && dy < 0) quadrant[3] = true;
      sum += z;
      ++count;
      hi = std::max(hi, z);
      lo = std::min(lo, z);
    }
  }
  if (!(quadrant[0] && quadrant[1] && quadrant[2] && quadrant[3])) return 0.0f;
  const auto fill = static_cast<float>(sum / count);
  const bool flat =
      hi - lo < static_cast<float>(c.spread_abs) + static_cast<float>(c.spread_rel) * fill * fill;
  return flat ? fill : 0.0f;
}

// The scattered dropouts of an IR-dark surface: 60 % of a sloped plane's pixels lost at random,
// with a 10 cm step and an unmeasured band along the left border. Near the step the wide fill
// window holds both sides, so the fallback leaves many holes the speckle rule fills; every hole
// is compared with the rules computed here pixel by pixel (box filter, radius = speckle_radius,
// so that the guided estimate is the window's mean). Holes in the band (the far side of the edge
// of the measured data) stay empty; with speckle_radius 0 the rule fills nothing.
TEST(DepthStage, SpeckleHolesTakeTheMeanOfTheirWindowWhenEveryQuadrantHoldsDepth) {
  constexpr int w = 640, h = 480, band = 40;
  std::vector<float> depth(static_cast<std::size_t>(w * h));
  std::mt19937 rng(11);
  std::bernoulli_distribution lost(0.6);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float z = 1.0f + 0.0005f * static_cast<float>(x) + 0.0003f * static_cast<float>(y) +
                      (x >= 400 ? 0.1f : 0.0f);
      depth[static_cast<std::size_t>(y * w + x)] = (x < band || lost(rng)) ? 0.0f : z;
    }
  }
  const std::vector<Rgb8> rgb(static_cast<std::size_t>(w * h), Rgb8{128, 128, 128});
  DepthStageConfig c;
  c.filter = DepthFilter::kBox;
  c.radius = c.speckle_radius;
  c.speckle_passes = 1;  // one pass: the rule on raw depths alone (the next test: more passes)
  const DepthStage stage(Calibration::registered(vga(), "test"), c);
  const DepthImage out = stage.filter(DepthImage(w, h, depth), RgbImage(w, h, rgb));
  DepthStageConfig off = c;
  off.speckle_radius = 0;
  const DepthImage out_off = DepthStage(Calibration::registered(vga(), "test"), off)
                                 .filter(DepthImage(w, h, depth), RgbImage(w, h, rgb));
  std::size_t by_speckle = 0, left = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (depth[static_cast<std::size_t>(y * w + x)] > 0.0f) continue;
      if (x < band) {
        ASSERT_EQ(out.at(x, y), 0.0f) << "hole in the unmeasured band at " << x << "," << y;
        continue;
      }
      // Holes the box filter's own window supports are filled by it first: not compared.
      if (box_supports(depth, w, h, x, y, c)) continue;
      const float fallback = reference_fallback_fill(depth, w, h, x, y, c);
      if (fallback > 0.0f) {
        ASSERT_NEAR(out.at(x, y), fallback, 1e-6f) << "fallback hole at " << x << "," << y;
        continue;
      }
      const float want = reference_speckle_fill(depth, w, h, x, y, c);
      // The box estimate is the mean in the filter's fixed point (0.1 mm).
      ASSERT_NEAR(out.at(x, y), want, 1e-4f) << "speckle hole at " << x << "," << y;
      ASSERT_EQ(out_off.at(x, y), 0.0f) << "filled without the speckle rule at " << x << "," << y;
      (want > 0.0f ? by_speckle : left) += 1;
    }
  }
  // Both outcomes occur: filled on either side of the step, left empty on it.
  EXPECT_GT(by_speckle, 1000u);
  EXPECT_GT(left, 100u);
}

// Further speckle passes: a sloped plane that returns a quarter of its pixels, a 10 cm step at
// x = 200, an unmeasured band. Each pass fills more of the surface, every fill within 1 cm of the
// plane it lies on (none across the step: the spread test), nothing in the band. The density
// gate: a further pass fills a hole only when fewer than speckle_sparse of its window's pixels
// are measured (raw); at 0.04 (none of 25) almost nothing beyond one pass, and only such holes.
TEST(DepthStage, FurtherSpecklePassesFillASparseSurfaceAndOnlyWhereItIsSparse) {
  constexpr int w = 640, h = 480, band = 40, step = 200, r = 2;
  auto truth = [](int x, int y) {
    return 1.0f + 0.0005f * static_cast<float>(x) + 0.0003f * static_cast<float>(y) +
           (x >= step ? 0.1f : 0.0f);
  };
  std::vector<float> depth(static_cast<std::size_t>(w * h));
  std::mt19937 rng(19);
  std::bernoulli_distribution lost(0.75);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      depth[static_cast<std::size_t>(y * w + x)] = (x < band || lost(rng)) ? 0.0f : truth(x, y);
    }
  }
  const std::vector<Rgb8> rgb(static_cast<std::size_t>(w * h), Rgb8{128, 128, 128});
  auto run = [&](int passes, double sparse) {
    DepthStageConfig c;
    c.speckle_radius = r;
    c.speckle_passes = passes;
    c.speckle_sparse = sparse;
    return DepthStage(Calibration::registered(vga(), "test"), c)
        .filter(DepthImage(w, h, depth), RgbImage(w, h, rgb));
  };
  auto measured_around = [&](int x, int y) {
    int n = 0;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        n += depth[static_cast<std::size_t>((y + dy) * w + x + dx)] > 0.0f ? 1 : 0;
      }
    }
    return n;
  };
  const DepthImage one = run(1, 0.3), two = run(2, 0.3), four = run(4, 0.3), gated = run(4, 0.04);
  std::size_t holes = 0, filled[3] = {0, 0, 0}, gated_more = 0;
  const DepthImage* outs[4] = {&one, &two, &four, &gated};
  for (int y = r; y < h - r; ++y) {
    for (int x = r; x < w - r; ++x) {
      if (depth[static_cast<std::size_t>(y * w + x)] > 0.0f) continue;
      for (const DepthImage* o : outs) {
        const float z = o->at(x, y);
        if (x < band) {
          ASSERT_EQ(z, 0.0f) << "hole in the unmeasured band at " << x << "," << y;
        } else if (z > 0.0f) {
          ASSERT_NEAR(z, truth(x, y), 0.01f) << "fill off its plane at " << x << "," << y;
        }
      }
      if (gated.at(x, y) != one.at(x, y)) {
        ++gated_more;
        ASSERT_EQ(one.at(x, y), 0.0f) << "one pass's fill changed at " << x << "," << y;
        ASSERT_EQ(measured_around(x, y), 0)
            << "gated fill with measured pixels near " << x << "," << y;
      }
      if (x >= band + 10 && std::abs(x - step) > 10) {
        ++holes;
        for (int k = 0; k < 3; ++k) filled[k] += outs[k]->at(x, y) > 0.0f ? 1 : 0;
      }
    }
  }
  // One pass leaves a good share of the holes; each further pass fills more.
  EXPECT_LT(filled[0], holes * 9 / 10);
  EXPECT_GT(filled[1], filled[0] + holes / 20);
  EXPECT_GT(filled[2], filled[1]);
  EXPECT_LT(gated_more, holes / 100);
}

TEST(DepthStage, SpecklePassesAndSparseShareOutOfRangeAreConfigErrors) {
  DepthStageConfig c;
  c.speckle_passes = 0;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_passes = 9;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_passes = 8;
  EXPECT_NO_THROW(DepthStage(Calibration::registered(vga(), "test"), c));
  c.speckle_sparse = 0.0;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_sparse = 1.5;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_sparse = 1.0;
  EXPECT_NO_THROW(DepthStage(Calibration::registered(vga(), "test"), c));
}

TEST(DepthStage, SpeckleRadiusOutOfRangeIsAConfigError) {
  DepthStageConfig c;
  c.speckle_radius = 8;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_radius = -1;
  EXPECT_THROW(DepthStage(Calibration::registered(vga(), "test"), c), ConfigError);
  c.speckle_radius = 7;
  EXPECT_NO_THROW(DepthStage(Calibration::registered(vga(), "test"), c));
}

// A tilted plane: normals within 1 degree of the true one, gravity opposite to it.
TEST(DepthStage, NormalsAndGravityOfATiltedPlane) {
  // Plane n . p + d = 0 with n facing the camera and up in the image (y < 0).
  const Eigen::Vector3d n = Eigen::Vector3d(0.0, -0.8, -0.6).normalized();
  const double d = 0.9;
  const Intrinsics k = vga();
  std::vector<float> depth(640 * 480, 0.0f);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const Eigen::Vector3d ray((x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0);
      const double t = -d / n.dot(ray);
      if (t > 0.3 && t < 4.0) depth[static_cast<std::size_t>(y * 640 + x)] = static_cast<float>(t);
    }
  }
  DepthStageConfig c;
  c.filter = DepthFilter::kNone;
  const DepthStage stage(Calibration::registered(k, "test"), c);
  const DepthStageResult r = stage.process(DepthImage(640, 480, depth), RgbImage{});
  const Point3f& pn = r.normals.at(320, 300);
  ASSERT_TRUE(pn.valid());
  EXPECT_GT(Eigen::Vector3d(pn.x, pn.y, pn.z).dot(n), std::cos(1.0 * M_PI / 180.0));
  ASSERT_TRUE(r.gravity.has_value());
  EXPECT_EQ(r.gravity_source, "dominant-plane");
  EXPECT_GT(r.gravity->dot(-n), std::cos(1.0 * M_PI / 180.0));
}

// With an accelerometer reading, gravity comes from it (rotated into the RGB frame).
/// compute_normals' per-pixel rule written out in scalar code (no vector paths).
Point3f reference_normal(const Cloud& cloud, int x, int y, int r) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Point3f c = cloud.at(x, y);
  if (!(c.z > 0.0f)) return {nan, nan, nan};
  const float dz = c.z - 0.4f;
  const float lim = 4.0f * (0.0012f + 0.0019f * dz * dz) + 0.01f;
  auto near = [&](int xx, int yy) {
    return xx >= 0 && yy >= 0 && xx < cloud.width() && yy < cloud.height() &&
           std::abs(cloud.at(xx, yy).z - c.z) < lim;
  };
  const bool xl = near(x - r, y), xh = near(x + r, y), yl = near(x, y - r), yh = near(x, y + r);
  if (!(xl || xh) || !(yl || yh)) return {nan, nan, nan};
  const Point3f ax = xl ? cloud.at(x - r, y) : c, bx = xh ? cloud.at(x + r, y) : c;
  const Point3f ay = yl ? cloud.at(x, y - r) : c, by = yh ? cloud.at(x, y + r) : c;
  const float tx0 = bx.x - ax.x, tx1 = bx.y - ax.y, tx2 = bx.z - ax.z;
  const float ty0 = by.x - ay.x, ty1 = by.y - ay.y, ty2 = by.z - ay.z;
  const float nx = ty1 * tx2 - ty2 * tx1, ny = ty2 * tx0 - ty0 * tx2, nz = ty0 * tx1 - ty1 * tx0;
  const float len2 = nx * nx + ny * ny + nz * nz;
  if (!(len2 > 1e-24f)) return {nan, nan, nan};
  float inv = 1.0f / std::sqrt(len2);
  if (nx * c.x + ny * c.y + nz * c.z > 0) inv = -inv;
  return {nx * inv, ny * inv, nz * inv};
}

TEST(DepthStage, NormalsBitIdenticalToTheScalarRule) {
  // 49 columns: the interior of each row is covered by the 8-wide (AVX2 when available), 4-wide
  // and scalar loops; holes, zeros and depth steps exercise every branch of the rule.
  const int w = 49, h = 23;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<Point3f> p(static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float z = 1.0f + 0.002f * static_cast<float>(x) + 0.05f * std::sin(0.3f * static_cast<float>(y));
      z += 0.003f * u(rng) + (x > 30 ? 0.2f : 0.0f);
      const float roll = u(rng);
      if (roll < 0.08f) z = std::numeric_limits<float>::quiet_NaN();
      else if (roll < 0.12f) z = 0.0f;
      p[static_cast<std::size_t>(y * w + x)] = {(static_cast<float>(x) - 24.0f) * z / 525.0f,
                                                (static_cast<float>(y) - 11.0f) * z / 525.0f, z};
    }
  }
  const Cloud cloud(w, h, std::move(p));
  for (int r = 1; r <= 3; ++r) {
    const NormalImage n = compute_normals(cloud, r);
    int with_normal = 0;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const Point3f want = reference_normal(cloud, x, y, r);
        const Point3f got = n.at(x, y);
        EXPECT_EQ(std::memcmp(&want, &got, sizeof(Point3f)), 0) << "r " << r << " at " << x << "," << y;
        with_normal += std::isfinite(want.x) ? 1 : 0;
      }
    }
    EXPECT_GT(with_normal, w * h / 3) << "r " << r;
  }
}

TEST(DepthStage, GravityFromTheAccelerometerWhenPresent) {
  std::vector<float> depth;
  std::vector<Rgb8> rgb;
  step_scene(depth, rgb);
  const DepthStage stage(Calibration::registered(vga(), "test"));
  AccelSample a;
  a.y = 819;
  const DepthStageResult r = stage.process(DepthImage(640, 480, depth), RgbImage(640, 480, rgb), a);
  ASSERT_TRUE(r.gravity.has_value());
  EXPECT_EQ(r.gravity_source, "accelerometer");
  EXPECT_NEAR(r.gravity->y(), 1.0, 1e-9);
}

struct FillFigures {
  double filled = 0, rmse = 0, invented = 0;  // share filled, RMSE (m), share with error > 2 cm
};

/// Blanks 8x8 blocks of valid pixels (fixed seed, ~4 % of the valid pixels) and scores the fill.
FillFigures blank_and_fill(const Frame& f, const Calibration& calib, DepthFilter filter) {
  const DepthImage& truth = *f.metric_depth();
  std::vector<float> holed = truth.copy_pixels();
  std::vector<std::uint8_t> blanked(truth.size(), 0);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(0, 631), uy(0, 471);
  for (int b = 0; b < 200; ++b) {
    const int x0 = ux(rng), y0 = uy(rng);
    for (int y = y0; y < y0 + 8; ++y) {
      for (int x = x0; x < x0 + 8; ++x) {
        const auto i = static_cast<std::size_t>(y * 640 + x);
        if (holed[i] > 0) {
          holed[i] = 0;
          blanked[i] = 1;
        }
      }
    }
  }
  DepthStageConfig c;
  c.filter = filter;
  const DepthStage stage(calib, c);
  const DepthImage out = stage.filter(DepthImage(640, 480, holed), *f.rgb());
  std::size_t n = 0, filled = 0, bad = 0;
  double se = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (!blanked[i]) continue;
    ++n;
    if (out.data()[i] == 0) continue;
    ++filled;
    const double e = out.data()[i] - truth.data()[i];
    se += e * e;
    if (std::abs(e) > 0.02) ++bad;
  }
  FillFigures r;
  r.filled = static_cast<double>(filled) / static_cast<double>(n);
  r.rmse = filled ? std::sqrt(se / static_cast<double>(filled)) : 0.0;
  r.invented = filled ? static_cast<double>(bad) / static_cast<double>(filled) : 0.0;
  return r;
}

// The comparison behind the default filter (docs/SEGMENTATION.md): every candidate on OSD frames
// with known depth blanked out. The default must fill most blanked pixels, accurately, and
// invent (error > 2 cm) almost nothing.
TEST(DepthStage, FilterComparisonOnOsdFramesWithBlankedPixels) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  const DepthFilter filters[] = {DepthFilter::kDomainTransform, DepthFilter::kBox,
                                 DepthFilter::kJointBilateral, DepthFilter::kGuided,
                                 DepthFilter::kFastGlobalSmoother};
  constexpr int kFilters = 5;
  FillFigures sum[kFilters];
  const char* scenes[] = {"learn3.pcd", "learn20.pcd", "learn29.pcd", "learn36.pcd"};
  for (const char* s : scenes) {
    auto rec = open_pcd(testing::real_data(std::string("osd-learn/") + s));
    const Frame f = *rec->next();
    for (int k = 0; k < kFilters; ++k) {
      const FillFigures r = blank_and_fill(f, rec->info().calibration, filters[k]);
      sum[k].filled += r.filled / 4;
      sum[k].rmse += r.rmse / 4;
      sum[k].invented += r.invented / 4;
    }
  }
  for (int k = 0; k < kFilters; ++k) {
    std::printf("filter %-16s filled %.3f  rmse %.4f m  invented(>2cm) %.4f\n",
                to_string(filters[k]).c_str(), sum[k].filled, sum[k].rmse, sum[k].invented);
  }
  const FillFigures& chosen = sum[0];  // the default, domain transform
  EXPECT_EQ(DepthStageConfig{}.filter, DepthFilter::kDomainTransform);
  EXPECT_GT(chosen.filled, 0.5);
  EXPECT_LT(chosen.rmse, 0.01);
  EXPECT_LT(chosen.invented, 0.02);
}

}  // namespace
}  // namespace unstack
