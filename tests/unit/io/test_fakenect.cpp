#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/geometry/depth.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/pnm.hpp"

namespace unstack {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// File names parse to type, host time and device timestamp; bad names are refused.
TEST(DumpName, ParsesAndFormats) {
  const auto e = parse_dump_name("d-1513096835.219278-2320228015.pgm");
  ASSERT_TRUE(e);
  EXPECT_EQ(e->type, 'd');
  EXPECT_DOUBLE_EQ(e->host_time, 1513096835.219278);
  EXPECT_EQ(e->device_time, 2320228015u);
  EXPECT_EQ(dump_name('d', e->host_time, e->device_time), "d-1513096835.219278-2320228015.pgm");
  for (const char* bad : {"", "x-1.0-2.pgm", "d-1.0-2.ppm", "d-abc-2.pgm", "d-1.0-99999999999.pgm",
                          "d-1.0-.pgm", "r--1.ppm", "a-1.0-2"}) {
    EXPECT_FALSE(parse_dump_name(bad)) << bad;
  }
}

// The OpenISS dump: 50 depth frames, 49 RGB, accelerometer data, sensible pairing, and gravity
// roughly along the image's downward axis.
TEST(FakenectRecording, OpenIssDesk) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  FakenectRecording rec(testing::real_data("openiss-desk"));
  EXPECT_EQ(rec.size(), 50u);
  EXPECT_TRUE(rec.info().has_accel);
  // The RGB times, read from INDEX.txt, to check that each frame got the nearest one.
  std::vector<double> rgb_times;
  {
    std::ifstream index(testing::real_data("openiss-desk/INDEX.txt"));
    std::string line;
    while (std::getline(index, line)) {
      const auto e = parse_dump_name(line);
      if (e && e->type == 'r') rgb_times.push_back(e->host_time);
    }
  }
  ASSERT_EQ(rgb_times.size(), 49u);
  std::size_t with_rgb = 0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Frame f = rec.read(i);
    ASSERT_TRUE(f.raw_disparity());
    EXPECT_EQ(f.raw_disparity()->width(), 640);
    if (f.rgb()) {
      ++with_rgb;
      // Paired within a frame period, with the nearest RGB image in time (NYU's toolbox rule).
      const double gap = std::abs(*f.rgb_host_time() - f.host_time());
      EXPECT_LT(gap, 1.0 / 30.0) << i;
      for (double rt : rgb_times) EXPECT_LE(gap, std::abs(rt - f.host_time()) + 1e-9) << i;
    }
    if (i == 0) {
      // The recorder writes the first accelerometer sample after the first depth frame, and a
      // frame only takes a sample from its past.
      EXPECT_FALSE(f.accel());
      continue;
    }
    ASSERT_TRUE(f.accel()) << i;
    EXPECT_LE(f.accel()->host_time, f.host_time());
    const auto g = gravity_from_accel(*f.accel());
    ASSERT_TRUE(g);
    EXPECT_GT(g->y(), 0.95) << "gravity should point down the image";
    EXPECT_GT(f.host_time(), rec.time_of(i - 1));
  }
  EXPECT_EQ(with_rgb, 50u);
  const double valid = valid_share(*rec.read(0).raw_disparity(), rec.info().calibration.disparity);
  EXPECT_GT(valid, 0.5);
}

// A dump converted and read back gives identical pixels, accelerometer and timing.
TEST(FakenectWriter, RoundTripIsExact) {
  UNSTACK_REQUIRE_REAL_DATA("openiss-desk");
  FakenectRecording a(testing::real_data("openiss-desk"));
  TempDir t;
  {
    FakenectWriter w(t / "out", a.info().calibration);
    for (std::size_t i = 0; i < a.size(); ++i) w.write(a.read(i));
  }
  FakenectRecording b(t / "out");
  ASSERT_EQ(b.size(), a.size());
  EXPECT_EQ(b.info().calibration, a.info().calibration);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Frame fa = a.read(i), fb = b.read(i);
    ASSERT_EQ(*fa.raw_disparity(), *fb.raw_disparity()) << i;
    ASSERT_EQ(fa.rgb().has_value(), fb.rgb().has_value());
    if (fa.rgb()) {
      ASSERT_EQ(*fa.rgb(), *fb.rgb()) << i;
    }
    EXPECT_EQ(fa.accel(), fb.accel()) << i;
    EXPECT_EQ(fa.host_time(), fb.host_time());
    EXPECT_EQ(fa.depth_device_time(), fb.depth_device_time());
  }
}

// The writer refuses to overwrite, and labels and metric depth survive a round trip.
TEST(FakenectWriter, RefusesNonEmptyFolderAndKeepsLabels) {
  TempDir t;
  fs::create_directories(t / "full");
  std::ofstream(t / "full" / "x") << "x";
  EXPECT_THROW(FakenectWriter(t / "full", Calibration::nyu_default()), InputError);

  const Calibration c = Calibration::registered({525, 525, 319.5, 239.5, 640, 480}, "reg");
  FrameData f;
  f.host_time = 10.0;
  f.metric_depth = DepthImage::filled(640, 480, 1.0f);
  f.labels = LabelImage::filled(640, 480, 31);
  f.rgb = RgbImage::filled(640, 480, Rgb8{9, 8, 7});
  {
    FakenectWriter w(t / "out", c);
    w.write(Frame(f));
  }
  FakenectRecording r(t / "out");
  EXPECT_TRUE(r.info().has_labels);
  const Frame g = r.read(0);
  EXPECT_EQ(*g.labels(), *f.labels);
  EXPECT_EQ(r.info().calibration, c);
  // 1 m quantised by the disparity model: within half a step (z^2 / a / 2).
  EXPECT_NEAR(DisparityConverter(c.disparity).metres(g.raw_disparity()->at(5, 5)), 1.0, 1.5e-3);
}

