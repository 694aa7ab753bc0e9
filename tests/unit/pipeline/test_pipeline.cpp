// The pipeline runners: same outputs sequential vs graph, bounded frames in flight, drops counted
// in live mode, exact percentiles, errors returned. Every run is bounded by run_bounded().
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <future>
#include <numeric>
#include <random>
#include <thread>

#include "test_support.hpp"
#include "unstack/core/allocator.hpp"
#include "unstack/pipeline/depth_stage.hpp"
#include "unstack/pipeline/output.hpp"
#include "unstack/pipeline/runner.hpp"

namespace unstack::pipeline {
namespace {

using namespace std::chrono_literals;

/// Frames with seeded random 11-bit disparity (some invalid), optionally paced.
class FakeSource final : public FrameSource {
 public:
  /// `w` x `h`: tiny frames make a source far faster than any stage (tests of drops, bounds).
  FakeSource(std::size_t n, std::chrono::microseconds period = 0us, int w = 640, int h = 480)
      : n_(n), period_(period), w_(w), h_(h) {
    info_.kind = "test";
    info_.calibration = Calibration::nyu_default();
  }
  [[nodiscard]] const SourceInfo& info() const override { return info_; }
  std::optional<Frame> next() override {
    if (i_ >= n_) return std::nullopt;
    if (period_.count() > 0) std::this_thread::sleep_for(period_);
    std::mt19937 rng(static_cast<unsigned>(1000 + i_));
    std::uniform_int_distribution<int> raw(500, 1100);
    std::vector<std::uint16_t> px(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_));
    const int invalid_every = 2 + static_cast<int>(i_ % 7);
    for (std::size_t k = 0; k < px.size(); ++k) {
      px[k] =
          static_cast<int>(k) % invalid_every == 0 ? 2047 : static_cast<std::uint16_t>(raw(rng));
    }
    FrameData d;
    d.sequence = i_;
    d.host_time = 1000.0 + static_cast<double>(i_) / 30.0;
    d.raw_disparity = DisparityImage(w_, h_, std::move(px));
    d.origin.index = static_cast<std::int64_t>(i_);
    ++i_;
    return Frame(std::move(d));
  }

