// Depth stage, segmentation and PCL's pipelines on one OSD frame (learn20: stacked boxes), VGA.
// Skips (with a message) when the shared OSD data is absent.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <optional>

#include "unstack/io/recordings.hpp"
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

/// The whole depth stage as the segmenter runs it: filter, cloud, normals, gravity.
void BM_DepthStage(benchmark::State& state) {
  if (!have(state)) return;
  const DepthStage stage(data().calib, SegmenterConfig{}.depth);
  for (auto _ : state) benchmark::DoNotOptimize(stage.process(*data().frame));
}
BENCHMARK(BM_DepthStage)->Unit(benchmark::kMillisecond);

void BM_Normals(benchmark::State& state) {
  if (!have(state)) return;
  const Cloud cloud = depth_to_cloud(*data().frame->metric_depth(), data().calib.rgb);
  for (auto _ : state) benchmark::DoNotOptimize(compute_normals(cloud, 3));
}
BENCHMARK(BM_Normals)->Unit(benchmark::kMillisecond);

/// Segmentation after the depth stage (the depth stage is not timed here).
void BM_SegmentAfterDepth(benchmark::State& state) {
  if (!have(state)) return;
  const Segmenter seg(data().calib);
  const DepthStageResult d = seg.depth_stage().process(*data().frame);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(d, *data().frame->rgb()));
}
BENCHMARK(BM_SegmentAfterDepth)->Unit(benchmark::kMillisecond);

/// Frame in, segmentation out: depth stage + segmentation.
void BM_SegmentFull(benchmark::State& state) {
  if (!have(state)) return;
  const Segmenter seg(data().calib);
  for (auto _ : state) benchmark::DoNotOptimize(seg.segment(*data().frame));
}
BENCHMARK(BM_SegmentFull)->Unit(benchmark::kMillisecond);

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
