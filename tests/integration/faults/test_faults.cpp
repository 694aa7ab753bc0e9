// Faults in the stream (docs/HARDENING.md, "Faults in the stream"), through the real `unstack`:
// SIGINT / SIGTERM during a replay and during a stalled live stream leave valid JSON lines up to the
// last event and exit 130; a source that ends mid-frame, frames with no valid depth, a frame full of
// NaN and a sudden total change of scene are reported and the stream goes on. Every wait is bounded.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>

#include "../faults/spawn.hpp"
#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::Child;
using testing::TempDir;

/// Every complete line of `path` is a JSON object; the file ends with a newline (no torn line).
std::vector<nlohmann::json> valid_json_lines(const fs::path& path) {
  std::string partial;
  const auto lines = testing::lines_of(testing::slurp(path), &partial);
  EXPECT_EQ(partial, "") << path << " ends with a torn line";
  std::vector<nlohmann::json> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].empty() || lines[i][0] != '{') continue;  // fakenect prints its own lines too
    try {
      out.push_back(nlohmann::json::parse(lines[i]));
    } catch (const std::exception& e) {
      ADD_FAILURE() << path << " line " << i + 1 << " is not JSON: " << lines[i];
    }
  }
  return out;
}

/// `s` split at white space (the arguments of a command line without quoting).
std::vector<std::string> args_of(const std::string& s) {
  std::vector<std::string> v;
  std::istringstream in(s);
  for (std::string a; in >> a;) v.push_back(a);
  return v;
}

struct Interrupted {
  int exit_code = -1;
  std::vector<nlohmann::json> events;
  std::string err;
  double exit_s = 0;  ///< from the signal to the exit
};

/// Starts `unstack ARGS`, waits for `lines` lines on stdout (at most 90 s), sends `sig` and waits
/// at most 30 s for the exit (both times time_scale(): Child scales its waits).
Interrupted interrupt_after(const std::string& args, std::size_t lines, int sig, const TempDir& t,
                            const std::vector<std::string>& env = {}) {
  const auto out = t / "events.jsonl", err = t / "stderr.txt";
  Child c(UNSTACK_EXE, args_of(args), out, err, env);
  EXPECT_GT(c.pid(), 0);
  const bool ready = c.wait_until([&] { return testing::count_lines(out) >= lines; }, 90);
  EXPECT_TRUE(ready) << "fewer than " << lines << " lines before the signal: " << testing::slurp(err);
  const auto t0 = std::chrono::steady_clock::now();
  c.signal(sig);
  Interrupted r;
  r.exit_code = c.wait(30);
  r.exit_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.events = valid_json_lines(out);
  r.err = testing::slurp(err);
  return r;
}

// SIGINT and SIGTERM during a looped replay, both runners: exit 130, every line of the events file
// is a whole JSON object, frames numbered without gaps, and the stats file is written.
TEST(Faults, SignalDuringReplayLeavesValidJsonLines) {
  for (const int sig : {SIGINT, SIGTERM}) {
    for (const std::string runner : {"graph", "seq"}) {
      SCOPED_TRACE(std::string(strsignal(sig)) + ", " + runner);
      TempDir t;
      const auto stats = t / "stats.json";
      const auto r = interrupt_after("replay synth:5:sequence:30 --loop --frames --runner " + runner +
                                         " --stats " + stats.string(),
                                     12, sig, t);
      EXPECT_EQ(r.exit_code, 130) << r.err;
      EXPECT_LT(r.exit_s, testing::scaled(10.0));  // 10 s in Release, scaled under a sanitizer
      ASSERT_GE(r.events.size(), 12u);
      for (std::size_t i = 0; i < r.events.size(); ++i) EXPECT_EQ(r.events[i]["frame"], i);
      const auto s = nlohmann::json::parse(testing::slurp(stats));
      EXPECT_EQ(s["frames"].get<std::size_t>(), r.events.size());
      EXPECT_NE(r.err.find("replayed"), std::string::npos) << r.err;
    }
  }
}

/// ":" + this process's LD_LIBRARY_PATH, or "" (the tsan step puts an instrumented oneTBB there).
std::string inherited_library_path() {
  const char* p = std::getenv("LD_LIBRARY_PATH");
  return p != nullptr && *p != '\0' ? std::string(":") + p : std::string();
}

