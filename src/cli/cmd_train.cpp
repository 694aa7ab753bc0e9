// unstack train: trains the structure-class and support classifiers from synthetic scenes (train
// split) and labelled real scenes (OSD convention), prints the confusion matrices on the train and
// test splits, and writes the model files (docs/CLASSIFY.md has the command that made the
// committed models in config/models/).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/training.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/source.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;
using namespace unstack::classify;

struct TrainOptions {
  std::string out;
  std::size_t scenes = 320;
  std::size_t test_scenes = 40;
  std::vector<std::string> real;
  std::uint64_t seed = 1;
  std::string only;
  std::string report;
  std::string edge_model;    ///< empty = the committed model, "none" = the rules alone
  std::string region_model;  ///< empty = the committed model, "none" = no merge
  StructureTrainingOptions structure;
  SupportTrainingOptions support;
};

/// The samples of one evaluation set, for both classifiers.
struct SetSamples {
  std::string name;
  StructureSamples gt, seg;
  SupportSamples support_gt, support_seg;
};

int run_train(TrainOptions o) {
  const bool do_structure = o.only.empty() || o.only == "structure";
  const bool do_support = o.only.empty() || o.only == "support";
  const fs::path out = o.out.empty() ? default_structure_model().parent_path() : fs::path(o.out);
  fs::create_directories(out);
  o.structure.seed = o.seed;
  o.support.seed = o.seed;

  std::vector<std::unique_ptr<Recording>> real;
  std::size_t real_frames = 0;
  for (const std::string& r : o.real) {
    real.push_back(open_recording(r));
    if (!real.back()->info().has_labels) {
      throw InputError(r, "the recording has no instance labels to train on");
    }
    real_frames += real.back()->size();
  }

  SetSamples synth_train{"synthetic train", {}, {}, {}, {}};
  SetSamples synth_test{"synthetic test", {}, {}, {}, {}};
  SetSamples real_train{"real train (even scene numbers)", {}, {}, {}, {}};
  SetSamples real_test{"real test (odd scene numbers)", {}, {}, {}, {}};

  install_interrupt_handlers();
  const std::vector<std::uint64_t> train_seeds = split_seeds(synth::Split::kTrain, o.scenes);
  const std::vector<std::uint64_t> test_seeds = split_seeds(synth::Split::kTest, o.test_scenes);
  Progress progress("train: scenes", train_seeds.size() + test_seeds.size() + real_frames);
  std::size_t done = 0;
  // The segmented regions are those the product segments: the committed edge and region models
  // and the segmenter's defaults, as `unstack segment` and the pipeline run them.
  SegmenterConfig seg_config;
  set_segmenter_models(seg_config, {}, o.edge_model, o.region_model);
  auto collect = [&](const LabelledFrame& f, SetSamples& set) {
    if (do_structure) structure_samples(f, &set.gt, &set.seg);
    if (do_support) support_samples(f, &set.support_gt, &set.support_seg);
  };
  {
    const Segmenter segmenter(Calibration::nyu_default(), seg_config);
    for (const auto* seeds : {&train_seeds, &test_seeds}) {
      SetSamples& set = seeds == &train_seeds ? synth_train : synth_test;
      for (const std::uint64_t s : *seeds) {
        if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
        progress.update(done++);
        collect(synth_frame(s, segmenter), set);
      }
    }
  }
  for (auto& rec : real) {
    const Segmenter segmenter(rec->info().calibration, seg_config);
    for (std::size_t i = 0; i < rec->size(); ++i) {
      if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
      progress.update(done++);
      std::optional<Frame> f;
      try {
        f = rec->next();
      } catch (const FrameError& e) {
        std::fprintf(stderr, "skipping corrupt frame: %s\n", e.what());
        continue;
      }
      if (!f) break;
      if (!f->labels()) continue;
      const int scene = osd_scene_number(*f);
      const int number = scene >= 0 ? scene : static_cast<int>(i);
      collect(osd_frame(*f, segmenter), number % 2 == 0 ? real_train : real_test);
    }
  }
  progress.finish();

  std::ostringstream report;
  const std::vector<const SetSamples*> sets = {&synth_train, &synth_test, &real_train, &real_test};
  if (do_structure) {
    StructureSamples all;
    for (const SetSamples* s : {&synth_train, &real_train}) {
      all.append(s->gt);
      all.append(s->seg);
    }
    std::fprintf(stderr, "train: structure classifier on %zu regions\n", all.size());
    const StructureClassifier model =
        StructureClassifier::train(all.features, all.labels, o.structure);
    const fs::path path = out / "structure.yml";
    model.save(path);
    report << "## Structure classes\n\nmodel " << path.string() << ", trained on " << all.size()
           << " regions (synthetic train ground-truth and segmented regions, real train)\n\n";
    for (const SetSamples* s : sets) {
      if (s->gt.size() == 0) continue;
      report << evaluate(model, s->gt).format(s->name + ", ground-truth regions") << "\n";
      report << evaluate(model, s->seg).format(s->name + ", segmented regions") << "\n";
    }
  }
  if (do_support) {
    SupportSamples all;
    all.append(synth_train.support_gt);
    all.append(synth_train.support_seg);
    std::fprintf(stderr, "train: support classifier on %zu pairs\n", all.size());
    const LearnedSupportModel model = LearnedSupportModel::train(all, o.support);
    const fs::path path = out / "support.yml";
    model.save(path);
    report << "## Support classes\n\nmodel " << path.string() << ", trained on " << all.size()
           << " ordered pairs (synthetic train ground-truth and segmented regions)\n\n";
    for (const SetSamples* s : sets) {
      if (s->support_gt.size() == 0) continue;
      report << evaluate(model, s->support_gt).format(s->name + ", ground-truth regions") << "\n";
      report << evaluate(model, s->support_seg).format(s->name + ", segmented regions") << "\n";
    }
  }
  std::cout << report.str() << std::flush;
  if (!o.report.empty()) {
    std::ofstream rep(o.report);
    rep << report.str();
    if (!rep) throw InputError(o.report, "cannot write the report");
  }
  return 0;
}

}  // namespace

