#include <gtest/gtest.h>

#include <chrono>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/replay.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

/// A dump of `n` frames 10 ms apart, each depth filled with its index (to identify it).
fs::path make_sequence(const fs::path& dir, int n) {
  FakenectWriter w(dir, Calibration::nyu_default());
  for (int i = 0; i < n; ++i) {
    FrameData f;
    f.host_time = 1000.0 + 0.01 * i;
    f.raw_disparity = DisparityImage::filled(640, 480, static_cast<std::uint16_t>(600 + i));
    w.write(Frame(f));
  }
  return dir;
}

int id(const Frame& f) { return f.raw_disparity()->at(0, 0) - 600; }

TEST(Replayer, SeekLoopAndSequenceNumbers) {
  TempDir t;
  FakenectRecording rec(make_sequence(t / "d", 4));
  ReplayOptions o;
  o.start = 2;
  o.loop = true;
  o.max_frames = 5;
  Replayer r(rec, o);
  std::vector<int> ids;
  std::vector<std::uint64_t> seq;
  while (auto f = r.next()) {
    ids.push_back(id(*f));
    seq.push_back(f->sequence());
  }
  EXPECT_EQ(ids, (std::vector<int>{2, 3, 2, 3, 2}));
  EXPECT_EQ(seq, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(r.stats().loops, 2u);
  EXPECT_THROW(Replayer(rec, ReplayOptions{0.0, false, 4, false, {}}), std::out_of_range);
}

// Paced at the recorded timing, 10 frames 10 ms apart take at least 90 ms (never less).
TEST(Replayer, RecordedPacingNeverRunsAhead) {
  TempDir t;
  FakenectRecording rec(make_sequence(t / "d", 10));
  Replayer r(rec, ReplayOptions{1.0, false, 0, false, {}});
  const auto t0 = std::chrono::steady_clock::now();
  int n = 0;
  while (r.next()) ++n;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(n, 10);
  EXPECT_GE(elapsed, 0.09 - 1e-3);
}

// A corrupt frame is skipped and counted; with strict it is fatal.
TEST(Replayer, CorruptFramesSkippedOrFatal) {
  TempDir t;
  const auto dir = make_sequence(t / "d", 3);
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().rfind("d-1000.010000", 0) == 0) fs::resize_file(e.path(), 10);
  }
  FakenectRecording rec(dir);
  Replayer lenient(rec, ReplayOptions{});
  std::vector<int> ids;
  int reported = 0;
  lenient.on_problem([&](const FrameError&) { ++reported; });
  while (auto f = lenient.next()) ids.push_back(id(*f));
  EXPECT_EQ(ids, (std::vector<int>{0, 2}));
  EXPECT_EQ(lenient.stats().corrupt, 1u);
  EXPECT_EQ(reported, 1);
  ReplayOptions strict;
  strict.strict = true;
  Replayer s(rec, strict);
  EXPECT_NO_THROW(s.next());
  EXPECT_THROW(s.next(), FrameError);
}

}  // namespace
}  // namespace unstack
