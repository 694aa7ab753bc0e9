#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string_view>

#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/pnm.hpp"

namespace unstack {

namespace fs = std::filesystem;

std::optional<DumpEntry> parse_dump_name(const std::string& name) {
  // <type>-<host time>-<device timestamp>.<ext>
  if (name.size() < 7 || name[1] != '-') return std::nullopt;
  DumpEntry e;
  e.type = name[0];
  const char* expected_ext = e.type == 'd' ? ".pgm" : e.type == 'r' ? ".ppm" : e.type == 'a' ? ".dump" : nullptr;
  if (expected_ext == nullptr) return std::nullopt;
  const auto dash = name.find('-', 2);
  const auto dot = name.rfind('.');
  if (dash == std::string::npos || dot == std::string::npos || dot < dash) return std::nullopt;
  if (name.substr(dot) != expected_ext) return std::nullopt;
  const std::string host = name.substr(2, dash - 2);
  const std::string dev = name.substr(dash + 1, dot - dash - 1);
  if (host.empty() || dev.empty()) return std::nullopt;
  // The recorder writes the host time with %f: digits, optionally '.' and digits. strtod alone
  // would also take white space, a sign, an exponent or hex ("1.5E82"), which no recorder writes.
  const auto point = host.find('.');
  const auto is_digits = [](std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (!is_digits(std::string_view(host).substr(0, point)) ||
      (point != std::string::npos && !is_digits(std::string_view(host).substr(point + 1)))) {
    return std::nullopt;
  }
  char* end = nullptr;
  e.host_time = std::strtod(host.c_str(), &end);
  if (end != host.c_str() + host.size() || !std::isfinite(e.host_time) || e.host_time < 0) {
    return std::nullopt;
  }
  if (!std::all_of(dev.begin(), dev.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      dev.size() > 10) {
    return std::nullopt;
  }
  const unsigned long long d = std::strtoull(dev.c_str(), nullptr, 10);
  if (d > 0xffffffffull) return std::nullopt;
  e.device_time = static_cast<std::uint32_t>(d);
  e.file = name;
  return e;
}

std::string dump_name(char type, double host_time, std::uint32_t device_time) {
  const char* ext = type == 'd' ? "pgm" : type == 'r' ? "ppm" : "dump";
  // %f of a large time is long (1e300 has 301 digits): size the buffer instead of truncating.
  const int n = std::snprintf(nullptr, 0, "%c-%f-%" PRIu32 ".%s", type, host_time, device_time, ext);
  std::string name(static_cast<std::size_t>(n > 0 ? n : 0), '\0');
  std::snprintf(name.data(), name.size() + 1, "%c-%f-%" PRIu32 ".%s", type, host_time, device_time,
                ext);
  return name;
}

FakenectRecording::FakenectRecording(const fs::path& dir,
                                     const std::optional<Calibration>& calibration_override,
                                     FakenectOptions options)
    : dir_(dir) {
  info_.kind = "fakenect";
  info_.location = dir.string();
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "not a folder");
  const fs::path index = dir / "INDEX.txt";
  std::ifstream in(index);
  if (!in) throw InputError(index.string(), "missing: not a fakenect / NYU raw dump");

  if (calibration_override) {
    info_.calibration = *calibration_override;
  } else if (fs::exists(dir / "calibration.yaml")) {
    info_.calibration = load_calibration((dir / "calibration.yaml").string());
  } else {
    info_.calibration = Calibration::nyu_default();
  }

  std::vector<DumpEntry> depth, rgb, accel;
  std::string line;
  std::size_t line_no = 0;
  double last[3] = {-1.0, -1.0, -1.0};
  while (std::getline(in, line)) {
    ++line_no;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (line.empty()) continue;
    auto e = parse_dump_name(line);
    if (!e) {
      info_.problems.push_back(index.string() + ":" + std::to_string(line_no) +
                               ": not a dump file name: '" + line.substr(0, 80) + "'");
      continue;
    }
    e->line = line_no;
    const int slot = e->type == 'd' ? 0 : e->type == 'r' ? 1 : 2;
    if (e->host_time < last[slot]) {
      info_.problems.push_back(index.string() + ":" + std::to_string(line_no) +
                               ": host time goes backwards (" + e->file + "): entry skipped");
      continue;
    }
    last[slot] = e->host_time;
    (slot == 0 ? depth : slot == 1 ? rgb : accel).push_back(*e);
  }
  if (depth.empty()) throw InputError(index.string(), "lists no depth frame (d-*.pgm)");
  info_.has_accel = !accel.empty();
  info_.has_labels = fs::is_directory(dir / "labels");

  std::size_t r = 0, a = 0;
  std::vector<bool> rgb_used(rgb.size(), false);
  for (const auto& d : depth) {
    Slot s{d, std::nullopt, std::nullopt};
    // Nearest RGB in time: advance while the next one is at least as close.
    while (r + 1 < rgb.size() &&
           std::abs(rgb[r + 1].host_time - d.host_time) <= std::abs(rgb[r].host_time - d.host_time)) {
      ++r;
    }
    if (!rgb.empty() && std::abs(rgb[r].host_time - d.host_time) <= options.rgb_tolerance) {
      s.rgb = rgb[r];
      rgb_used[r] = true;
    }
    while (a < accel.size() && accel[a].host_time <= d.host_time) ++a;
    if (a > 0 && d.host_time - accel[a - 1].host_time <= options.accel_max_age) s.accel = accel[a - 1];
    frames_.push_back(std::move(s));
  }
  const auto unpaired_depth = std::count_if(frames_.begin(), frames_.end(),
                                            [](const Slot& s) { return !s.rgb; });
  if (unpaired_depth > 0) {
    info_.problems.push_back(index.string() + ": " + std::to_string(unpaired_depth) +
                             " depth frame(s) have no RGB image within " +
                             std::to_string(options.rgb_tolerance) + " s");
  }
  // A stretch without depth: 3 or more RGB images in a row that no depth frame took (a single
  // unused one is normal, the two streams run at slightly different rates).
  for (std::size_t i = 0; i < rgb.size();) {
    std::size_t j = i;
    while (j < rgb.size() && !rgb_used[j]) ++j;
    if (j - i >= 3) {
      info_.problems.push_back(index.string() + ":" + std::to_string(rgb[i].line) + "-" +
                               std::to_string(rgb[j - 1].line) + ": " + std::to_string(j - i) +
                               " RGB images in a row have no depth frame (no depth for " +
                               std::to_string(rgb[j - 1].host_time - rgb[i].host_time) + " s)");
    }
    i = j == i ? i + 1 : j;
  }
}

std::optional<Frame> FakenectRecording::next() {
  if (cursor_ >= frames_.size()) return std::nullopt;
  const std::size_t i = cursor_++;
  return read(i);
}

void FakenectRecording::seek(std::size_t index) {
  if (index > frames_.size()) {
    throw std::out_of_range("seek to frame " + std::to_string(index) + " of " +
                            std::to_string(frames_.size()));
  }
  cursor_ = index;
}

double FakenectRecording::time_of(std::size_t index) const {
  return frames_.at(index).depth.host_time;
}

Frame FakenectRecording::read(std::size_t index) const {
  const Slot& s = frames_.at(index);
  const auto frame_no = static_cast<std::int64_t>(index);
  FrameData f;
  f.sequence = index;
  f.host_time = s.depth.host_time;
  f.depth_device_time = s.depth.device_time;
  f.origin = {"fakenect", (dir_ / s.depth.file).string(), {}, frame_no};
  const auto& kd = info_.calibration.depth;
  const auto& kc = info_.calibration.rgb;
  try {
    f.raw_disparity = pnm::read_p5_u16le((dir_ / s.depth.file).string(), kd.width, kd.height);
    if (s.rgb) {
      f.origin.rgb_file = (dir_ / s.rgb->file).string();
      f.rgb = pnm::read_p6(f.origin.rgb_file, kc.width, kc.height);
      f.rgb_host_time = s.rgb->host_time;
      f.rgb_device_time = s.rgb->device_time;
    }
    if (s.accel) {
      const std::string path = (dir_ / s.accel->file).string();
      const auto bytes = pnm::read_file(path, 1024);
      if (bytes.size() != 12) {
        throw InputError(path, "accelerometer dump is " + std::to_string(bytes.size()) +
                                   " bytes, expected 12 (freenect_raw_tilt_state)");
      }
      AccelSample a;
      std::memcpy(&a.x, bytes.data() + 0, 2);
      std::memcpy(&a.y, bytes.data() + 2, 2);
      std::memcpy(&a.z, bytes.data() + 4, 2);
      std::memcpy(&a.tilt_angle, bytes.data() + 6, 1);
      std::memcpy(&a.tilt_status, bytes.data() + 7, 1);
      a.host_time = s.accel->host_time;
      f.accel = a;
    }
    const fs::path labels = dir_ / "labels" / (std::to_string(index) + ".png");
    if (info_.has_labels && fs::exists(labels)) {
      const cv::Mat m = cv::imread(labels.string(), cv::IMREAD_UNCHANGED);
      if (m.empty() || m.type() != CV_16UC1 || m.cols != kc.width || m.rows != kc.height) {
        throw InputError(labels.string(), "not a 16-bit label image of the RGB size");
      }
      std::vector<std::uint16_t> px(m.total());
      std::memcpy(px.data(), m.data, px.size() * 2);
      f.labels = LabelImage(m.cols, m.rows, std::move(px));
    }
  } catch (const InputError& e) {
    throw FrameError(e, frame_no);
  }
  return Frame(std::move(f));
}

}  // namespace unstack
