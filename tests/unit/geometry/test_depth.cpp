#include <gtest/gtest.h>

#include <cmath>

#include "unstack/geometry/depth.hpp"

namespace unstack {
namespace {

constexpr int W = 640, H = 480;

DisparityImage plane_raw(double z, const DisparityModel& m) {
  return DisparityImage::filled(W, H, m.to_raw(z));
}

// A fronto-parallel plane converts to its (quantised) metric depth and registers at z + t_z.
TEST(Registration, PlaneAtKnownDistance) {
  const Calibration c = Calibration::nyu_default();
  const DisparityConverter conv(c.disparity);
  const DepthRegistrar reg(c);
  const double z_true = 2.0;
  const DepthImage d = conv.convert(plane_raw(z_true, c.disparity));
  const float zq = d.at(100, 100);
  // The quantisation step at 2 m is about z^2 / a = 11 mm: the nearest raw is within half of it.
  EXPECT_NEAR(zq, z_true, 0.5 * z_true * z_true / c.disparity.a + 1e-6);
  for (float z : d.pixels()) ASSERT_EQ(z, zq);

  const DepthImage r = reg.register_depth(d);
  const float expected = zq + static_cast<float>(c.t_CD.z());
  std::size_t valid_inner = 0, inner = 0;
  // The RGB camera sees wider than the depth camera (f 519 vs 583 px): only RGB pixels well inside
  // the depth camera's view, u in [60, 580) and v in [60, 420), can all receive depth.
  for (int v = 60; v < 420; ++v) {
    for (int u = 60; u < 580; ++u) {
      ++inner;
      const float z = r.at(u, v);
      if (z > 0) {
        ++valid_inner;
        ASSERT_NEAR(z, expected, 1e-5) << u << "," << v;
      }
    }
  }
  // Depth pixels are 11 % denser than RGB pixels there, so every such RGB pixel gets one.
  EXPECT_EQ(valid_inner, inner);
}

// One depth pixel lands exactly where the pinhole model and the extrinsics put it.
TEST(Registration, SinglePixelLandsAtProjectedPosition) {
  const Calibration c = Calibration::nyu_default();
  const DepthRegistrar reg(c);
  std::vector<float> px(W * H, 0.0f);
  const int u = 400, v = 300;
  const double z = 1.25;
  px[v * W + u] = static_cast<float>(z);
  const DepthImage r = reg.register_depth(DepthImage(W, H, std::move(px)));
  const double x = (u - c.depth.cx) / c.depth.fx * z + c.t_CD.x();
  const double y = (v - c.depth.cy) / c.depth.fy * z + c.t_CD.y();
  const double zc = z + c.t_CD.z();
  const int uc = static_cast<int>(std::floor(c.rgb.fx * x / zc + c.rgb.cx + 0.5));
  const int vc = static_cast<int>(std::floor(c.rgb.fy * y / zc + c.rgb.cy + 0.5));
  std::size_t valid = 0;
  for (float d : r.pixels()) valid += d > 0;
  EXPECT_EQ(valid, 1u);
  EXPECT_NEAR(r.at(uc, vc), zc, 1e-6);
}

// Where two depth pixels land on one RGB pixel, the nearer one wins.
TEST(Registration, ZBufferNearerWins) {
  Calibration c = Calibration::registered({500, 500, 320, 240, W, H}, "test");
  c.depth.fx = c.depth.fy = 1000;  // twice the RGB focal length: 2x2 depth pixels per RGB pixel
  c.depth.cx = 320;
  c.depth.cy = 240;
  const DepthRegistrar reg(c);
  std::vector<float> px(W * H, 0.0f);
  // Depth pixels (419, 340) and (420, 340) land at u = 369.5 and 370.0: both on RGB pixel
  // (370, 290). The farther one comes second in scan order, so only a z-buffer keeps the nearer.
  px[340 * W + 419] = 1.0f;
  px[340 * W + 420] = 2.0f;
  const DepthImage r = reg.register_depth(DepthImage(W, H, std::move(px)));
  EXPECT_FLOAT_EQ(r.at(370, 290), 1.0f);
  std::size_t valid = 0;
  for (float d : r.pixels()) valid += d > 0;
  EXPECT_EQ(valid, 1u);
}

// A hole in the depth stays a hole after registration: nothing is smeared into it.
TEST(Registration, HolesStayHoles) {
  const Calibration c = Calibration::nyu_default();
  std::vector<float> px(W * H, 1.5f);
  for (int v = 200; v < 280; ++v) {
    for (int u = 280; u < 360; ++u) px[v * W + u] = 0.0f;
  }
  const DepthImage r = DepthRegistrar(c).register_depth(DepthImage(W, H, std::move(px)));
  // The hole's centre, projected: (320, 240) at 1.5 m.
  const double zc = 1.5 + c.t_CD.z();
  const double uc = c.rgb.fx * ((320 - c.depth.cx) / c.depth.fx * 1.5 + c.t_CD.x()) / zc + c.rgb.cx;
  const double vc = c.rgb.fy * ((240 - c.depth.cy) / c.depth.fy * 1.5 + c.t_CD.y()) / zc + c.rgb.cy;
  for (int dv = -25; dv <= 25; ++dv) {
    for (int du = -25; du <= 25; ++du) {
      ASSERT_EQ(r.at(static_cast<int>(uc) + du, static_cast<int>(vc) + dv), 0.0f);
    }
  }
}

// Registering raw disparity directly equals converting, then registering.
TEST(Registration, RawDisparityPathEqualsTwoStepPath) {
  const Calibration c = Calibration::nyu_default();
  const DisparityConverter conv(c.disparity);
  const DepthRegistrar reg(c);
  std::vector<std::uint16_t> px(W * H);
  std::uint32_t state = 12345u;  // fixed LCG: a varied scene with holes and out-of-range values
  for (auto& p : px) {
    state = state * 1664525u + 1013904223u;
    p = static_cast<std::uint16_t>(300 + (state >> 16) % 1800);
  }
  const DisparityImage raw(W, H, std::move(px));
  EXPECT_EQ(reg.register_disparity(raw, conv), reg.register_depth(conv.convert(raw)));
}

// Raw 2047 and values beyond the model's range are invalid after conversion.
TEST(Disparity, InvalidRawValuesBecomeZero) {
  const DisparityConverter conv{DisparityModel{}};
  const DisparityImage raw(4, 1, {2047, 1100, 4000, 700});
  const DepthImage d = conv.convert(raw);
  EXPECT_EQ(d.at(0, 0), 0.0f);
  EXPECT_EQ(d.at(1, 0), 0.0f);
  EXPECT_EQ(d.at(2, 0), 0.0f);  // not an 11-bit value at all
  EXPECT_NEAR(d.at(3, 0), 351.3 / (1092.5 - 700), 1e-6);
}

// The organised cloud back-projects each pixel through the RGB intrinsics; no reading is NaN.
TEST(Cloud, BackProjectsThroughIntrinsics) {
  const Intrinsics k{500, 400, 320, 240, W, H};
  std::vector<float> px(W * H, 0.0f);
  px[100 * W + 50] = 2.0f;
  const Cloud cloud = depth_to_cloud(DepthImage(W, H, std::move(px)), k);
  const Point3f p = cloud.at(50, 100);
  EXPECT_FLOAT_EQ(p.x, (50 - 320) / 500.0f * 2.0f);
  EXPECT_FLOAT_EQ(p.y, (100 - 240) / 400.0f * 2.0f);
  EXPECT_FLOAT_EQ(p.z, 2.0f);
  EXPECT_FALSE(cloud.at(0, 0).valid());
}

// A level Kinect's reading gives gravity along +y; implausible readings give nothing.
TEST(Gravity, FromAccelerometer) {
  auto g = gravity_from_accel({0, 819, 0, 0, 0, 0.0});
  ASSERT_TRUE(g);
  EXPECT_NEAR((*g - Eigen::Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);
  // Pitched down by 30 degrees: gravity gains a +z component (forward) of sin(30 deg).
  g = gravity_from_accel({0, static_cast<std::int16_t>(std::lround(819 * std::cos(M_PI / 6))),
                          static_cast<std::int16_t>(std::lround(819 * std::sin(M_PI / 6))), 0, 0, 0.0});
  ASSERT_TRUE(g);
  EXPECT_NEAR(g->z(), 0.5, 1e-3);
  EXPECT_NEAR(g->y(), std::cos(M_PI / 6), 1e-3);
  EXPECT_FALSE(gravity_from_accel({0, 0, 0, 0, 0, 0.0}));
  EXPECT_FALSE(gravity_from_accel({0, 3000, 0, 0, 0, 0.0}));
}

}  // namespace
}  // namespace unstack
