#include "unstack/core/calibration.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/LU>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "unstack/core/error.hpp"

namespace unstack {

float DisparityModel::to_metres(int raw) const noexcept {
  if (raw < min_raw || raw > max_raw || raw >= 2047) return 0.0f;
  const double denom = b - raw;
  if (denom <= 0.0) return 0.0f;
  const double z = a / denom;
  if (z < min_z || z > max_z) return 0.0f;
  return static_cast<float>(z);
}

std::uint16_t DisparityModel::to_raw(double metres) const noexcept {
  if (!(metres > 0.0) || !std::isfinite(metres)) return 2047;
  const long raw = std::lround(b - a / metres);
  if (raw < min_raw || raw > max_raw || raw < 0 || raw >= 2047) return 2047;
  if (to_metres(static_cast<int>(raw)) == 0.0f) return 2047;
  return static_cast<std::uint16_t>(raw);
}

Calibration Calibration::nyu_default() {
  Calibration c;
  c.name = "nyu-kinect";
  c.depth = {582.6245, 582.6910, 313.0448, 238.4439, 640, 480};
  c.rgb = {518.8579, 519.4696, 325.5824, 253.7362, 640, 480};
  c.R_CD = Eigen::Matrix3d::Identity();
  c.t_CD = Eigen::Vector3d(0.025032, -0.000293, 0.000662);
  return c;
}

Calibration Calibration::registered(const Intrinsics& rgb, std::string name) {
  Calibration c;
  c.name = std::move(name);
  c.depth = rgb;
  c.rgb = rgb;
  return c;
}

bool operator==(const Calibration& a, const Calibration& b) {
  return a.name == b.name && a.depth == b.depth && a.rgb == b.rgb && a.R_CD == b.R_CD &&
         a.t_CD == b.t_CD && a.disparity == b.disparity;
}

namespace {

void check_intrinsics(const Intrinsics& k, const std::string& prefix, const std::string& path) {
  auto finite_positive = [&](double v, const char* key) {
    if (!std::isfinite(v)) throw ConfigError(path, prefix + "." + key, "must be a finite number");
    if (v <= 0) throw ConfigError(path, prefix + "." + key, "must be positive");
  };
  finite_positive(k.fx, "fx");
  finite_positive(k.fy, "fy");
  if (!std::isfinite(k.cx)) throw ConfigError(path, prefix + ".cx", "must be a finite number");
  if (!std::isfinite(k.cy)) throw ConfigError(path, prefix + ".cy", "must be a finite number");
  if (k.width <= 0 || k.width > 8192) throw ConfigError(path, prefix + ".width", "must be 1..8192");
  if (k.height <= 0 || k.height > 8192) {
    throw ConfigError(path, prefix + ".height", "must be 1..8192");
  }
  if (k.cx < 0 || k.cx > k.width) throw ConfigError(path, prefix + ".cx", "must lie inside the image");
  if (k.cy < 0 || k.cy > k.height) {
    throw ConfigError(path, prefix + ".cy", "must lie inside the image");
  }
}

}  // namespace

void Calibration::validate(const std::string& path) const {
  check_intrinsics(depth, "depth", path);
  check_intrinsics(rgb, "rgb", path);
  if (!R_CD.allFinite()) throw ConfigError(path, "R_CD", "must be finite");
  if ((R_CD * R_CD.transpose() - Eigen::Matrix3d::Identity()).norm() > 1e-4 ||
      R_CD.determinant() < 0) {
    throw ConfigError(path, "R_CD", "must be a rotation matrix (orthonormal, determinant +1)");
  }
  if (!t_CD.allFinite()) throw ConfigError(path, "t_CD", "must be finite");
  if (t_CD.norm() > 1.0) throw ConfigError(path, "t_CD", "is longer than 1 m: not a Kinect");
  const auto& d = disparity;
  if (!std::isfinite(d.a) || d.a <= 0) throw ConfigError(path, "disparity.a", "must be positive");
  if (!std::isfinite(d.b) || d.b <= 0) throw ConfigError(path, "disparity.b", "must be positive");
  if (d.min_raw < 0 || d.min_raw > 2046) {
    throw ConfigError(path, "disparity.min_raw", "must be 0..2046");
  }
  if (d.max_raw < d.min_raw || d.max_raw > 2046) {
    throw ConfigError(path, "disparity.max_raw", "must be min_raw..2046");
  }
  if (!std::isfinite(d.min_z) || d.min_z < 0) {
    throw ConfigError(path, "disparity.min_z", "must be >= 0");
  }
  if (!std::isfinite(d.max_z) || d.max_z <= d.min_z) {
    throw ConfigError(path, "disparity.max_z", "must be greater than min_z");
  }
}

namespace {

template <class T>
T read_scalar(const YAML::Node& node, const std::string& key, const std::string& path) {
  if (!node) throw ConfigError(path, key, "is missing");
  if (!node.IsScalar()) throw ConfigError(path, key, "must be a number");
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw ConfigError(path, key, "must be a number, got '" + node.Scalar() + "'");
  }
}

template <class T>
T read_scalar_or(const YAML::Node& node, const std::string& key, const std::string& path,
                 T fallback) {
  return node ? read_scalar<T>(node, key, path) : fallback;
}

Intrinsics read_intrinsics(const YAML::Node& node, const std::string& prefix,
                           const std::string& path) {
  if (!node) throw ConfigError(path, prefix, "is missing");
  if (!node.IsMap()) throw ConfigError(path, prefix, "must be a map with fx, fy, cx, cy");
  Intrinsics k;
  k.fx = read_scalar<double>(node["fx"], prefix + ".fx", path);
  k.fy = read_scalar<double>(node["fy"], prefix + ".fy", path);
  k.cx = read_scalar<double>(node["cx"], prefix + ".cx", path);
  k.cy = read_scalar<double>(node["cy"], prefix + ".cy", path);
  k.width = read_scalar_or<int>(node["width"], prefix + ".width", path, 640);
  k.height = read_scalar_or<int>(node["height"], prefix + ".height", path, 480);
  return k;
}

/// Whether `s` is well-formed UTF-8 (no stray continuation byte, overlong form, surrogate or code
/// point above U+10FFFF). YAML is Unicode text; yaml-cpp passes other bytes through unchecked, and
/// its emitter then cannot write them back.
bool valid_utf8(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    }
    if ((c & 0xe0) == 0xc0) {
      n = 1;
      cp = c & 0x1fu;
    } else if ((c & 0xf0) == 0xe0) {
      n = 2;
      cp = c & 0x0fu;
    } else if ((c & 0xf8) == 0xf0) {
      n = 3;
      cp = c & 0x07u;
    } else {
      return false;
    }
    for (std::size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3fu);
    }
    constexpr std::uint32_t kMin[] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    i += n + 1;
  }
  return true;
}

