// Where frames come from. Two small interfaces, one frame type (docs/ARCHITECTURE.md):
//  - FrameSource: anything that yields frames in order (a live Kinect, a generator, a recording);
//  - Recording: a FrameSource over stored frames, with a size and random access (seek).
// Pacing (recorded timing or as fast as possible) and looping are not the sources' business: they
// live in io/replay.hpp and work for every Recording.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/calibration.hpp"
#include "unstack/core/frame.hpp"

namespace unstack {

/// What a source knows about itself before any frame is read.
struct SourceInfo {
  std::string kind;      ///< "fakenect", "nyu", "tum", "pcd", "synth", "freenect"
  std::string location;  ///< the path or spec it was opened from
  Calibration calibration;  ///< the geometry of its frames
  bool has_accel = false;
  /// Whether frame times are recorded ones; false when the source has none and frames are spaced
  /// 1/30 s apart (PCD files, single pairs).
  bool has_timing = true;
  bool has_labels = false;
  /// Problems found while opening that did not stop it (an entry skipped, an RGB never paired).
  std::vector<std::string> problems;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual const SourceInfo& info() const = 0;
  /// The next frame, or nothing at the end. Throws FrameError for a corrupt frame after moving past
  /// it (the caller may go on), InputError or DeviceError when the source cannot go on at all.
  virtual std::optional<Frame> next() = 0;
  /// Asks a next() that is blocked, or about to block, in another thread to return nothing soon
  /// (the consumer is stopping: a signal, --frames reached). Thread-safe; after it, next() ends
  /// the stream. Sources whose next() never blocks for long keep this default, which does nothing.
  virtual void interrupt() {}
};

class Recording : public FrameSource {
 public:
  /// Number of frames in the recording.
  [[nodiscard]] virtual std::size_t size() const = 0;
  /// Positions the recording so that next() yields frame `index`; throws std::out_of_range.
  virtual void seek(std::size_t index) = 0;
  /// Host capture time of frame `index` in seconds (for pacing), without reading the frame.
  [[nodiscard]] virtual double time_of(std::size_t index) const = 0;
};

/// Opens a recording from a path or spec (docs/FORMATS.md):
///   DIR with INDEX.txt          fakenect / NYU raw dump
///   DIR with rgb.txt, depth.txt TUM RGB-D sequence
///   FILE.pcd or DIR of *.pcd    organised PCD files (labels exposed when present)
///   DIR with one *.pgm + *.ppm  a single NYU raw pair (e.g. NYU_depth.pgm, NYU_color.ppm)
///   DIR with one depth + colour PNG   a single TUM pair
///   fakenect:DIR, tum:DIR, pcd:PATH, nyu:DEPTH.pgm,COLOR.ppm, tum-pair:DEPTH.png,COLOR.png
/// Throws InputError naming the path when nothing fits.
/// `calibration_override` replaces the source's own calibration when given.
std::unique_ptr<Recording> open_recording(const std::string& spec,
                                          const std::optional<Calibration>& calibration_override = {});

}  // namespace unstack
