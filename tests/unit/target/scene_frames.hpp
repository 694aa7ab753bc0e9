// Frames for the target tests built straight from the renderer, so a test can move an occluder
// exactly where it wants (tests/unit/target/).
#pragma once

#include <cstdint>

#include "unstack/core/frame.hpp"
#include "unstack/synth/recording.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/renderer.hpp"

namespace unstack::testing {

/// A frame of `scene` as SynthRecording makes it (raw disparity, RGB, labels, accelerometer).
inline Frame frame_of(const synth::Scene& scene, std::uint64_t index, std::uint64_t noise_seed) {
  const synth::KinectRenderer renderer(Calibration::nyu_default());
  synth::RenderedFrame r = renderer.render(scene, noise_seed);
  FrameData d;
  d.sequence = index;
  d.host_time = synth::synth_host_time(index);
  d.raw_disparity = std::move(r.raw);
  d.rgb = std::move(r.rgb);
  d.labels = std::move(r.labels);
  d.accel = synth::accel_for(scene.T_WD, d.host_time);
  d.origin = {"synth", "", "", static_cast<std::int64_t>(index)};
  return Frame(std::move(d));
}

/// Regions (ids, pixel counts, 2D boxes; kind object) of a label image: a segmentation made
/// from ground truth, to test merging and tracking without the segmenter's errors.
inline Segmentation segmentation_of(const LabelImage& labels) {
  Segmentation s;
  s.labels = labels;
  std::vector<Region> regions(65536);
  std::vector<bool> seen(65536, false);
  for (int y = 0; y < labels.height(); ++y) {
    for (int x = 0; x < labels.width(); ++x) {
      const std::uint16_t l = labels.at(x, y);
      if (l == 0) continue;
      Region& r = regions[l];
      if (!seen[l]) {
        seen[l] = true;
        r.id = l;
        r.x0 = r.x1 = x;
        r.y0 = r.y1 = y;
      }
      ++r.pixels;
      r.x0 = std::min(r.x0, x);
      r.x1 = std::max(r.x1, x);
      r.y0 = std::min(r.y0, y);
      r.y1 = std::max(r.y1, y);
    }
  }
  for (std::size_t i = 1; i < regions.size(); ++i) {
    if (seen[i]) s.regions.push_back(regions[i]);
  }
  return s;
}

}  // namespace unstack::testing