/// A small valid dump written by hand (2 depth, 2 RGB, 1 accel), to break on purpose.
fs::path make_dump(const fs::path& dir) {
  fs::create_directories(dir);
  const auto d = DisparityImage::filled(640, 480, 800);
  const auto c = RgbImage::filled(640, 480, Rgb8{1, 2, 3});
  pnm::write_p6((dir / "r-100.000000-1.ppm").string(), c);
  pnm::write_p5_u16le((dir / "d-100.001000-2.pgm").string(), d);
  std::ofstream(dir / "a-100.002000-2.dump", std::ios::binary) << std::string("\0\0\x33\x03\0\0\0\0\0\0\0\0", 12);
  pnm::write_p6((dir / "r-100.033000-3.ppm").string(), c);
  pnm::write_p5_u16le((dir / "d-100.034000-4.pgm").string(), d);
  std::ofstream(dir / "INDEX.txt") << "r-100.000000-1.ppm\nd-100.001000-2.pgm\na-100.002000-2.dump\n"
                                      "r-100.033000-3.ppm\nd-100.034000-4.pgm\n";
  return dir;
}

TEST(FakenectRecording, HandMadeDumpPairs) {
  TempDir t;
  FakenectRecording r(make_dump(t / "ok"));
  ASSERT_EQ(r.size(), 2u);
  EXPECT_TRUE(r.info().problems.empty());
  EXPECT_FALSE(r.read(0).accel());  // the accelerometer sample comes after frame 0
  ASSERT_TRUE(r.read(1).accel());
  EXPECT_EQ(r.read(1).accel()->y, 0x0333);
  EXPECT_EQ(r.read(1).origin().rgb_file, (t / "ok" / "r-100.033000-3.ppm").string());
}

// A file named `labels` (the fuzz input of docs/HARDENING.md finding 9) is no labels folder: the
// recording reads without labels instead of failing on a path that is not a folder.
TEST(FakenectRecording, AFileNamedLabelsIsNoLabelsFolder) {
  TempDir t;
  const auto dir = make_dump(t / "dump");
  std::ofstream(dir / "labels") << "not a folder";
  FakenectRecording r(dir);
  EXPECT_FALSE(r.info().has_labels);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_FALSE(r.read(0).labels().has_value());
  EXPECT_TRUE(r.read(1).raw_disparity().has_value());
}

// Broken dumps: each gives a clear error naming the file and the fault, or a listed problem.
TEST(FakenectRecording, BrokenDumps) {
  TempDir t;
  // Not a folder, no INDEX.txt, an INDEX with no depth.
  EXPECT_THROW(FakenectRecording(t / "absent"), InputError);
  fs::create_directories(t / "empty");
  try {
    FakenectRecording r(t / "empty");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("INDEX.txt: missing"), std::string::npos) << e.what();
  }
  fs::create_directories(t / "nodepth");
  std::ofstream(t / "nodepth" / "INDEX.txt") << "r-1.0-1.ppm\n";
  EXPECT_THROW(FakenectRecording(t / "nodepth"), InputError);

  // A listed file that is absent: the frame is corrupt, named, and the recording goes on.
  const auto missing = make_dump(t / "missing");
  fs::remove(missing / "d-100.001000-2.pgm");
  FakenectRecording r(missing);
  try {
    (void)r.next();
    FAIL();
  } catch (const FrameError& e) {
    EXPECT_EQ(e.frame(), 0);
    EXPECT_NE(std::string(e.what()).find("d-100.001000-2.pgm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(frame 0)"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(r.next().has_value()) << "frame 1 is still readable after a corrupt frame 0";

  // Truncated depth, truncated accelerometer dump.
  const auto trunc = make_dump(t / "trunc");
  fs::resize_file(trunc / "d-100.034000-4.pgm", 5000);
  fs::resize_file(trunc / "a-100.002000-2.dump", 7);
  FakenectRecording tr(trunc);
  EXPECT_THROW((void)tr.read(1), FrameError);

  // Timestamps going backwards and garbage lines are skipped and listed as problems.
  const auto back = make_dump(t / "back");
  std::ofstream(back / "INDEX.txt", std::ios::app) << "d-50.000000-9.pgm\nnot a file name\n";
  FakenectRecording br(back);
  EXPECT_EQ(br.size(), 2u);
  ASSERT_EQ(br.info().problems.size(), 2u);
  EXPECT_NE(br.info().problems[0].find("host time goes backwards"), std::string::npos);
  EXPECT_NE(br.info().problems[1].find("not a dump file name"), std::string::npos);
}

}  // namespace
}  // namespace unstack
