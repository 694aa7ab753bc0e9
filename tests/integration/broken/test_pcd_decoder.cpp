// drivers/pcd's own PCD decoder (pcd_format.cpp) against PCL's PCDReader: the same fields and the
// same bytes on every real OSD scene and on clouds PCL writes in all three encodings; and the
// LZF decoder on malformed blocks (docs/HARDENING.md, findings A and B).
#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "pcd_format.hpp"
#include "test_support.hpp"
#include "unstack/core/error.hpp"

namespace unstack {
namespace {

using testing::TempDir;

/// Every named field of every point holds the same bytes in both clouds.
void expect_same_cloud(const pcl::PCLPointCloud2& ref, const pcd::Cloud& ours, const std::string& what) {
  ASSERT_EQ(ours.width, ref.width) << what;
  ASSERT_EQ(ours.height, ref.height) << what;
  std::size_t named = 0;
  for (const auto& rf : ref.fields) {
    if (rf.name == "_") continue;
    ++named;
    const auto* f = ours.field(rf.name);
    ASSERT_NE(f, nullptr) << what << ": field " << rf.name;
    ASSERT_EQ(f->size, static_cast<std::uint32_t>(pcl::getFieldSize(rf.datatype))) << what << " " << rf.name;
    ASSERT_EQ(f->count, rf.count) << what << " " << rf.name;
    const std::size_t bytes = std::size_t{f->size} * f->count;
    std::size_t differ = 0;
    for (std::size_t i = 0; i < ours.points(); ++i) {
      if (std::memcmp(ours.data.data() + i * ours.point_step + f->offset,
                      ref.data.data() + i * ref.point_step + rf.offset, bytes) != 0) {
        ++differ;
      }
    }
    EXPECT_EQ(differ, 0u) << what << ": field " << rf.name << " differs at " << differ << " points";
  }
  std::size_t ours_named = 0;
  for (const auto& f : ours.fields) ours_named += f.name != "_";
  EXPECT_EQ(ours_named, named) << what;
}

pcl::PCLPointCloud2 pcl_read(const std::string& path) {
  pcl::PCLPointCloud2 c;
  pcl::PCDReader reader;
  EXPECT_EQ(reader.read(path, c), 0) << path;
  return c;
}

// All 45 OSD learn scenes (binary_compressed, label x y z rgba): the same layout and bytes as PCL's.
TEST(PcdDecoder, SameAsPclOnEveryOsdScene) {
  UNSTACK_REQUIRE_REAL_DATA("osd-learn");
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(testing::real_data("osd-learn"))) {
    if (e.path().extension() != ".pcd") continue;
    ++files;
    const std::string path = e.path().string();
    const pcl::PCLPointCloud2 ref = pcl_read(path);
    const pcd::Cloud ours = pcd::read_pcd(path, 0);
    EXPECT_EQ(ours.encoding, pcd::Encoding::kBinaryCompressed);
    ASSERT_EQ(ours.point_step, ref.point_step) << path;
    ASSERT_EQ(ours.data.size(), ref.data.size()) << path;
    EXPECT_EQ(std::memcmp(ours.data.data(), ref.data.data(), ref.data.size()), 0) << path;
    expect_same_cloud(ref, ours, path);
  }
  EXPECT_EQ(files, 45u);
}

// Clouds PCL writes (organised 16x12 XYZRGBL with NaN points; XYZ only) in ascii, binary and
// binary_compressed: our decoder reads what PCL's reader reads.
TEST(PcdDecoder, SameAsPclOnEveryEncodingPclWrites) {
  TempDir dir;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> coord(-2.0f, 2.0f);
  pcl::PointCloud<pcl::PointXYZRGBL> cloud(16, 12);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    auto& p = cloud[i];
    p.x = coord(rng);
    p.y = coord(rng);
    p.z = i % 7 == 0 ? std::numeric_limits<float>::quiet_NaN() : std::abs(coord(rng)) + 0.3f;
    p.rgba = static_cast<std::uint32_t>(rng());
    p.label = static_cast<std::uint32_t>(rng() % 100);
  }
  pcl::PointCloud<pcl::PointXYZ> xyz(8, 4);
  for (auto& p : xyz) p = pcl::PointXYZ(coord(rng), coord(rng), coord(rng));
  pcl::PCDWriter writer;
  int written = 0;
  for (const int mode : {0, 1, 2}) {
    for (const bool rich : {true, false}) {
      const std::string path = (dir / ("c" + std::to_string(mode) + (rich ? "rich" : "xyz") + ".pcd")).string();
      pcl::PCLPointCloud2 blob;
      if (rich) pcl::toPCLPointCloud2(cloud, blob);
      else pcl::toPCLPointCloud2(xyz, blob);
      const int rc = mode == 0   ? writer.writeASCII(path, blob, Eigen::Vector4f::Zero(),
                                                     Eigen::Quaternionf::Identity(), 8)
                     : mode == 1 ? writer.writeBinary(path, blob)
                                 : writer.writeBinaryCompressed(path, blob);
      ASSERT_EQ(rc, 0) << path;
      ++written;
      const pcd::Cloud ours = pcd::read_pcd(path, 0);
      EXPECT_EQ(static_cast<int>(ours.encoding), mode) << path;
      expect_same_cloud(pcl_read(path), ours, path);
    }
  }
  EXPECT_EQ(written, 6);
}

