// A FrameSource over frames held in memory (copies share the pixels): tests and benchmarks that
// must not measure rendering or file reading.
#pragma once

#include <optional>
#include <vector>

#include "unstack/io/source.hpp"

namespace unstack::testing {

class MemorySource final : public FrameSource {
 public:
  MemorySource(SourceInfo info, const std::vector<Frame>& frames)
      : info_(std::move(info)), frames_(frames) {}
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override {
    if (i_ >= frames_.size()) return std::nullopt;
    return frames_[i_++];
  }

 private:
  SourceInfo info_;
  const std::vector<Frame>& frames_;
  std::size_t i_ = 0;
};

}  // namespace unstack::testing
