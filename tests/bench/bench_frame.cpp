// Reading + converting + registering one VGA frame (issue 2 target: under 3 ms on one core).
// Uses the shared OpenISS dump when present, else a dump written here from a synthetic plane.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "test_support.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/fakenect.hpp"

namespace {

using namespace unstack;

std::filesystem::path dump_dir() {
  const auto real = unstack::testing::real_data("openiss-desk");
  if (std::filesystem::exists(real / "INDEX.txt")) return real;
  static const auto tmp = std::filesystem::temp_directory_path() / "unstack-bench-dump";
  if (!std::filesystem::exists(tmp / "INDEX.txt")) {
    std::filesystem::remove_all(tmp);
    const Calibration c = Calibration::nyu_default();
    FakenectWriter w(tmp, c);
    FrameData f;
    f.host_time = 1.0;
    f.raw_disparity = DisparityImage::filled(640, 480, c.disparity.to_raw(1.5));
    f.rgb = RgbImage::filled(640, 480, Rgb8{100, 120, 140});
    w.write(Frame(f));
  }
  return tmp;
}

void BM_ReadConvertRegister(benchmark::State& state) {
  FakenectRecording rec(dump_dir());
  const Calibration& c = rec.info().calibration;
  const DisparityConverter conv(c.disparity);
  const DepthRegistrar reg(c);
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame f = rec.read(i++ % rec.size());
    const DepthImage d = reg.register_disparity(*f.raw_disparity(), conv);
    benchmark::DoNotOptimize(d.data());
  }
}
BENCHMARK(BM_ReadConvertRegister)->Unit(benchmark::kMillisecond);

void BM_ReadOnly(benchmark::State& state) {
  FakenectRecording rec(dump_dir());
  std::size_t i = 0;
  for (auto _ : state) {
    const Frame f = rec.read(i++ % rec.size());
    benchmark::DoNotOptimize(f.raw_disparity()->data());
  }
}
BENCHMARK(BM_ReadOnly)->Unit(benchmark::kMillisecond);

void BM_ConvertRegister(benchmark::State& state) {
  FakenectRecording rec(dump_dir());
  const Calibration& c = rec.info().calibration;
  const DisparityConverter conv(c.disparity);
  const DepthRegistrar reg(c);
  const Frame f = rec.read(0);
  for (auto _ : state) {
    const DepthImage d = reg.register_depth(conv.convert(*f.raw_disparity()));
    benchmark::DoNotOptimize(d.data());
  }
}
BENCHMARK(BM_ConvertRegister)->Unit(benchmark::kMillisecond);

// The fused path the pipeline uses: disparity straight into the RGB grid.
void BM_RegisterDisparity(benchmark::State& state) {
  FakenectRecording rec(dump_dir());
  const Calibration& c = rec.info().calibration;
  const DisparityConverter conv(c.disparity);
  const DepthRegistrar reg(c);
  const Frame f = rec.read(0);
  for (auto _ : state) {
    const DepthImage d = reg.register_disparity(*f.raw_disparity(), conv);
    benchmark::DoNotOptimize(d.data());
  }
}
BENCHMARK(BM_RegisterDisparity)->Unit(benchmark::kMillisecond);

void BM_Cloud(benchmark::State& state) {
  FakenectRecording rec(dump_dir());
  const Calibration& c = rec.info().calibration;
  const DepthImage d = DepthRegistrar(c).register_depth(
      DisparityConverter(c.disparity).convert(*rec.read(0).raw_disparity()));
  for (auto _ : state) {
    const Cloud cloud = depth_to_cloud(d, c.rgb);
    benchmark::DoNotOptimize(cloud.data());
  }
}
BENCHMARK(BM_Cloud)->Unit(benchmark::kMillisecond);

}  // namespace
