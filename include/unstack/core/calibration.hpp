// Kinect v1 calibration: both cameras' intrinsics, the depth-to-RGB extrinsics and the disparity
// model. Loaded from YAML (config/calibration/*.yaml) and validated on load.
//
// Frames: the depth (IR) camera frame D and the RGB camera frame C, both x right, y down, z forward,
// metres. A point p_D in the depth frame is p_C = R_CD * p_D + t_CD in the RGB frame.
#pragma once

#include <Eigen/Core>
#include <string>

namespace unstack {

/// Pinhole intrinsics in pixels for an image of `width` x `height`.
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 640, height = 480;
  friend bool operator==(const Intrinsics&, const Intrinsics&) = default;
};

/// Raw 11-bit disparity to metres: z = a / (b - raw) (NYU toolbox `depth_rel2depth_abs`).
/// A raw value is valid when min_raw <= raw <= max_raw, raw != 2047, and z lies in [min_z, max_z].
struct DisparityModel {
  double a = 351.3;
  double b = 1092.5;
  int min_raw = 0;
  int max_raw = 2046;
  double min_z = 0.3;
  double max_z = 10.0;
  friend bool operator==(const DisparityModel&, const DisparityModel&) = default;

  /// Metres for a raw value, or 0 when the value is invalid.
  [[nodiscard]] float to_metres(int raw) const noexcept;
  /// The nearest raw value for a depth in metres (inverse model, rounded), 2047 when out of range.
  [[nodiscard]] std::uint16_t to_raw(double metres) const noexcept;
};

struct Calibration {
  std::string name = "nyu-kinect";
  Intrinsics depth;  ///< IR camera
  Intrinsics rgb;    ///< RGB camera
  Eigen::Matrix3d R_CD = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_CD = Eigen::Vector3d::Zero();  ///< metres
  DisparityModel disparity;

  /// The NYU Depth v2 Kinect values (docs/KINECT.md): the default everywhere.
  static Calibration nyu_default();
  /// Depth already registered to an RGB camera with these intrinsics (TUM, PCD, converted data).
  static Calibration registered(const Intrinsics& rgb, std::string name);

  /// Throws ConfigError naming the key (`rgb.fx`, `R_CD`, ...) when a value is not finite or out of
  /// range; `path` is put in the message.
  void validate(const std::string& path = "<calibration>") const;
  friend bool operator==(const Calibration& a, const Calibration& b);
};

/// Reads and validates a calibration YAML file (format in docs/FORMATS.md). Throws ConfigError
/// (unreadable file, missing key, wrong type, invalid value) naming the file and the key.
Calibration load_calibration(const std::string& path);
/// Writes `calibration` as YAML that load_calibration reads back exactly.
void save_calibration(const Calibration& calibration, const std::string& path);

}  // namespace unstack
