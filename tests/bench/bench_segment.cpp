// Depth stage, segmentation and PCL's pipelines on one OSD frame (learn20: stacked boxes), VGA.
// Skips (with a message) when the shared OSD data is absent.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <utility>

#include "unstack/geometry/depth.hpp"
#include "unstack/io/recordings.hpp"
#include "unstack/io/source.hpp"
#include "unstack/segment/pcl_baselines.hpp"
#include "unstack/segment/segmentation.hpp"

namespace {

using namespace unstack;

const std::string kFile = std::string(UNSTACK_REAL_DATA_DIR) + "/osd-learn/learn20.pcd";

struct Data {
  Calibration calib;
  std::optional<Frame> frame;
};

const Data& data() {
  static const Data d = [] {
    Data out;
    if (!std::filesystem::exists(kFile)) return out;
    auto rec = open_pcd(kFile);
    out.calib = rec->info().calibration;
    out.frame = rec->next();
    return out;
  }();
  return d;
}

bool have(benchmark::State& state) {
  if (data().frame) return true;
  state.SkipWithError(("OSD frame absent: " + kFile).c_str());
  return false;
}

void BM_DepthFilter(benchmark::State& state, DepthFilter filter) {
  if (!have(state)) return;
  DepthStageConfig c;
  c.filter = filter;
  const DepthStage stage(data().calib, c);
  const DepthImage& depth = *data().frame->metric_depth();
  const RgbImage& rgb = *data().frame->rgb();
  for (auto _ : state) benchmark::DoNotOptimize(stage.filter(depth, rgb));
}
BENCHMARK_CAPTURE(BM_DepthFilter, joint_bilateral, DepthFilter::kJointBilateral)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthFilter, guided, DepthFilter::kGuided)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthFilter, fgs, DepthFilter::kFastGlobalSmoother)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthFilter, box, DepthFilter::kBox)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthFilter, domain_transform, DepthFilter::kDomainTransform)
    ->Unit(benchmark::kMillisecond);

/// The whole depth stage as the segmenter runs it: filter, cloud, normals, gravity.
void BM_DepthStage(benchmark::State& state) {
  if (!have(state)) return;
  const DepthStage stage(data().calib, SegmenterConfig{}.depth);
  for (auto _ : state) benchmark::DoNotOptimize(stage.process(*data().frame));
}
BENCHMARK(BM_DepthStage)->Unit(benchmark::kMillisecond);

/// The same with one speckle pass (speckle_passes 1, the default until session 19).
void BM_DepthStageOnePass(benchmark::State& state) {
  if (!have(state)) return;
  DepthStageConfig c = SegmenterConfig{}.depth;
  c.speckle_passes = 1;
  const DepthStage stage(data().calib, c);
  for (auto _ : state) benchmark::DoNotOptimize(stage.process(*data().frame));
}
BENCHMARK(BM_DepthStageOnePass)->Unit(benchmark::kMillisecond);

/// The depth filter on a frame with IR-dark speckle (synth:63: a book and a box returning a fifth
/// to two fifths of their pixels), one speckle pass against the default: what the further
/// passes cost where they have work. (learn20, BM_DepthStage, has almost none.)
void BM_DepthFilterSpeckle(benchmark::State& state, int passes) {
  static const std::optional<Frame> frame = [] {
    auto rec = open_recording("synth:63");
    return rec->next();
  }();
  static const Calibration calib = open_recording("synth:63")->info().calibration;
  DepthStageConfig c = SegmenterConfig{}.depth;
  if (passes > 0) c.speckle_passes = passes;
  const DepthStage stage(calib, c);
  const std::optional<DepthImage> depth = registered_depth(*frame, calib);
  for (auto _ : state) benchmark::DoNotOptimize(stage.filter(*depth, *frame->rgb()));
}
BENCHMARK_CAPTURE(BM_DepthFilterSpeckle, default, 0)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DepthFilterSpeckle, one_pass, 1)->Unit(benchmark::kMillisecond);

void BM_Normals(benchmark::State& state) {
  if (!have(state)) return;
  const Cloud cloud = depth_to_cloud(*data().frame->metric_depth(), data().calib.rgb);
  for (auto _ : state) benchmark::DoNotOptimize(compute_normals(cloud, 3));
}
BENCHMARK(BM_Normals)->Unit(benchmark::kMillisecond);

