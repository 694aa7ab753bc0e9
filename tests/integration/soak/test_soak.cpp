// Soak: `unstack replay DUMP --loop`, DUMP = `unstack convert synth:11:sequence:20` (a scene over
// time: objects removed, so the scene changes within every loop, docs/SYNTH.md; converted once so
// the loop measures the pipeline, not the renderer) with a target (the sequence's most loaded
// object that no event touches), so every loop re-plans, for UNSTACK_SOAK_SECONDS (default 60),
// sampled every 0.5 s, then SIGINT. Asserts, start (the first fifth, after a warm-up loop)
// against end (the last fifth):
// - resident memory flat: RSS at the end at most 10 % + 16 MiB above RSS at the start;
// - latency stable: p99 at the end at most 2x p99 at the start + 20 ms (the machine is shared);
// - re-plans: the pipeline re-plans (stats "replans" > 0), and the count per loop of the
//   deterministic sequence does not drift: the last complete loop's re-plans equal the second's
//   (the first starts from nothing), counted from the events' "plan_state": "new".
// Prints the figures (duration, frames, loops, RSS and p99 at start and end) for docs/HARDENING.md.
// UNSTACK_SOAK_ARGS: extra arguments for the replay, split at spaces (e.g. "--release-memory 0",
// to compare the allocator settings of docs/HARDENING.md under the same load).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../faults/spawn.hpp"
#include "synth_targets.hpp"
#include "test_support.hpp"
#include "unstack/synth/recording.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;

double p99(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(v.size())))];
}

TEST(Soak, LoopedReplayKeepsMemoryAndLatencyFlat) {
  const char* env = std::getenv("UNSTACK_SOAK_SECONDS");
  if (env == nullptr || std::atof(env) <= 0) GTEST_SKIP() << "set UNSTACK_SOAK_SECONDS (.ci/run sets 60)";
  const double seconds = std::max(20.0, std::atof(env));
  constexpr int kLoopFrames = 20;
  testing::TempDir t;
  const auto dump = t / "dump";
  const auto conv = testing::run_unstack("convert synth:11:sequence:" + std::to_string(kLoopFrames) + " --to " +
                                             dump.string(),
                                         600);
  ASSERT_EQ(conv.exit_code, 0) << conv.output;
  const synth::SynthRecording rec({11, synth::SceneKind::kSequence, kLoopFrames});
  const int target = testing::most_loaded_untouched_object(rec.sequence());
  ASSERT_NE(target, 0);
  const auto out = t / "events.jsonl", err = t / "stderr.txt", stats = t / "stats.json";
  std::vector<std::string> args = {"replay", dump.string(), "--loop", "--frames", "--target",
                                    "label:" + std::to_string(target), "--stats", stats.string()};
  if (const char* extra = std::getenv("UNSTACK_SOAK_ARGS")) {
    std::istringstream words(extra);
    for (std::string w; words >> w;) args.push_back(w);
  }
  testing::Child c(UNSTACK_EXE, args, out, err);
  ASSERT_GT(c.pid(), 0);
  struct Sample {
    double t;
    long rss_kib;
    std::size_t lines;
  };
  std::vector<Sample> samples;
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  while (elapsed() < seconds && c.running()) {
    const auto [rss, hwm] = c.rss_kib();
    (void)hwm;
    if (rss > 0) samples.push_back({elapsed(), rss, testing::count_lines(out)});
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  const long peak_kib = c.rss_kib().second;
  c.signal(SIGINT);
  const int code = c.wait(60);
  const std::string e = testing::slurp(err);
  ASSERT_EQ(code, 130) << e;

  std::vector<nlohmann::json> events;
  for (const auto& l : testing::lines_of(testing::slurp(out))) events.push_back(nlohmann::json::parse(l));
  const auto s = nlohmann::json::parse(testing::slurp(stats));
  ASSERT_GE(events.size(), static_cast<std::size_t>(3 * kLoopFrames)) << "too few frames for a soak: " << e;
  ASSERT_GE(samples.size(), 10u);

  // Start = the first fifth after the first loop (caches warm), end = the last fifth.
  const std::size_t n = events.size();
  const std::size_t warm = kLoopFrames;
  const std::size_t fifth = (n - warm) / 5;
  std::vector<double> lat_start, lat_end;
  for (std::size_t i = warm; i < warm + fifth; ++i) lat_start.push_back(events[i]["latency_ms"].get<double>());
  for (std::size_t i = n - fifth; i < n; ++i) lat_end.push_back(events[i]["latency_ms"].get<double>());
  // RSS: the highest sample in each window (by frames done), so a lucky low sample hides nothing.
  long rss_start = 0, rss_end = 0;
  for (const auto& x : samples) {
    if (x.lines >= warm && x.lines < warm + fifth) rss_start = std::max(rss_start, x.rss_kib);
    if (x.lines >= n - fifth) rss_end = std::max(rss_end, x.rss_kib);
  }
  if (rss_start == 0) rss_start = samples[samples.size() / 5].rss_kib;
  if (rss_end == 0) rss_end = samples.back().rss_kib;
  const double p_start = p99(lat_start), p_end = p99(lat_end);
  const double dur = samples.back().t;
  std::printf("soak: %.1f s, %zu frames (%.1f loops of %d), RSS start %.1f MiB end %.1f MiB (peak %.1f MiB), "
              "p99 start %.2f ms end %.2f ms, replans %s, dropped %s\n",
              dur, n, static_cast<double>(n) / kLoopFrames, kLoopFrames, rss_start / 1024.0, rss_end / 1024.0,
              peak_kib / 1024.0, p_start, p_end, s["replans"].dump().c_str(), s["dropped"].dump().c_str());
  ::testing::Test::RecordProperty("rss_start_kib", std::to_string(rss_start));
  ::testing::Test::RecordProperty("rss_end_kib", std::to_string(rss_end));

  EXPECT_LE(static_cast<double>(rss_end), 1.10 * static_cast<double>(rss_start) + 16 * 1024)
      << "resident memory grew from " << rss_start << " to " << rss_end << " KiB";
  EXPECT_LE(p_end, 2.0 * p_start + 20.0) << "p99 latency went from " << p_start << " to " << p_end << " ms";
  EXPECT_EQ(s["frames"].get<std::size_t>(), n);
  EXPECT_EQ(s["failed"], 0);

  // Re-plans per loop.
  const std::size_t replans = s.value("replans", 0);
  ASSERT_GT(replans, 0u) << "a soak with a target must re-plan: " << e;
  std::vector<std::size_t> per_loop;
  std::int64_t last_index = -1;
  std::size_t counted = 0;
  for (const auto& ev : events) {
    const std::int64_t idx = ev["index"].get<std::int64_t>();
    if (idx <= last_index || per_loop.empty()) per_loop.push_back(0);
    last_index = idx;
    if (ev.value("plan_state", "") == "new") {
      ++per_loop.back();
      ++counted;
    }
  }
  EXPECT_EQ(counted, replans) << "events and stats disagree on the re-plans";
  ASSERT_GE(per_loop.size(), 4u);
  std::string loops;
  for (const std::size_t k : per_loop) loops += std::to_string(k) + " ";
  std::printf("soak: re-plans per loop: %s\n", loops.c_str());
  // The second and the last complete loops (the last entry may be a partial loop).
  EXPECT_EQ(per_loop[per_loop.size() - 2], per_loop[1]) << "re-plans per loop drifted: " << loops;
  EXPECT_GT(per_loop[1], 0u) << loops;
}

}  // namespace
}  // namespace unstack
