// Replay of any Recording: pacing (as recorded, scaled, or as fast as possible), looping, seeking,
// and corrupt-frame policy. The replayer, not the sources, numbers the frames it yields: sequence
// 0, 1, 2, ... in the order yielded, across loops; origin().index keeps the recording's index.
#pragma once

#include <chrono>
#include <cstdint>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "unstack/core/error.hpp"
#include "unstack/io/source.hpp"

namespace unstack {

struct ReplayOptions {
  /// 0 = as fast as possible; 1 = the recorded timing; 2 = twice as fast, ...
  double speed = 0.0;
  bool loop = false;
  std::size_t start = 0;     ///< first frame index (seek)
  bool strict = false;       ///< a corrupt frame is fatal instead of skipped
  std::optional<std::uint64_t> max_frames;  ///< stop after this many frames yielded
};

/// Counters kept while replaying.
struct ReplayStats {
  std::uint64_t yielded = 0;
  std::uint64_t corrupt = 0;
  std::uint64_t loops = 0;
  std::vector<std::string> problems;  ///< one line per corrupt frame (capped at 1000 lines)
};

class Replayer final : public FrameSource {
 public:
  /// Throws std::out_of_range when `options.start` is past the end.
  Replayer(Recording& recording, ReplayOptions options);
  [[nodiscard]] const SourceInfo& info() const override { return recording_.info(); }
  /// The next frame at its due time. Corrupt frames are skipped and counted (reported through the
  /// callback), or rethrown as FrameError when strict.
  std::optional<Frame> next() override;
  /// Wakes a next() waiting for a frame's due time (paced replay): it returns nothing, and so does
  /// every later call. Thread-safe.
  void interrupt() override;
  [[nodiscard]] const ReplayStats& stats() const noexcept { return stats_; }
  /// Called with each corrupt-frame error before it is skipped.
  void on_problem(std::function<void(const FrameError&)> callback) { on_problem_ = std::move(callback); }

 private:
  Recording& recording_;
  ReplayOptions options_;
  ReplayStats stats_;
  std::size_t index_ = 0;
  std::optional<std::chrono::steady_clock::time_point> wall_start_;
  double recorded_start_ = 0.0;
  double loop_offset_ = 0.0;  ///< recorded seconds added per completed loop
  std::function<void(const FrameError&)> on_problem_;
  std::mutex wait_mutex_;
  std::condition_variable wake_;
  bool interrupted_ = false;  ///< guarded by wait_mutex_
};

}  // namespace unstack
