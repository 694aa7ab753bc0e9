// The libfreenect record ("fakenect") format, also the layout of NYU Depth v2 raw scenes.
//
// A folder with INDEX.txt listing, in capture order, files named
// `<type>-<host time %f>-<device timestamp %u>.<ext>`: `d-*.pgm` raw 11-bit depth (P5 640x480
// 65535, little-endian), `r-*.ppm` RGB (P6 640x480 255), `a-*.dump` a 12-byte
// freenect_raw_tilt_state. unstack also writes, beside them and never listed in INDEX.txt (so
// Debian's fakenect ignores them): `calibration.yaml` (the geometry of the frames) and
// `labels/<frame>.png` (16-bit instance labels, when the frames have them).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "unstack/io/source.hpp"

namespace unstack {

/// One parsed INDEX.txt line.
struct DumpEntry {
  char type = 0;  ///< 'd', 'r' or 'a'
  double host_time = 0.0;
  std::uint32_t device_time = 0;
  std::string file;  ///< the bare file name as listed
  std::size_t line = 0;  ///< 1-based line in INDEX.txt
};

/// Parses one INDEX.txt file name; nothing when it is not of the form above.
std::optional<DumpEntry> parse_dump_name(const std::string& name);
/// The file name for an entry: `<type>-<host %f>-<device %u>.<pgm|ppm|dump>`.
std::string dump_name(char type, double host_time, std::uint32_t device_time);

struct FakenectOptions {
  /// An RGB image pairs with a depth frame when their host times differ by at most this (seconds).
  double rgb_tolerance = 0.05;
  /// An accelerometer sample is attached when it is at most this old (seconds).
  double accel_max_age = 1.0;
};

/// Reads a dump folder. Depth frames are primary (one frame each); each gets the RGB image
/// nearest in host time within the tolerance (as NYU's toolbox pairs them) and the latest
/// accelerometer sample at or before it. Entries that cannot be used (an unparsable name, a host
/// time that goes backwards) are skipped and listed in info().problems.
class FakenectRecording final : public Recording {
 public:
  /// Throws InputError when the folder or INDEX.txt is missing or lists no depth frame.
  explicit FakenectRecording(const std::filesystem::path& dir,
                             const std::optional<Calibration>& calibration_override = {},
                             FakenectOptions options = {});
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override;
  [[nodiscard]] std::size_t size() const override { return frames_.size(); }
  void seek(std::size_t index) override;
  [[nodiscard]] double time_of(std::size_t index) const override;
  /// Reads frame `index` without moving the cursor. Throws FrameError naming the bad file.
  [[nodiscard]] Frame read(std::size_t index) const;

 private:
  struct Slot {
    DumpEntry depth;
    std::optional<DumpEntry> rgb;
    std::optional<DumpEntry> accel;
  };
  std::filesystem::path dir_;
  SourceInfo info_;
  std::vector<Slot> frames_;
  std::size_t cursor_ = 0;
};

/// Writes frames as a dump that Debian's `fakenect` plays and FakenectRecording reads back with
/// identical pixels. Frames need raw disparity on the depth grid, or metric depth (then converted
/// with the calibration's disparity model, quantised as a Kinect would). INDEX.txt is rewritten
/// after each frame, so an interrupted conversion leaves a valid, shorter dump.
class FakenectWriter {
 public:
  /// `dir` must not exist or be an empty folder (nothing is overwritten). Writes calibration.yaml.
  FakenectWriter(const std::filesystem::path& dir, const Calibration& calibration);
  ~FakenectWriter();
  FakenectWriter(const FakenectWriter&) = delete;
  FakenectWriter& operator=(const FakenectWriter&) = delete;

  /// Writes one frame (depth, and RGB / accelerometer / labels when present). Frames must come in
  /// non-decreasing host time. Throws InputError on a write failure, std::invalid_argument when
  /// the frame has no depth or is not 640x480.
  void write(const Frame& frame);
  /// Flushes INDEX.txt; called by the destructor too.
  void finish();
  [[nodiscard]] std::size_t frames_written() const noexcept { return frames_; }

 private:
  void flush_index();
  std::filesystem::path dir_;
  Calibration calibration_;
  std::vector<std::string> index_;
  std::string last_rgb_name_;
  std::string last_accel_name_;
  double last_time_ = -1.0;
  std::size_t frames_ = 0;
  bool finished_ = false;
};

}  // namespace unstack
