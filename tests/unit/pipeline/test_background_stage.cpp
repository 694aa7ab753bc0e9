// BackgroundStage: a job never holds up the frames behind it, is published on a later frame with
// its fields, counters and timings, a waiting job is superseded by a newer one, a job's error
// fails a later frame, sync mode publishes on the trigger frame, OpenCV's parallel loops in a
// job stay on the job's thread. Every wait is bounded.
#include <gtest/gtest.h>
#include <oneapi/tbb/task_arena.h>

#include <opencv2/core/utility.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "test_support.hpp"
#include "unstack/pipeline/background_stage.hpp"
#include "unstack/pipeline/opencv_loops.hpp"
#include "unstack/pipeline/runner.hpp"

namespace unstack::pipeline {
namespace {

using namespace std::chrono_literals;

// Tiny frames, sequence 0..n-1.
class Frames final : public FrameSource {
 public:
  explicit Frames(std::size_t n) : n_(n) { info_.calibration = Calibration::nyu_default(); }
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override {
    if (i_ >= n_) return std::nullopt;
    FrameData d;
    d.sequence = i_;
    d.origin.index = static_cast<std::int64_t>(i_);
    d.raw_disparity = DisparityImage(4, 4, std::vector<std::uint16_t>(16, 700));
    ++i_;
    return Frame(std::move(d));
  }

 private:
  SourceInfo info_;
  std::size_t n_, i_ = 0;
};

// A gate the test opens; waits are bounded (a stuck test fails instead of hanging): 10 s times
// time_scale().
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  bool wait() {
    std::unique_lock lock(m);
    return cv.wait_for(lock, std::chrono::duration<double>(testing::scaled(10.0)), [&] { return open; });
  }
  void release() {
    std::lock_guard lock(m);
    open = true;
    cv.notify_all();
  }
};

struct Out {
  std::uint64_t frame;
};

// The job's one stage: waits for the gate on its first job (when given one), then says which
// frame it worked on.
struct Work {
  static constexpr bool kStateful = true;
  Gate* gate = nullptr;
  std::vector<std::uint64_t>* ran = nullptr;  // written by the job only, read after drain
  std::atomic<int>* finished = nullptr;       // jobs done, for the sink to wait on
  std::atomic<bool>* started = nullptr;       // a job began
  bool fail = false;
  std::string_view name() const { return "work"; }
  void process(FrameContext& ctx) {
    if (started != nullptr) *started = true;
    if (gate != nullptr && ran->empty() && !gate->wait()) throw std::runtime_error("gate timeout");
    if (fail) throw std::runtime_error("job failed");
    ran->push_back(ctx.frame().sequence());
    ctx.event()["worked"] = ctx.frame().sequence();
    ctx.count("work_done");
    ctx.put(Out{ctx.frame().sequence()});
    if (finished != nullptr) ++*finished;
  }
};

// Publishes Out (or nothing) as "in_force" and "fresh" event fields.
void publish(const FrameContext* done, bool fresh, FrameContext& ctx) {
  if (done != nullptr) ctx.event()["in_force"] = done->at<Out>().frame;
  ctx.event()["fresh"] = fresh;
}

struct Seen {
  std::uint64_t frame;
  nlohmann::json event;
  std::vector<std::pair<std::string, std::uint64_t>> counters;
  std::size_t timings;
  bool replanned;
};

RunOptions graph_options() {
  RunOptions o;
  o.runner = RunnerKind::kGraph;
  o.threads = 2;
  return o;
}

TEST(BackgroundStage, FramesGoOnWhileTheJobRunsAndALaterFramePublishesIt) {
  Gate gate;
  std::vector<std::uint64_t> ran;
  std::atomic<int> finished{0};
  Pipeline inner;
  inner.add(Work{&gate, &ran, &finished});
  Pipeline p;
  p.add(BackgroundStage(
      "bg", std::move(inner), [](const FrameContext& c) { return c.frame().sequence() == 0; },
      publish, true));
  std::vector<Seen> seen;
  Frames src(40);
  const auto r = run(src, p,
                     [&](const FrameContext& c) {
                       seen.push_back({c.frame().sequence(), c.event(), c.counters(),
                                       c.timings().size(), c.replanned()});
                       // Frames 0..9 are output while the job waits for the gate: the frame
                       // path does not wait for the job. Then the job may finish.
                       if (c.frame().sequence() == 9) gate.release();
                       // Give the job time to finish before the source runs out (bounded).
                       for (int i = 0; i < 400 && c.frame().sequence() >= 9 && finished == 0; ++i) {
                         std::this_thread::sleep_for(5ms);
                       }
                     },
                     graph_options());
  ASSERT_FALSE(r.error);
  ASSERT_EQ(seen.size(), 40u);
  for (std::size_t i = 0; i < 10; ++i) {
    EXPECT_FALSE(seen[i].event.contains("in_force")) << "frame " << i;
    const std::string job = seen[i].event["bg_job"];
    EXPECT_TRUE(job == "queued" || job == "running") << "frame " << i << ": " << job;
  }
  // Exactly one frame publishes it fresh, with the job's fields, counters and timings; every
  // frame after it carries it.
  std::size_t first = 0;
  while (first < seen.size() && !seen[first].event.contains("in_force")) ++first;
  ASSERT_LT(first, seen.size()) << "never published";
  EXPECT_GE(first, 10u);
  EXPECT_TRUE(seen[first].event["fresh"].get<bool>());
  EXPECT_EQ(seen[first].event["in_force"], 0);
  EXPECT_EQ(seen[first].event["worked"], 0);
  EXPECT_EQ(seen[first].event["bg_from"], 0);
  EXPECT_GE(seen[first].event["bg_ms"].get<double>(), 0.0);
  EXPECT_EQ(seen[first].timings, 1u);
  bool counted = false;
  for (const auto& [k, v] : seen[first].counters) counted |= k == "work_done" && v == 1;
  EXPECT_TRUE(counted);
  for (std::size_t i = first + 1; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].event["in_force"], 0) << "frame " << i;
    EXPECT_FALSE(seen[i].event["fresh"].get<bool>()) << "frame " << i;
    EXPECT_FALSE(seen[i].event.contains("worked")) << "frame " << i;
    EXPECT_EQ(seen[i].timings, 0u);
  }
  EXPECT_EQ(ran, (std::vector<std::uint64_t>{0}));
  // The job's call is a row of its own after the pipeline's stage.
  ASSERT_EQ(r.stage_names, (std::vector<std::string>{"bg", "bg/work"}));
  EXPECT_EQ(r.stages[1].count, 1u);
}

