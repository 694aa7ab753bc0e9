// The Kinect model: noise statistics against the published curve, quantisation, projector shadows,
// hollow shapes, determinism of whole frames and the synth: recording.
#include <gtest/gtest.h>

#include <cmath>

#include "unstack/core/error.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/synth/renderer.hpp"

namespace {

using namespace unstack;
using namespace unstack::synth;
using Eigen::Isometry3d;
using Eigen::Vector3d;

// A wall facing the camera at depth z (camera frame = world frame).
SceneObject wall_at(double z) {
  SceneObject w;
  w.kind = ObjectKind::kWall;
  w.structure = StructureClass::kWall;
  w.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  w.T_WO.translation() = Vector3d(0, 0, z);
  w.parts.push_back({Shape::kHalfSpace, Isometry3d::Identity(), Vector3d::Zero(), 0});
  return w;
}

Scene scene_of(std::vector<SceneObject> objects) {
  Scene s;
  for (std::size_t i = 0; i < objects.size(); ++i) objects[i].id = static_cast<int>(i) + 1;
  s.objects = std::move(objects);
  s.T_WD = Isometry3d::Identity();
  return s;
}

SceneObject box_at(const Vector3d& centre, const Vector3d& size) {
  SceneObject b;
  b.kind = ObjectKind::kBox;
  b.T_WO.translation() = centre;
  b.dims = size;
  b.parts.push_back({Shape::kBox, Isometry3d::Identity(), size, 0});
  return b;
}

// Expected std of the converted depth of a plane at z: Gaussian axial noise, then the 11-bit
// quantiser, integrated numerically.
double expected_std(const DisparityModel& m, double z) {
  const double s = axial_sigma(z);
  double w = 0, mean = 0, sq = 0;
  for (int k = -8000; k <= 8000; ++k) {
    const double x = k / 1000.0;
    const double p = std::exp(-0.5 * x * x);
    const double v = m.to_metres(m.to_raw(z + s * x));
    w += p;
    mean += p * v;
    sq += p * v * v;
  }
  mean /= w;
  return std::sqrt(sq / w - mean * mean);
}

// Measured depth noise on a flat plane follows sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 (plus the
// quantisation step), at several distances.
TEST(Render, DepthNoiseOnAPlaneMatchesTheAxialModel) {
  RenderOptions opt;
  opt.dropouts = false;
  const Calibration cal = Calibration::nyu_default();
  const KinectRenderer r(cal, opt);
  for (double z : {0.8, 1.2, 1.6, 2.0, 2.5, 3.0}) {
    const auto f = r.render(scene_of({wall_at(z)}), 42);
    double n = 0, mean = 0, sq = 0;
    for (auto raw : f.raw.pixels()) {
      const double m = cal.disparity.to_metres(raw);
      ASSERT_GT(m, 0.0);
      n += 1;
      mean += m;
      sq += m * m;
    }
    mean /= n;
    const double sd = std::sqrt(sq / n - mean * mean);
    const double expect = expected_std(cal.disparity, z);
    EXPECT_NEAR(sd, expect, 0.03 * expect) << "z = " << z;
    EXPECT_NEAR(mean, z, 0.2 * axial_sigma(z) + 0.001) << "z = " << z;
    // Against the published curve with the quantisation step q = z^2 / a added as uniform noise.
    const double q = z * z / cal.disparity.a;
    EXPECT_NEAR(sd, std::sqrt(axial_sigma(z) * axial_sigma(z) + q * q / 12), 0.15 * sd);
  }
}

TEST(Render, WithoutNoiseEveryPixelIsTheQuantisedDepth) {
  RenderOptions opt;
  opt.dropouts = false;
  opt.depth_noise = false;
  const Calibration cal = Calibration::nyu_default();
  const auto f = KinectRenderer(cal, opt).render(scene_of({wall_at(1.3)}), 1);
  for (auto raw : f.raw.pixels()) ASSERT_EQ(raw, cal.disparity.to_raw(1.3));
}

// A box 1.1 m away in front of a wall at 2 m: the projector, 7.5 cm beside the IR camera on the
// RGB camera's side (-x here), casts a shadow on the wall beside the box's +x edge, about
// f * b * (1/z1 - 1/z2) pixels wide, and none beside its -x edge.
TEST(Render, ProjectorShadowLiesBesideTheBoxEdge) {
  RenderOptions opt;
  opt.dropouts = false;
  opt.depth_noise = false;
  const Calibration cal = Calibration::nyu_default();
  const Scene s = scene_of({wall_at(2.0), box_at(Vector3d(0, 0, 1.2), Vector3d(0.2, 0.2, 0.2))});
  const auto with = KinectRenderer(cal, opt).render(s, 1);
  opt.shadows = false;
  const auto without = KinectRenderer(cal, opt).render(s, 1);
  const int v = static_cast<int>(cal.depth.cy);
  int left_edge = -1, right_edge = -1;
  for (int u = 0; u < 640; ++u) {
    if (with.depth_labels.at(u, v) == 2) {
      if (left_edge < 0) left_edge = u;
      right_edge = u;
    }
  }
  ASSERT_GT(left_edge, 0);
  int right_shadow = 0, left_shadow = 0;
  for (int u = right_edge + 1; u < 640 && with.raw.at(u, v) == 2047; ++u) ++right_shadow;
  for (int u = left_edge - 1; u >= 0 && with.raw.at(u, v) == 2047; --u) ++left_shadow;
  const double expect = cal.depth.fx * 0.075 * (1 / 1.1 - 1 / 2.0);
  EXPECT_NEAR(right_shadow, expect, 2.0);
  EXPECT_EQ(left_shadow, 0);
  for (auto raw : without.raw.pixels()) ASSERT_NE(raw, 2047);
}

// Looking down into a bowl: the inner floor (bottom + wall) is seen through the open top, and the
// rim in between.
TEST(Render, OpenContainerShowsItsInnerFloor) {
  RenderOptions opt;
  opt.dropouts = false;
  opt.depth_noise = false;
  SceneObject bowl;
  bowl.kind = ObjectKind::kBowl;
  // Bowl axis along -z (towards the camera): its open top faces the camera at z = 1.0.
  bowl.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  bowl.T_WO.translation() = Vector3d(0, 0, 1.05);
  bowl.parts.push_back(
      {Shape::kOpenCylinder, Isometry3d::Identity(), Vector3d(0.2, 0.2, 0.1), 0.01});
  const auto f = KinectRenderer(Calibration::nyu_default(), opt).render(scene_of({bowl}), 1);
  const int cu = static_cast<int>(std::lround(Calibration::nyu_default().depth.cx));
  const int cv = static_cast<int>(std::lround(Calibration::nyu_default().depth.cy));
  EXPECT_NEAR(f.ideal_depth.at(cu, cv), 1.09, 1e-4);  // floor: 1.05 + 0.05 - 0.01
  // On the rim (radius 0.095 m at 1.0 m): the top face of the wall.
  const int ru = cu + static_cast<int>(std::lround(0.095 * 582.6245 / 1.0));
  EXPECT_NEAR(f.ideal_depth.at(ru, cv), 1.0, 1e-4);
  // Outside the bowl: nothing.
  EXPECT_EQ(f.ideal_depth.at(cu + 150, cv), 0.0f);
}

// The two cameras see the same geometry: a depth pixel's surface point, moved into the RGB camera
// with R_CD, t_CD and projected with the RGB intrinsics, lands on a pixel labelled with the same
// object (except near edges and where the RGB camera's view is occluded).
TEST(Render, DepthAndRgbCamerasAgreeThroughTheCalibration) {
  const Calibration cal = Calibration::nyu_default();
  SynthRecording rec(parse_synth_spec("synth:0"));
  const RenderedFrame f = rec.render(0);
  std::size_t n = 0, same = 0;
  for (int v = 0; v < 480; v += 3) {
    for (int u = 0; u < 640; u += 3) {
      const double z = f.ideal_depth.at(u, v);
      if (z <= 0) continue;
      const Vector3d p_D((u - cal.depth.cx) / cal.depth.fx * z,
                         (v - cal.depth.cy) / cal.depth.fy * z, z);
      const Vector3d p_C = cal.R_CD * p_D + cal.t_CD;
      const int uc = static_cast<int>(std::lround(cal.rgb.fx * p_C.x() / p_C.z() + cal.rgb.cx));
      const int vc = static_cast<int>(std::lround(cal.rgb.fy * p_C.y() / p_C.z() + cal.rgb.cy));
      if (!f.labels.contains(uc, vc)) continue;
      ++n;
      same += f.labels.at(uc, vc) == f.depth_labels.at(u, v) ? 1 : 0;
    }
  }
  ASSERT_GT(n, 10000u);
  EXPECT_GT(static_cast<double>(same) / static_cast<double>(n), 0.97);
}

TEST(Render, SameSeedGivesTheSameBytes) {
  SynthRecording a(parse_synth_spec("synth:9:mixed"));
  SynthRecording b(parse_synth_spec("synth:9:mixed"));
  const Frame fa = *a.next(), fb = *b.next();
  EXPECT_TRUE(*fa.raw_disparity() == *fb.raw_disparity());
  EXPECT_TRUE(*fa.rgb() == *fb.rgb());
  EXPECT_TRUE(*fa.labels() == *fb.labels());
  EXPECT_EQ(*fa.accel(), *fb.accel());
  SynthRecording c(parse_synth_spec("synth:10:mixed"));
  EXPECT_FALSE(*fa.raw_disparity() == *c.next()->raw_disparity());
}

TEST(Render, StaticRecordingRedrawsNoiseEachFrame) {
  SynthRecording r(parse_synth_spec("synth:4:stack:2"));
  ASSERT_EQ(r.size(), 2u);
  const Frame f0 = *r.next(), f1 = *r.next();
  EXPECT_FALSE(r.next().has_value());
  EXPECT_FALSE(*f0.raw_disparity() == *f1.raw_disparity());
  EXPECT_TRUE(*f0.labels() == *f1.labels());
  r.seek(1);
  EXPECT_TRUE(*r.next()->raw_disparity() == *f1.raw_disparity());
}

// The accelerometer reads 819 counts along gravity in the depth camera frame; labels mark every
// visible graspable object on the RGB grid; a real scene loses some depth, but not most.
TEST(Render, FramesCarryConsistentAccelAndLabels) {
  SynthRecording r(parse_synth_spec("synth:21:mixed"));
  const Frame f = *r.next();
  const Scene& s = r.sequence().scene;
  const Vector3d g = s.T_WD.linear().transpose() * Vector3d(0, 0, -1);
  const Vector3d a(f.accel()->x, f.accel()->y, f.accel()->z);
  EXPECT_NEAR(a.norm(), 819.0, 2.0);
  EXPECT_GT(a.normalized().dot(g), 0.9999);
  ASSERT_TRUE(f.labels().has_value());
  EXPECT_EQ(f.labels()->width(), 640);
  std::vector<int> count(s.objects.size() + 1, 0);
  for (auto l : f.labels()->pixels()) ++count.at(l);
  int visible = 0;
  for (const auto& o : s.objects) {
    if (o.structure == StructureClass::kGraspable && count[static_cast<std::size_t>(o.id)] > 50) {
      ++visible;
    }
  }
  EXPECT_GE(visible, 2);
  std::size_t valid = 0;
  for (auto raw : f.raw_disparity()->pixels()) valid += raw != 2047 ? 1 : 0;
  const double share = static_cast<double>(valid) / (640.0 * 480.0);
  EXPECT_GT(share, 0.6);
  EXPECT_LT(share, 0.99);
}

TEST(Render, SpecErrorsNameTheProblem) {
  EXPECT_EQ(parse_synth_spec("synth:12").frames, 1);
  EXPECT_EQ(parse_synth_spec("synth:12:sequence").frames, 30);
  EXPECT_EQ(parse_synth_spec("synth:12:side:5").frames, 5);
  auto message = [](const std::string& spec) {
    try {
      (void)parse_synth_spec(spec);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("synth:x").find("seed 'x' is not an unsigned integer"), std::string::npos);
  EXPECT_NE(message("synth:1:pile").find("unknown kind 'pile'"), std::string::npos);
  EXPECT_NE(message("synth:1:stack:0").find("frame count '0'"), std::string::npos);
  EXPECT_NE(message("synth").find("expected synth:SEED"), std::string::npos);
}

}  // namespace
