// unstack live: frames from a Kinect (libfreenect; or Debian's fakenect playing a dump) through the
// pipeline, one JSON event line per frame on stdout, a summary on stderr.
//
// Ending: --frames N, SIGINT / SIGTERM, or the watchdog: no depth frame for --timeout seconds is a
// stall (exit 5) or, under fakenect (FAKENECT_PATH set) or with --on-stall end, the end of the
// recording (exit 0). A stalled libfreenect reader cannot be joined; after every output is
// flushed the process then ends with std::_Exit (drivers/freenect/.../freenect.hpp).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include "cli/command.hpp"
#include "cli/common.hpp"
#include "cli/view_options.hpp"
#include "cli/pipeline_options.hpp"
#include "cli/pipeline_view.hpp"
#include "unstack/core/error.hpp"
#include "unstack/drivers/freenect.hpp"
#include "unstack/pipeline/stages.hpp"
#include "unstack/pipeline/output.hpp"
#include "unstack/pipeline/runner.hpp"

namespace unstack::cli {
namespace {

struct LiveCliOptions {
  std::int64_t frames = -1;
  double timeout_s = 1.0;
  double first_timeout_s = 5.0;
  int device = 0;
  bool reconnect = false;
  double reconnect_window_s = 10.0;
  std::string on_stall = "auto";
  bool no_rgb = false;
  bool no_accel = false;
  bool no_events = false;
  std::string calibration;
  std::string stats;
  std::string trace;
  bool profile = false;
  int threads = 0;
  std::size_t in_flight = 0;
  std::string runner = "graph";
  ViewOptions view;  // --overlay, --video, --dot, --view (cli/view_options.hpp)
  PipelineCliOptions pipeline;
};

std::chrono::milliseconds to_ms(double s) {
  return std::chrono::milliseconds(static_cast<std::int64_t>(s * 1000.0 + 0.5));
}

int finish(int code) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  if (LiveSource::threads_abandoned()) std::_Exit(code);  // a reader is stuck in libfreenect
  return code;
}

int run_live(const LiveCliOptions& o) {
  install_interrupt_handlers();
  LiveOptions lo;
  lo.device_index = o.device;
  lo.timeout = to_ms(o.timeout_s);
  lo.first_frame_timeout = to_ms(std::max(o.first_timeout_s, o.timeout_s));
  lo.reconnect = o.reconnect;
  lo.reconnect_window = to_ms(o.reconnect_window_s);
  lo.rgb = !o.no_rgb;
  lo.accel = !o.no_accel;
  const bool stall_ends =
      o.on_stall == "end" || (o.on_stall == "auto" && LiveSource::under_fakenect());
  lo.on_stall = stall_ends ? StallPolicy::kEndOfStream : StallPolicy::kError;
  if (!o.calibration.empty()) lo.calibration = load_calibration(o.calibration);

  pipeline::RunResult result;
  LiveStats live_stats;
  {
    LiveSource source(lo);  // throws DeviceError (exit 5) when there is no Kinect
    pipeline::Pipeline p =
        pipeline::make_frame_pipeline(pipeline_config(o.pipeline, source.info().calibration, true));
    PlanEventWriter plan_events(o.pipeline.events);

    pipeline::RunOptions ro;
    ro.runner =
        o.runner == "seq" ? pipeline::RunnerKind::kSequential : pipeline::RunnerKind::kGraph;
    ro.threads = o.threads;
    ro.max_in_flight = o.in_flight;
    ro.drop_when_busy = true;
    apply_run_options(o.pipeline, ro);
    ro.latency_from_host_time = true;
    ro.trace = !o.trace.empty();
    ViewOutputs views(o.view, source.info());
    ro.should_stop = [&views] { return interrupted() || views.stop_requested(); };
    if (o.frames >= 0) ro.max_frames = static_cast<std::uint64_t>(o.frames);
    const bool events = !o.no_events;
    result = pipeline::run(
        source, p,
        [events, &views, &plan_events](const pipeline::FrameContext& ctx) {
          if (events) std::cout << pipeline::frame_event(ctx).dump() << "\n" << std::flush;
          plan_events.write(ctx);
          show(views, ctx);
        },
        ro);
    views.finish();
    live_stats = source.stats();
  }  // the source stops its readers here (or abandons stalled ones)

  result.dropped += live_stats.queue_dropped;
  if (!o.stats.empty()) {
    auto j = pipeline::stats_json(result);
    j["source_dropped"] = live_stats.queue_dropped;
    j["with_rgb"] = live_stats.with_rgb;
    j["stalls"] = live_stats.stalls;
    j["reconnects"] = live_stats.reconnects;
    write_json_file(o.stats, j, "the stats file");
  }
  if (!o.trace.empty()) pipeline::write_chrome_trace(o.trace, result);
  if (o.profile) pipeline::write_profile_table(std::cerr, result);

  std::string end = "stopped after --frames";
  if (interrupted()) {
    end = "interrupted";
  } else if (result.error) {
    end = "error";
  } else if (!live_stats.end_reason.empty()) {
    end = "end of stream: " + live_stats.end_reason;
  }
  std::fprintf(stderr,
               "live: %llu frames (%llu with RGB), %llu dropped, %llu stall(s), %llu "
               "reconnect(s), %.3f s; %s\n",
               static_cast<unsigned long long>(result.frames),
               static_cast<unsigned long long>(live_stats.with_rgb),
               static_cast<unsigned long long>(result.dropped),
               static_cast<unsigned long long>(live_stats.stalls),
               static_cast<unsigned long long>(live_stats.reconnects), result.elapsed_s,
               end.c_str());
  if (result.error) {
    try {
      std::rethrow_exception(result.error);
    } catch (const Error& e) {
      std::cerr << "unstack: error: " << e.what() << "\n";
      return finish(static_cast<int>(e.exit_code()));
    } catch (const std::exception& e) {
      std::cerr << "unstack: internal error: " << e.what() << "\n";
      return finish(static_cast<int>(ExitCode::kInternal));
    }
  }
  return finish(interrupted() ? static_cast<int>(ExitCode::kInterrupted) : 0);
}

}  // namespace

