// `unstack live` end to end: under Debian's fakenect (the real libfreenect API over a recorded
// dump) and with no device at all. Every command runs under `timeout`, so no test can hang.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "slowed_dump.hpp"
#include "test_support.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/fakenect.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

struct Run {
  int exit_code = -1;
  std::string out;  ///< stdout
  std::string err;  ///< stderr
  double seconds = 0;
};

/// Runs a shell command line with a hard time limit (`timeout_s` times time_scale()), stdout and
/// stderr captured apart.
Run run(const std::string& cmdline, const TempDir& tmp, int timeout_s = 60) {
  const fs::path err = tmp / "stderr.txt";
  const std::string cmd = "timeout -s KILL " + std::to_string(testing::scaled_s(timeout_s)) + " " +
                          cmdline + " 2>" + err.string();
  Run r;
  const auto t0 = std::chrono::steady_clock::now();
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
  const int status = pclose(pipe);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}

/// The JSON event lines of stdout (Debian's fakenect mock prints its own "Warning: No more
/// lines" there at the end of a recording; that line is not ours).
std::vector<nlohmann::json> json_lines(const std::string& text) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '{') lines.push_back(nlohmann::json::parse(line));
  }
  return lines;
}

/// A copy of `src` (symlinks) in which every entry after the `k`-th depth frame is `gap_s` later:
/// fakenect then sends nothing for that long, as a Kinect that stalls.
fs::path dump_with_gap(const fs::path& src, const fs::path& dst, int k, double gap_s) {
  fs::create_directories(dst);
  std::ifstream in(src / "INDEX.txt");
  std::ofstream out(dst / "INDEX.txt");
  std::string name;
  int depth_seen = 0;
  while (std::getline(in, name)) {
    auto e = parse_dump_name(name);
    if (!e) continue;
    if (e->type == 'd') ++depth_seen;
    const double t = e->host_time + (depth_seen > k ? gap_s : 0.0);
    const std::string renamed = dump_name(e->type, t, e->device_time);
    fs::create_symlink(src / name, dst / renamed);
    out << renamed << "\n";
  }
  return dst;
}

using testing::slowed_dump;

std::string under_fakenect(const fs::path& dump, const std::string& args) {
  return std::string(FAKENECT_EXE) + " " + dump.string() + " " + UNSTACK_EXE + " live " + args;
}

#define UNSTACK_REQUIRE_FAKENECT()                                               \
  do {                                                                           \
    if (std::string(FAKENECT_EXE).find("NOTFOUND") != std::string::npos) {       \
      GTEST_SKIP() << "fakenect not installed (Debian package libfreenect-bin)"; \
    }                                                                            \
  } while (0)

// No Kinect: one line naming the problem, exit code 5 (ExitCode::kDevice).
TEST(Live, NoKinectExitsFiveWithOneLine) {
  TempDir t;
  const auto r = run(
      "env -u FAKENECT_PATH -u LD_LIBRARY_PATH " + std::string(UNSTACK_EXE) + " live --frames 3",
      t);
  if (r.exit_code == 0) GTEST_SKIP() << "a Kinect is attached to this machine";
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err,
            "unstack: error: no Kinect found (libfreenect sees 0 device(s); asked for #0)\n");
}

