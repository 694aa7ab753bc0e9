// Labelled synthetic frames shared by the classify tests (rendering, the depth stage and the
// segmenter cost about a second a frame, so each is built once per test binary).
#pragma once

#include <map>
#include <vector>

#include "unstack/classify/training.hpp"

namespace unstack::classify {

/// 12 training scenes (seed % 10 in 0..7) or 4 test scenes (seed % 10 == 9).
inline const std::vector<LabelledFrame>& frames(synth::Split split) {
  static const Segmenter segmenter(Calibration::nyu_default());
  static std::map<synth::Split, std::vector<LabelledFrame>> cache;
  auto it = cache.find(split);
  if (it == cache.end()) {
    std::vector<LabelledFrame> v;
    const std::size_t n = split == synth::Split::kTrain ? 12 : 4;
    for (const std::uint64_t s : split_seeds(split, n)) v.push_back(synth_frame(s, segmenter));
    it = cache.emplace(split, std::move(v)).first;
  }
  return it->second;
}

}  // namespace unstack::classify