UNSTACK_COMMAND(
    live, "Run the pipeline on a live Kinect (or under fakenect on a dump)", [](CLI::App& app) {
      auto o = std::make_shared<LiveCliOptions>();
      app.add_option("--frames", o->frames, "Stop after this many frames");
      add_pipeline_options(app, o->pipeline);
      app.add_option("--timeout", o->timeout_s,
                     "Watchdog: seconds without a depth frame that make a stall")
          ->capture_default_str()
          ->check(CLI::Range(0.05, 60.0));
      app.add_option("--first-timeout", o->first_timeout_s,
                     "Seconds allowed for the first frame (device start-up)")
          ->capture_default_str()
          ->check(CLI::Range(0.05, 120.0));
      app.add_option("--device", o->device, "Kinect index")->check(CLI::NonNegativeNumber);
      app.add_flag("--reconnect", o->reconnect,
                   "On a stall, wait --reconnect-window more seconds for the stream to "
                   "resume before giving up");
      app.add_option("--reconnect-window", o->reconnect_window_s,
                     "Seconds --reconnect waits for the stream to resume")
          ->capture_default_str()
          ->check(CLI::Range(0.0, 600.0));
      app.add_option("--on-stall", o->on_stall,
                     "What a stall is: error (exit 5), end (of the stream, exit 0), or "
                     "auto (end under fakenect, else error)")
          ->capture_default_str()
          ->check(CLI::IsMember({"auto", "error", "end"}));
      app.add_flag("--no-rgb", o->no_rgb, "Do not read the RGB stream");
      app.add_flag("--no-accel", o->no_accel, "Do not read the accelerometer");
      app.add_flag("--no-events", o->no_events, "Do not print the per-frame JSON lines");
      app.add_option("--calibration", o->calibration, "Calibration YAML")->check(CLI::ExistingFile);
      app.add_option("--stats", o->stats, "Write the run summary as JSON to FILE");
      app.add_option("--trace", o->trace, "Write a Chrome trace-event JSON to FILE");
      app.add_flag("--profile", o->profile, "Print per-stage latency at the end");
      app.add_option("--threads", o->threads, "Graph worker threads (0 = all cores)")
          ->check(CLI::NonNegativeNumber);
      app.add_option("--in-flight", o->in_flight, "Frames in flight at most (0 = threads + 1)");
      add_view_options(app, o->view);
      app.add_option("--runner", o->runner, "graph (default) or seq")
          ->check(CLI::IsMember({"graph", "seq"}));
      return [o] { return run_live(*o); };
    });

}  // namespace unstack::cli