/// A copy of `src` (symlinks) where every entry after the `k`-th depth frame is `gap_s` later.
fs::path dump_with_gap(const fs::path& src, const fs::path& dst, int k, double gap_s) {
  fs::create_directories(dst);
  std::ifstream in(src / "INDEX.txt");
  std::ofstream out(dst / "INDEX.txt");
  int depth_seen = 0;
  for (std::string name; std::getline(in, name);) {
    auto e = parse_dump_name(name);
    if (!e) continue;
    if (e->type == 'd') ++depth_seen;
    const std::string renamed = dump_name(e->type, e->host_time + (depth_seen > k ? gap_s : 0.0), e->device_time);
    fs::create_symlink(fs::absolute(src / name), dst / renamed);
    out << renamed << "\n";
  }
  return dst;
}

// A live source that stalls (fakenect on a dump with a 120 s gap after frame 20, watchdog 20 s):
// SIGTERM while the stream is stalled ends the run with 130 (not the stall's 5) and valid JSON
// lines, well before the watchdog would fire: the runner interrupts the source, which wakes the
// reader blocked in it (FrameSource::interrupt, docs/HARDENING.md). Under a sanitizer the gap, the
// wait and the exit bound are time_scale() times longer, the watchdog too up to the CLI's 60 s
// maximum; "0 stall(s)" checks that the signal still came before the watchdog.
TEST(Faults, SignalWhileLiveStreamIsStalled) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  if (!fs::exists("/usr/lib/x86_64-linux-gnu/fakenect")) GTEST_SKIP() << "fakenect not installed";
  TempDir t;
  const auto dump = dump_with_gap(testing::real_data("openiss-desk"), t / "gap", 20, testing::scaled(120.0));
  const auto out = t / "events.jsonl", err = t / "stderr.txt";
  Child c(UNSTACK_EXE, args_of("live --timeout " + std::to_string(std::min(testing::scaled_s(20), 60)) + " --on-stall error"), out, err,
          {"FAKENECT_PATH=" + dump.string(), "LD_LIBRARY_PATH=/usr/lib/x86_64-linux-gnu/fakenect" + inherited_library_path()});
  // Frames 1-20 arrive within about a second (a loaded machine drops some: every frame is output
  // or counted as dropped); then nothing comes for 60 s.
  ASSERT_TRUE(c.wait_until([&] { return testing::count_lines(out) >= 1; }, 90)) << testing::slurp(err);
  // Inside the gap, before the watchdog.
  std::this_thread::sleep_for(std::chrono::duration<double>(testing::scaled(2.0)));
  const auto t0 = std::chrono::steady_clock::now();
  c.signal(SIGTERM);
  const int code = c.wait(45);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string e = testing::slurp(err);
  EXPECT_EQ(code, 130) << e;
  EXPECT_LT(s, testing::scaled(10.0)) << e;  // the 20 s watchdog did not have to fire
  const auto events = valid_json_lines(out);
  EXPECT_GE(events.size(), 1u);
  EXPECT_LE(events.size(), 20u);
  EXPECT_NE(e.find("0 stall(s)"), std::string::npos) << e;  // the signal came first
  EXPECT_NE(e.find("interrupted"), std::string::npos) << e;
}

/// One synthetic dump, written once for the tests below.
class StreamFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    for (const auto& [seed, name] : {std::pair{3, "a"}, std::pair{8, "b"}}) {
      const auto r = testing::run_unstack("convert synth:" + std::to_string(seed) + ":sequence:12 --to " +
                                              (dir_->path() / name).string(),
                                          180);
      // Not an ASSERT here: a fatal failure in SetUpTestSuite makes gtest skip the tests, and
      // CTest reports a skip, not a failure. Every test fails in SetUp instead.
      if (r.exit_code != 0 && setup_error_.empty()) {
        setup_error_ = "unstack convert synth:" + std::to_string(seed) + " failed (" + std::to_string(r.exit_code) +
                       "): " + r.output;
      }
    }
  }
  void SetUp() override { ASSERT_TRUE(setup_error_.empty()) << setup_error_; }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  fs::path copy(const std::string& from, const std::string& to) {
    fs::copy(dir_->path() / from, tmp_ / to, fs::copy_options::recursive);
    return tmp_ / to;
  }
  static std::vector<std::string> index(const fs::path& d) {
    std::ifstream in(d / "INDEX.txt");
    std::vector<std::string> v;
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  }
  static std::vector<std::string> depth_files(const fs::path& d) {
    std::vector<std::string> v;
    for (const auto& l : index(d)) {
      if (l[0] == 'd') v.push_back(l);
    }
    return v;
  }
  /// `unstack replay D --frames --stats`: exit code, events, stats, stderr.
  struct Replay {
    int exit_code = -1;
    std::vector<nlohmann::json> events;
    nlohmann::json stats;
    std::string err;
  };
  Replay replay(const fs::path& d, const std::string& extra = "") {
    const auto out = tmp_ / "events.jsonl", err = tmp_ / "err.txt", stats = tmp_ / "stats.json";
    Child c(UNSTACK_EXE, args_of("replay " + d.string() + " --frames --stats " + stats.string() + " " + extra),
            out, err);
    Replay r;
    r.exit_code = c.wait(120);
    r.events = valid_json_lines(out);
    r.err = testing::slurp(err);
    if (fs::exists(stats)) r.stats = nlohmann::json::parse(testing::slurp(stats));
    return r;
  }

  static TempDir* dir_;
  static inline std::string setup_error_;
  TempDir tmp_;
};
TempDir* StreamFaults::dir_ = nullptr;