 private:
  SourceInfo info_;
  std::size_t n_, i_ = 0;
  std::chrono::microseconds period_;
  int w_, h_;
};

/// Stateless; sleeps a frame-dependent time so that parallel calls finish out of order.
struct JitterStage {
  static constexpr bool kStateful = false;
  std::string_view name() const { return "jitter"; }
  void process(FrameContext& ctx) const {
    std::this_thread::sleep_for(std::chrono::microseconds((ctx.frame().sequence() * 7919) % 5000));
    ctx.event()["jitter"] = ctx.frame().sequence() % 5;
  }
};

/// Stateful: an order-dependent running hash of the depth stage's output; fails the frame if it
/// sees admission numbers out of order. Re-plans every 8th frame.
struct ChainStage {
  static constexpr bool kStateful = true;
  std::string_view name() const { return "chain"; }
  void process(FrameContext& ctx) {
    if (ctx.admitted() != expected) throw std::logic_error("out of order");
    ++expected;
    const double v = ctx.at<RegisteredDepth>().valid_share;
    hash = hash * 1099511628211ull ^ static_cast<std::uint64_t>(v * 1e12);
    ctx.event()["chain"] = hash;
    if (ctx.admitted() % 8 == 0) ctx.mark_replan();
  }
  std::uint64_t expected = 0;
  std::uint64_t hash = 1469598103934665603ull;
};

/// Stateless and slow: fixed cost per frame.
struct SlowStage {
  static constexpr bool kStateful = false;
  std::chrono::milliseconds cost;
  std::string_view name() const { return "slow"; }
  void process(FrameContext&) const { std::this_thread::sleep_for(cost); }
};

struct SerialSlowStage {
  static constexpr bool kStateful = true;
  std::chrono::milliseconds cost;
  std::string_view name() const { return "serial-slow"; }
  void process(FrameContext&) { std::this_thread::sleep_for(cost); }
};

/// Stateless: tracks how many frames are between it and the sink.
struct Enter {
  static constexpr bool kStateful = false;
  std::atomic<int>* inside;
  std::atomic<int>* peak;
  std::string_view name() const { return "enter"; }
  void process(FrameContext&) const {
    const int now = inside->fetch_add(1) + 1;
    int p = peak->load();
    while (now > p && !peak->compare_exchange_weak(p, now)) {
    }
    std::this_thread::sleep_for(3ms);
  }
};

struct Fails {
  static constexpr bool kStateful = true;
  std::string_view name() const { return "fails"; }
  void process(FrameContext& ctx) {
    if (ctx.admitted() == 5) throw std::runtime_error("frame five");
  }
};

/// Runs `f` on another thread and fails (then aborts, so the test binary cannot hang) when it
/// does not return within `limit` (times time_scale()).
template <class F>
RunResult run_bounded(F f, std::chrono::seconds limit = 60s) {
  auto fut = std::async(std::launch::async, std::move(f));
  const double limit_s = testing::scaled(static_cast<double>(limit.count()));
  if (fut.wait_for(std::chrono::duration<double>(limit_s)) != std::future_status::ready) {
    ADD_FAILURE() << "runner did not return within " << limit_s << " s";
    std::abort();
  }
  return fut.get();
}

Pipeline make_pipeline(const Calibration& c) {
  Pipeline p;
  p.add(DepthStage(c)).add(JitterStage{}).add(ChainStage{});
  return p;
}

std::vector<nlohmann::json> events_of(std::size_t frames, RunOptions o) {
  FakeSource src(frames);
  std::vector<nlohmann::json> events;
  const auto p = make_pipeline(src.info().calibration);
  const auto r = run_bounded([&] {
    return run(
        src, p,
        [&](const FrameContext& ctx) {
          auto j = frame_event(ctx);
          j.erase("latency_ms");  // the only field that may differ between runs
          events.push_back(j);
        },
        o);
  });
  if (r.error) std::rethrow_exception(r.error);
  EXPECT_EQ(r.dropped, 0u);
  EXPECT_EQ(r.frames, frames);
  EXPECT_EQ(r.replans, (frames + 7) / 8);
  return events;
}

// As fast as possible, the graph drops nothing and outputs exactly what the sequential runner does,
// in the same order, although the jitter stage finishes frames out of order.
TEST(Pipeline, GraphGivesTheSequentialOutputs) {
  RunOptions seq;
  seq.runner = RunnerKind::kSequential;
  const auto expected = events_of(40, seq);
  ASSERT_EQ(expected.size(), 40u);
  for (int threads : {1, 2, 4}) {
    RunOptions g;
    g.runner = RunnerKind::kGraph;
    g.threads = threads;
    g.max_in_flight = 4;
    EXPECT_EQ(events_of(40, g), expected) << threads << " threads";
  }
}

// Handing free pages back to the system after every frame changes nothing in the outputs.
TEST(Pipeline, ReleasingMemoryEveryFrameKeepsTheOutputs) {
  RunOptions seq;
  seq.runner = RunnerKind::kSequential;
  seq.release_memory_every_s = 0;
  const auto expected = events_of(24, seq);
  for (RunnerKind kind : {RunnerKind::kSequential, RunnerKind::kGraph}) {
    RunOptions o;
    o.runner = kind;
    o.threads = 2;
    o.release_memory_every_s = 1e-9;
    EXPECT_EQ(events_of(24, o), expected) << (kind == RunnerKind::kGraph ? "graph" : "sequential");
  }
}

long resident_kib() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

/// On its first frame: allocates 64 MiB in 16 KiB blocks (below glibc's mmap threshold, so on
/// the heap), keeps every 16th and frees the rest: 60 MiB of free heap between live blocks, which
/// stays resident until someone trims it.
struct Fragmenter {
  static constexpr bool kStateful = true;
  std::vector<std::unique_ptr<char[]>> kept;
  long* resident_after_free;
  std::string_view name() const { return "fragmenter"; }
  void process(FrameContext& ctx) {
    if (ctx.admitted() != 0) return;
    std::vector<std::unique_ptr<char[]>> all;
    for (int i = 0; i < 4096; ++i) {
      all.emplace_back(new char[16 * 1024]);
      std::fill_n(all.back().get(), 16 * 1024, static_cast<char>(i));  // touched: resident
    }
    for (std::size_t i = 0; i < all.size(); ++i) {
      if (i % 16 == 0) kept.push_back(std::move(all[i]));
    }
    all.clear();
    *resident_after_free = resident_kib();
  }
};

// The runner's periodic release returns the holes to the system (RSS drops by most of the 60 MiB);
// with it off they stay resident.
// glibc's allocator only: a sanitizer brings its own (with a quarantine of freed blocks).
TEST(Pipeline, ReleasingMemoryReturnsFreedHeapToTheSystem) {
  if (!unstack::glibc_allocator()) GTEST_SKIP() << "a sanitizer's allocator, not glibc's";
  for (double every : {0.0, 1e-9}) {
    FakeSource src(4, 0us, 8, 8);
    long after_free = 0;
    Pipeline p;
    p.add(Fragmenter{{}, &after_free});
    RunOptions o;
    o.runner = RunnerKind::kSequential;  // one thread: the blocks are on this thread's heap
    o.release_memory_every_s = every;
    const auto r = run_bounded([&] { return run(src, p, nullptr, o); });
    ASSERT_FALSE(r.error);
    const long after_run = resident_kib();
    std::printf("release every %g s: RSS %ld KiB after the frees, %ld KiB after the run\n", every,
                after_free, after_run);
    if (every > 0) {
      EXPECT_LT(after_run, after_free - 40 * 1024) << "released: " << after_free << " -> " << after_run << " KiB";
    } else {
      EXPECT_GT(after_run, after_free - 8 * 1024) << "kept: " << after_free << " -> " << after_run << " KiB";
    }
  }
}

#if defined(__SANITIZE_THREAD__)
/// Stateless, but not: two frames on two workers update one counter without a lock.
struct RacyStage {
  static constexpr bool kStateful = false;
  int* counter;
  std::string_view name() const { return "racy"; }
  void process(FrameContext&) const {
    const int v = *counter;
    std::this_thread::sleep_for(2ms);
    *counter = v + 1;
  }
};

// The canary of the tsan step: a race in stage code, run by the graph's workers, is reported
// (exit code 66) and not hidden by tests/unit/pipeline/tsan.supp or by oneTBB's hand-overs.
TEST(PipelineTsan, ARaceInAStageIsReported) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        int counter = 0;
        FakeSource src(16, 0us, 8, 8);
        Pipeline p;
        p.add(RacyStage{&counter});
        RunOptions o;
        o.threads = 2;
        o.max_in_flight = 4;
        (void)run_graph(src, p, nullptr, o);
        std::exit(0);
      },
      ::testing::ExitedWithCode(66), "ThreadSanitizer: data race");
}
#endif

