// The sequential and flow-graph runners (contracts in runner.hpp).
//
// Graph threading: the reader thread owns source.next(); the calling thread (the feeder) owns
// admission (numbering, try_put into the limiter); the oneTBB workers of a task_arena sized
// `threads` run the stage nodes; the serial sink node runs the user's sink. `mu` guards the
// mailbox, the reader/feeder flags and the drop counter; the sink takes it only to count a
// completion and wake the feeder.
#include "unstack/pipeline/runner.hpp"

#include <oneapi/tbb/flow_graph.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/task_arena.h>

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "unstack/pipeline/opencv_loops.hpp"

namespace unstack::pipeline {

namespace {

namespace flow = oneapi::tbb::flow;
using namespace std::chrono_literals;

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double latency_ms(const FrameContext& ctx, const RunOptions& o) {
  if (o.latency_from_host_time) return (unix_now() - ctx.frame().host_time()) * 1000.0;
  return std::chrono::duration<double, std::milli>(Clock::now() - ctx.born()).count();
}

// Calls malloc_trim at most once every `every_s` seconds (0 = never). Not thread-safe: one
// caller, the thread that admits frames.
class MemoryReleaser {
 public:
  explicit MemoryReleaser(double every_s) : every_s_(every_s), last_(Clock::now()) {}
  void tick() {
    if (every_s_ <= 0) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < every_s_) return;
    last_ = now;
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
  }

 private:
  double every_s_;
  Clock::time_point last_;
};

void run_stage(const StageSlot& stage, std::size_t index, FrameContext& ctx, Profiler& profiler) {
  const auto begin = Clock::now();
  stage.process(ctx);
  profiler.record_stage(index, ctx, begin, Clock::now());
}

std::vector<std::string> names_of(const Pipeline& p) {
  std::vector<std::string> names;
  for (const auto& s : p.stages()) names.push_back(s.name);
  return names;
}

// What the runners record of a frame at the sink, after it was output.
void record_frame(RunResult& r, Profiler& profiler, const FrameContext& ctx) {
  profiler.record_output(ctx.latency_ms());
  for (const auto& t : ctx.timings()) profiler.record_timing(t);
  ++r.frames;
  if (ctx.replanned()) {
    ++r.replans;
    profiler.record_replan(ctx.latency_ms() +
                           std::chrono::duration<double, std::milli>(ctx.born() - ctx.plan_born()).count());
  }
  for (const auto& [k, v] : ctx.counters()) r.counters[k] += v;
}

// Background work of the stages (BackgroundStage) finishes before the run returns.
void drain(const Pipeline& p) {
  for (const auto& s : p.stages()) {
    if (s.drain) s.drain();
  }
}

void finish_result(RunResult& r, const Profiler& profiler, Clock::time_point start) {
  r.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  r.stages = profiler.stage_summaries();
  for (auto& n : profiler.timing_names()) r.stage_names.push_back(std::move(n));
  r.latency = profiler.output_summary();
  r.replan_latency = profiler.replan_summary();
  r.trace = profiler.trace();
}

}  // namespace

RunResult run_sequential(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
                         const RunOptions& o) {
  use_caller_arena_for_opencv_loops();
  RunResult r;
  r.runner = RunnerKind::kSequential;
  r.threads = 1;
  r.max_in_flight = 1;
  r.stage_names = names_of(pipeline);
  const auto start = Clock::now();
  Profiler profiler(pipeline.stages().size(), o.trace, start);
  std::uint64_t admitted = 0;
  MemoryReleaser releaser(o.release_memory_every_s);
  try {
    while (!(o.should_stop && o.should_stop())) {
      if (o.max_frames && admitted >= *o.max_frames) break;
      auto frame = source.next();
      if (!frame) break;
      FrameContext ctx(std::move(*frame), admitted++, Clock::now());
      r.peak_in_flight = 1;
      try {
        for (std::size_t i = 0; i < pipeline.stages().size(); ++i) {
          run_stage(pipeline.stages()[i], i, ctx, profiler);
        }
        ctx.set_latency_ms(latency_ms(ctx, o));
        if (sink) sink(ctx);
      } catch (...) {
        ++r.failed;
        r.error = std::current_exception();
        break;
      }
      record_frame(r, profiler, ctx);
      releaser.tick();
    }
  } catch (...) {
    r.error = std::current_exception();  // from the source
  }
  try {
    drain(pipeline);
  } catch (...) {
    if (!r.error) r.error = std::current_exception();
  }
  finish_result(r, profiler, start);
  return r;
}

