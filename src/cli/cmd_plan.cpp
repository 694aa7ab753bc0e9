// unstack plan SOURCE --target T --out DIR: per frame N (six digits from 0) the files of
// `unstack segment` (N.labels.png, N.overlay.png, N.json) plus N.plan.json, whose region ids are
// those of N.labels.png. Formats: docs/PLAN.md.
#include <charconv>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/plan/scene_plan.hpp"
#include "unstack/plan/truth.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/segment/segmentation_io.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/classify/support_classifier.hpp"
#include "unstack/classify/support_model.hpp"
#include "unstack/support/geometric.hpp"
#include "unstack/support/scene.hpp"
#include "unstack/support/synth_scene.hpp"
#include "unstack/synth/ground_truth.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

struct PlanCliOptions {
  SourceOptions source;
  std::string target;
  std::string out;
  std::string classifier = "fused";
  std::string models;  ///< folder of support.yml and structure.yml; empty = config/models
  std::string regions = "segmented";
  std::string support_truth;  ///< OSD support ground truth folder (classifier "truth" on OSD)
  std::string filter;  ///< empty: the depth stage's default (the pipeline's)
  bool all_pairs = false;
  bool no_check = false;
  double margin = 0.0;
  std::size_t max_frames = 0;
};

/// `--target`: region:N or N (a region id of N.labels.png), px:X,Y (the region under that RGB
/// pixel), label:N (the region matching ground-truth object N). The same syntax as
/// unstack/target/spec.hpp, so its parser can replace this one.
struct Target {
  enum class Kind { kRegion, kPixel, kLabel } kind = Kind::kRegion;
  int id = 0, x = 0, y = 0;
};

int parse_int(std::string_view s, const std::string& spec) {
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc{} || p != s.data() + s.size() || v < 0) {
    throw UsageError(std::string("--target") + ": " + "'" + spec +
                                               "' is not a target: expected region:N, N, px:X,Y or "
                                               "label:N");
  }
  return v;
}

Target parse_target(const std::string& spec) {
  Target t;
  const std::string_view s = spec;
  if (s.rfind("px:", 0) == 0) {
    const auto comma = s.find(',');
    if (comma == std::string_view::npos) parse_int("", spec);
    t.kind = Target::Kind::kPixel;
    t.x = parse_int(s.substr(3, comma - 3), spec);
    t.y = parse_int(s.substr(comma + 1), spec);
  } else if (s.rfind("label:", 0) == 0) {
    t.kind = Target::Kind::kLabel;
    t.id = parse_int(s.substr(6), spec);
  } else {
    t.id = parse_int(s.rfind("region:", 0) == 0 ? s.substr(7) : s, spec);
  }
  return t;
}

/// The region id the target names in this frame; PlanError when there is none.
std::uint16_t resolve_target(const Target& t, const std::string& spec, const LabelImage& labels,
                             const std::optional<LabelImage>& truth_objects) {
  switch (t.kind) {
    case Target::Kind::kRegion:
      return static_cast<std::uint16_t>(t.id);
    case Target::Kind::kPixel: {
      if (!labels.contains(t.x, t.y)) {
        throw plan::PlanError(plan::PlanError::Kind::kUnknownTarget,
                              "target " + spec + ": the pixel lies outside the " +
                                  std::to_string(labels.width()) + "x" +
                                  std::to_string(labels.height()) + " image");
      }
      const std::uint16_t id = labels.at(t.x, t.y);
      if (id == 0) {
        throw plan::PlanError(plan::PlanError::Kind::kUnknownTarget,
                              "target " + spec + ": no region under that pixel");
      }
      return id;
    }
    case Target::Kind::kLabel: {
      if (!truth_objects) {
        throw plan::PlanError(plan::PlanError::Kind::kUnknownTarget,
                              "target " + spec + ": the source has no ground-truth labels");
      }
      const auto match = plan::match_regions(*truth_objects, labels);
      // The region of that object with most pixels.
      std::vector<std::size_t> count(match.size(), 0);
      for (const std::uint16_t r : labels.pixels()) ++count[r];
      std::uint16_t best = 0;
      for (std::size_t r = 1; r < match.size(); ++r) {
        if (match[r] == t.id && (best == 0 || count[r] > count[best])) {
          best = static_cast<std::uint16_t>(r);
        }
      }
      if (best == 0) {
        throw plan::PlanError(plan::PlanError::Kind::kUnknownTarget,
                              "target " + spec + ": no region matches ground-truth object " +
                                  std::to_string(t.id));
      }
      return best;
    }
  }
  return 0;
}

