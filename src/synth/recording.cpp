#include "unstack/synth/recording.hpp"

#include <charconv>
#include <stdexcept>

#include "unstack/core/error.hpp"

namespace unstack::synth {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

template <class T>
bool parse_number(const std::string& s, T& value) {
  const auto* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, value);
  return r.ec == std::errc() && r.ptr == end && !s.empty();
}

}  // namespace

SynthSpec parse_synth_spec(const std::string& spec) {
  const auto parts = split(spec, ':');
  if (parts.size() < 2 || parts.size() > 4 || parts[0] != "synth") {
    throw InputError(spec, "expected synth:SEED[:KIND[:FRAMES]]");
  }
  SynthSpec s;
  if (!parse_number(parts[1], s.seed)) {
    throw InputError(spec, "seed '" + parts[1] + "' is not an unsigned integer");
  }
  if (parts.size() >= 3) {
    const auto kind = parse_scene_kind(parts[2]);
    if (!kind) {
      throw InputError(spec, "unknown kind '" + parts[2] +
                                 "' (expected stack, side, contain, mixed or sequence)");
    }
    s.kind = *kind;
  }
  s.frames = s.kind == SceneKind::kSequence ? 30 : 1;
  if (parts.size() == 4) {
    if (!parse_number(parts[3], s.frames) || s.frames < 1 || s.frames > 100000) {
      throw InputError(spec, "frame count '" + parts[3] + "' is not in 1..100000");
    }
  }
  return s;
}

double synth_host_time(std::size_t i) noexcept {
  return 1700000000.0 + static_cast<double>(i) / 30.0;
}

SynthRecording::SynthRecording(const SynthSpec& spec, const Calibration& calibration,
                               RenderOptions options)
    : spec_(spec),
      seq_(generate_sequence(spec.seed, spec.kind, spec.frames)),
      renderer_(calibration, options) {
  info_.kind = "synth";
  info_.location = "synth:" + std::to_string(spec.seed) + ":" + to_string(spec.kind) + ":" +
                   std::to_string(spec.frames);
  info_.calibration = calibration;
  info_.has_accel = true;
  info_.has_labels = true;
}

RenderedFrame SynthRecording::render(std::size_t index) const {
  if (index >= size()) throw std::out_of_range("SynthRecording: frame index out of range");
  const Scene scene = seq_.at(static_cast<int>(index));
  return renderer_.render(scene, mix64(spec_.seed * 0x100000001B3ull + index));
}

Frame SynthRecording::frame(std::size_t index) const {
  RenderedFrame r = render(index);
  const Scene scene = seq_.at(static_cast<int>(index));
  FrameData d;
  d.sequence = index;
  d.host_time = synth_host_time(index);
  d.depth_device_time = static_cast<std::uint32_t>(index * 2000000u);
  d.rgb_device_time = static_cast<std::uint32_t>(index * 2000000u + 1000u);
  d.rgb_host_time = d.host_time;
  d.raw_disparity = std::move(r.raw);
  d.rgb = std::move(r.rgb);
  d.labels = std::move(r.labels);
  d.accel = accel_for(scene.T_WD, d.host_time);
  d.origin = {"synth", "", "", static_cast<std::int64_t>(index)};
  return Frame(std::move(d));
}

std::optional<Frame> SynthRecording::next() {
  if (pos_ >= size()) return std::nullopt;
  return frame(pos_++);
}

void SynthRecording::seek(std::size_t index) {
  if (index >= size()) throw std::out_of_range("SynthRecording::seek: index out of range");
  pos_ = index;
}

double SynthRecording::time_of(std::size_t index) const {
  if (index >= size()) throw std::out_of_range("SynthRecording::time_of: index out of range");
  return synth_host_time(index);
}

std::unique_ptr<Recording> open_synth(const std::string& spec) {
  return std::make_unique<SynthRecording>(parse_synth_spec(spec));
}

}  // namespace unstack::synth
