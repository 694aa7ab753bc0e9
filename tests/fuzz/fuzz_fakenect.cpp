// libFuzzer target: a whole fakenect dump folder. The input's first section is INDEX.txt, the
// others are files of the folder (frames, accelerometer dumps, calibration.yaml, labels/N.png);
// see split_sections(). Opens it as FakenectRecording and reads every frame.
#include <cstdint>

#include "fuzz_support.hpp"
#include "unstack/io/fakenect.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  static fuzz::ScratchDir dir;
  dir.reset();
  for (const auto& s : fuzz::split_sections(data, size, "INDEX.txt")) dir.write(s.name, s.bytes);
  fuzz::expect_errors([&] {
    FakenectRecording rec(dir.path());
    double last = -1.0;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      if (rec.time_of(i) < last) unstack::fuzz::fail("frame times go backwards");
      last = rec.time_of(i);
      fuzz::expect_errors([&] {
        const Frame f = rec.read(i);
        if (f.sequence() != i) unstack::fuzz::fail("frame sequence differs from its index");
      });
    }
  });
  return 0;
}
