// Labelled frames (synthetic and OSD), region matching, confusion matrices.
#include "unstack/classify/training.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "unstack/core/error.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::classify {

std::vector<std::uint16_t> match_to_truth(const LabelImage& segmented,
                                          std::span<const Region> regions, const LabelImage& truth,
                                          double min_share) {
  if (segmented.width() != truth.width() || segmented.height() != truth.height()) {
    throw std::invalid_argument("match_to_truth: label images differ in size");
  }
  std::vector<int> index(65536, -1);
  for (std::size_t i = 0; i < regions.size(); ++i) index[regions[i].id] = static_cast<int>(i);
  std::vector<std::unordered_map<std::uint16_t, std::size_t>> overlap(regions.size());
  std::vector<std::size_t> size(regions.size(), 0);
  const std::uint16_t* s = segmented.data();
  const std::uint16_t* t = truth.data();
  for (std::size_t i = 0; i < segmented.size(); ++i) {
    if (s[i] == 0 || index[s[i]] < 0) continue;
    const auto r = static_cast<std::size_t>(index[s[i]]);
    ++size[r];
    if (t[i] != 0) ++overlap[r][t[i]];
  }
  std::vector<std::uint16_t> out(regions.size(), 0);
  for (std::size_t r = 0; r < regions.size(); ++r) {
    std::uint16_t best = 0;
    std::size_t best_n = 0;
    for (const auto& [label, n] : overlap[r]) {
      if (n > best_n || (n == best_n && label < best)) {
        best = label;
        best_n = n;
      }
    }
    if (size[r] > 0 && static_cast<double>(best_n) >= min_share * static_cast<double>(size[r])) {
      out[r] = best;
    }
  }
  return out;
}

synth::SceneKind kind_for_seed(std::uint64_t seed) noexcept {
  static constexpr synth::SceneKind kinds[] = {synth::SceneKind::kStack, synth::SceneKind::kSide,
                                               synth::SceneKind::kContain,
                                               synth::SceneKind::kMixed};
  return kinds[(seed / 10) % 4];
}

std::vector<std::uint64_t> split_seeds(synth::Split split, std::size_t count) {
  std::vector<std::uint64_t> out;
  for (std::uint64_t s = 0; out.size() < count; ++s) {
    if (synth::split_of_seed(s) == split) out.push_back(s);
  }
  return out;
}

namespace {

LabelledFrame finish(LabelledFrame lf, const Frame& frame, const Segmenter& segmenter) {
  lf.depth = segmenter.depth_stage().process(frame);
  lf.rgb = frame.rgb() ? *frame.rgb() : RgbImage{};
  lf.truth_regions = describe_regions(lf.truth, lf.depth.cloud);
  lf.segmentation = segmenter.segment(lf.depth, lf.rgb);
  return lf;
}

}  // namespace

LabelledFrame synth_frame(std::uint64_t seed, const Segmenter& segmenter) {
  synth::SynthSpec spec;
  spec.seed = seed;
  spec.kind = kind_for_seed(seed);
  spec.frames = 1;
  const synth::SynthRecording rec(spec);
  return synth_frame(rec.frame(0), rec.sequence().at(0),
                     "synth:" + std::to_string(seed) + ":" + synth::to_string(spec.kind), segmenter);
}

LabelledFrame synth_frame(const Frame& frame, const synth::Scene& scene, std::string name,
                          const Segmenter& segmenter) {
  LabelledFrame lf;
  lf.name = std::move(name);
  if (!frame.labels()) throw InputError(lf.name, "synthetic frame without labels");
  lf.truth = *frame.labels();
  lf.scene = scene;
  lf = finish(std::move(lf), frame, segmenter);
  for (const Region& r : lf.truth_regions) {
    lf.truth_classes.push_back(lf.scene->object(r.id).structure);
  }
  return lf;
}

int osd_scene_number(const Frame& f) {
  const std::string stem = std::filesystem::path(f.origin().file).stem().string();
  std::size_t i = stem.size();
  while (i > 0 && std::isdigit(static_cast<unsigned char>(stem[i - 1]))) --i;
  if (i < stem.size() && stem.size() - i < 9) return std::stoi(stem.substr(i));
  return -1;
}

LabelledFrame osd_frame(const Frame& frame, const Segmenter& segmenter) {
  LabelledFrame lf;
  lf.name = std::filesystem::path(frame.origin().file).filename().string();
  if (lf.name.empty()) lf.name = "frame " + std::to_string(frame.origin().index);
  if (!frame.labels()) {
    throw InputError(frame.origin().file, "the frame has no instance labels",
                     static_cast<std::int64_t>(frame.origin().index));
  }
  const LabelImage& osd = *frame.labels();
  std::vector<std::uint16_t> t(osd.size());
  for (std::size_t i = 0; i < osd.size(); ++i) {
    const std::uint16_t l = osd.data()[i];
    t[i] = l == 0 ? 0 : (l < 20 ? 1 : static_cast<std::uint16_t>(l / 10));
  }
  lf.truth = LabelImage(osd.width(), osd.height(), std::move(t));
  lf = finish(std::move(lf), frame, segmenter);
  for (const Region& r : lf.truth_regions) {
    lf.truth_classes.push_back(r.id == 1 ? StructureClass::kFurniture : StructureClass::kGraspable);
  }
  return lf;
}

