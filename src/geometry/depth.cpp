#include "unstack/geometry/depth.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace unstack {

DisparityConverter::DisparityConverter(const DisparityModel& model) {
  for (int raw = 0; raw < 2048; ++raw) lut_[static_cast<std::size_t>(raw)] = model.to_metres(raw);
}

DepthImage DisparityConverter::convert(const DisparityImage& raw) const {
  std::vector<float> out(raw.size());
  const std::uint16_t* in = raw.data();
  // Values above 2047 (any of the top five bits set) are not 11-bit readings: invalid.
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = in[i] > 2047u ? 0.0f : lut_[in[i]];
  return {raw.width(), raw.height(), std::move(out)};
}

DepthRegistrar::DepthRegistrar(const Calibration& calibration) : calib_(calibration) {
  const auto& k = calib_.depth;
  const Eigen::Matrix3f R = calib_.R_CD.cast<float>();
  rays_.resize(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height));
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3f ray(static_cast<float>((u - k.cx) / k.fx),
                                static_cast<float>((v - k.cy) / k.fy), 1.0f);
      rays_[static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) +
            static_cast<std::size_t>(u)] = R * ray;
    }
  }
}

namespace {

/// The registration loop, shared by metric depth and raw disparity: `depth_of(i)` gives pixel i's
/// depth in metres (0 = none). Rounds to the nearest RGB pixel centre (pixel u covers
/// [u - 0.5, u + 0.5)); an RGB pixel keeps the nearest depth that lands on it (z-buffer), and
/// pixels that receive none stay 0.
template <class DepthOf>
DepthImage project(const Calibration& calib, const std::vector<Eigen::Vector3f>& rays,
                   DepthOf depth_of) {
  const auto& kc = calib.rgb;
  const int w = kc.width, h = kc.height;
  std::vector<float> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0f);
  const float fx = static_cast<float>(kc.fx), fy = static_cast<float>(kc.fy);
  // +0.5 folded in: truncation of a value >= 0 then rounds to the nearest centre.
  const float cx = static_cast<float>(kc.cx) + 0.5f, cy = static_cast<float>(kc.cy) + 0.5f;
  const float tx = static_cast<float>(calib.t_CD.x()), ty = static_cast<float>(calib.t_CD.y()),
              tz = static_cast<float>(calib.t_CD.z());
  const float wf = static_cast<float>(w), hf = static_cast<float>(h);
  float* o = out.data();
  const std::size_t n = rays.size();
  for (std::size_t i = 0; i < n; ++i) {
    const float z = depth_of(i);
    if (!(z > 0.0f)) continue;
    const Eigen::Vector3f& r = rays[i];
    const float pz = z * r.z() + tz;
    if (pz <= 0.0f) continue;
    const float inv = 1.0f / pz;
    const float fu = fx * (z * r.x() + tx) * inv + cx;
    const float fv = fy * (z * r.y() + ty) * inv + cy;
    if (!(fu >= 0.0f && fv >= 0.0f && fu < wf && fv < hf)) continue;
    float& slot = o[static_cast<std::size_t>(fv) * static_cast<std::size_t>(w) +
                    static_cast<std::size_t>(fu)];
    if (slot == 0.0f || pz < slot) slot = pz;
  }
  return {w, h, std::move(out)};
}

}  // namespace

DepthImage DepthRegistrar::register_depth(const DepthImage& depth) const {
  check_size(depth.width(), depth.height());
  const float* d = depth.data();
  return project(calib_, rays_, [d](std::size_t i) { return d[i]; });
}

DepthImage DepthRegistrar::register_disparity(const DisparityImage& raw,
                                              const DisparityConverter& converter) const {
  check_size(raw.width(), raw.height());
  const std::uint16_t* d = raw.data();
  return project(calib_, rays_, [d, &converter](std::size_t i) {
    return d[i] > 2047u ? 0.0f : converter.metres(d[i]);
  });
}

void DepthRegistrar::check_size(int width, int height) const {
  const auto& kd = calib_.depth;
  if (width != kd.width || height != kd.height) {
    throw std::invalid_argument("register_depth: depth image is " + std::to_string(width) + "x" +
                                std::to_string(height) + ", calibration expects " +
                                std::to_string(kd.width) + "x" + std::to_string(kd.height));
  }
}

Cloud depth_to_cloud(const DepthImage& depth, const Intrinsics& k) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Each point written once, in raster order (no NaN fill of the whole cloud first).
  std::vector<Point3f> pts;
  pts.reserve(depth.size());
  const float ifx = static_cast<float>(1.0 / k.fx), ify = static_cast<float>(1.0 / k.fy);
  const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
  for (int v = 0; v < depth.height(); ++v) {
    const float* row = depth.row(v);
    const float ry = (static_cast<float>(v) - cy) * ify;
    for (int u = 0; u < depth.width(); ++u) {
      const float z = row[u];
      if (z > 0.0f) {
        pts.push_back({(static_cast<float>(u) - cx) * ifx * z, ry * z, z});
      } else {
        pts.push_back({nan, nan, nan});
      }
    }
  }
  return {depth.width(), depth.height(), std::move(pts)};
}

std::optional<DepthImage> registered_depth(const Frame& frame, const Calibration& calibration) {
  if (frame.metric_depth()) {
    if (frame.metric_depth_grid() == Grid::kRgbCamera) return frame.metric_depth();
    return DepthRegistrar(calibration).register_depth(*frame.metric_depth());
  }
  if (frame.raw_disparity()) {
    return DepthRegistrar(calibration)
        .register_disparity(*frame.raw_disparity(), DisparityConverter(calibration.disparity));
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> gravity_from_accel(const AccelSample& a) {
  constexpr double kCountsPerG = 819.0;
  const Eigen::Vector3d v(a.x, a.y, a.z);
  const double g = v.norm() / kCountsPerG;
  if (!(g > 0.5 && g < 1.5)) return std::nullopt;
  return v.normalized();
}

double valid_share(const DepthImage& depth) {
  if (depth.empty()) return 0.0;
  std::size_t n = 0;
  for (float z : depth.pixels()) n += z > 0.0f ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(depth.size());
}

double valid_share(const DisparityImage& raw, const DisparityModel& model) {
  if (raw.empty()) return 0.0;
  const DisparityConverter conv(model);
  std::size_t n = 0;
  for (std::uint16_t r : raw.pixels()) n += (r <= 2047u && conv.metres(r) > 0.0f) ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(raw.size());
}

}  // namespace unstack