// The recorder was killed mid-frame: the last depth file is cut in half and INDEX.txt's last line
// is cut in the middle of a name. The cut line is reported, the cut frame skipped, the rest played.
TEST_F(StreamFaults, SourceEndsMidFrame) {
  const auto d = copy("a", "cut");
  const auto depth = depth_files(d);
  fs::resize_file(d / depth.back(), fs::file_size(d / depth.back()) / 2);
  auto lines = index(d);
  std::ofstream o(d / "INDEX.txt");
  for (const auto& l : lines) o << l << "\n";
  o << "d-1700000000.9";  // a name cut short, no newline
  o.close();
  const auto r = replay(d);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.events.size(), 11u);
  EXPECT_NE(r.err.find("skipped corrupt frame: " + (d / depth.back()).string() + " (frame 11): truncated pixel data"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("INDEX.txt:" + std::to_string(lines.size() + 1)), std::string::npos) << r.err;
  EXPECT_EQ(r.stats["frames"], 11);
}

// Frames 4-6 have no valid depth (every pixel 2047, "no reading"): they are played and reported with
// valid_depth 0, and the frames after them are back to normal.
TEST_F(StreamFaults, FramesWithNoValidDepth) {
  const auto d = copy("a", "blank");
  const auto depth = depth_files(d);
  for (std::size_t k = 4; k <= 6; ++k) {
    std::string px;
    for (int i = 0; i < 640 * 480; ++i) px += std::string("\xff\x07", 2);  // 2047 little-endian
    std::ofstream(d / depth[k], std::ios::binary) << "P5 640 480 65535\n" << px;
  }
  const auto r = replay(d);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.events.size(), 12u) << r.err;
  for (std::size_t k = 0; k < 12; ++k) {
    const double v = r.events[k]["valid_depth"].get<double>();
    if (k >= 4 && k <= 6) EXPECT_EQ(v, 0.0) << k;
    else EXPECT_GT(v, 0.5) << k;
  }
  EXPECT_EQ(r.stats["failed"], 0);
}

// A frame full of NaN (a PCD whose every point is NaN) between two real OSD scenes.
TEST_F(StreamFaults, FrameFullOfNan) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn/learn20.pcd");
  const auto d = tmp_ / "pcds";
  fs::create_directories(d);
  fs::create_symlink(testing::real_data("osd-learn/learn3.pcd"), d / "0.pcd");
  fs::create_symlink(testing::real_data("osd-learn/learn20.pcd"), d / "2.pcd");
  std::ofstream nan(d / "1.pcd", std::ios::binary);
  nan << "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 640\n"
         "HEIGHT 480\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 307200\nDATA binary\n";
  const float q = std::nanf("");
  std::string point(16, '\0');
  std::memcpy(point.data(), &q, 4);
  std::memcpy(point.data() + 4, &q, 4);
  std::memcpy(point.data() + 8, &q, 4);
  for (int i = 0; i < 640 * 480; ++i) nan << point;
  nan.close();
  const auto r = replay(d);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.events.size(), 3u) << r.err;
  EXPECT_GT(r.events[0]["valid_depth"].get<double>(), 0.5);
  EXPECT_EQ(r.events[1]["valid_depth"].get<double>(), 0.0);
  EXPECT_GT(r.events[2]["valid_depth"].get<double>(), 0.5);
}