ConfusionMatrix::ConfusionMatrix(std::vector<std::string> class_names)
    : names_(std::move(class_names)), counts_(names_.size() * names_.size(), 0) {}

void ConfusionMatrix::add(std::size_t truth, std::size_t predicted, std::size_t count) {
  counts_.at(truth * names_.size() + predicted) += count;
}

std::size_t ConfusionMatrix::count(std::size_t truth, std::size_t predicted) const {
  return counts_.at(truth * names_.size() + predicted);
}

std::size_t ConfusionMatrix::total() const noexcept {
  std::size_t n = 0;
  for (const std::size_t c : counts_) n += c;
  return n;
}

double ConfusionMatrix::accuracy() const noexcept {
  std::size_t right = 0;
  for (std::size_t k = 0; k < names_.size(); ++k) right += counts_[k * names_.size() + k];
  const std::size_t n = total();
  return n ? static_cast<double>(right) / static_cast<double>(n) : 0.0;
}

double ConfusionMatrix::class_accuracy(std::size_t truth) const {
  std::size_t row = 0;
  for (std::size_t p = 0; p < names_.size(); ++p) row += count(truth, p);
  return row ? static_cast<double>(count(truth, truth)) / static_cast<double>(row)
             : std::numeric_limits<double>::quiet_NaN();
}

double ConfusionMatrix::balanced_accuracy() const {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < names_.size(); ++k) {
    const double a = class_accuracy(k);
    if (!std::isnan(a)) {
      sum += a;
      ++n;
    }
  }
  return n ? sum / n : 0.0;
}

std::string ConfusionMatrix::format(std::string_view title) const {
  std::ostringstream s;
  s << title << " (rows truth, columns prediction)\n\n| truth \\ predicted |";
  for (const std::string& n : names_) s << ' ' << n << " |";
  s << " accuracy |\n|---|";
  for (std::size_t k = 0; k <= names_.size(); ++k) s << "---|";
  s << '\n';
  char buf[96];
  for (std::size_t t = 0; t < names_.size(); ++t) {
    s << "| " << names_[t] << " |";
    for (std::size_t p = 0; p < names_.size(); ++p) s << ' ' << count(t, p) << " |";
    const double a = class_accuracy(t);
    if (std::isnan(a)) {
      s << " - |\n";
    } else {
      std::snprintf(buf, sizeof buf, " %.1f %% |\n", 100.0 * a);
      s << buf;
    }
  }
  std::snprintf(buf, sizeof buf, "\noverall accuracy %.2f %% of %zu, balanced %.2f %%\n",
                100.0 * accuracy(), total(), 100.0 * balanced_accuracy());
  s << buf;
  return s.str();
}

std::vector<std::string> structure_class_names() {
  std::vector<std::string> out;
  for (int c = 0; c < kStructureClassCount; ++c) {
    out.emplace_back(structure_class_name(static_cast<StructureClass>(c)));
  }
  return out;
}

void StructureSamples::append(const StructureSamples& other) {
  features.insert(features.end(), other.features.begin(), other.features.end());
  labels.insert(labels.end(), other.labels.begin(), other.labels.end());
}

void structure_samples(const LabelledFrame& frame, StructureSamples* gt,
                       StructureSamples* segmented) {
  const RegionFeatureExtractor extract(frame.depth, frame.rgb);
  std::unordered_map<std::uint16_t, StructureClass> truth_class;
  for (std::size_t i = 0; i < frame.truth_regions.size(); ++i) {
    truth_class[frame.truth_regions[i].id] = frame.truth_classes[i];
  }
  if (gt != nullptr) {
    const std::vector<RegionFeatures> f = extract.features(frame.truth, frame.truth_regions);
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (frame.truth_classes[i] == StructureClass::kOther) continue;
      gt->features.push_back(f[i]);
      gt->labels.push_back(frame.truth_classes[i]);
    }
  }
  if (segmented != nullptr) {
    const Segmentation& s = frame.segmentation;
    const std::vector<std::uint16_t> match = match_to_truth(s.labels, s.regions, frame.truth);
    const std::vector<RegionFeatures> f = extract.features(s.labels, s.regions);
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (match[i] == 0) continue;
      const StructureClass c = truth_class.at(match[i]);
      if (c == StructureClass::kOther) continue;
      segmented->features.push_back(f[i]);
      segmented->labels.push_back(c);
    }
  }
}

ConfusionMatrix evaluate(const StructureClassifier& classifier, const StructureSamples& samples) {
  ConfusionMatrix m(structure_class_names());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const StructurePrediction p = classifier.predict(samples.features[i]);
    m.add(static_cast<std::size_t>(samples.labels[i]), static_cast<std::size_t>(p.cls));
  }
  return m;
}

}  // namespace unstack::classify
