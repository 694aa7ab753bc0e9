// The one frame type every source yields and every stage reads.
//
// A Frame is an immutable value: it is built once from FrameData, then only read. Copies share the
// data (cheap), so a frame may be fanned out to several stages and threads.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "unstack/core/image.hpp"

namespace unstack {

/// Which camera's pixel grid an image is on.
enum class Grid : std::uint8_t {
  kDepthCamera,  ///< the IR camera's grid: raw Kinect depth, not aligned with RGB
  kRgbCamera,    ///< the RGB camera's grid: registered depth
};

/// One accelerometer reading of a Kinect v1 (`freenect_raw_tilt_state`): counts, 819 = 1 g.
struct AccelSample {
  std::int16_t x = 0, y = 0, z = 0;
  std::int8_t tilt_angle = 0;  ///< half degrees, as the device reports it
  std::uint8_t tilt_status = 0;
  double host_time = 0.0;      ///< seconds since the Unix epoch
  friend bool operator==(const AccelSample&, const AccelSample&) = default;
};

/// Where a frame came from: the source kind, the file(s) and the index in the recording.
struct FrameOrigin {
  std::string source;  ///< e.g. "fakenect", "nyu", "tum", "pcd", "synth"
  std::string file;    ///< the depth file (or the only file), empty for generated frames
  std::string rgb_file;
  std::int64_t index = 0;  ///< frame index in the recording, from 0
  friend bool operator==(const FrameOrigin&, const FrameOrigin&) = default;
};

/// The parts a frame is built from. Fill it, then construct a Frame from it.
struct FrameData {
  std::uint64_t sequence = 0;  ///< number given by the source, from 0, increasing
  double host_time = 0.0;      ///< capture time on the host, seconds since the Unix epoch
  std::optional<std::uint32_t> depth_device_time;  ///< Kinect ~60 MHz counter, wraps every ~71.6 s
  std::optional<std::uint32_t> rgb_device_time;
  std::optional<double> rgb_host_time;
  /// Raw 11-bit disparity on the depth camera grid (Kinect sources).
  std::optional<DisparityImage> raw_disparity;
  /// Metric depth, metres, 0 = none, on `metric_depth_grid` (sources that give metric depth).
  std::optional<DepthImage> metric_depth;
  Grid metric_depth_grid = Grid::kRgbCamera;
  std::optional<RgbImage> rgb;
  std::optional<AccelSample> accel;
  /// Ground-truth instance labels on the RGB grid, when the source has them.
  std::optional<LabelImage> labels;
  FrameOrigin origin;
};

class Frame {
 public:
  explicit Frame(FrameData data) : d_(std::make_shared<const FrameData>(std::move(data))) {}

  [[nodiscard]] std::uint64_t sequence() const noexcept { return d_->sequence; }
  [[nodiscard]] double host_time() const noexcept { return d_->host_time; }
  [[nodiscard]] const std::optional<std::uint32_t>& depth_device_time() const noexcept {
    return d_->depth_device_time;
  }
  [[nodiscard]] const std::optional<std::uint32_t>& rgb_device_time() const noexcept {
    return d_->rgb_device_time;
  }
  [[nodiscard]] const std::optional<double>& rgb_host_time() const noexcept {
    return d_->rgb_host_time;
  }
  [[nodiscard]] const std::optional<DisparityImage>& raw_disparity() const noexcept {
    return d_->raw_disparity;
  }
  [[nodiscard]] const std::optional<DepthImage>& metric_depth() const noexcept {
    return d_->metric_depth;
  }
  [[nodiscard]] Grid metric_depth_grid() const noexcept { return d_->metric_depth_grid; }
  [[nodiscard]] const std::optional<RgbImage>& rgb() const noexcept { return d_->rgb; }
  [[nodiscard]] const std::optional<AccelSample>& accel() const noexcept { return d_->accel; }
  [[nodiscard]] const std::optional<LabelImage>& labels() const noexcept { return d_->labels; }
  [[nodiscard]] const FrameOrigin& origin() const noexcept { return d_->origin; }
  [[nodiscard]] const FrameData& data() const noexcept { return *d_; }

 private:
  std::shared_ptr<const FrameData> d_;
};

}  // namespace unstack