// The recorded frames arrive with the same pixels as the file reader gives (live mode may drop a
// frame when this machine is busy: every frame is then either output or counted as dropped), the
// end of the recording (where a sync reader would block forever) is detected, and the run exits 0.
// Under a sanitizer the recording is played time_scale() times slower, so that build sees frames at
// the rate a Release build does (the TSan step dropped 6 of 50 at the recorded rate); a Release
// build plays it as recorded.
TEST(Live, FakenectDeliversTheRecordingAndEndsCleanly) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto dump = testing::real_data("openiss-desk");
  // The driver alone: registration only, so a busy machine drops as little as possible.
  const auto r = run(under_fakenect(slowed_dump(dump, t / "slow"),
                                    "--stages depth --timeout " + testing::scaled_arg(0.5) +
                                        " --stats " + (t / "s.json").string()),
                     t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  FakenectRecording rec(dump);
  std::map<std::uint32_t, std::size_t> by_device_time;
  for (std::size_t i = 0; i < rec.size(); ++i) by_device_time[*rec.read(i).depth_device_time()] = i;
  const auto events = json_lines(r.out);
  std::ifstream in(t / "s.json");
  const auto stats = nlohmann::json::parse(in);
  ASSERT_EQ(events.size() + stats["dropped"].get<std::size_t>(), rec.size()) << r.err;
  EXPECT_GE(events.size(), rec.size() - 5) << r.err;  // a few drops at most, even when loaded
  const DisparityConverter converter(rec.info().calibration.disparity);
  const DepthRegistrar registrar(rec.info().calibration);
  std::size_t last = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i]["frame"].get<std::size_t>() >= i, true);
    EXPECT_TRUE(events[i]["rgb"].get<bool>()) << i;
    EXPECT_GE(events[i]["latency_ms"].get<double>(), 0.0);
    const auto it = by_device_time.find(events[i]["depth_device_time"].get<std::uint32_t>());
    ASSERT_NE(it, by_device_time.end()) << i;
    EXPECT_TRUE(i == 0 || it->second > last) << i;  // in recording order
    last = it->second;
    // fakenect passes the dump's pixels through libfreenect unchanged.
    const double expected = valid_share(
        registrar.register_depth(converter.convert(*rec.read(it->second).raw_disparity())));
    EXPECT_DOUBLE_EQ(events[i]["valid_depth"].get<double>(), expected) << i;
  }
  EXPECT_NE(r.err.find("end of stream: end of the fakenect recording"), std::string::npos) << r.err;
  // The recording lasts 1.6 s (time_scale() times that under a sanitizer); start-up and exit add a
  // few seconds at most (a sanitizer build's start-up and exit are time_scale() times slower).
  EXPECT_LT(r.seconds, testing::scaled(15.0));
  EXPECT_EQ(stats["frames"], events.size());
  EXPECT_EQ(stats["stalls"], 0);  // the event loop reports the end: no watchdog wait
  EXPECT_EQ(stats["latency_ms"]["count"], events.size());
  EXPECT_EQ(stats["stages"]["depth"]["count"], events.size());
  for (const char* k : {"p50", "p95", "p99", "max"}) {
    EXPECT_GT(stats["latency_ms"][k].get<double>(), 0.0) << k;
  }
}

// --frames stops early without waiting for the recording to end; the readers are then joined.
// Live mode drops what it cannot keep up with: under a sanitizer the recording is played
// time_scale() times slower (and the watchdog waits that much longer), so ten frames still arrive.
TEST(Live, FramesLimitStopsEarly) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto r = run(under_fakenect(slowed_dump(testing::real_data("openiss-desk"), t / "slow"),
                                    "--frames 10 --timeout " + testing::scaled_arg(1.0)),
                     t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_lines(r.out).size(), 10u);
  EXPECT_NE(r.err.find("live: 10 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stopped after --frames"), std::string::npos) << r.err;
}

// A Kinect that stops sending (here: a 3 s gap in the recording) is caught by the watchdog within
// --timeout: a device error, exit 5, after every event so far was written. Under a sanitizer the
// gap, the watchdog and the bound are time_scale() times longer (the same order of events).
TEST(Live, StallIsADeviceErrorWithinTheTimeout) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto dump = dump_with_gap(testing::real_data("openiss-desk"), t / "gap", 20, testing::scaled(3.0));
  const std::string watchdog = "--timeout " + testing::scaled_arg(0.4);
  const std::string stalled =
      "Kinect #0 stalled: no depth frame for " + std::to_string(testing::scaled_ms(0.4)) + " ms";
  auto r = run(
      under_fakenect(dump, "--on-stall error " + watchdog + " --stats " + (t / "s.json").string()), t);
  EXPECT_EQ(r.exit_code, 5) << r.err;
  const auto events = json_lines(r.out);
  EXPECT_NE(r.err.find("unstack: error: " + stalled + "\n"), std::string::npos) << r.err;
  // Frame 20 is due 3 s after frame 19: the run must end well before that gap is over.
  EXPECT_LT(r.seconds, testing::scaled(0.6 + 3.0 + 2.0)) << r.err;
  std::ifstream in(t / "s.json");
  const auto stats = nlohmann::json::parse(in);
  EXPECT_EQ(stats["frames"], events.size());
  EXPECT_EQ(events.size() + stats["dropped"].get<std::size_t>(), 20u);  // the 20 before the gap
  EXPECT_EQ(stats["stalls"], 1);
  // With --on-stall end the same stall ends the stream cleanly.
  r = run(under_fakenect(dump, "--on-stall end " + watchdog + " --no-events"), t);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("end of stream: " + stalled), std::string::npos) << r.err;
}

