// Inputs the fuzzers (tests/fuzz, docs/HARDENING.md) found crashing or breaking a property, kept
// so that the fixes stay fixed. Each test names the target and the finding.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/fakenect.hpp"
#include "unstack/io/recordings.hpp"

namespace unstack {
namespace {

using unstack::testing::TempDir;

// fuzz_dump_name: strtod took "151309683.217E82" as a host time of 1.5e90, which dump_name() then
// wrote truncated to 95 characters (no extension). The recorder writes %f: digits '.' digits.
TEST(FuzzRegressions, DumpNameHostTimeWithExponentIsRejected) {
  EXPECT_FALSE(parse_dump_name("r-151309683.217E82-2321038574.ppm"));
  EXPECT_FALSE(parse_dump_name("d-1.5e3-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d- 1.5-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d-+1.5-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d-0x1p3-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d-.5-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d-5.-7.pgm"));
  EXPECT_FALSE(parse_dump_name("d-1.2.3-7.pgm"));
  const auto ok = parse_dump_name("r-1513096835.217482-2321038574.ppm");
  ASSERT_TRUE(ok);
  EXPECT_DOUBLE_EQ(ok->host_time, 1513096835.217482);
  EXPECT_EQ(ok->device_time, 2321038574u);
  const auto whole = parse_dump_name("d-17-0.pgm");
  ASSERT_TRUE(whole);
  EXPECT_DOUBLE_EQ(whole->host_time, 17.0);
}

// fuzz_dump_name: dump_name() wrote into a 96-byte buffer, so a large host time lost its tail.
TEST(FuzzRegressions, DumpNameOfAHugeHostTimeIsWrittenWhole) {
  const double t = 1.5130968321e90;
  const std::string name = dump_name('r', t, 2321038574u);
  EXPECT_GT(name.size(), 96u);
  EXPECT_TRUE(name.ends_with("-2321038574.ppm")) << name;
  const auto back = parse_dump_name(name);
  ASSERT_TRUE(back) << name;
  EXPECT_EQ(back->type, 'r');
  EXPECT_DOUBLE_EQ(back->host_time, t);
}

// fuzz_pcd: PCL 1.13's PCDReader::readHeader throws std::out_of_range on a DATA line with no
// second token ("DATA)ascii"); the exception escaped open_pcd(). open_pcd() now reads the header's
// numbers itself before PCL does (and turns any exception of PCL's into an InputError), so this is
// an InputError (a FrameError of frame 0) naming the file. The fuzzer's input, without its
// garbled point lines.
TEST(FuzzRegressions, PcdDataLineWithoutEncodingIsAnInputError) {
  const TempDir dir;
  const auto path = dir / "cloud.pcd";
  std::ofstream(path) << "# .PCD v0.$7 - Point Cloud Data file format\nVERSION 0.7\n"
                         "FIELDS x y z rgba label\nSIZE 4 4 4 4 4\nTYPE F F F U U\n"
                         "COUNT 1 1 1 1 1\nWIDTH 4\nHEIGHT 4\nVIEWPOINT 0 0 0 1 0 0 0\n"
                         "POINTS 16\nDATA)ascii\n-0.468750 -0.468750 1.000000 8405024 2\n";
  try {
    (void)open_pcd(path);
    FAIL() << "open_pcd accepted a PCD file without a DATA encoding";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), path.string());
    EXPECT_NE(std::string(e.what()).find("PCD header: no DATA line"), std::string::npos)
        << e.what();
  }
}

const char* const kPcdHeader4x4 =
    "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgba label\n"
    "SIZE 4 4 4 4 4\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH 4\nHEIGHT 4\n"
    "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 16\n";

/// open_pcd() on `bytes`; the message of the InputError it must throw (naming the file).
std::string pcd_error(const std::string& bytes) {
  const TempDir dir;
  const auto path = dir / "cloud.pcd";
  std::ofstream(path, std::ios::binary) << bytes;
  try {
    (void)open_pcd(path);
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), path.string());
    return e.what();
  }
  ADD_FAILURE() << "open_pcd accepted the file";
  return {};
}

