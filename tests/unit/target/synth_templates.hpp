// Templates rendered from the synthetic generator's textures, for the target tests, the
// evaluation tool and the benchmark: an object of a generated scene photographed alone ("studio"
// render, no other object, no background), from a viewpoint that differs from the scene camera's
// (azimuth offset, closer), cropped to the object with its mask as alpha.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "unstack/core/calibration.hpp"
#include "unstack/core/image.hpp"
#include "unstack/synth/renderer.hpp"
#include "unstack/synth/scene.hpp"

namespace unstack::testing {

struct RgbaTemplate {
  RgbImage rgb;
  Image<std::uint8_t> mask;  ///< 255 on the object
};

/// `object` rendered alone, seen from the direction of `T_WD_scene` turned by `azimuth` radians
/// about the world's vertical through the object, at `distance` metres from its centre (0: at the
/// scene camera's distance).
inline RgbaTemplate studio_template(const synth::SceneObject& object,
                                    const Eigen::Isometry3d& T_WD_scene, double azimuth,
                                    double distance, std::uint64_t noise_seed = 77) {
  synth::Scene studio;
  synth::SceneObject o = object;
  o.id = 1;
  o.present = true;
  studio.objects.push_back(o);
  const Eigen::Vector3d c =
      o.T_WO * Eigen::Vector3d(0, 0, 0.5 * o.dims.z());  // T_WO's origin: centre of the bottom face
  Eigen::Vector3d v = T_WD_scene.translation() - c;
  v = Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) * v;
  const Eigen::Vector3d pos = c + v.normalized() * (distance > 0 ? distance : v.norm());
  const Eigen::Vector3d z = (c - pos).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  studio.T_WD = Eigen::Isometry3d::Identity();
  studio.T_WD.linear().col(0) = x;
  studio.T_WD.linear().col(1) = y;
  studio.T_WD.linear().col(2) = z;
  studio.T_WD.translation() = pos;
  const synth::KinectRenderer renderer(Calibration::nyu_default());
  const synth::RenderedFrame f = renderer.render(studio, noise_seed);
  int x0 = f.rgb.width(), y0 = f.rgb.height(), x1 = -1, y1 = -1;
  for (int yy = 0; yy < f.labels.height(); ++yy) {
    for (int xx = 0; xx < f.labels.width(); ++xx) {
      if (f.labels.at(xx, yy) != 1) continue;
      x0 = std::min(x0, xx);
      y0 = std::min(y0, yy);
      x1 = std::max(x1, xx);
      y1 = std::max(y1, yy);
    }
  }
  RgbaTemplate t;
  if (x1 < 0) return t;
  const int w = x1 - x0 + 1, h = y1 - y0 + 1;
  std::vector<Rgb8> px;
  std::vector<std::uint8_t> mk;
  for (int yy = y0; yy <= y1; ++yy) {
    for (int xx = x0; xx <= x1; ++xx) {
      px.push_back(f.rgb.at(xx, yy));
      mk.push_back(f.labels.at(xx, yy) == 1 ? 255 : 0);
    }
  }
  t.rgb = RgbImage(w, h, std::move(px));
  t.mask = Image<std::uint8_t>(w, h, std::move(mk));
  return t;
}

/// Writes a template as an RGBA PNG (alpha = mask); false when OpenCV cannot write it.
inline bool write_rgba_png(const RgbaTemplate& t, const std::string& path) {
  cv::Mat m(t.rgb.height(), t.rgb.width(), CV_8UC4);
  for (int y = 0; y < t.rgb.height(); ++y) {
    for (int x = 0; x < t.rgb.width(); ++x) {
      const Rgb8 p = t.rgb.at(x, y);
      m.at<cv::Vec4b>(y, x) = {p.b, p.g, p.r, t.mask.at(x, y)};
    }
  }
  return cv::imwrite(path, m);
}

}  // namespace unstack::testing
