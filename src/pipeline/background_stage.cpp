#include "unstack/pipeline/background_stage.hpp"

#include <oneapi/tbb/task_arena.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "unstack/pipeline/opencv_loops.hpp"

namespace unstack::pipeline {

namespace {
constexpr int kBackgroundNice = 5;
}  // namespace

// A job: the triggering frame's context copy, and what the inner stages added to it.
struct BackgroundStage::Job {
  std::shared_ptr<FrameContext> ctx;
  nlohmann::json added = nlohmann::json::object();            // event fields of the inner stages
  std::vector<std::pair<std::string, std::uint64_t>> counted;  // their counters
};

struct BackgroundStage::Shared {
  std::string name;
  Pipeline inner;
  std::mutex m;
  std::condition_variable cv;
  std::shared_ptr<Job> pending;     // waiting to run (at most one)
  std::shared_ptr<const Job> done;  // finished, not yet published
  bool running = false;             // the worker is running a job
  bool stop = false;
  std::exception_ptr error;         // thrown by a job, rethrown on the next frame
  std::thread worker;               // started with the first job

  // Runs the inner stages on the job's context, timing each call.
  void run(Job& job) const {
    FrameContext& c = *job.ctx;
    const nlohmann::json before = c.event();
    const auto counted_before = c.counters();
    for (const auto& s : inner.stages()) {
      const auto begin = Clock::now();
      s.process(c);
      c.add_timing({name + "/" + s.name, c.frame().sequence(), c.admitted(), begin, Clock::now()});
    }
    for (const auto& [k, v] : c.event().items()) {
      if (!before.contains(k)) job.added[k] = v;
    }
    for (const auto& [k, v] : c.counters()) {
      std::uint64_t was = 0;
      for (const auto& [k0, v0] : counted_before) {
        if (k0 == k) was = v0;
      }
      if (v > was) job.counted.emplace_back(k, v - was);
    }
  }

  // The worker thread: runs jobs until stopped.
  void work() {
    // Below the frame path's threads: on a 2-core machine the scheduler then hands the cores to
    // a frame that needs them and the re-segmentation takes what is left (the frame path's
    // latency does not depend on it). Best effort: without permission the nice value stays.
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), kBackgroundNice);
    // The job runs inside a one-thread arena: OpenCV's parallel loops stay on this thread
    // (opencv_loops.hpp: they run in their caller's arena) instead of flooding the graph's
    // workers with tasks that the frame path's would queue behind (seen: frames held up for the
    // whole re-segmentation).
    oneapi::tbb::task_arena serial(1, 1);
    std::unique_lock lock(m);
    for (;;) {
      cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return stop || pending; });
      if (stop) return;
      if (!pending) continue;
      std::shared_ptr<Job> job = std::move(pending);
      pending.reset();
      running = true;
      lock.unlock();
      std::exception_ptr failed;
      try {
        serial.execute([&] { run(*job); });
      } catch (...) {
        failed = std::current_exception();
      }
      lock.lock();
      running = false;
      if (failed) {
        if (!error) error = failed;
      } else {
        done = std::move(job);
      }
      cv.notify_all();
    }
  }
};

BackgroundStage::BackgroundStage(std::string name, Pipeline inner, Trigger trigger,
                                 Publish publish, bool async)
    : name_(std::move(name)),
      async_(async),
      trigger_(std::move(trigger)),
      publish_(std::move(publish)),
      shared_(std::make_shared<Shared>()) {
  shared_->name = name_;
  shared_->inner = std::move(inner);
}

BackgroundStage::BackgroundStage(BackgroundStage&&) noexcept = default;

BackgroundStage::~BackgroundStage() {
  if (!shared_) return;
  {
    std::lock_guard lock(shared_->m);
    shared_->stop = true;
    shared_->cv.notify_all();
  }
  if (shared_->worker.joinable()) shared_->worker.join();  // after the job in flight, if any
}

void BackgroundStage::drain() {
  std::unique_lock lock(shared_->m);
  shared_->pending.reset();  // its result could not be published any more: not worth running
  while (shared_->running) {
    shared_->cv.wait_for(lock, std::chrono::milliseconds(100));
  }
}

void BackgroundStage::process(FrameContext& ctx) {
  Shared& s = *shared_;
  {
    std::lock_guard lock(s.m);
    if (s.error) std::rethrow_exception(std::exchange(s.error, nullptr));
  }
  bool fresh = false;
  if (trigger_(ctx)) {
    auto job = std::make_shared<Job>();
    job->ctx = std::make_shared<FrameContext>(ctx);
    if (!async_) {
      s.run(*job);
      in_force_ = std::move(job);
      fresh = true;
    } else {
      std::lock_guard lock(s.m);
      if (s.pending) ctx.count("scene_jobs_superseded");
      s.pending = std::move(job);
      if (!s.worker.joinable()) {
        use_caller_arena_for_opencv_loops();  // the job's arena then holds OpenCV's loops too
        s.worker = std::thread([&s] { s.work(); });
      }
      s.cv.notify_all();
      ctx.count("scene_jobs");
    }
  }
  if (async_) {
    std::lock_guard lock(s.m);
    if (s.done) {
      in_force_ = std::move(s.done);
      s.done.reset();
      fresh = true;
    }
    ctx.event()[name_ + "_job"] = s.pending ? "queued" : (s.running ? "running" : "idle");
  }
  const Job* job = in_force_.get();
  publish_(job ? job->ctx.get() : nullptr, fresh, ctx);
  if (!fresh) return;
  const FrameContext& done = *job->ctx;
  for (const auto& [k, v] : job->added.items()) ctx.event()[k] = v;
  for (const auto& [k, v] : job->counted) ctx.count(k, v);
  for (const auto& t : done.timings()) ctx.add_timing(t);
  if (async_) {
    ctx.set_plan_born(done.born());
    ctx.event()[name_ + "_from"] = done.frame().sequence();
    ctx.event()[name_ + "_ms"] =
        std::chrono::duration<double, std::milli>(Clock::now() - done.born()).count();
  }
}

}  // namespace unstack::pipeline
