// unstack train-edges: trains the segmenter's learned edge veto (docs/SEGMENTATION.md, "A learned
// veto on the edge rules") from synthetic mixed scenes: each scene is segmented by the rules
// alone, every patch takes the ground-truth object most of its pixels show, and each edge
// between two patches each at least 70 % one object's is a sample (1: the same object, 0: two).
// unstack train-regions: trains its learned region merge (docs/SEGMENTATION.md, "A learned merge
// of regions") the same way on the regions step 9 leaves (the segmenter as the commands run it,
// the committed edge model included, the region merge off), each pair of adjacent object regions
// each at least half one object's a sample.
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
#include "unstack/segment/region_model.hpp"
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

struct TrainRegionsOptions {
  std::string out;
  std::uint64_t first = 1001;
  std::size_t scenes = 480;
  double purity = 0.5;
  ForestTraining forest{50, 12, 5};
};

/// The labelled pairs of one scene: each part's majority object and its share of the part.
template <class Features>
void label_edges(const PairSamples<Features>& s, const LabelImage& truth, double purity,
                 std::vector<Features>& features, std::vector<std::uint8_t>& same) {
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
  for (const auto& e : s.edges) {
    if (!pure(e.a) || !pure(e.b)) continue;
    features.push_back(e.features);
    same.push_back(major[e.a].object == major[e.b].object ? 1 : 0);
  }
}

/// `scenes` mixed scenes of the train split from seed `first` on, each one's frame 0 handed to
/// `sample(frame, calibration)`, with a progress bar named `what`. Returns the seeds of the first
/// and the last scene.
template <class Sample>
std::pair<std::uint64_t, std::uint64_t> for_training_scenes(const char* what, std::uint64_t first,
                                                            std::size_t scenes, Sample&& sample) {
  if (scenes == 0) throw UsageError("--scenes must be at least 1");
  Progress progress(std::string(what) + ": scenes", scenes);
  std::size_t done = 0;
  std::uint64_t lo = 0, hi = 0;
  for (std::uint64_t seed = first; done < scenes; ++seed) {
    if (synth::split_of_seed(seed) != synth::Split::kTrain) continue;
    synth::SynthSpec spec;
    spec.seed = seed;
    spec.kind = synth::SceneKind::kMixed;
    spec.frames = 1;
    const synth::SynthRecording rec(spec);
    const Frame frame = rec.frame(0);
    if (!frame.labels()) throw InputError("synth:" + std::to_string(seed), "no labels");
    sample(frame, rec.info().calibration);
    if (done == 0) lo = seed;
    hi = seed;
    progress.update(++done);
  }
  progress.finish();
  return {lo, hi};
}

/// Trains and writes a model on the samples, after a summary line.
template <class Model>
void train_and_write(const char* what, const std::filesystem::path& out, std::size_t scenes,
                     std::pair<std::uint64_t, std::uint64_t> seeds, const char* pairs,
                     const std::vector<typename Model::Features>& features,
                     const std::vector<std::uint8_t>& same, const ForestTraining& forest,
                     double same_at, double different_at) {
  std::size_t ones = 0;
  for (const std::uint8_t s : same) ones += s;
  std::cout << what << ": " << scenes << " scenes (synth:" << seeds.first << " ... " << seeds.second
            << ", mixed, train split), " << same.size() << " " << pairs << ": " << ones
            << " one object, " << same.size() - ones << " two\n";
  if (ones == 0 || ones == same.size()) {
    throw UsageError(std::string(what) + ": the " + std::to_string(scenes) + " scenes gave " +
                     pairs + " of one class only (" + std::to_string(ones) +
                     " one object): take more --scenes");
  }
  const auto model = Model::train(features, same, forest);
  // In-sample check at the segmenter's default thresholds.
  const std::vector<float> p = model->predict(features);
  std::size_t same_diff = 0, diff_same = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (same[i] && p[i] < different_at) ++same_diff;
    if (!same[i] && p[i] > same_at) ++diff_same;
  }
  std::printf(
      "%s: in-sample, one object called two (p < %.2f): %.4f; two called one "
      "(p > %.2f): %.4f\n",
      what, different_at, static_cast<double>(same_diff) / static_cast<double>(ones), same_at,
      static_cast<double>(diff_same) / static_cast<double>(same.size() - ones));
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  model->save(out);
  std::cout << what << ": wrote " << out.string() << "\n";
}

