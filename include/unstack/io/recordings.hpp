// The file-based recordings other than fakenect dumps. Each is a Recording (io/source.hpp).
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "unstack/io/source.hpp"

namespace unstack {

/// A recording whose frames are all loaded by one function of the frame index; the common shape
/// of the single-pair and per-file sources below.
class IndexedRecording : public Recording {
 public:
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override;
  [[nodiscard]] std::size_t size() const override { return times_.size(); }
  void seek(std::size_t index) override;
  [[nodiscard]] double time_of(std::size_t index) const override { return times_.at(index); }
  /// Reads frame `index`; throws FrameError naming the file.
  [[nodiscard]] virtual Frame read(std::size_t index) const = 0;

 protected:
  SourceInfo info_;
  std::vector<double> times_;  ///< host time per frame, seconds
  std::size_t cursor_ = 0;
};

/// One NYU Depth v2 raw pair: a little-endian P5 raw disparity file and a P6 RGB file, unregistered.
std::unique_ptr<Recording> open_nyu_pair(const std::filesystem::path& depth_pgm,
                                         const std::filesystem::path& color_ppm,
                                         const std::optional<Calibration>& calibration = {});

/// The intrinsics TUM recommends for its registered depth (ROS defaults): f 525, c (319.5, 239.5).
Intrinsics tum_default_intrinsics();
/// A TUM RGB-D sequence folder (rgb.txt, depth.txt; depth PNG metres = value / 5000, registered).
/// Depth is primary; each gets the nearest RGB within `max_difference` s (TUM's associate.py: 0.02).
std::unique_ptr<Recording> open_tum_sequence(const std::filesystem::path& dir,
                                             const std::optional<Calibration>& calibration = {},
                                             double max_difference = 0.02);
/// A single TUM depth PNG + colour PNG pair.
std::unique_ptr<Recording> open_tum_pair(const std::filesystem::path& depth_png,
                                         const std::filesystem::path& color_png,
                                         const std::optional<Calibration>& calibration = {});

/// Organised PCD files (a file, or a folder of *.pcd in natural order: learn2 before learn10).
/// Metric depth on the RGB grid from z, RGB from rgb/rgba, instance labels from a `label` field.
/// The intrinsics are fitted to the organised points (u = fx x/z + cx) unless given. PCD files carry
/// no time: frames are spaced 1/30 s apart.
std::unique_ptr<Recording> open_pcd(const std::filesystem::path& path,
                                    const std::optional<Calibration>& calibration = {});

}  // namespace unstack
