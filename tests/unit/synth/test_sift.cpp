// The RGB artwork carries enough detail for SIFT: a package seen frontally (the template) is found
// again, rotated, tilted and farther away, among other packages.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "unstack/synth/renderer.hpp"

namespace {

using namespace unstack;
using namespace unstack::synth;
using Eigen::Isometry3d;
using Eigen::Vector3d;

SceneObject package_box(const Vector3d& size, std::uint32_t seed, Rgb8 base, Rgb8 accent) {
  SceneObject b;
  b.kind = ObjectKind::kBox;
  b.dims = size;
  b.parts.push_back({Shape::kBox, Isometry3d::Identity(), size, 0});
  b.material.pattern = 1;
  b.material.base = base;
  b.material.accent = accent;
  b.material.ink = {20, 20, 25};
  b.material.texture_seed = seed;
  return b;
}

SceneObject wall(double z) {
  SceneObject w;
  w.kind = ObjectKind::kWall;
  w.structure = StructureClass::kWall;
  w.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  w.T_WO.translation() = Vector3d(0, 0, z);
  w.parts.push_back({Shape::kHalfSpace, Isometry3d::Identity(), Vector3d::Zero(), 0});
  w.material.base = {180, 180, 175};
  return w;
}

cv::Mat grey(const RgbImage& rgb) {
  cv::Mat m(rgb.height(), rgb.width(), CV_8UC1);
  for (int y = 0; y < rgb.height(); ++y) {
    for (int x = 0; x < rgb.width(); ++x) {
      const Rgb8 p = rgb.at(x, y);
      m.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((p.r * 77 + p.g * 150 + p.b * 29) >> 8);
    }
  }
  return m;
}

Scene scene_of(std::vector<SceneObject> objects) {
  Scene s;
  for (std::size_t i = 0; i < objects.size(); ++i) objects[i].id = static_cast<int>(i) + 1;
  s.objects = std::move(objects);
  return s;
}

TEST(Sift, PackageTemplateIsFoundInAClutteredView) {
  const Vector3d size(0.2, 0.15, 0.06);
  const SceneObject target = package_box(size, 0x1234567u, {230, 200, 40}, {200, 30, 30});
  const KinectRenderer renderer(Calibration::nyu_default());

  // Template: the top face (local +z) frontal at 0.47 m.
  SceneObject t = target;
  t.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  t.T_WO.translation() = Vector3d(0, 0, 0.5);
  const auto ft = renderer.render(scene_of({wall(1.2), t}), 1);
  cv::Mat templ_full = grey(ft.rgb);
  cv::Mat mask(480, 640, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) mask.at<std::uint8_t>(y, x) = ft.labels.at(x, y) == 2 ? 255 : 0;
  }
  const cv::Rect box = cv::boundingRect(mask);
  ASSERT_GT(box.width, 150);
  const cv::Mat templ = templ_full(box).clone();

  // Scene: the same package 0.7 m away, rotated 30 degrees in the image and tilted 20 degrees,
  // beside two other packages.
  SceneObject s = target;
  s.T_WO.linear() =
      (Eigen::AngleAxisd(0.52, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.35, Vector3d::UnitX()) *
       Eigen::Vector3d(1, -1, -1).asDiagonal());
  s.T_WO.translation() = Vector3d(0.05, 0.02, 0.7);
  SceneObject a = package_box(Vector3d(0.15, 0.2, 0.1), 0xBEEFu, {40, 90, 200}, {240, 240, 240});
  a.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  a.T_WO.translation() = Vector3d(-0.22, -0.05, 0.9);
  SceneObject b = package_box(Vector3d(0.12, 0.12, 0.2), 0xF00Du, {60, 170, 60}, {250, 220, 0});
  b.T_WO.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  b.T_WO.translation() = Vector3d(0.25, -0.1, 0.95);
  const auto fs = renderer.render(scene_of({wall(1.3), s, a, b}), 2);
  const cv::Mat scene = grey(fs.rgb);

  auto sift = cv::SIFT::create();
  std::vector<cv::KeyPoint> kt, ks;
  cv::Mat dt, ds;
  sift->detectAndCompute(templ, cv::noArray(), kt, dt);
  sift->detectAndCompute(scene, cv::noArray(), ks, ds);
  ASSERT_GT(kt.size(), 50u);
  cv::BFMatcher matcher(cv::NORM_L2);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(dt, ds, knn, 2);
  std::vector<cv::Point2f> pt, ps;
  for (const auto& m : knn) {
    if (m.size() == 2 && m[0].distance < 0.75f * m[1].distance) {
      pt.push_back(kt[static_cast<std::size_t>(m[0].queryIdx)].pt);
      ps.push_back(ks[static_cast<std::size_t>(m[0].trainIdx)].pt);
    }
  }
  ASSERT_GE(pt.size(), 10u);
  std::vector<std::uint8_t> inliers;
  const cv::Mat H = cv::findHomography(pt, ps, cv::RANSAC, 4.0, inliers);
  ASSERT_FALSE(H.empty());
  int n_in = 0;
  for (auto i : inliers) n_in += i;
  EXPECT_GE(n_in, 15) << kt.size() << " template keypoints, " << pt.size() << " ratio matches";
  // The template's centre maps onto the target package in the scene.
  std::vector<cv::Point2f> c{{templ.cols / 2.0f, templ.rows / 2.0f}}, cs;
  cv::perspectiveTransform(c, cs, H);
  const int cx = static_cast<int>(cs[0].x), cy = static_cast<int>(cs[0].y);
  ASSERT_TRUE(fs.labels.contains(cx, cy));
  EXPECT_EQ(fs.labels.at(cx, cy), 2);
}

}  // namespace
