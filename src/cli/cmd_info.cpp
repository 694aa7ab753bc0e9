// unstack info SOURCE: what a recording holds and what is wrong with it.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/replay.hpp"

namespace unstack::cli {
namespace {

struct InfoOptions {
  SourceOptions source;
  bool json = false;
  bool strict = false;
};

int run_info(const InfoOptions& o) {
  auto rec = open_source(o.source);
  const SourceInfo& info = rec->info();
  std::vector<std::string> problems = info.problems;
  std::size_t frames = 0, with_rgb = 0, with_accel = 0, with_labels = 0;
  double valid_sum = 0;
  int dw = 0, dh = 0, cw = 0, ch = 0;
  Eigen::Vector3d gravity_sum = Eigen::Vector3d::Zero();
  std::size_t gravity_n = 0;
  Progress progress("info", rec->size());
  Replayer replayer(*rec, ReplayOptions{});  // as fast as possible, once, corrupt frames skipped
  replayer.on_problem([&problems](const FrameError& e) { problems.emplace_back(e.what()); });
  while (const std::optional<Frame> f = replayer.next()) {
    progress.update(frames);
    ++frames;
    if (f->raw_disparity()) {
      dw = f->raw_disparity()->width();
      dh = f->raw_disparity()->height();
      valid_sum += valid_share(*f->raw_disparity(), info.calibration.disparity);
    } else if (f->metric_depth()) {
      dw = f->metric_depth()->width();
      dh = f->metric_depth()->height();
      valid_sum += valid_share(*f->metric_depth());
    }
    if (f->rgb()) {
      ++with_rgb;
      cw = f->rgb()->width();
      ch = f->rgb()->height();
    }
    if (f->accel()) {
      ++with_accel;
      if (auto g = gravity_from_accel(*f->accel())) {
        gravity_sum += *g;
        ++gravity_n;
      }
    }
    if (f->labels()) ++with_labels;
  }
  progress.finish();
  const std::size_t n = rec->size();
  const double duration = n > 1 ? rec->time_of(n - 1) - rec->time_of(0) : 0.0;
  const double rate = duration > 0 ? static_cast<double>(n - 1) / duration : 0.0;
  const double valid = frames ? valid_sum / static_cast<double>(frames) : 0.0;

  nlohmann::json j;
  j["source"] = info.location;
  j["kind"] = info.kind;
  j["calibration"] = info.calibration.name;
  j["frames"] = n;
  j["frames_read"] = frames;
  const std::uint64_t corrupt = replayer.stats().corrupt;
  j["frames_corrupt"] = corrupt;
  j["timing"] = info.has_timing;
  if (info.has_timing) {
    j["duration_s"] = duration;
    j["rate_hz"] = rate;
  }
  j["depth_resolution"] = {dw, dh};
  j["rgb_resolution"] = {cw, ch};
  j["frames_with_rgb"] = with_rgb;
  j["valid_depth_share"] = valid;
  j["accelerometer"] = with_accel > 0;
  j["frames_with_accelerometer"] = with_accel;
  if (gravity_n > 0) {
    const Eigen::Vector3d g = (gravity_sum / static_cast<double>(gravity_n)).normalized();
    j["gravity_depth_camera"] = {g.x(), g.y(), g.z()};
  }
  j["labels"] = with_labels > 0;
  j["problems"] = problems;

  if (o.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("source        %s (%s)\n", info.location.c_str(), info.kind.c_str());
    std::printf("calibration   %s\n", info.calibration.name.c_str());
    std::printf("frames        %zu (%zu read, %llu corrupt, %zu with RGB)\n", n, frames,
                static_cast<unsigned long long>(corrupt), with_rgb);
    if (info.has_timing) {
      std::printf("duration      %.3f s, %.2f Hz\n", duration, rate);
    } else {
      std::printf("duration      none recorded (frames are spaced 1/30 s apart for replay)\n");
    }
    std::printf("resolution    depth %dx%d, rgb %dx%d\n", dw, dh, cw, ch);
    std::printf("valid depth   %.1f %%\n", 100.0 * valid);
    std::printf("accelerometer %s", with_accel ? "yes" : "no");
    if (gravity_n > 0) {
      const auto& g = j["gravity_depth_camera"];
      std::printf(" (gravity in the depth camera frame %.3f %.3f %.3f)", g[0].get<double>(),
                  g[1].get<double>(), g[2].get<double>());
    }
    std::printf("\nlabels        %s\n", with_labels ? "yes" : "no");
    std::printf("problems      %zu\n", problems.size());
    for (const auto& p : problems) std::printf("  - %s\n", p.c_str());
  }
  if (o.strict && !problems.empty()) return static_cast<int>(ExitCode::kInput);
  return 0;
}

}  // namespace

UNSTACK_COMMAND(info, "Describe a recording: frames, timing, resolution, valid depth, problems",
                [](CLI::App& app) {
                  auto o = std::make_shared<InfoOptions>();
                  add_source_options(app, o->source);
                  app.add_flag("--json", o->json, "Print JSON instead of a table");
                  app.add_flag("--strict", o->strict, "Exit 3 when any problem was found");
                  return [o] { return run_info(*o); };
                });

}  // namespace unstack::cli
