#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "unstack/core/error.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/pnm.hpp"

namespace unstack {

namespace fs = std::filesystem;

namespace {

/// A device counter for frames that have none: the host time on a 60 MHz clock, wrapped.
std::uint32_t synthetic_device_time(double host_time) {
  const double ticks = std::fmod(std::floor(host_time * 60e6), 4294967296.0);
  return static_cast<std::uint32_t>(ticks);
}

}  // namespace

FakenectWriter::FakenectWriter(const fs::path& dir, const Calibration& calibration)
    : dir_(dir), calibration_(calibration) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw InputError(dir.string(), "exists and is not a folder");
    if (!fs::is_empty(dir, ec)) {
      throw InputError(dir.string(), "exists and is not empty: refusing to overwrite");
    }
  } else if (!fs::create_directories(dir, ec) || ec) {
    throw InputError(dir.string(), "cannot create the folder: " + ec.message());
  }
  calibration_.validate();
  save_calibration(calibration_, (dir_ / "calibration.yaml").string());
}

FakenectWriter::~FakenectWriter() {
  try {
    finish();
  } catch (...) {
    // A destructor must not throw; finish() reported nothing we could act on here.
  }
}

void FakenectWriter::write(const Frame& frame) {
  const auto& kd = calibration_.depth;
  DisparityImage raw;
  if (frame.raw_disparity()) {
    raw = *frame.raw_disparity();
  } else if (frame.metric_depth()) {
    const DepthImage& m = *frame.metric_depth();
    std::vector<std::uint16_t> px(m.size());
    for (std::size_t i = 0; i < px.size(); ++i) px[i] = calibration_.disparity.to_raw(m.data()[i]);
    raw = DisparityImage(m.width(), m.height(), std::move(px));
  } else {
    throw std::invalid_argument("FakenectWriter: frame " + std::to_string(frame.sequence()) +
                                " has no depth");
  }
  if (raw.width() != kd.width || raw.height() != kd.height || raw.width() != 640 ||
      raw.height() != 480) {
    throw std::invalid_argument("FakenectWriter: depth is " + std::to_string(raw.width()) + "x" +
                                std::to_string(raw.height()) + "; fakenect dumps are 640x480");
  }
  const double t = frame.host_time();
  if (t < last_time_) {
    throw std::invalid_argument("FakenectWriter: frame " + std::to_string(frame.sequence()) +
                                " goes back in time");
  }

  // This frame's files, listed in INDEX.txt in host-time order (as the recorder lists them).
  std::vector<std::pair<double, std::string>> entries;
  if (frame.rgb()) {
    const double rt = frame.rgb_host_time().value_or(t);
    const std::uint32_t rdev = frame.rgb_device_time().value_or(synthetic_device_time(rt));
    const std::string name = dump_name('r', rt, rdev);
    // Two depth frames may share one RGB image (nearest-in-time pairing): write it once.
    if (name != last_rgb_name_) {
      pnm::write_p6((dir_ / name).string(), *frame.rgb());
      entries.emplace_back(rt, name);
      last_rgb_name_ = name;
    }
  }
  const std::uint32_t ddev = frame.depth_device_time().value_or(synthetic_device_time(t));
  const std::string dname = dump_name('d', t, ddev);
  pnm::write_p5_u16le((dir_ / dname).string(), raw);
  entries.emplace_back(t, dname);
  if (frame.accel()) {
    const AccelSample& a = *frame.accel();
    // A sample from the frame's past keeps its time; one without a time is stamped with the frame's.
    const double at = a.host_time > 0 && a.host_time <= t ? a.host_time : t;
    const std::string aname = dump_name('a', at, ddev);
    if (aname != last_accel_name_) {
      std::uint8_t bytes[12] = {};
      std::memcpy(bytes + 0, &a.x, 2);
      std::memcpy(bytes + 2, &a.y, 2);
      std::memcpy(bytes + 4, &a.z, 2);
      std::memcpy(bytes + 6, &a.tilt_angle, 1);
      std::memcpy(bytes + 7, &a.tilt_status, 1);
      const fs::path apath = dir_ / aname;
      std::ofstream f(apath, std::ios::binary);
      if (!f.write(reinterpret_cast<const char*>(bytes), sizeof bytes) || !f.flush()) {
        throw InputError(apath.string(), "write failed");
      }
      entries.emplace_back(at, aname);
      last_accel_name_ = aname;
    }
  }
  std::stable_sort(entries.begin(), entries.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  for (auto& e : entries) index_.push_back(std::move(e.second));
  if (frame.labels()) {
    fs::create_directories(dir_ / "labels");
    const LabelImage& l = *frame.labels();
    const cv::Mat m(l.height(), l.width(), CV_16UC1, const_cast<std::uint16_t*>(l.data()));
    const fs::path lpath = dir_ / "labels" / (std::to_string(frames_) + ".png");
    if (!cv::imwrite(lpath.string(), m)) throw InputError(lpath.string(), "write failed");
  }
  last_time_ = t;
  ++frames_;
  flush_index();
}

void FakenectWriter::flush_index() {
  // Write beside, then rename: INDEX.txt is always a complete list of files that exist.
  const fs::path tmp = dir_ / "INDEX.txt.tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    for (const auto& name : index_) f << name << "\n";
    if (!f.flush()) throw InputError(tmp.string(), "write failed");
  }
  std::error_code ec;
  fs::rename(tmp, dir_ / "INDEX.txt", ec);
  if (ec) throw InputError((dir_ / "INDEX.txt").string(), "cannot replace: " + ec.message());
}

void FakenectWriter::finish() {
  if (finished_) return;
  finished_ = true;
  flush_index();
}

}  // namespace unstack
