// Synthetic scenes as a Recording (io/source.hpp), so tests and tools need no files, and the
// ground truth that goes with them.
//
// Spec: `synth:SEED[:KIND[:FRAMES]]`, e.g. `synth:42`, `synth:7:contain`, `synth:3:sequence:60`.
// SEED is a decimal unsigned 64-bit number; KIND one of stack, side, contain, mixed (default),
// sequence; FRAMES the number of frames (default 1 for the static kinds, 30 for
// sequence; 1..100000). A static kind repeats its scene with fresh sensor noise in every frame.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "unstack/io/source.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/renderer.hpp"

namespace unstack::synth {

struct SynthSpec {
  std::uint64_t seed = 0;
  SceneKind kind = SceneKind::kMixed;
  int frames = 1;
};

/// Parses a `synth:` spec; throws InputError naming the spec and what is wrong.
[[nodiscard]] SynthSpec parse_synth_spec(const std::string& spec);

/// Capture time of frame i of every synthetic recording: a fixed epoch plus i / 30 s.
[[nodiscard]] double synth_host_time(std::size_t i) noexcept;

class SynthRecording final : public Recording {
 public:
  explicit SynthRecording(const SynthSpec& spec,
                          const Calibration& calibration = Calibration::nyu_default(),
                          RenderOptions options = {});

  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override;
  [[nodiscard]] std::size_t size() const override { return static_cast<std::size_t>(seq_.frames); }
  void seek(std::size_t index) override;
  [[nodiscard]] double time_of(std::size_t index) const override;

  [[nodiscard]] const SceneSequence& sequence() const noexcept { return seq_; }
  [[nodiscard]] const SynthSpec& spec() const noexcept { return spec_; }
  /// Frame `index` (rendered on demand; the same bytes every time). Throws std::out_of_range.
  [[nodiscard]] Frame frame(std::size_t index) const;
  /// Frame `index` with its ground-truth render layers (ideal depth, labels on both grids).
  [[nodiscard]] RenderedFrame render(std::size_t index) const;

 private:
  SynthSpec spec_;
  SceneSequence seq_;
  KinectRenderer renderer_;
  SourceInfo info_;
  std::size_t pos_ = 0;
};

/// Opens `synth:...` (for open_recording).
[[nodiscard]] std::unique_ptr<Recording> open_synth(const std::string& spec);

/// The ground truth of a sequence as JSON text (format in docs/SYNTH.md). `label_files[i]` names
/// frame i's label PNG (may be empty).
[[nodiscard]] std::string ground_truth_json(const SceneSequence& seq,
                                            const std::vector<std::string>& label_files);

}  // namespace unstack::synth
