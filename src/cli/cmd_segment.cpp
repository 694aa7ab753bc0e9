// unstack segment SOURCE --out DIR: per frame N (six digits from 0) N.labels.png (16-bit region
// ids on the RGB grid, 0 = none), N.overlay.png (regions tinted over the RGB image, boundaries
// white) and N.json (regions: id, kind, pixels, centroid and 3D box in the RGB camera frame,
// structure class and its probability from the structure model, docs/CLASSIFY.md).
// Format: docs/SEGMENTATION.md.
#include <cstdio>
#include <filesystem>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/classify/structure.hpp"
#include "unstack/core/error.hpp"
#include "unstack/segment/segmentation.hpp"
#include "unstack/segment/segmentation_io.hpp"

namespace unstack::cli {
namespace {

namespace fs = std::filesystem;

struct SegmentOptions {
  SourceOptions source;
  std::string out;
  std::string filter;  ///< empty: the depth stage's default (the pipeline's)
  std::size_t max_frames = 0;
  std::string structure_model;  ///< empty = the default model
  std::string edge_model;       ///< empty = the committed model, "none" = the rules alone
  std::string region_model;     ///< empty = the committed model, "none" = no learned merge
  bool no_structure = false;
};

int run_segment(const SegmentOptions& o) {
  classify::StructureClassifier structure;
  if (!o.no_structure) {
    structure = classify::StructureClassifier::load(o.structure_model.empty()
                                                        ? classify::default_structure_model()
                                                        : fs::path(o.structure_model));
  }
  SegmenterConfig config;
  // Before any output, like the models above.
  set_segmenter_models(config, {}, o.edge_model, o.region_model);
  auto rec = open_source(o.source);
  fs::create_directories(o.out);
  if (!o.filter.empty()) config.depth.filter = parse_depth_filter(o.filter);
  const Segmenter segmenter(rec->info().calibration, config);
  install_interrupt_handlers();
  const std::size_t total = o.max_frames ? std::min(o.max_frames, rec->size()) : rec->size();
  Progress progress("segment", total);
  std::size_t n = 0;
  while (n < total) {
    if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
    progress.update(n);
    std::optional<Frame> f;
    try {
      f = rec->next();
    } catch (const FrameError& e) {
      std::fprintf(stderr, "skipping corrupt frame: %s\n", e.what());
      ++n;  // keep N = frame index in the recording
      continue;
    }
    if (!f) break;
    const DepthStageResult depth = segmenter.depth_stage().process(*f);
    const RgbImage rgb = f->rgb() ? *f->rgb() : RgbImage{};
    const Segmentation seg = segmenter.segment(depth, rgb);
    std::vector<RegionStructure> classes;
    if (!structure.empty()) {
      for (const classify::StructurePrediction& p : structure.predict(seg, depth, rgb)) {
        classes.push_back({p.id, p.cls, p.probability});
      }
    }
    write_segmentation(o.out, n, *f, seg, classes);
    ++n;
  }
  progress.finish();
  return 0;
}

}  // namespace

UNSTACK_COMMAND(segment, "Segment frames into planes and objects (labels, overlay, JSON)",
                [](CLI::App& app) {
                  auto o = std::make_shared<SegmentOptions>();
                  add_source_options(app, o->source);
                  app.add_option("--out", o->out, "Output folder")->required();
                  app.add_option("--depth-filter", o->filter,
                                 "Depth stage filter: domain-transform (default, the pipeline's), "
                                 "none, box, joint-bilateral, guided, fgs");
                  app.add_option("--max-frames", o->max_frames, "Stop after this many frames");
                  app.add_option("--structure-model", o->structure_model,
                                 "Structure-class model (default config/models/structure.yml, "
                                 "or $UNSTACK_MODELS/structure.yml)");
                  app.add_option("--edge-model", o->edge_model,
                                 "Learned edge veto (default config/models/edges.yml.gz, or "
                                 "$UNSTACK_MODELS/edges.yml.gz; none: the rules alone)");
                  app.add_option("--region-model", o->region_model,
                                 "Learned region merge (default config/models/regions.yml.gz, "
                                 "or $UNSTACK_MODELS/regions.yml.gz; none: no merge)");
                  app.add_flag("--no-structure", o->no_structure,
                               "Do not classify regions (no structure_class in N.json)");
                  return [o] { return run_segment(*o); };
                });

}  // namespace unstack::cli