// The limiter bounds frames between admission and output, and the bound is reached.
TEST(Pipeline, FramesInFlightAreBounded) {
  FakeSource src(24, 0us, 8, 8);
  std::atomic<int> inside{0};
  std::atomic<int> peak{0};
  Pipeline p;
  p.add(Enter{&inside, &peak}).add(SerialSlowStage{5ms});
  RunOptions o;
  o.threads = 4;
  o.max_in_flight = 3;
  const auto r = run_bounded([&] {
    return run_graph(
        src, p, [&](const FrameContext&) { inside.fetch_sub(1); }, o);
  });
  ASSERT_FALSE(r.error);
  EXPECT_EQ(r.frames, 24u);
  EXPECT_EQ(r.max_in_flight, 3u);
  EXPECT_LE(peak.load(), 3);
  EXPECT_LE(r.peak_in_flight, 3u);
  EXPECT_EQ(r.peak_in_flight, 3u);  // a slow serial stage fills the bound
}

// Live mode: a source faster than the graph loses the oldest unstarted frames, every one counted;
// outputs stay in order with gapless admission numbers. The same input without drop mode loses
// nothing.
TEST(Pipeline, LiveModeDropsOldestAndCountsDrops) {
  constexpr std::size_t kFrames = 30;
  for (bool drop : {true, false}) {
    FakeSource src(kFrames, 2ms, 8, 8);
    Pipeline p;
    p.add(SerialSlowStage{12ms});
    RunOptions o;
    o.threads = 2;
    o.max_in_flight = 2;
    o.drop_when_busy = drop;
    std::vector<std::uint64_t> seqs, admitted;
    const auto r = run_bounded([&] {
      return run_graph(
          src, p,
          [&](const FrameContext& c) {
            seqs.push_back(c.frame().sequence());
            admitted.push_back(c.admitted());
          },
          o);
    });
    ASSERT_FALSE(r.error);
    EXPECT_EQ(r.frames + r.dropped, kFrames) << drop;
    EXPECT_EQ(r.frames, seqs.size());
    EXPECT_TRUE(std::is_sorted(seqs.begin(), seqs.end()));
    EXPECT_EQ(std::adjacent_find(seqs.begin(), seqs.end()), seqs.end());
    for (std::size_t i = 0; i < admitted.size(); ++i) EXPECT_EQ(admitted[i], i);
    if (drop) {
      EXPECT_GT(r.dropped, 5u);             // 12 ms per frame against a frame every 2 ms
      EXPECT_EQ(seqs.back(), kFrames - 1);  // the newest frame is never the one dropped
    } else {
      EXPECT_EQ(r.dropped, 0u);
    }
  }
}