TEST(BackgroundStage, AWaitingJobIsSupersededByTheNewestOne) {
  Gate gate;
  std::vector<std::uint64_t> ran;
  std::atomic<int> finished{0};
  std::atomic<bool> started{false};
  Pipeline inner;
  inner.add(Work{&gate, &ran, &finished, &started});
  Pipeline p;
  // Frames 0, 1, 2 trigger while job 0 waits at the gate: job 1 waits and is superseded by 2.
  p.add(BackgroundStage(
      "bg", std::move(inner), [](const FrameContext& c) { return c.frame().sequence() <= 2; },
      publish, true));
  std::vector<nlohmann::json> events;
  Frames src(30);
  RunOptions o;
  o.runner = RunnerKind::kSequential;  // frames 0..2 certainly trigger before the gate opens
  const auto r = run(src, p,
                     [&](const FrameContext& c) {
                       events.push_back(c.event());
                       // Job 0 has begun (and waits at the gate) before frames 1 and 2 come.
                       for (int i = 0; i < 400 && c.frame().sequence() == 0 && !started; ++i) {
                         std::this_thread::sleep_for(5ms);
                       }
                       if (c.frame().sequence() == 3) gate.release();
                       for (int i = 0; i < 400 && c.frame().sequence() >= 3 && finished < 2; ++i) {
                         std::this_thread::sleep_for(5ms);
                       }
                     },
                     o);
  ASSERT_FALSE(r.error);
  EXPECT_EQ(r.counters.at("scene_jobs"), 3u);
  EXPECT_EQ(r.counters.at("scene_jobs_superseded"), 1u);
  EXPECT_EQ(ran, (std::vector<std::uint64_t>{0, 2}));  // job 1 never ran
  EXPECT_EQ(events[1]["bg_job"], "queued");
  EXPECT_EQ(events.back()["in_force"], 2);
}

TEST(BackgroundStage, AJobErrorFailsALaterFrame) {
  std::vector<std::uint64_t> ran;
  Pipeline inner;
  Work w;
  w.ran = &ran;
  w.fail = true;
  inner.add(w);
  Pipeline p;
  p.add(BackgroundStage(
      "bg", std::move(inner), [](const FrameContext& c) { return c.frame().sequence() == 0; },
      publish, true));
  Frames src(2000);
  std::uint64_t outputs = 0;
  const auto r = run(src, p,
                     [&](const FrameContext&) {
                       ++outputs;
                       std::this_thread::sleep_for(1ms);
                     },
                     graph_options());
  ASSERT_TRUE(r.error);
  EXPECT_THROW(std::rethrow_exception(r.error), std::runtime_error);
  EXPECT_LT(outputs, 2000u);  // the run ended on the error, long before the source did
  EXPECT_GE(r.failed, 1u);
}