std::vector<double> read_list(const YAML::Node& node, const std::string& key,
                              const std::string& path, std::size_t n) {
  if (!node) throw ConfigError(path, key, "is missing");
  if (!node.IsSequence() || node.size() != n) {
    throw ConfigError(path, key, "must be a list of " + std::to_string(n) + " numbers");
  }
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) {
    v.push_back(read_scalar<double>(node[i], key + "[" + std::to_string(i) + "]", path));
  }
  return v;
}

}  // namespace

Calibration load_calibration(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path, "", "cannot open the calibration file");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, "", std::string("not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw ConfigError(path, "", "must be a YAML map");
  Calibration c;
  c.name = root["name"] && root["name"].IsScalar() ? root["name"].Scalar() : "unnamed";
  if (!valid_utf8(c.name)) throw ConfigError(path, "name", "is not valid UTF-8 text");
  c.depth = read_intrinsics(root["depth"], "depth", path);
  c.rgb = read_intrinsics(root["rgb"], "rgb", path);
  if (root["R_CD"]) {
    const auto r = read_list(root["R_CD"], "R_CD", path, 9);
    for (int i = 0; i < 9; ++i) c.R_CD(i / 3, i % 3) = r[static_cast<std::size_t>(i)];
  }
  const auto t = read_list(root["t_CD"], "t_CD", path, 3);
  c.t_CD = Eigen::Vector3d(t[0], t[1], t[2]);
  if (const auto d = root["disparity"]) {
    if (!d.IsMap()) throw ConfigError(path, "disparity", "must be a map");
    auto& m = c.disparity;
    m.a = read_scalar_or<double>(d["a"], "disparity.a", path, m.a);
    m.b = read_scalar_or<double>(d["b"], "disparity.b", path, m.b);
    m.min_raw = read_scalar_or<int>(d["min_raw"], "disparity.min_raw", path, m.min_raw);
    m.max_raw = read_scalar_or<int>(d["max_raw"], "disparity.max_raw", path, m.max_raw);
    m.min_z = read_scalar_or<double>(d["min_z"], "disparity.min_z", path, m.min_z);
    m.max_z = read_scalar_or<double>(d["max_z"], "disparity.max_z", path, m.max_z);
  }
  c.validate(path);
  return c;
}

void save_calibration(const Calibration& c, const std::string& path) {
  std::ostringstream out;
  out << std::setprecision(17);
  auto intr = [&](const char* name, const Intrinsics& k) {
    out << name << ":\n  fx: " << k.fx << "\n  fy: " << k.fy << "\n  cx: " << k.cx
        << "\n  cy: " << k.cy << "\n  width: " << k.width << "\n  height: " << k.height << "\n";
  };
  out << "# unstack calibration (docs/FORMATS.md). Frames: D depth camera, C RGB camera;\n"
      << "# p_C = R_CD * p_D + t_CD, metres.\n";
  // The name is any text load_calibration() accepted: let yaml-cpp quote and escape it.
  YAML::Emitter name;
  name << YAML::DoubleQuoted << c.name;
  if (!name.good()) throw ConfigError(path, "name", "cannot be written: " + name.GetLastError());
  out << "name: " << name.c_str() << "\n";
  intr("depth", c.depth);
  intr("rgb", c.rgb);
  out << "R_CD: [";
  for (int i = 0; i < 9; ++i) out << (i ? ", " : "") << c.R_CD(i / 3, i % 3);
  out << "]\nt_CD: [" << c.t_CD.x() << ", " << c.t_CD.y() << ", " << c.t_CD.z() << "]\n";
  const auto& d = c.disparity;
  out << "disparity:\n  a: " << d.a << "\n  b: " << d.b << "\n  min_raw: " << d.min_raw
      << "\n  max_raw: " << d.max_raw << "\n  min_z: " << d.min_z << "\n  max_z: " << d.max_z
      << "\n";
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw ConfigError(path, "", "cannot write the calibration file");
  f << out.str();
  if (!f.flush()) throw ConfigError(path, "", "write failed");
}

}  // namespace unstack
