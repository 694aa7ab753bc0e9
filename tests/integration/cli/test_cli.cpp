#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::run_unstack;
using testing::TempDir;

TEST(Cli, HelpAndUsageErrors) {
  auto r = run_unstack("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* cmd : {"info", "convert", "replay"}) {
    EXPECT_NE(r.output.find(cmd), std::string::npos) << cmd;
    const auto sub = run_unstack(std::string(cmd) + " --help");
    EXPECT_EQ(sub.exit_code, 0) << cmd;
    EXPECT_NE(sub.output.find("Exit codes"), std::string::npos) << cmd;
  }
  EXPECT_EQ(run_unstack("").exit_code, 2);
  EXPECT_EQ(run_unstack("frobnicate").exit_code, 2);
  EXPECT_EQ(run_unstack("info").exit_code, 2);
  EXPECT_EQ(run_unstack("replay x --rate sideways").exit_code, 2);
}

TEST(Cli, InfoOnOpenIssDesk) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  const auto r = run_unstack("info --json " + testing::real_data("openiss-desk").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["frames"], 50);
  EXPECT_EQ(j["frames_with_rgb"], 50);
  EXPECT_EQ(j["frames_corrupt"], 0);
  EXPECT_TRUE(j["accelerometer"].get<bool>());
  EXPECT_FALSE(j["labels"].get<bool>());
  EXPECT_TRUE(j["timing"].get<bool>());
  EXPECT_NEAR(j["rate_hz"].get<double>(), 30.0, 2.0);
  EXPECT_EQ(j["depth_resolution"], nlohmann::json::array({640, 480}));
  EXPECT_GT(j["gravity_depth_camera"][1].get<double>(), 0.95);
  EXPECT_GT(j["valid_depth_share"].get<double>(), 0.5);
}

// PCD files carry no time: info says so instead of reporting a made-up rate.
TEST(Cli, InfoOnUntimedPcd) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn");
  const auto r = run_unstack("info --json " + testing::real_data("osd-learn/learn20.pcd").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_FALSE(j["timing"].get<bool>());
  EXPECT_FALSE(j.contains("rate_hz"));
  EXPECT_TRUE(j["labels"].get<bool>());
  EXPECT_EQ(j["frames"], 1);
}

TEST(Cli, BadInputExitCodes) {
  TempDir t;
  auto r = run_unstack("info " + (t / "absent").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find((t / "absent").string()), std::string::npos) << r.output;
  std::ofstream(t / "bad.yaml") << "depth: {fx: .nan, fy: 500, cx: 320, cy: 240}\n"
                                   "rgb: {fx: 500, fy: 500, cx: 320, cy: 240}\nt_CD: [0, 0, 0]\n";
  UNSTACK_REQUIRE_REAL_DATA("nyu-basement");
  r = run_unstack("info --calibration " + (t / "bad.yaml").string() + " " +
                  testing::real_data("nyu-basement").string());
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_NE(r.output.find("depth.fx"), std::string::npos) << r.output;
}

// convert writes a dump whose pixels read back identically, and refuses to overwrite.
TEST(Cli, ConvertRoundTrip) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  const auto src = testing::real_data("openiss-desk");
  auto r = run_unstack("convert " + src.string() + " --to " + (t / "out").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 50 frames"), std::string::npos) << r.output;
  FakenectRecording a(src), b(t / "out");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(*a.read(i).raw_disparity(), *b.read(i).raw_disparity());
    ASSERT_EQ(*a.read(i).rgb(), *b.read(i).rgb());
  }
  r = run_unstack("convert " + src.string() + " --to " + (t / "out").string());
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.output.find("refusing to overwrite"), std::string::npos) << r.output;
  // The OSD scenes (metric, registered, labelled) convert too and keep their labels.
  UNSTACK_REQUIRE_REAL_DATA("osd-learn");
  r = run_unstack("convert " + testing::real_data("osd-learn/learn3.pcd").string() + " --to " +
                  (t / "osd").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  FakenectRecording osd(t / "osd");
  EXPECT_TRUE(osd.read(0).labels().has_value());
}

// A corrupt frame in a replay is reported and skipped; --strict makes it fatal.
TEST(Cli, ReplaySkipsCorruptFramesUnlessStrict) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  TempDir t;
  ASSERT_EQ(run_unstack("convert " + testing::real_data("openiss-desk").string() + " --to " +
                        (t / "d").string()).exit_code, 0);
  FakenectRecording rec(t / "d");
  fs::resize_file(rec.read(3).origin().file, 100);
  auto r = run_unstack("replay " + (t / "d").string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("replayed 49 frames (1 corrupt skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("truncated pixel data"), std::string::npos) << r.output;
  r = run_unstack("replay --strict " + (t / "d").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  r = run_unstack("replay --seek 60 " + (t / "d").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("past the last frame"), std::string::npos) << r.output;
}

// Debian's fakenect plays a dump written by `unstack convert`: the format is really fakenect's.
TEST(Cli, FakenectPlaysConvertedDump) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  if (std::string(FAKENECT_EXE).find("NOTFOUND") != std::string::npos) {
    GTEST_SKIP() << "fakenect not installed (Debian package libfreenect-bin)";
  }
  TempDir t;
  ASSERT_EQ(run_unstack("convert " + testing::real_data("openiss-desk").string() + " --to " +
                        (t / "d").string()).exit_code, 0);
  const std::string cmd = "timeout " + std::to_string(testing::scaled_s(60)) + " " + FAKENECT_EXE + " " + (t / "d").string() + " " +
                          FAKENECT_PROBE + " 5 2>/dev/null";
  FILE* pipe = popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, pipe)) out += buf;
  ASSERT_EQ(pclose(pipe), 0) << out;
  FakenectRecording rec(t / "d");
  std::istringstream lines(out);
  for (std::size_t i = 0; i < 5; ++i) {
    unsigned ts = 0;
    unsigned long long sum = 0;
    ASSERT_TRUE(lines >> ts >> sum) << out;
    const Frame f = rec.read(i);
    unsigned long long expected = 0;
    for (auto v : f.raw_disparity()->pixels()) expected += v;
    EXPECT_EQ(ts, *f.depth_device_time()) << i;
    EXPECT_EQ(sum, expected) << i;
  }
}

}  // namespace
}  // namespace unstack