// fuzz_pcd (out-of-memory): a binary_compressed block whose header claims 4026532160 uncompressed
// bytes; PCL allocated that before decompressing. The sizes must now fit the file and LZF's ratio.
TEST(FuzzRegressions, PcdCompressedBlockClaimingGigabytesIsAnInputError) {
  std::string block("\x4a\x01\x00\x00\x40\x01\x00\xf0", 8);  // 330 -> 4026532160
  block += std::string(64, '\x3e');
  const std::string what =
      pcd_error(std::string(kPcdHeader4x4) + "DATA binary_compressed\n" + block);
  EXPECT_NE(what.find("binary_compressed sizes 330 -> 4026532160 do not fit"), std::string::npos)
      << what;
}

// Found while fixing the above: PCL's readHeader() itself resizes the cloud to what WIDTH x HEIGHT
// declares (3 GB touched for this 150-byte file), so the declared size is checked before PCL runs.
TEST(FuzzRegressions, PcdHeaderDeclaringMorePointsThanTheFileHoldsIsAnInputError) {
  const std::string what = pcd_error(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 16384\n"
      "HEIGHT 16384\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 268435456\nDATA ascii\n0 0 0\n");
  EXPECT_NE(what.find("declares 268435456 points (3221225472 bytes), more than the 6 bytes"),
            std::string::npos)
      << what;
  const std::string binary = pcd_error(std::string(kPcdHeader4x4) + "DATA binary\n" +
                                       std::string(319, '\0'));
  EXPECT_NE(binary.find("declares 16 points (320 bytes), more than the 319 bytes"),
            std::string::npos)
      << binary;
}

// The pre-check computes the point size from SIZE and COUNT as PCL does; a header without them,
// or with lists of different lengths, would let PCL size the cloud differently, so it is refused.
TEST(FuzzRegressions, PcdHeaderWithoutSizesIsAnInputError) {
  const std::string what = pcd_error(
      "VERSION 0.7\nFIELDS x y z\nTYPE F F F\nWIDTH 4\nHEIGHT 4\nPOINTS 16\nDATA ascii\n");
  EXPECT_NE(what.find("FIELDS, SIZE, TYPE and COUNT must be present and name the same number"),
            std::string::npos)
      << what;
  EXPECT_NE(pcd_error("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 4\nHEIGHT 4\n"
                      "POINTS 16\nDATA ascii\n")
                .find("FIELDS, SIZE, TYPE and COUNT"),
            std::string::npos);
}

// fuzz_pcd (heap-buffer-overflow, read): an `rgba` field of 1 byte (SIZE 1, TYPE U) at the end of
// the point; the frame reader copied 4 bytes of packed colour from it, past the last point.
TEST(FuzzRegressions, PcdColourFieldOfOneByteIsAFrameError) {
  const TempDir dir;
  const auto path = dir / "cloud.pcd";
  std::string body;
  for (int i = 0; i < 16; ++i) body += std::to_string(0.1 * (i % 4 - 1.5)) + " " +
                                       std::to_string(0.1 * (i / 4 - 1.5)) + " 1.0 7\n";
  std::ofstream(path) << "VERSION 0.7\nFIELDS x y z rgba\nSIZE 4 4 4 1\nTYPE F F F U\n"
                         "COUNT 1 1 1 1\nWIDTH 4\nHEIGHT 4\nPOINTS 16\nDATA ascii\n" << body;
  const auto rec = open_pcd(path);
  try {
    (void)rec->next();
    FAIL() << "a 1-byte colour field was read as 4 bytes";
  } catch (const FrameError& e) {
    EXPECT_EQ(e.path(), path.string());
    EXPECT_NE(std::string(e.what()).find("field 'rgba' is not a packed 4-byte colour"),
              std::string::npos)
        << e.what();
  }
}

// fuzz_tum: a depth.txt file name with NUL bytes ("1. \0\0d1.pn://.5") reached the frame reader;
// InputError::what() (a C string) stopped at the NUL, and rethrowing it as a FrameError cut the
// message at the path's length: std::out_of_range escaped next(). The list parser now rejects
// control characters in file names, and the rethrow no longer assumes the message's length.
TEST(FuzzRegressions, TumListFileNameWithNulIsAnInputError) {
  const TempDir dir;
  std::ofstream(dir / "depth.txt") << "# depth maps\n1.0 d" << std::string(2, '\0') << "1.png\n";
  std::ofstream(dir / "rgb.txt") << "# color images\n0.99 c1.png\n";
  try {
    (void)open_tum_sequence(dir.path());
    FAIL() << "open_tum_sequence accepted a file name with NUL bytes";
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), (dir / "depth.txt").string());
    EXPECT_NE(std::string(e.what()).find("line 2: the file name has a control character"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace unstack