// LZF: a back reference before the start, a literal run past the input's end, output that does not
// fit, and a well-formed block.
TEST(PcdDecoder, LzfRejectsMalformedBlocks) {
  std::vector<std::uint8_t> out(64);
  // Literal "abc" then a reference of length 3+2... distance 3: "abcabcab".
  const std::vector<std::uint8_t> good = {2, 'a', 'b', 'c', (3 << 5) | 0, 2};
  EXPECT_EQ(pcd::lzf_decompress(good.data(), good.size(), out.data(), out.size()), 8u);
  EXPECT_EQ(std::string(out.begin(), out.begin() + 8), "abcabcab");
  const std::vector<std::uint8_t> before_start = {0, 'a', (1 << 5) | 0, 5};
  EXPECT_EQ(pcd::lzf_decompress(before_start.data(), before_start.size(), out.data(), out.size()), 0u);
  const std::vector<std::uint8_t> run_past_end = {9, 'a', 'b'};
  EXPECT_EQ(pcd::lzf_decompress(run_past_end.data(), run_past_end.size(), out.data(), out.size()), 0u);
  EXPECT_EQ(pcd::lzf_decompress(good.data(), good.size(), out.data(), 7), 0u);
  const std::vector<std::uint8_t> cut_reference = {0, 'a', (7 << 5)};
  EXPECT_EQ(pcd::lzf_decompress(cut_reference.data(), cut_reference.size(), out.data(), out.size()), 0u);
}

std::string read_error(const std::string& bytes) {
  TempDir dir;
  const auto path = (dir / "cloud.pcd").string();
  std::ofstream(path, std::ios::binary) << bytes;
  try {
    (void)pcd::read_pcd(path, 0);
  } catch (const InputError& e) {
    EXPECT_EQ(e.path(), path);
    return e.what();
  }
  ADD_FAILURE() << "read_pcd accepted the file";
  return {};
}

const char* const kHeader =
    "VERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 2\n"
    "HEIGHT 2\nPOINTS 4\n";