// --trace writes Chrome trace events: one named track per stage, the frame number in args.
TEST(Live, TraceHasOneTrackPerStageWithFrameNumbers) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  // The whole product pipeline, with a target, so that every stage has a track. The recording is
  // played 3 x time_scale() times slower: live mode drops what it cannot keep up with, and at the
  // recorded rate a sanitizer build, or a Release build beside two busy loops (4 of 6 runs at
  // df385ab, session 25), kept too few frames for the scene to settle into a plan (replans 0).
  // Keeping up at the recorded rate is the other live tests' subject.
  const auto r =
      run(under_fakenect(slowed_dump(testing::real_data("openiss-desk"), t / "slow", 3.0),
                         "--timeout " + testing::scaled_arg(0.3) +
                             " --no-events --scene-jobs inline --target px:320,240 "
                             "--trace " +
                             (t / "trace.json").string() + " --stats " + (t / "s.json").string()),
          t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json_lines(r.out).empty());
  std::ifstream in(t / "trace.json");
  const auto trace = nlohmann::json::parse(in);
  std::ifstream sin(t / "s.json");
  const auto stats = nlohmann::json::parse(sin);
  // --scene-jobs inline: every stage runs once per output frame (how many background jobs finish
  // within the recording depends on the machine; their rows are tested in
  // tests/unit/pipeline/test_background_stage.cpp).
  const std::vector<std::string> stages{"depth",     "change",   "smooth", "segment",
                                        "structure", "geometry", "target", "plan"};
  std::map<std::string, std::set<std::uint64_t>> frames_of;
  std::set<std::string> named;
  for (const auto& e : trace["traceEvents"]) {
    if (e["ph"] == "X") {
      const std::string name = e["name"];
      const auto it = std::find(stages.begin(), stages.end(), name);
      ASSERT_NE(it, stages.end()) << name;
      EXPECT_EQ(e["tid"], it - stages.begin()) << name;  // one track per stage, in pipeline order
      EXPECT_TRUE(frames_of[name].insert(e["args"]["frame"].get<std::uint64_t>()).second)
          << name << " called twice on a frame";
    }
    if (e["ph"] == "M" && e["name"] == "thread_name") named.insert(e["args"]["name"]);
  }
  const auto out = stats["frames"].get<std::size_t>();
  EXPECT_EQ(out + stats["dropped"].get<std::size_t>(), 50u);  // every frame output or counted
  for (const auto& s : stages) {
    EXPECT_TRUE(named.count(s)) << s;
    EXPECT_EQ(frames_of[s].size(), out) << s;  // each stage once per output frame
    EXPECT_EQ(frames_of[s], frames_of["depth"]) << s;
  }
  EXPECT_GE(stats["replans"].get<int>(), 1);
}

// `unstack replay` through the pipeline: as fast as possible the graph drops nothing and prints
// the events of the sequential runner; paced, it reports its drops in the stats.
TEST(ReplayPipeline, GraphMatchesSequentialAndWritesStats) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const std::string src = testing::real_data("openiss-desk").string();
  auto strip = [](std::vector<nlohmann::json> v) {
    for (auto& j : v) j.erase("latency_ms");
    return v;
  };
  const auto seq = run(std::string(UNSTACK_EXE) + " replay " + src + " --frames --runner seq", t);
  ASSERT_EQ(seq.exit_code, 0) << seq.err;
  const auto graph =
      run(std::string(UNSTACK_EXE) + " replay " + src +
              " --frames --runner graph --threads 2 --stats " + (t / "g.json").string(),
          t);
  ASSERT_EQ(graph.exit_code, 0) << graph.err;
  const auto a = strip(json_lines(seq.out));
  ASSERT_EQ(a.size(), 50u);
  EXPECT_EQ(strip(json_lines(graph.out)), a);
  std::ifstream in(t / "g.json");
  const auto stats = nlohmann::json::parse(in);
  EXPECT_EQ(stats["frames"], 50);
  EXPECT_EQ(stats["dropped"], 0);
  EXPECT_EQ(stats["threads"], 2);
  EXPECT_EQ(stats["stages"]["depth"]["count"], 50);
  const auto paced = run(std::string(UNSTACK_EXE) + " replay " + src + " --rate recorded --stats " +
                             (t / "p.json").string(),
                         t);
  ASSERT_EQ(paced.exit_code, 0) << paced.err;
  std::ifstream pin(t / "p.json");
  const auto ps = nlohmann::json::parse(pin);
  EXPECT_EQ(ps["frames"].get<int>() + ps["dropped"].get<int>(), 50);
  EXPECT_EQ(ps["latency_ms"]["count"], ps["frames"]);
}

}  // namespace
}  // namespace unstack
