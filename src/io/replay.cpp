#include "unstack/io/replay.hpp"

#include <stdexcept>

#include "unstack/core/error.hpp"

namespace unstack {

Replayer::Replayer(Recording& recording, ReplayOptions options)
    : recording_(recording), options_(options), index_(options.start) {
  if (options_.start >= recording_.size() && recording_.size() > 0) {
    throw std::out_of_range("seek to frame " + std::to_string(options_.start) + ", but the " +
                            "recording has " + std::to_string(recording_.size()) + " frames");
  }
  if (options_.speed < 0.0) throw std::invalid_argument("replay speed must be >= 0");
  if (recording_.size() > 0) recording_.seek(index_);
}

void Replayer::interrupt() {
  {
    const std::lock_guard lock(wait_mutex_);
    interrupted_ = true;
  }
  wake_.notify_all();
}

std::optional<Frame> Replayer::next() {
  for (;;) {
    {
      const std::lock_guard lock(wait_mutex_);
      if (interrupted_) return std::nullopt;
    }
    if (options_.max_frames && stats_.yielded >= *options_.max_frames) return std::nullopt;
    if (index_ >= recording_.size()) {
      if (!options_.loop || recording_.size() == 0 || stats_.yielded == 0) return std::nullopt;
      // One frame period beyond the last frame, so the loop seam keeps the recorded rhythm.
      const std::size_t n = recording_.size();
      const double span = recording_.time_of(n - 1) - recording_.time_of(options_.start);
      const double period = n - options_.start > 1 ? span / static_cast<double>(n - 1 - options_.start) : 1.0 / 30.0;
      loop_offset_ += span + period;
      index_ = options_.start;
      recording_.seek(index_);
      ++stats_.loops;
    }
    const std::size_t index = index_++;
    std::optional<Frame> frame;
    try {
      frame = recording_.next();
    } catch (const FrameError& e) {
      ++stats_.corrupt;
      if (stats_.problems.size() < 1000) stats_.problems.emplace_back(e.what());
      if (options_.strict) throw;
      if (on_problem_) on_problem_(e);
      continue;
    }
    if (!frame) return std::nullopt;

    if (options_.speed > 0.0) {
      const double t = recording_.time_of(index) + loop_offset_;
      const auto now = std::chrono::steady_clock::now();
      if (!wall_start_) {
        wall_start_ = now;
        recorded_start_ = t;
      } else {
        const auto due = *wall_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                            std::chrono::duration<double>((t - recorded_start_) /
                                                                          options_.speed));
        // Wait for the due time, or for interrupt() (a long gap in the recording must not hold
        // up a stop).
        std::unique_lock lock(wait_mutex_);
        if (wake_.wait_until(lock, due, [this] { return interrupted_; })) return std::nullopt;
      }
    }
    FrameData data = frame->data();
    data.sequence = stats_.yielded++;
    return Frame(std::move(data));
  }
}

}  // namespace unstack