TEST(BackgroundStage, SyncModePublishesOnTheTriggerFrame) {
  std::vector<std::uint64_t> ran;
  Pipeline inner;
  inner.add(Work{nullptr, &ran, nullptr});
  Pipeline p;
  p.add(BackgroundStage(
      "bg", std::move(inner), [](const FrameContext& c) { return c.frame().sequence() % 5 == 0; },
      publish, false));
  std::vector<nlohmann::json> events;
  Frames src(12);
  const auto r = run(src, p, [&](const FrameContext& c) { events.push_back(c.event()); },
                     graph_options());
  ASSERT_FALSE(r.error);
  ASSERT_EQ(events.size(), 12u);
  for (std::size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i]["in_force"], i - i % 5) << i;
    EXPECT_EQ(events[i]["fresh"].get<bool>(), i % 5 == 0) << i;
    EXPECT_FALSE(events[i].contains("bg_job"));
  }
  EXPECT_EQ(ran, (std::vector<std::uint64_t>{0, 5, 10}));
}

// A job stage that runs an OpenCV parallel loop and records, for every stripe, the thread and
// the size of the arena it ran in.
struct OpenCvLoop {
  static constexpr bool kStateful = true;
  std::mutex* m = nullptr;
  std::vector<std::thread::id>* stage_threads = nullptr;
  std::vector<std::thread::id>* stripe_threads = nullptr;
  std::vector<int>* stripe_concurrency = nullptr;
  std::atomic<int>* finished = nullptr;
  std::string_view name() const { return "opencv_loop"; }
  void process(FrameContext& ctx) {
    {
      std::lock_guard lock(*m);
      stage_threads->push_back(std::this_thread::get_id());
    }
    cv::parallel_for_(cv::Range(0, 64), [&](const cv::Range& r) {
      volatile double sink = 0;  // a little work per stripe, so that idle workers could steal
      for (int i = r.start * 20000; i < r.end * 20000; ++i) sink = sink + i;
      std::lock_guard lock(*m);
      stripe_threads->push_back(std::this_thread::get_id());
      stripe_concurrency->push_back(oneapi::tbb::this_task_arena::max_concurrency());
    });
    ctx.put(Out{ctx.frame().sequence()});
    ++*finished;
  }
};

// With OpenCV's own backend the loop ran in OpenCV's arena (as large as the machine) on the
// graph's workers; now it runs in the job's one-thread arena, so on the job's thread alone.
TEST(BackgroundStage, OpenCvLoopsInAJobRunOnTheJobThread) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "needs 2 cores to tell arenas apart";
  std::mutex m;
  std::vector<std::thread::id> stage_threads, stripe_threads;
  std::vector<int> stripe_concurrency;
  std::atomic<int> finished{0};
  Pipeline inner;
  inner.add(OpenCvLoop{&m, &stage_threads, &stripe_threads, &stripe_concurrency, &finished});
  Pipeline p;
  p.add(BackgroundStage(
      "bg", std::move(inner), [](const FrameContext& c) { return c.frame().sequence() % 4 == 0; },
      publish, true));
  Frames src(12);
  const auto r = run(
      src, p,
      [&](const FrameContext&) {
        // Hold frames back until the job of their trigger finished: jobs are not superseded.
        const auto until = std::chrono::steady_clock::now() +
                           std::chrono::duration<double>(testing::scaled(10.0));
        while (finished.load() < 1 && std::chrono::steady_clock::now() < until) {
          std::this_thread::sleep_for(1ms);
        }
      },
      graph_options());
  ASSERT_FALSE(r.error);
  std::lock_guard lock(m);
  ASSERT_FALSE(stage_threads.empty());
  ASSERT_EQ(stripe_threads.size(), 64 * stage_threads.size());
  for (std::size_t i = 0; i < stripe_threads.size(); ++i) {
    EXPECT_EQ(stripe_threads[i], stage_threads[i / 64]) << "stripe " << i % 64;
    EXPECT_EQ(stripe_concurrency[i], 1) << "stripe " << i % 64;
  }
}

// Outside any pipeline: the loop takes the size of the arena it is called in.
TEST(OpenCvLoops, RunInTheCallersArena) {
  use_caller_arena_for_opencv_loops();
  use_caller_arena_for_opencv_loops();  // idempotent
  for (const int size : {1, 3}) {
    oneapi::tbb::task_arena arena(size, size == 1 ? 1 : 0);
    std::mutex m;
    std::vector<int> concurrency;
    int threads_seen_by_opencv = 0;
    arena.execute([&] {
      threads_seen_by_opencv = cv::getNumThreads();
      cv::parallel_for_(cv::Range(0, 16), [&](const cv::Range&) {
        std::lock_guard lock(m);
        concurrency.push_back(oneapi::tbb::this_task_arena::max_concurrency());
      });
    });
    EXPECT_EQ(threads_seen_by_opencv, size);
    ASSERT_EQ(concurrency.size(), 16u);
    for (const int c : concurrency) EXPECT_EQ(c, size);
  }
}

}  // namespace
}  // namespace unstack::pipeline