// A stage that throws stops the run; the error comes back instead of a hang or a crash.
TEST(Pipeline, StageErrorIsReturned) {
  for (auto kind : {RunnerKind::kSequential, RunnerKind::kGraph}) {
    FakeSource src(50);
    Pipeline p;
    p.add(Fails{});
    RunOptions o;
    o.runner = kind;
    o.threads = 2;
    const auto r = run_bounded([&] { return run(src, p, nullptr, o); });
    ASSERT_TRUE(r.error);
    EXPECT_GE(r.failed, 1u);
    EXPECT_LT(r.frames, 50u);
    try {
      std::rethrow_exception(r.error);
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "frame five");
    }
  }
}

// --frames: exactly N admitted and output, by both runners.
TEST(Pipeline, MaxFramesStopsAfterN) {
  for (auto kind : {RunnerKind::kSequential, RunnerKind::kGraph}) {
    FakeSource src(50);
    Pipeline p;
    p.add(DepthStage(src.info().calibration));
    RunOptions o;
    o.runner = kind;
    o.max_frames = 7;
    o.trace = true;
    const auto r = run_bounded([&] { return run(src, p, nullptr, o); });
    EXPECT_EQ(r.frames, 7u);
    ASSERT_EQ(r.stages.size(), 1u);
    EXPECT_EQ(r.stages[0].count, 7u);
    EXPECT_EQ(r.trace.size(), 7u);
    EXPECT_EQ(stats_json(r)["stages"]["depth"]["count"], 7);
  }
}

TEST(Profile, NearestRankPercentilesAreExact) {
  std::vector<double> v(100);
  std::iota(v.begin(), v.end(), 1.0);
  std::shuffle(v.begin(), v.end(), std::mt19937(7));
  const auto s = summarize(v);
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.p50, 50.0);
  EXPECT_EQ(s.p95, 95.0);
  EXPECT_EQ(s.p99, 99.0);
  EXPECT_EQ(s.max, 100.0);
  EXPECT_EQ(percentile({4, 1, 3, 2}, 50), 2.0);
  EXPECT_EQ(percentile({4, 1, 3, 2}, 51), 3.0);
  EXPECT_EQ(percentile({9}, 99), 9.0);
  EXPECT_EQ(percentile({}, 50), 0.0);
  const auto one = summarize({2.5});
  EXPECT_EQ(one.p50, 2.5);
  EXPECT_EQ(one.p99, 2.5);
  EXPECT_EQ(summarize({}).count, 0u);
}

TEST(Pipeline, RejectsTwoStagesWithOneName) {
  Pipeline p;
  p.add(SlowStage{1ms});
  try {
    p.add(SlowStage{2ms});
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "Pipeline: two stages named slow");
  }
}

TEST(FrameContext, OutputsAreWrittenOnceAndNamedWhenMissing) {
  FakeSource src(1);
  FrameContext ctx(*src.next(), 0, Clock::now());
  EXPECT_EQ(ctx.get<int>(), nullptr);
  EXPECT_THROW((void)ctx.at<int>(), std::logic_error);
  ctx.put(3);
  EXPECT_EQ(ctx.at<int>(), 3);
  EXPECT_THROW(ctx.put(4), std::logic_error);
}

}  // namespace
}  // namespace unstack::pipeline