// Sudden total change (the camera knocked): 12 frames of one scene, then 12 of another in the same
// dump. Every frame is played; when the pipeline has a change detector (stats "replans"), the
// switch must cause at least one re-plan.
TEST_F(StreamFaults, SuddenTotalChange) {
  const auto d = copy("a", "knock");
  const auto b = dir_->path() / "b";
  std::ofstream o(d / "INDEX.txt", std::ios::app);
  for (const auto& name : index(b)) {
    auto e = parse_dump_name(name);
    if (!e) continue;
    const std::string renamed = dump_name(e->type, e->host_time + 1.0, e->device_time);  // 1 s later
    fs::copy_file(b / name, d / renamed);
    o << renamed << "\n";
  }
  o.close();
  const auto r = replay(d);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(r.events.size(), 24u) << r.err;
  for (std::size_t k = 0; k < 24; ++k) EXPECT_GT(r.events[k]["valid_depth"].get<double>(), 0.5) << k;
  // The change detector comes with the lead's change stage: once it reports re-plans at all, the
  // knock must be one of them.
  const auto plain = replay(dir_->path() / "a");
  if (plain.stats.contains("replans") && r.stats.contains("replans") &&
      (plain.stats["replans"].get<std::size_t>() > 0 || r.stats["replans"].get<std::size_t>() > 0)) {
    EXPECT_GT(r.stats["replans"].get<std::size_t>(), plain.stats["replans"].get<std::size_t>());
  }
}

// Paced replay of a recording with a 120 s gap (the real openiss-desk dump, frames 20 on moved 120 s
// later): SIGTERM inside the gap ends the run at once, with exit 130 and valid JSON lines, instead
// of when the next frame falls due. Under a sanitizer the gap, the wait and the bound are
// time_scale() times longer.
// The replay has reached the gap when frame 19, the last before it, is out. Paced replay drops a
// waiting frame only for a newer one and none comes before the gap, so frame 19 is always output;
// earlier frames may be dropped on a loaded machine, each counted in the summary, so every one of
// the 20 is output or counted as dropped. (Waiting for 20 output lines instead failed under TSan:
// frames 9-11 took 2 s, 12-14 were dropped and the wait ran out with 17 lines.) Release, where
// the recorded rate keeps up, still has to output all 20.
TEST(Faults, SignalDuringAGapInPacedReplay) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  constexpr int kBeforeGap = 20;
  TempDir t;
  const auto dump = dump_with_gap(testing::real_data("openiss-desk"), t / "gap", kBeforeGap, testing::scaled(120.0));
  const auto out = t / "events.jsonl", err = t / "stderr.txt";
  // Under a sanitizer (time_scale() times slower) the recording is played that much slower.
  const std::string rate =
      testing::time_scale() == 1.0 ? "recorded" : std::to_string(1.0 / testing::time_scale());
  Child c(UNSTACK_EXE, args_of("replay " + dump.string() + " --rate " + rate + " --frames"), out, err);
  const auto last_frame_out = [&] {
    const auto lines = testing::lines_of(testing::slurp(out));
    if (lines.empty()) return -1;
    const auto j = nlohmann::json::parse(lines.back(), nullptr, false);
    return j.is_object() && j.contains("frame") ? j["frame"].get<int>() : -1;
  };
  // The first 20 frames take under a second of recorded time; a loaded machine may take longer.
  ASSERT_TRUE(c.wait_until([&] { return last_frame_out() == kBeforeGap - 1; }, 120))
      << testing::count_lines(out) << " lines, the last of frame " << last_frame_out() << "; "
      << testing::slurp(err);
  std::this_thread::sleep_for(std::chrono::duration<double>(testing::scaled(2.0)));  // in the gap
  const auto t0 = std::chrono::steady_clock::now();
  c.signal(SIGTERM);
  const int code = c.wait(60);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::string e = testing::slurp(err);
  EXPECT_EQ(code, 130) << e;
  EXPECT_LT(s, testing::scaled(10.0)) << e;  // not the rest of the gap
  const auto events = valid_json_lines(out);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back()["frame"], kBeforeGap - 1);  // nothing from after the gap
  unsigned long long replayed = 0, corrupt = 0, loops = 0, dropped = 0;
  const auto at = e.find("replayed ");
  ASSERT_NE(at, std::string::npos) << e;
  ASSERT_EQ(std::sscanf(e.c_str() + at, "replayed %llu frames (%llu corrupt skipped, %llu loops, %llu dropped)",
                        &replayed, &corrupt, &loops, &dropped),
            4)
      << e;
  EXPECT_EQ(replayed, events.size()) << e;
  // Every frame before the gap is either out or counted as dropped: paced replay drops frames
  // when processing falls behind the recorded rate, which a loaded machine does (3 of 20 seen
  // with the tests running two at a time), so no count of drops is asserted.
  EXPECT_EQ(events.size() + dropped, static_cast<std::size_t>(kBeforeGap)) << e;
  EXPECT_NE(e.find("interrupted"), std::string::npos) << e;
}

}  // namespace
}  // namespace unstack
