// unstack replay SOURCE: plays a recording through the pipeline (src/pipeline): the graph runner by
// default, the sequential one with --runner seq. Stages are composed once, in pipeline/stages.hpp.

#include <cstdio>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/view_options.hpp"
#include "cli/pipeline_options.hpp"
#include "cli/pipeline_view.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/replay.hpp"
#include "unstack/pipeline/stages.hpp"
#include "unstack/pipeline/output.hpp"
#include "unstack/pipeline/runner.hpp"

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
  // Pipeline options (src/pipeline): every replay runs through the pipeline's stages.
  bool profile = false;
  std::string stats;
  std::string trace;
  std::string runner = "graph";  // "graph" (the product) or "seq" (the reference)
  int threads = 0;
  std::size_t in_flight = 0;
  ViewOptions view;  // --overlay, --video, --dot, --view (cli/view_options.hpp)
  PipelineCliOptions pipeline;
};

// Replay through the pipeline: paced replay drops the oldest unstarted frame when busy (like
// live), as fast as possible drops nothing.
int run_replay_pipeline(const ReplayCliOptions& o, Replayer& replayer, const SourceInfo& info,
                        double speed, std::size_t expected_frames) {
  pipeline::Pipeline p = pipeline::make_frame_pipeline(pipeline_config(o.pipeline, info.calibration, speed > 0));
  PlanEventWriter plan_events(o.pipeline.events);
  pipeline::RunOptions ro;
  ro.runner = o.runner == "seq" ? pipeline::RunnerKind::kSequential : pipeline::RunnerKind::kGraph;
  ro.threads = o.threads;
  ro.max_in_flight = o.in_flight;
  ro.drop_when_busy = speed > 0;
  apply_run_options(o.pipeline, ro);
  ro.trace = !o.trace.empty();
  ViewOutputs views(o.view, info);
  ro.should_stop = [&views] { return interrupted() || views.stop_requested(); };
  const bool events = o.frames;
  Progress progress("replay", expected_frames);
  std::size_t done = 0;
  // The sink runs serially, in frame order, so it may print and count without a lock.
  const auto r = pipeline::run(
      replayer, p,
      [events, &progress, &done, &views, &plan_events](const pipeline::FrameContext& ctx) {
        if (events) std::cout << pipeline::frame_event(ctx).dump() << "\n" << std::flush;
        plan_events.write(ctx);
        show(views, ctx);
        progress.update(++done);
      },
      ro);
  progress.finish();
  views.finish();
  const auto& st = replayer.stats();
  std::fprintf(stderr,
               "replayed %llu frames (%llu corrupt skipped, %llu loops, %llu dropped) in %.3f s, "
               "%.1f frames/s%s\n",
               static_cast<unsigned long long>(r.frames),
               static_cast<unsigned long long>(st.corrupt),
               static_cast<unsigned long long>(st.loops),
               static_cast<unsigned long long>(r.dropped), r.elapsed_s,
               r.elapsed_s > 0 ? static_cast<double>(r.frames) / r.elapsed_s : 0.0,
               interrupted() ? " (interrupted)" : "");
  if (o.profile) pipeline::write_profile_table(std::cerr, r);
  if (!o.stats.empty()) pipeline::write_stats(o.stats, r);
  if (!o.trace.empty()) pipeline::write_chrome_trace(o.trace, r);
  if (r.error) std::rethrow_exception(r.error);
  if (interrupted()) return static_cast<int>(ExitCode::kInterrupted);
  return 0;
}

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

  return run_replay_pipeline(o, replayer, info, ro.speed, o.loop ? 0 : rec->size() - o.seek);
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
                  add_pipeline_options(app, o->pipeline);
                  app.add_flag("--profile", o->profile, "Print per-stage latency at the end");
                  app.add_option("--stats", o->stats, "Write the run summary JSON to FILE");
                  app.add_option("--trace", o->trace, "Write a Chrome trace-event JSON to FILE");
                  app.add_option("--runner", o->runner,
                                 "graph (oneTBB flow graph, the default) or seq (sequential "
                                 "reference)")
                      ->capture_default_str()
                      ->check(CLI::IsMember({"graph", "seq"}));
                  app.add_option("--threads", o->threads, "Graph worker threads (0 = all cores)")
                      ->check(CLI::NonNegativeNumber);
                  app.add_option("--in-flight", o->in_flight,
                                 "Frames in flight at most (0 = threads + 1)");
                  add_view_options(app, o->view);
                  return [o] { return run_replay(*o); };
                });

}  // namespace unstack::cli
