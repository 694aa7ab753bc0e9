// unstack replay SOURCE: plays a recording through the per-frame stages. The stages available so
// far are depth conversion and registration; later stages plug into the pipeline (src/pipeline).
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "unstack/core/error.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/replay.hpp"

namespace unstack::cli {
namespace {

struct ReplayCliOptions {
  SourceOptions source;
  std::string rate = "max";
  bool loop = false;
  std::size_t seek = 0;
  bool strict = false;
  std::int64_t max_frames = -1;
  bool frames = false;
};

double parse_rate(const std::string& s) {
  if (s == "max") return 0.0;
  if (s == "recorded") return 1.0;
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used == s.size() && v > 0) return v;
  } catch (const std::exception&) {
  }
  throw CLI::ValidationError("--rate", "must be 'recorded', 'max' or a positive speed factor");
}

int run_replay(const ReplayCliOptions& o) {
  install_interrupt_handlers();
  auto rec = open_source(o.source);
  const SourceInfo& info = rec->info();
  for (const auto& p : info.problems) std::cerr << "unstack: warning: " << p << "\n";
  if (o.strict && !info.problems.empty()) {
    throw InputError(info.location, std::to_string(info.problems.size()) +
                                        " problem(s) in the recording and --strict is set");
  }
  ReplayOptions ro;
  ro.speed = parse_rate(o.rate);
  ro.loop = o.loop;
  ro.start = o.seek;
  ro.strict = o.strict;
  if (o.max_frames >= 0) ro.max_frames = static_cast<std::uint64_t>(o.max_frames);
  if (rec->size() > 0 && o.seek >= rec->size()) {
    throw InputError(info.location, "--seek " + std::to_string(o.seek) + " is past the last frame (" +
                                        std::to_string(rec->size()) + " frames)");
  }
  Replayer replayer(*rec, ro);
  replayer.on_problem([](const FrameError& e) {
    std::cerr << "unstack: skipped corrupt frame: " << e.what() << "\n";
  });

  const DisparityConverter converter(info.calibration.disparity);
  const DepthRegistrar registrar(info.calibration);
  const auto t0 = std::chrono::steady_clock::now();
  double valid_sum = 0;
  std::uint64_t n = 0;
  Progress progress("replay", o.loop ? 0 : rec->size() - o.seek);
  while (!interrupted()) {
    auto f = replayer.next();
    if (!f) break;
    std::optional<DepthImage> depth;
    if (f->raw_disparity()) {
      depth = registrar.register_disparity(*f->raw_disparity(), converter);
    } else if (f->metric_depth()) {
      depth = f->metric_depth_grid() == Grid::kRgbCamera ? *f->metric_depth()
                                                          : registrar.register_depth(*f->metric_depth());
    }
    const double valid = depth ? valid_share(*depth) : 0.0;
    valid_sum += valid;
    ++n;
    if (o.frames) {
      nlohmann::json j{{"frame", f->sequence()},
                       {"index", f->origin().index},
                       {"time", f->host_time()},
                       {"rgb", f->rgb().has_value()},
                       {"valid_depth", valid}};
      std::cout << j.dump() << "\n" << std::flush;
    }
    progress.update(static_cast<std::size_t>(n));
  }
  progress.finish();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& st = replayer.stats();
  std::fprintf(stderr,
               "replayed %llu frames (%llu corrupt skipped, %llu loops) in %.3f s, %.1f frames/s, "
               "mean valid registered depth %.1f %%\n",
               static_cast<unsigned long long>(n), static_cast<unsigned long long>(st.corrupt),
               static_cast<unsigned long long>(st.loops), elapsed,
               elapsed > 0 ? static_cast<double>(n) / elapsed : 0.0,
               n ? 100.0 * valid_sum / static_cast<double>(n) : 0.0);
  if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
  return 0;
}

}  // namespace

UNSTACK_COMMAND(replay, "Replay a recording through the pipeline (pacing, looping, seeking)",
                [](CLI::App& app) {
                  auto o = std::make_shared<ReplayCliOptions>();
                  add_source_options(app, o->source);
                  app.add_option("--rate", o->rate,
                                 "recorded (the recorded timing), max (as fast as possible, the "
                                 "default) or a speed factor such as 2")
                      ->capture_default_str()
                      ->check(CLI::Validator(
                          [](std::string& s) {
                            try {
                              (void)parse_rate(s);
                            } catch (const CLI::ValidationError&) {
                              return std::string("must be 'recorded', 'max' or a positive factor");
                            }
                            return std::string();
                          },
                          "recorded|max|FACTOR"));
                  app.add_flag("--loop", o->loop, "Start again at the end (until interrupted)");
                  app.add_option("--seek", o->seek, "Start at this frame index");
                  app.add_flag("--strict", o->strict, "A corrupt frame is fatal (exit 3), not skipped");
                  app.add_option("--max-frames", o->max_frames, "Stop after this many frames");
                  app.add_flag("--frames", o->frames, "Print one JSON line per frame on stdout");
                  return [o] { return run_replay(*o); };
                });

}  // namespace unstack::cli