int run_plan(const PlanCliOptions& o) {
  const Target target = parse_target(o.target);
  if (o.classifier != "geometric" && o.classifier != "learned" && o.classifier != "fused" &&
      o.classifier != "truth") {
    throw UsageError(std::string("--classifier") + ": " + "'" + o.classifier +
                     "' is not available: fused, learned, geometric or truth");
  }
  if (o.regions != "segmented" && o.regions != "ground-truth") {
    throw UsageError(std::string("--regions") + ": " + "expected segmented or ground-truth");
  }
  auto rec = open_source(o.source);
  const auto* synth_rec = dynamic_cast<const synth::SynthRecording*>(rec.get());
  const bool osd = rec->info().kind == "pcd";
  std::vector<plan::OsdSupportTruth> osd_truth;
  if (o.classifier == "truth") {
    if (osd) {
      if (o.support_truth.empty()) {
        throw UsageError(std::string("--support-truth") + ": " + "--classifier truth on OSD scenes needs --support-truth DIR");
      }
      osd_truth = plan::load_osd_support_dir(o.support_truth);
    } else if (synth_rec == nullptr) {
      throw InputError(rec->info().location,
                       "--classifier truth needs ground-truth support: a synth: source, or OSD "
                       "scenes with --support-truth");
    }
  }
  if (o.regions == "ground-truth" && !rec->info().has_labels) {
    throw InputError(rec->info().location, "--regions ground-truth: the source has no labels");
  }
  // The models the pipeline uses: structure classes for segmented regions, the support network
  // for the learned and fused classifiers.
  std::optional<classify::StructureClassifier> structure;
  std::optional<classify::LearnedSupportModel> network;
  if (o.classifier != "truth") {
    structure = classify::StructureClassifier::load(classify::model_in(o.models, classify::default_structure_model()));
  }
  if (o.classifier == "learned" || o.classifier == "fused") {
    network = classify::LearnedSupportModel::load(classify::model_in(o.models, classify::default_support_model()));
  }
  SegmenterConfig config;
  set_segmenter_models(config, o.models);  // the segmenter's
  fs::create_directories(o.out);
  if (!o.filter.empty()) config.depth.filter = parse_depth_filter(o.filter);
  const Segmenter segmenter(rec->info().calibration, config);
  plan::PlanOptions popt;
  popt.inference = o.all_pairs ? plan::Inference::kAllPairs : plan::Inference::kHierarchical;
  popt.physical_check = !o.no_check;
  popt.stability_margin = o.margin;
  install_interrupt_handlers();
  const std::size_t total = o.max_frames ? std::min(o.max_frames, rec->size()) : rec->size();
  Progress progress("plan", total);
  for (std::size_t n = 0; n < total; ++n) {
    if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
    progress.update(n);
    std::optional<Frame> f;
    try {
      f = rec->next();
    } catch (const FrameError& e) {
      std::fprintf(stderr, "skipping corrupt frame: %s\n", e.what());
      continue;
    }
    if (!f) break;
    const DepthStageResult depth = segmenter.depth_stage().process(*f);
    // Ground-truth objects of the frame (synth ids; OSD: table 1, object k), when known.
    std::optional<LabelImage> truth_objects;
    if (f->labels()) truth_objects = osd ? plan::osd_object_labels(*f->labels()) : *f->labels();
    const synth::Scene* synth_scene = nullptr;
    synth::Scene synth_state;
    if (synth_rec != nullptr) {
      synth_state = synth_rec->sequence().at(static_cast<int>(n));
      synth_scene = &synth_state;
    }
    Segmentation seg;
    support::Scene scene;
    std::vector<RegionStructure> classes;
    if (o.regions == "segmented") {
      const RgbImage rgb = f->rgb() ? *f->rgb() : RgbImage{};
      seg = segmenter.segment(depth, rgb);
      scene = support::build_scene(seg, depth);
      if (structure) {
        for (const auto& p : classify::apply_structure_classes(*structure, seg, depth, rgb, scene)) {
          classes.push_back({p.id, p.cls, p.probability});
        }
      }
    } else {
      seg.labels = *truth_objects;
      seg.regions = describe_regions(seg.labels, depth.cloud);
      seg.gravity = depth.gravity;
      seg.gravity_source = depth.gravity_source;
      if (synth_scene != nullptr) {
        scene = support::build_ground_truth_scene(*synth_scene, seg.labels, depth);
      } else {
        std::vector<support::RegionSpec> specs;
        for (Region& r : seg.regions) {
          const bool table = osd && r.id == 1;
          if (table) r.kind = RegionKind::kPlane;
          specs.push_back({r.id, table ? RegionKind::kPlane : RegionKind::kObject,
                           table ? support::StructureClass::kFurniture
                                 : support::StructureClass::kGraspable});
        }
        scene = support::build_scene_from_labels(seg.labels, depth, specs);
      }
    }
    write_segmentation(o.out, n, *f, seg, classes);
    try {
      if (scene.size() == 0 ||
          std::none_of(scene.regions.begin(), scene.regions.end(),
                       [](const support::SceneRegion& r) { return plan::takes_part(r); })) {
        throw plan::PlanError(plan::PlanError::Kind::kEmptyScene,
                              "the scene is empty: no object regions");
      }
      const std::uint16_t target_id = resolve_target(target, o.target, seg.labels, truth_objects);
      std::unique_ptr<classify::SceneSupportModel> model;
      std::unique_ptr<support::PairClassifier> truth;
      if (o.classifier != "truth") {
        model = std::make_unique<classify::SceneSupportModel>(
            scene, classify::parse_support_model(o.classifier), network ? &*network : nullptr);
      } else {
        // Ground truth through the regions' best-matching objects (docs/EVAL.md).
        const auto match = plan::match_regions(*truth_objects, seg.labels);
        std::vector<int> objects;
        for (const support::SceneRegion& r : scene.regions) {
          objects.push_back(r.label < match.size() ? match[r.label] : 0);
        }
        plan::TruthFunction fn;
        if (synth_scene != nullptr) {
          const auto links = synth_scene->active_links();
          fn = [links](int a, int b) { return synth::support_class(links, a, b); };
        } else {
          const std::string file = f->origin().file;
          const std::string stem = fs::path(file).stem().string();
          const auto it = std::find_if(osd_truth.begin(), osd_truth.end(),
                                       [&](const plan::OsdSupportTruth& t) { return t.scene == stem; });
          if (it == osd_truth.end()) {
            throw InputError(o.support_truth, "no support ground truth for scene " + stem);
          }
          const plan::OsdSupportTruth truth = *it;
          fn = [truth](int a, int b) { return truth.support(a, b); };
        }
        truth = std::make_unique<plan::TruthClassifier>(std::move(objects), std::move(fn));
      }
      const plan::FramePlan p =
          plan::plan_scene(scene, target_id, model ? model->classifier() : *truth, popt);
      nlohmann::ordered_json j;
      j["frame"] = n;
      j["source"] = rec->info().location;
      j["classifier"] = o.classifier;
      j["region_source"] = o.regions;
      j["target_spec"] = o.target;
      const nlohmann::ordered_json pj = plan::to_json(p);
      for (auto it = pj.begin(); it != pj.end(); ++it) j[it.key()] = *it;
      char name[32];
      std::snprintf(name, sizeof name, "%06zu.plan.json", n);
      const fs::path file = fs::path(o.out) / name;
      write_json_file(file.string(), j, "the plan");
    } catch (const plan::PlanError& e) {
      throw InputError(rec->info().location, e.what(), static_cast<std::int64_t>(n));
    }
  }
  progress.finish();
  return 0;
}

}  // namespace