int run_train_edges(const TrainEdgesOptions& o) {
  const std::filesystem::path out =
      o.out.empty() ? edge_model_path() : std::filesystem::path(o.out);
  std::vector<EdgeFeatures> features;
  std::vector<std::uint8_t> same;
  const auto seeds = for_training_scenes(
      "train-edges", o.first, o.scenes, [&](const Frame& frame, const Calibration& calib) {
        SegmenterConfig config;  // the rules alone
        config.depth.speckle_passes = o.speckle_passes;
        config.orphan_patch_pixels = o.orphan_patch_pixels;
        const Segmenter segmenter(calib, config);
        label_edges(segmenter.edge_samples(frame), *frame.labels(), o.purity, features, same);
      });
  const SegmenterConfig defaults;
  train_and_write<EdgeModel>("train-edges", out, o.scenes, seeds, "edges", features, same, o.forest,
                             defaults.edge_same, defaults.edge_different);
  return 0;
}

int run_train_regions(const TrainRegionsOptions& o) {
  const std::filesystem::path out =
      o.out.empty() ? region_model_path() : std::filesystem::path(o.out);
  std::vector<RegionFeatures> features;
  std::vector<std::uint8_t> same;
  const auto edges = load_edge_model();  // the segmenter as the commands run it
  const auto seeds = for_training_scenes(
      "train-regions", o.first, o.scenes, [&](const Frame& frame, const Calibration& calib) {
        SegmenterConfig config;
        config.edge_model = edges;
        const Segmenter segmenter(calib, config);
        label_edges(segmenter.region_samples(frame), *frame.labels(), o.purity, features, same);
      });
  const SegmenterConfig defaults;
  train_and_write<RegionModel>("train-regions", out, o.scenes, seeds, "region pairs", features,
                               same, o.forest, defaults.region_same, 1.0 - defaults.region_same);
  return 0;
}

/// --first, --scenes, --trees, --depth and --min-samples.
void add_training_options(CLI::App& app, std::uint64_t& first, std::size_t& scenes,
                          ForestTraining& forest) {
  app.add_option("--first", first, "First seed; train-split seeds (seed % 10 < 8) from here on")
      ->capture_default_str();
  app.add_option("--scenes", scenes, "Number of scenes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--trees", forest.trees, "Trees in the forest")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--depth", forest.max_depth, "Maximum tree depth")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--min-samples", forest.min_samples, "Minimum samples in a node to split it")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

// Registered by hand: the command's name has a hyphen, which UNSTACK_COMMAND cannot spell.
const bool train_edges_registered = register_command(
    {"train-edges", "Train the segmenter's learned edge veto on synthetic scenes",
     [](CLI::App& app) {
       auto o = std::make_shared<TrainEdgesOptions>();
       app.add_option("--out", o->out,
                      "Model file (default config/models/edges.yml.gz; .gz compresses)");
       add_training_options(app, o->first, o->scenes, o->forest);
       app.add_option("--purity", o->purity,
                      "Share of a patch one object must hold for its edges to count")
           ->capture_default_str()
           ->check(CLI::Range(0.5, 1.0));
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

const bool train_regions_registered = register_command(
    {"train-regions", "Train the segmenter's learned region merge on synthetic scenes",
     [](CLI::App& app) {
       auto o = std::make_shared<TrainRegionsOptions>();
       app.add_option("--out", o->out,
                      "Model file (default config/models/regions.yml.gz; .gz compresses)");
       add_training_options(app, o->first, o->scenes, o->forest);
       app.add_option("--purity", o->purity,
                      "Share of a region one object must hold for its pairs to count")
           ->capture_default_str()
           ->check(CLI::Range(0.5, 1.0));
       return [o] { return run_train_regions(*o); };
     }});

}  // namespace
}  // namespace unstack::cli