/// The segmenter as the commands run it: with the committed edge and region models
/// (config/models/edges.yml.gz, regions.yml.gz; the library's default config has neither).
SegmenterConfig product() {
  SegmenterConfig config;
  config.edge_model = load_edge_model();
  config.region_model = load_region_model();
  return config;
}

enum class Variant {
  kProduct,
  kNoOccludedJoin,
  kRulesOnly,
  kNoOrphans,
  kSession20,
  kSession21,
  kNoRegionMerge,
  kNoCorner,
  kNoColourFill,
  kNoLevelSplit
};

/// The product's config for a variant.
SegmenterConfig variant(Variant v) {
  SegmenterConfig config = product();
  if (v == Variant::kNoOccludedJoin) config.occluded_max_gap = 0.0;
  if (v == Variant::kRulesOnly) config.edge_model = nullptr;
  if (v == Variant::kNoOrphans) {
    // Session 19's segmenter: no orphan patches, three fill passes, the size before the fill.
    config.orphan_patch_pixels = 0;
    config.fill_passes = 3;
    config.region_fill_floor = config.min_region_pixels;
    config.colour_fill_distance = 0;
    config.level_split_colour = 0;
  }
  // Session 20's segmenter: a container's inside shares at least 15 % of its boundary with it.
  if (v == Variant::kSession20) {
    config.interior_share = 0.15;
    config.colour_fill_distance = 0;
    config.level_split_colour = 0;
  }
  // Session 21's segmenter: no corner test across occluders, no learned region merge.
  if (v == Variant::kSession21) {
    config.occluded_corner_deg = 0.0;
    config.region_model = nullptr;
    config.colour_fill_distance = 0;
    config.level_split_colour = 0;
  }
  // Without session 22's learned region merge only.
  if (v == Variant::kNoRegionMerge) config.region_model = nullptr;
  // Without session 22's corner test across occluders only.
  if (v == Variant::kNoCorner) config.occluded_corner_deg = 0.0;
  // Without step 11, the colour fill of pixels without depth (on by default since session 24).
  if (v == Variant::kNoColourFill) config.colour_fill_distance = 0;
  // Without step 12, the level split of stacked objects (session 24).
  if (v == Variant::kNoLevelSplit) config.level_split_colour = 0;
  return config;
}

/// Segmentation after the depth stage (the depth stage is not timed here); the variants without
/// the join across occluders (docs/SEGMENTATION.md, step 9), without the edge model (the rules
/// alone), without session 20's orphan patches and fill, with session 20's interior share, as
/// session 21 segmented (no corner test across occluders, no learned region merge), without
/// the region merge alone, without the colour fill and without the level split, for their cost
/// in the same run (the session variants are those sessions' segmenters, without the colour fill
/// and the level split).
void BM_SegmentAfterDepth(benchmark::State& state, Variant v) {
  if (!have(state)) return;
  const Segmenter seg(data().calib, variant(v));
  const DepthStageResult d = seg.depth_stage().process(*data().frame);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(d, *data().frame->rgb()));
}
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, default, Variant::kProduct)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, no_occluded_join, Variant::kNoOccludedJoin)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, rules_only, Variant::kRulesOnly)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, no_orphans, Variant::kNoOrphans)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, session20, Variant::kSession20)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, session21, Variant::kSession21)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, no_region_merge, Variant::kNoRegionMerge)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, no_colour_fill, Variant::kNoColourFill)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepth, no_level_split, Variant::kNoLevelSplit)
    ->Unit(benchmark::kMillisecond);

/// The same on a synthetic frame where orphan patches have work (synth:75: two small cans in a
/// bowl), with and without them, and with session 20's interior share.
void BM_SegmentAfterDepthSynth(benchmark::State& state, Variant v) {
  static const std::optional<Frame> frame = [] { return open_recording("synth:75")->next(); }();
  static const Calibration calib = open_recording("synth:75")->info().calibration;
  const Segmenter seg(calib, variant(v));
  const DepthStageResult d = seg.depth_stage().process(*frame);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(d, *frame->rgb()));
}
BENCHMARK_CAPTURE(BM_SegmentAfterDepthSynth, default, Variant::kProduct)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepthSynth, no_orphans, Variant::kNoOrphans)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentAfterDepthSynth, session20, Variant::kSession20)
    ->Unit(benchmark::kMillisecond);

