// `unstack live` end to end: under Debian's fakenect (the real libfreenect API over a recorded
// dump) and with no device at all. Every command runs under `timeout`, so no test can hang.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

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

/// Runs a shell command line with a hard time limit, stdout and stderr captured apart.
Run run(const std::string& cmdline, const TempDir& tmp, int timeout_s = 60) {
  const fs::path err = tmp / "stderr.txt";
  const std::string cmd = "timeout -s KILL " + std::to_string(timeout_s) + " " + cmdline + " 2>" +
                          err.string();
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

std::string under_fakenect(const fs::path& dump, const std::string& args) {
  return std::string(FAKENECT_EXE) + " " + dump.string() + " " + UNSTACK_EXE + " live " + args;
}

#define UNSTACK_REQUIRE_FAKENECT()                                                 \
  do {                                                                             \
    if (std::string(FAKENECT_EXE).find("NOTFOUND") != std::string::npos) {         \
      GTEST_SKIP() << "fakenect not installed (Debian package libfreenect-bin)";   \
    }                                                                              \
  } while (0)

// No Kinect: one line naming the problem, exit code 5 (ExitCode::kDevice).
TEST(Live, NoKinectExitsFiveWithOneLine) {
  TempDir t;
  const auto r = run("env -u FAKENECT_PATH -u LD_LIBRARY_PATH " + std::string(UNSTACK_EXE) +
                         " live --frames 3",
                     t);
  if (r.exit_code == 0) GTEST_SKIP() << "a Kinect is attached to this machine";
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "unstack: error: no Kinect found (libfreenect sees 0 device(s); asked for #0)\n");
}

// Every recorded frame arrives, with the same pixels as the file reader gives, the end of the
// recording (where fakenect blocks forever) is detected by the watchdog, and the run exits 0.
TEST(Live, FakenectDeliversTheRecordingAndEndsCleanly) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto dump = testing::real_data("openiss-desk");
  const auto r = run(under_fakenect(dump, "--timeout 0.5 --stats " + (t / "s.json").string()), t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  FakenectRecording rec(dump);
  const auto events = json_lines(r.out);
  ASSERT_EQ(events.size(), rec.size()) << r.err;
  const DisparityConverter converter(rec.info().calibration.disparity);
  const DepthRegistrar registrar(rec.info().calibration);
  for (std::size_t i = 0; i < events.size(); ++i) {
    EXPECT_EQ(events[i]["frame"], i);
    EXPECT_TRUE(events[i]["rgb"].get<bool>()) << i;
    EXPECT_GE(events[i]["latency_ms"].get<double>(), 0.0);
    // fakenect passes the dump's pixels through libfreenect unchanged.
    const double expected =
        valid_share(registrar.register_depth(converter.convert(*rec.read(i).raw_disparity())));
    EXPECT_DOUBLE_EQ(events[i]["valid_depth"].get<double>(), expected) << i;
  }
  EXPECT_NE(r.err.find("end of stream: end of the fakenect recording"), std::string::npos)
      << r.err;
  // The recording lasts 1.6 s; start-up, the 0.5 s watchdog and exit add a few seconds at most.
  EXPECT_LT(r.seconds, 15.0);
  std::ifstream in(t / "s.json");
  const auto stats = nlohmann::json::parse(in);
  EXPECT_EQ(stats["frames"], rec.size());
  EXPECT_EQ(stats["dropped"], 0);
  EXPECT_EQ(stats["stalls"], 0);  // the event loop reports the end: no watchdog wait
  EXPECT_EQ(stats["latency_ms"]["count"], rec.size());
  EXPECT_EQ(stats["stages"]["depth"]["count"], rec.size());
  for (const char* k : {"p50", "p95", "p99", "max"}) {
    EXPECT_GT(stats["latency_ms"][k].get<double>(), 0.0) << k;
  }
}

// --frames stops early without waiting for the recording to end; the readers are then joined.
TEST(Live, FramesLimitStopsEarly) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto r = run(under_fakenect(testing::real_data("openiss-desk"), "--frames 10"), t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json_lines(r.out).size(), 10u);
  EXPECT_NE(r.err.find("live: 10 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("stopped after --frames"), std::string::npos) << r.err;
}

// A Kinect that stops sending (here: a 3 s gap in the recording) is caught by the watchdog within
// --timeout: a device error, exit 5, after every event so far was written.
TEST(Live, StallIsADeviceErrorWithinTheTimeout) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto dump = dump_with_gap(testing::real_data("openiss-desk"), t / "gap", 20, 3.0);
  auto r = run(under_fakenect(dump, "--on-stall error --timeout 0.4 --stats " +
                                        (t / "s.json").string()),
               t);
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_EQ(json_lines(r.out).size(), 20u);
  EXPECT_NE(r.err.find("unstack: error: Kinect #0 stalled: no depth frame for 400 ms\n"),
            std::string::npos)
      << r.err;
  // Frame 20 is due 3 s after frame 19: the run must end well before that gap is over.
  EXPECT_LT(r.seconds, 0.6 + 3.0 + 2.0) << r.err;
  std::ifstream in(t / "s.json");
  const auto stats = nlohmann::json::parse(in);
  EXPECT_EQ(stats["frames"], 20);
  EXPECT_EQ(stats["stalls"], 1);
  // With --on-stall end the same stall ends the stream cleanly.
  r = run(under_fakenect(dump, "--on-stall end --timeout 0.4 --no-events"), t);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("live: 20 frames"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("end of stream: Kinect #0 stalled: no depth frame for 400 ms"),
            std::string::npos)
      << r.err;
}

// --trace writes Chrome trace events: one named track per stage, the frame number in args.
TEST(Live, TraceHasOneTrackPerStageWithFrameNumbers) {
  UNSTACK_REQUIRE_FAKENECT();
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto r = run(under_fakenect(testing::real_data("openiss-desk"),
                                    "--timeout 0.3 --no-events --trace " +
                                        (t / "trace.json").string()),
                     t);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(json_lines(r.out).empty());
  std::ifstream in(t / "trace.json");
  const auto trace = nlohmann::json::parse(in);
  std::set<std::uint64_t> frames;
  bool named = false;
  for (const auto& e : trace["traceEvents"]) {
    if (e["ph"] == "X") {
      EXPECT_EQ(e["name"], "depth");
      EXPECT_EQ(e["tid"], 0);
      frames.insert(e["args"]["frame"].get<std::uint64_t>());
    }
    if (e["ph"] == "M" && e["name"] == "thread_name" && e["args"]["name"] == "depth") named = true;
  }
  EXPECT_EQ(frames.size(), 50u);
  EXPECT_EQ(*frames.rbegin(), 49u);
  EXPECT_TRUE(named);
}

}  // namespace
}  // namespace unstack