UNSTACK_COMMAND(plan, "Plan the removal order for a target, per frame (segmentation + N.plan.json)",
                [](CLI::App& app) {
                  auto o = std::make_shared<PlanCliOptions>();
                  add_source_options(app, o->source);
                  app.add_option("--target", o->target,
                                 "Target: region:N or N (region id of N.labels.png), px:X,Y (the "
                                 "region under that RGB pixel), label:N (the region matching "
                                 "ground-truth object N)")
                      ->required();
                  app.add_option("--out", o->out, "Output folder")->required();
                  app.add_option("--classifier", o->classifier,
                                 "Support model: fused (default, the pipeline's), learned, "
                                 "geometric (no training), or truth (ground truth of synth: or OSD "
                                 "scenes; checks, not results)");
                  app.add_option("--models", o->models,
                                 "Folder of support.yml and structure.yml (default config/models)");
                  app.add_option("--regions", o->regions,
                                 "segmented (default: the segmenter's regions) or ground-truth "
                                 "(the source's instance labels)");
                  app.add_option("--support-truth", o->support_truth,
                                 "OSD support ground truth folder (tests/data/osd-support)");
                  app.add_flag("--all-pairs", o->all_pairs,
                               "Infer over all ordered pairs instead of hierarchically");
                  app.add_flag("--no-physical-check", o->no_check,
                               "Keep the paper's order without the physical check");
                  app.add_option("--stability-margin", o->margin,
                                 "Centre of mass distance inside the support polygon, metres");
                  app.add_option("--depth-filter", o->filter,
                                 "Depth stage filter: domain-transform (default, the pipeline's), "
                                 "none, box, joint-bilateral, guided, fgs");
                  app.add_option("--max-frames", o->max_frames, "Stop after this many frames");
                  return [o] { return run_plan(*o); };
                });

}  // namespace unstack::cli