/// The same on a frame where the corner test across occluders joins a box (synth:163: a cube
/// behind a can, seen on both sides of it), with and without the test.
void BM_SegmentOccludedCorner(benchmark::State& state, Variant v) {
  static const std::optional<Frame> frame = [] { return open_recording("synth:163")->next(); }();
  static const Calibration calib = open_recording("synth:163")->info().calibration;
  const Segmenter seg(calib, variant(v));
  const DepthStageResult d = seg.depth_stage().process(*frame);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(d, *frame->rgb()));
}
BENCHMARK_CAPTURE(BM_SegmentOccludedCorner, default, Variant::kProduct)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentOccludedCorner, no_corner, Variant::kNoCorner)
    ->Unit(benchmark::kMillisecond);

/// Frame in, segmentation out: depth stage + segmentation.
void BM_SegmentFull(benchmark::State& state, bool model) {
  if (!have(state)) return;
  SegmenterConfig config = product();
  if (!model) config.edge_model = nullptr;
  const Segmenter seg(data().calib, config);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(*data().frame));
}
BENCHMARK_CAPTURE(BM_SegmentFull, default, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentFull, rules_only, false)->Unit(benchmark::kMillisecond);

/// The same on learn36 (a pot with handles seen over its rim, a bowl, a tin): the frame where the
/// container test runs on an interior in pieces (docs/SEGMENTATION.md, step 7).
void BM_SegmentFullPot(benchmark::State& state) {
  static const std::optional<std::pair<Calibration, Frame>> pot =
      []() -> std::optional<std::pair<Calibration, Frame>> {
    const std::string file = std::string(UNSTACK_REAL_DATA_DIR) + "/osd-learn/learn36.pcd";
    if (!std::filesystem::exists(file)) return std::nullopt;
    auto rec = open_pcd(file);
    return std::pair{rec->info().calibration, *rec->next()};
  }();
  if (!pot) {
    state.SkipWithError("OSD frame absent: learn36.pcd");
    return;
  }
  const Segmenter seg(pot->first, product());
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(pot->second));
}
BENCHMARK(BM_SegmentFullPot)->Unit(benchmark::kMillisecond);

/// Incremental segmentation of learn20 after a change over one ground-truth object (its pixels
/// dilated by 4), and of an unchanged frame (empty change mask).
void BM_SegmentIncremental(benchmark::State& state, bool one_object) {
  if (!have(state)) return;
  const Segmenter seg(data().calib, product());
  const Frame& f = *data().frame;
  const Segmentation first = seg.segment(f);
  const int w = first.labels.width(), h = first.labels.height();
  std::vector<std::uint8_t> mask(first.labels.size(), 0);
  if (one_object && f.labels()) {
    const LabelImage& gt = *f.labels();
    // The first object label (OSD: label / 10 >= 2), dilated by 4 pixels.
    std::uint16_t target = 0;
    for (std::size_t i = 0; i < gt.size() && !target; ++i) {
      if (gt.data()[i] / 10 >= 2) target = gt.data()[i];
    }
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (gt.at(x, y) != target) continue;
        for (int yy = std::max(0, y - 4); yy <= std::min(h - 1, y + 4); ++yy) {
          for (int xx = std::max(0, x - 4); xx <= std::min(w - 1, x + 4); ++xx) {
            mask[static_cast<std::size_t>(yy * w + xx)] = 1;
          }
        }
      }
    }
  }
  const MaskImage changed(w, h, std::move(mask));
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment_incremental(f, first, changed));
}
BENCHMARK_CAPTURE(BM_SegmentIncremental, one_object, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SegmentIncremental, unchanged, false)->Unit(benchmark::kMillisecond);

void BM_PclPlanesOcc(benchmark::State& state) {
  if (!have(state)) return;
  const Cloud cloud = depth_to_cloud(*data().frame->metric_depth(), data().calib.rgb);
  for (auto _ : state) {
    benchmark::DoNotOptimize(pcl_planes_connected_components(cloud, *data().frame->rgb()));
  }
}
BENCHMARK(BM_PclPlanesOcc)->Unit(benchmark::kMillisecond);

void BM_PclSupervoxelLccp(benchmark::State& state) {
  if (!have(state)) return;
  const Cloud cloud = depth_to_cloud(*data().frame->metric_depth(), data().calib.rgb);
  for (auto _ : state) benchmark::DoNotOptimize(pcl_supervoxel_lccp(cloud, *data().frame->rgb()));
}
BENCHMARK(BM_PclSupervoxelLccp)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