// The fault classes behind findings A and B and what the decoder says instead.
TEST(PcdDecoder, RejectsWhatPclMisread) {
  // Finding A's class: a compressed block smaller than the points (PCL resized its buffer to the
  // block and unpacked every point into it).
  std::string block("\x40\x00\x00\x00\x20\x00\x00\x00", 8);
  block += std::string(1, '\x1f') + std::string(32, '\x01');
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary_compressed\n" + block).find("do not fit"),
            std::string::npos);
  std::string small("\x21\x00\x00\x00\x20\x00\x00\x00", 8);
  small += std::string(1, '\x1f') + std::string(32, '\x01');
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary_compressed\n" + small)
                .find("more than the 32 bytes of data can hold"),
            std::string::npos);
  std::string big("\x21\x00\x00\x00\x50\x00\x00\x00", 8);
  big += std::string(1, '\x1f') + std::string(32, '\x01');
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary_compressed\n" + big)
                .find("block holds 80 bytes, the header's points need 64"),
            std::string::npos);
  // Finding B's input: PCL read `DATA binary_compressed\xff...` as binary_compressed by prefix.
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary_compressed\xff\xff\n").find("is not ascii, binary or binary_compressed"),
            std::string::npos);
  // Not LZF: a literal run longer than the block.
  std::string notlzf("\x05\x00\x00\x00\x40\x00\x00\x00", 8);
  notlzf += "\x1f" "abcd";
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary_compressed\n" + notlzf).find("not valid LZF"),
            std::string::npos);
  EXPECT_NE(read_error(std::string(kHeader) + "DATA ascii\n1 2 3 4\n1 2 3\n# padding\n").find("point 1 has 3 values"),
            std::string::npos);
  EXPECT_NE(read_error(std::string(kHeader) + "DATA ascii\n1 2 3 4\n1 2 3 -4\n0 0 0 0\n0 0 0 0\n")
                .find("point 1, field 'label': '-4' is not a U4 value"),
            std::string::npos);
  EXPECT_NE(read_error(std::string(kHeader) + "DATA ascii\n1 2 3 4\n1 2 3 4\n").find("truncated point data: 2 of 4"),
            std::string::npos);
  EXPECT_NE(read_error(std::string(kHeader) + "DATA ascii\n" + std::string(600, '1') + "\n0 0 0 0\n0 0 0 0\n0 0 0 0\n")
                .find("longer than"),
            std::string::npos);
  EXPECT_NE(read_error("").find("empty file"), std::string::npos);
  EXPECT_NE(read_error("VERSION 0.7\nFIELDS x\nSIZE 4\nTYPE F\nWIDTH 3\nHEIGHT 2\nPOINTS 5\nDATA ascii\n")
                .find("POINTS 5 is not WIDTH x HEIGHT (3 x 2)"),
            std::string::npos);
  EXPECT_NE(read_error("VERSION 0.7\nFIELDS x\nSIZE 2\nTYPE F\nWIDTH 1\nDATA ascii\n1\n").find("TYPE F of SIZE 2"),
            std::string::npos);
  EXPECT_NE(read_error(std::string(kHeader) + "DATA binary\n" + std::string(63, '\0')).find("more than the 63 bytes"),
            std::string::npos);
}

// ascii values are read as PCL reads them: nan, inf, exponents, and every integer width in range.
TEST(PcdDecoder, AsciiValues) {
  TempDir dir;
  const auto path = (dir / "v.pcd").string();
  std::ofstream(path) << "VERSION 0.7\nFIELDS x y z a b\nSIZE 4 4 4 1 2\nTYPE F F F I U\nCOUNT 1 1 1 1 1\n"
                         "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n"
                         "nan 1e3 -inf -128 65535\n# a comment\n\n0.5 -2.25 3 127 0\n";
  const auto c = pcd::read_pcd(path, 0);
  ASSERT_EQ(c.point_step, 15u);
  float v[3];
  std::memcpy(v, c.data.data(), 12);
  EXPECT_TRUE(std::isnan(v[0]));
  EXPECT_EQ(v[1], 1000.0f);
  EXPECT_TRUE(std::isinf(v[2]) && v[2] < 0);
  EXPECT_EQ(static_cast<std::int8_t>(c.data[12]), -128);
  EXPECT_EQ(c.data[13] | (c.data[14] << 8), 65535);
  std::memcpy(v, c.data.data() + 15, 12);
  EXPECT_EQ(v[0], 0.5f);
  EXPECT_EQ(v[1], -2.25f);
  EXPECT_EQ(static_cast<std::int8_t>(c.data[27]), 127);
}

}  // namespace
}  // namespace unstack
