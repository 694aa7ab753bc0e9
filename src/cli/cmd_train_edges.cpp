// unstack train-edges: trains the segmenter's learned edge veto (docs/SEGMENTATION.md, "A learned
// veto on the edge rules") from synthetic mixed scenes: each scene is segmented by the rules
// alone, every patch takes the ground-truth object most of its pixels show, and each edge
// between two patches each at least 70 % one object's is a sample (1: the same object, 0: two).
// The scenes are the train-split seeds (seed % 10 < 8) from --first on; the default 1001 keeps
// them apart from every set the segmenter is measured on (synth:9 ... 399, 1-90, 101-190).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/segment/edge_model.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/synth/generator.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::cli {
namespace {

struct TrainEdgesOptions {
  std::string out;
  std::uint64_t first = 1001;
  std::size_t scenes = 480;
  double purity = 0.7;
  /// The depth stage's speckle passes behind the training scenes: 1, the stage the committed
  /// model was trained behind (session 18); the segmenter runs 2 since session 19, and a model
  /// trained behind those was no better (docs/SEGMENTATION.md, "IR-dark surfaces: a second
  /// speckle pass").
  int speckle_passes = 1;
  /// Orphan patches behind the training scenes: 0, the committed model's segmenter (the
  /// segmenter makes them from 60 pixels since session 20; docs/SEGMENTATION.md, "Orphan pixels").
  std::size_t orphan_patch_pixels = 0;
  EdgeModelTraining forest;
};

/// The labelled edges of one scene: the patch's majority object and its share of the patch.
void label_edges(const EdgeSamples& s, const LabelImage& truth, double purity,
                 std::vector<EdgeFeatures>& features, std::vector<std::uint8_t>& same) {
  constexpr std::uint32_t kNone = 0xffffffffu;
  std::unordered_map<std::uint64_t, std::size_t> count;  // (patch << 16 | object) -> pixels
  std::unordered_map<std::uint32_t, std::size_t> total;
  for (std::size_t i = 0; i < s.patch.size(); ++i) {
    if (s.patch[i] == kNone) continue;
    ++count[(std::uint64_t{s.patch[i]} << 16) | truth.data()[i]];
    ++total[s.patch[i]];
  }
  struct Majority {
    std::uint16_t object = 0;
    std::size_t pixels = 0;
  };
  std::unordered_map<std::uint32_t, Majority> major;
  for (const auto& [key, k] : count) {
    Majority& m = major[static_cast<std::uint32_t>(key >> 16)];
    const auto object = static_cast<std::uint16_t>(key & 0xffffu);
    if (k > m.pixels || (k == m.pixels && object < m.object)) m = {object, k};
  }
  auto pure = [&](std::uint32_t p) {
    const auto it = major.find(p);
    return it != major.end() &&
           static_cast<double>(it->second.pixels) >= purity * static_cast<double>(total[p]);
  };
  for (const EdgeSamples::Edge& e : s.edges) {
    if (!pure(e.a) || !pure(e.b)) continue;
    features.push_back(e.features);
    same.push_back(major[e.a].object == major[e.b].object ? 1 : 0);
  }
}

int run_train_edges(const TrainEdgesOptions& o) {
  if (o.scenes == 0) throw UsageError("--scenes must be at least 1");
  const std::filesystem::path out =
      o.out.empty() ? edge_model_path() : std::filesystem::path(o.out);
  std::vector<EdgeFeatures> features;
  std::vector<std::uint8_t> same;
  Progress progress("train-edges: scenes", o.scenes);
  std::size_t done = 0;
  std::uint64_t first = 0, last = 0;
  for (std::uint64_t seed = o.first; done < o.scenes; ++seed) {
    if (synth::split_of_seed(seed) != synth::Split::kTrain) continue;
    synth::SynthSpec spec;
    spec.seed = seed;
    spec.kind = synth::SceneKind::kMixed;
    spec.frames = 1;
    const synth::SynthRecording rec(spec);
    const Frame frame = rec.frame(0);
    if (!frame.labels()) throw InputError("synth:" + std::to_string(seed), "no labels");
    SegmenterConfig config;  // the rules alone
    config.depth.speckle_passes = o.speckle_passes;
    config.orphan_patch_pixels = o.orphan_patch_pixels;
    const Segmenter segmenter(rec.info().calibration, config);
    label_edges(segmenter.edge_samples(frame), *frame.labels(), o.purity, features, same);
    if (done == 0) first = seed;
    last = seed;
    progress.update(++done);
  }
  progress.finish();
  std::size_t ones = 0;
  for (const std::uint8_t s : same) ones += s;
  std::cout << "train-edges: " << o.scenes << " scenes (synth:" << first << " ... " << last
            << ", mixed, train split), " << same.size() << " edges: " << ones << " one object, "
            << same.size() - ones << " two\n";
  const auto model = EdgeModel::train(features, same, o.forest);
  // In-sample check at the segmenter's default thresholds.
  const SegmenterConfig defaults;
  const std::vector<float> p = model->predict(features);
  std::size_t same_diff = 0, diff_same = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (same[i] && p[i] < defaults.edge_different) ++same_diff;
    if (!same[i] && p[i] > defaults.edge_same) ++diff_same;
  }
  std::printf(
      "train-edges: in-sample, one object called two (p < %.2f): %.4f; two called one "
      "(p > %.2f): %.4f\n",
      defaults.edge_different, static_cast<double>(same_diff) / static_cast<double>(ones),
      defaults.edge_same, static_cast<double>(diff_same) / static_cast<double>(same.size() - ones));
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  model->save(out);
  std::cout << "train-edges: wrote " << out.string() << "\n";
  return 0;
}

// Registered by hand: the command's name has a hyphen, which UNSTACK_COMMAND cannot spell.
const bool train_edges_registered = register_command(
    {"train-edges", "Train the segmenter's learned edge veto on synthetic scenes",
     [](CLI::App& app) {
       auto o = std::make_shared<TrainEdgesOptions>();
       app.add_option("--out", o->out,
                      "Model file (default config/models/edges.yml.gz; .gz compresses)");
       app.add_option("--first", o->first,
                      "First seed; train-split seeds (seed % 10 < 8) from here on")
           ->capture_default_str();
       app.add_option("--scenes", o->scenes, "Number of scenes")
           ->capture_default_str()
           ->check(CLI::PositiveNumber);
       app.add_option("--purity", o->purity,
                      "Share of a patch one object must hold for its edges to count")
           ->capture_default_str()
           ->check(CLI::Range(0.5, 1.0));
       app.add_option("--trees", o->forest.trees, "Trees in the forest")
           ->capture_default_str()
           ->check(CLI::PositiveNumber);
       app.add_option("--depth", o->forest.max_depth, "Maximum tree depth")
           ->capture_default_str()
           ->check(CLI::PositiveNumber);
       app.add_option("--min-samples", o->forest.min_samples,
                      "Minimum samples in a node to split it")
           ->capture_default_str()
           ->check(CLI::PositiveNumber);
       app.add_option("--speckle-passes", o->speckle_passes,
                      "Speckle passes of the depth stage behind the training scenes (1: the "
                      "stage the committed model was trained behind; the segmenter runs 2)")
           ->capture_default_str()
           ->check(CLI::Range(1, 8));
       app.add_option("--orphan-patch-pixels", o->orphan_patch_pixels,
                      "Orphan patches behind the training scenes (0: none, the segmenter the "
                      "committed model was trained behind; the segmenter makes them from 60)")
           ->capture_default_str();
       return [o] { return run_train_edges(*o); };
     }});

}  // namespace
}  // namespace unstack::cli
