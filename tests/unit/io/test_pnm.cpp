#include <gtest/gtest.h>

#include <fstream>

#include "test_support.hpp"
#include "unstack/core/error.hpp"
#include "unstack/io/pnm.hpp"

namespace unstack {
namespace {

using testing::TempDir;

void write_bytes(const std::filesystem::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// 16-bit P5 is read in little-endian (host) order, as Kinect recorders write it.
TEST(Pnm, P5IsLittleEndian) {
  TempDir t;
  write_bytes(t / "a.pgm", std::string("P5 2 1 65535\n") + std::string("\x01\x02\xff\x07", 4));
  const auto img = pnm::read_p5_u16le((t / "a.pgm").string());
  EXPECT_EQ(img.at(0, 0), 0x0201);
  EXPECT_EQ(img.at(1, 0), 0x07ff);
}

// Writing then reading gives the same pixels, for both kinds; comments in headers are allowed.
TEST(Pnm, RoundTripAndComments) {
  TempDir t;
  const Image<std::uint16_t> d(3, 2, {1, 2, 3, 2047, 65535, 0});
  pnm::write_p5_u16le((t / "d.pgm").string(), d);
  EXPECT_EQ(pnm::read_p5_u16le((t / "d.pgm").string()), d);
  const RgbImage c(2, 1, {{1, 2, 3}, {4, 5, 6}});
  pnm::write_p6((t / "c.ppm").string(), c);
  EXPECT_EQ(pnm::read_p6((t / "c.ppm").string()), c);
  write_bytes(t / "k.ppm", std::string("P6\n# a comment\n1 1\n255\n") + "abc");
  EXPECT_EQ(pnm::read_p6((t / "k.ppm").string()).at(0, 0), (Rgb8{'a', 'b', 'c'}));
}

struct Broken {
  std::string name;
  std::string bytes;
  std::string message;
};

class PnmBroken : public ::testing::TestWithParam<Broken> {};

// Each broken file gives an error that names the file and the fault.
TEST_P(PnmBroken, ClearError) {
  TempDir t;
  const auto path = t / GetParam().name;
  write_bytes(path, GetParam().bytes);
  const std::string e = error_of([&] { pnm::read_p5_u16le(path.string(), 640, 480); });
  EXPECT_NE(e.find(path.string()), std::string::npos) << e;
  EXPECT_NE(e.find(GetParam().message), std::string::npos) << e;
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, PnmBroken,
    ::testing::Values(
        Broken{"empty.pgm", "", "expected magic P5 or P6"},
        Broken{"text.pgm", "hello world", "expected magic P5 or P6"},
        Broken{"ascii.pgm", "P2 640 480 65535\n", "expected magic P5 or P6"},
        Broken{"p6.pgm", "P6 640 480 255\n", "expected a P5"},
        Broken{"maxval.pgm", "P5 640 480 255\n", "maxval is 255"},
        Broken{"size.pgm", "P5 320 240 65535\n" + std::string(320 * 240 * 2, '\0'), "expected 640x480"},
        Broken{"truncated.pgm", "P5 640 480 65535\n" + std::string(1000, '\0'), "truncated pixel data"},
        Broken{"header.pgm", "P5 640", "expected the height"},
        Broken{"absurd.pgm", "P5 99999999 480 65535\n", "absurd"},
        Broken{"zero.pgm", "P5 0 480 65535\n", "absurd dimensions"}),
    [](const auto& info) {
      std::string n = info.param.name;
      for (char& c : n) c = std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return n;
    });

TEST(Pnm, MissingFileNamesIt) {
  const std::string e = error_of([] { pnm::read_p6("/nonexistent/x.ppm"); });
  EXPECT_NE(e.find("/nonexistent/x.ppm: cannot open"), std::string::npos) << e;
}

}  // namespace
}  // namespace unstack