UNSTACK_COMMAND(
    train, "Train the structure-class and support classifiers (models in config/models/)",
    [](CLI::App& app) {
      auto o = std::make_shared<TrainOptions>();
      app.add_option("--out", o->out,
                     "Folder for structure.yml and support.yml (default: config/models of the "
                     "source tree, or $UNSTACK_MODELS)");
      app.add_option("--scenes", o->scenes,
                     "Synthetic training scenes (seeds with seed % 10 in 0..7, from 0)")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      app.add_option("--test-scenes", o->test_scenes,
                     "Synthetic test scenes (seeds with seed % 10 == 9, from 9)")
          ->capture_default_str();
      app.add_option("--real", o->real,
                     "A labelled real recording (OSD convention), repeatable: even scene numbers "
                     "train, odd ones test");
      app.add_option("--seed", o->seed, "Seed of sample order and initial weights")
          ->capture_default_str();
      app.add_option("--only", o->only, "Train only one model: structure or support")
          ->check(CLI::IsMember({"structure", "support"}));
      app.add_option("--report", o->report, "Also write the confusion matrices to this file");
      app.add_option("--edge-model", o->edge_model,
                     "Learned edge veto of the segmenter (default config/models/edges.yml.gz, "
                     "or $UNSTACK_MODELS/edges.yml.gz; none: the rules alone)");
      app.add_option("--region-model", o->region_model,
                     "Learned region merge of the segmenter (default "
                     "config/models/regions.yml.gz, or $UNSTACK_MODELS/regions.yml.gz; none: no "
                     "merge)");
      app.add_option("--structure-lr", o->structure.learning_rate,
                     "Structure: OpenCV LogisticRegression learning rate")
          ->capture_default_str();
      app.add_option("--structure-iterations", o->structure.iterations,
                     "Structure: mini-batch updates per one-vs-rest model")
          ->capture_default_str();
      app.add_option("--structure-batch", o->structure.batch, "Structure: mini-batch size")
          ->capture_default_str();
      app.add_option("--support-lr", o->support.learning_rate, "Support: SGD learning rate")
          ->capture_default_str();
      app.add_option("--support-updates", o->support.updates, "Support: mini-batch updates")
          ->capture_default_str();
      app.add_option("--support-batch", o->support.batch, "Support: mini-batch size")
          ->capture_default_str();
      app.add_option("--support-hidden", o->support.hidden, "Support: hidden units")
          ->capture_default_str();
      return [o] { return run_train(*o); };
    });

}  // namespace unstack::cli