namespace {

struct InFlight {
  InFlight(Frame f, std::uint64_t admitted, Clock::time_point born)
      : ctx(std::move(f), admitted, born) {}
  FrameContext ctx;
  bool failed = false;
};
using Msg = std::shared_ptr<InFlight>;

struct Waiting {
  Frame frame;
  Clock::time_point born;
};

}  // namespace

RunResult run_graph(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
                    const RunOptions& o) {
  use_caller_arena_for_opencv_loops();  // before any thread of the run starts
  RunResult r;
  r.runner = RunnerKind::kGraph;
  r.threads = o.threads > 0 ? o.threads
                            : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  r.max_in_flight = o.max_in_flight > 0 ? o.max_in_flight : static_cast<std::size_t>(r.threads) + 1;
  r.stage_names = names_of(pipeline);
  const auto start = Clock::now();
  Profiler profiler(pipeline.stages().size(), o.trace, start);

  // KINECT.md: workers are capped at max_allowed_parallelism - 1, and a task_arena alone does not
  // lift the cap; N + 1 gives the arena its N workers. No slot is reserved for the feeder, which
  // only enters to try_put.
  oneapi::tbb::global_control parallelism(oneapi::tbb::global_control::max_allowed_parallelism,
                                          static_cast<std::size_t>(r.threads) + 1);
  oneapi::tbb::task_arena arena(r.threads, 0);

  std::mutex mu;
  std::condition_variable cv;
  std::optional<Waiting> mailbox;
  bool reader_done = false;
  bool stop = false;
  std::exception_ptr source_error;
  std::mutex error_mu;
  std::exception_ptr stage_error;
  std::atomic<bool> stage_failed{false};
  std::atomic<std::uint64_t> completions{0};

  std::unique_ptr<flow::graph> graph;
  std::vector<std::shared_ptr<void>> nodes;  // destroyed before `graph` (declared after it)
  flow::limiter_node<Msg>* limiter = nullptr;

  arena.execute([&] {
    graph = std::make_unique<flow::graph>();
    auto lim = std::make_shared<flow::limiter_node<Msg>>(*graph, r.max_in_flight);
    limiter = lim.get();
    nodes.push_back(lim);
    flow::sender<Msg>* prev = lim.get();
    auto add_sequencer = [&] {
      auto seq = std::make_shared<flow::sequencer_node<Msg>>(
          *graph, [](const Msg& m) { return static_cast<std::size_t>(m->ctx.admitted()); });
      flow::make_edge(*prev, *seq);
      prev = seq.get();
      nodes.push_back(seq);
    };
    for (std::size_t i = 0; i < pipeline.stages().size(); ++i) {
      const StageSlot& stage = pipeline.stages()[i];
      // A sequencer before every stateful stage, and before the sink: one serial node feeding
      // another does not keep the order (seen here: the sink got frames 11, 12, 10 with 4 threads).
      if (stage.stateful) add_sequencer();
      auto node = std::make_shared<flow::function_node<Msg, Msg>>(
          *graph, stage.stateful ? flow::serial : flow::unlimited, [&, i](Msg m) {
            if (m->failed) return m;
            try {
              run_stage(pipeline.stages()[i], i, m->ctx, profiler);
            } catch (...) {
              m->failed = true;
              std::lock_guard lock(error_mu);
              if (!stage_error) stage_error = std::current_exception();
              stage_failed.store(true);
            }
            return m;
          });
      flow::make_edge(*prev, *node);
      prev = node.get();
      nodes.push_back(node);
    }
    add_sequencer();
    auto out = std::make_shared<flow::function_node<Msg, flow::continue_msg>>(
        *graph, flow::serial, [&](Msg m) {
          if (m->failed) {
            ++r.failed;
          } else {
            try {
              m->ctx.set_latency_ms(latency_ms(m->ctx, o));
              if (sink) sink(m->ctx);
              record_frame(r, profiler, m->ctx);
            } catch (...) {
              ++r.failed;
              std::lock_guard lock(error_mu);
              if (!stage_error) stage_error = std::current_exception();
              stage_failed.store(true);
            }
          }
          {
            // Notified under the lock: once the feeder has seen the last completion through `mu`
            // (after wait_for_all) no worker touches `cv` any more, and TSan can see that too.
            std::lock_guard lock(mu);
            completions.fetch_add(1);
            cv.notify_all();
          }
          return flow::continue_msg{};
        });
    flow::make_edge(*prev, *out);
    flow::make_edge(*out, lim->decrementer());
    nodes.push_back(out);
  });

  std::thread reader([&] {
    try {
      for (;;) {
        {
          std::lock_guard lock(mu);
          if (stop) break;
        }
        auto frame = source.next();  // bounded by the source (a LiveSource has a watchdog)
        const auto born = Clock::now();
        std::unique_lock lock(mu);
        if (!frame || stop) break;
        if (mailbox && o.drop_when_busy) {
          ++r.dropped;  // the waiting frame is the oldest unstarted one: it goes
        } else {
          while (mailbox && !stop) cv.wait_for(lock, 100ms);
          if (stop) break;
        }
        mailbox = Waiting{std::move(*frame), born};
        cv.notify_all();
      }
    } catch (...) {
      std::lock_guard lock(mu);
      // A source that fails after the run was stopped (a live watchdog firing after SIGINT) does
      // not turn the interrupted run into an error.
      if (!stop) source_error = std::current_exception();
    }
    std::lock_guard lock(mu);
    reader_done = true;
    cv.notify_all();
  });

  std::uint64_t admitted = 0;
  MemoryReleaser releaser(o.release_memory_every_s);
  {
    std::unique_lock lock(mu);
    for (;;) {
      if ((o.should_stop && o.should_stop()) || stage_failed.load() ||
          (o.max_frames && admitted >= *o.max_frames)) {
        break;
      }
      if (!mailbox) {
        if (reader_done) break;
        cv.wait_for(lock, 50ms);
        continue;
      }
      // Live: take the frame out so that a newer one arriving meanwhile does not count it as
      // dropped if it gets in. Replay: leave it in, so the reader waits instead of dropping.
      Waiting w = o.drop_when_busy ? std::move(*mailbox) : *mailbox;
      if (o.drop_when_busy) mailbox.reset();
      const std::uint64_t seen = completions.load();
      lock.unlock();
      auto msg = std::make_shared<InFlight>(w.frame, admitted, w.born);
      const bool in = limiter->try_put(msg);  // spawns into the graph's arena
      if (in) releaser.tick();  // not under the lock: the reader may hand over a frame meanwhile
      lock.lock();
      if (in) {
        ++admitted;
        if (!o.drop_when_busy) mailbox.reset();
        r.peak_in_flight = std::max<std::size_t>(
            r.peak_in_flight, static_cast<std::size_t>(admitted - completions.load()));
        cv.notify_all();
        continue;
      }
      if (o.drop_when_busy) {
        if (mailbox) {
          ++r.dropped;  // a newer frame came while we tried: ours is the oldest unstarted
        } else {
          mailbox = std::move(w);
        }
      }
      if (completions.load() != seen) {
        // A frame completed but its decrement may not have reached the limiter yet.
        lock.unlock();
        std::this_thread::sleep_for(50us);
        lock.lock();
      } else {
        cv.wait_for(lock, 20ms, [&] { return completions.load() != seen; });
      }
    }
    stop = true;
    cv.notify_all();
  }
  // A reader blocked in a stalled live source returns now instead of at its watchdog.
  source.interrupt();
  arena.execute([&] {
    graph->wait_for_all();
    try {
      drain(pipeline);
    } catch (...) {
      std::lock_guard lock(error_mu);
      if (!stage_error) stage_error = std::current_exception();
    }
  });
  reader.join();
  nodes.clear();
  graph.reset();

  if (stage_error) {
    r.error = stage_error;
  } else if (source_error) {
    r.error = source_error;
  }
  finish_result(r, profiler, start);
  return r;
}

RunResult run(FrameSource& source, const Pipeline& pipeline, const Sink& sink,
              const RunOptions& options) {
  return options.runner == RunnerKind::kGraph ? run_graph(source, pipeline, sink, options)
                                              : run_sequential(source, pipeline, sink, options);
}

}  // namespace unstack::pipeline
