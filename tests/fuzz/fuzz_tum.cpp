// libFuzzer target: a TUM RGB-D sequence folder. The input's first section is depth.txt; the
// others are files of the folder, among them rgb.txt and the PNGs the lists name (see
// split_sections()). Opens it with open_tum_sequence() and reads every frame.
#include <cstdint>

#include "fuzz_support.hpp"
#include "unstack/io/recordings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  static fuzz::ScratchDir dir;
  dir.reset();
  for (const auto& s : fuzz::split_sections(data, size, "depth.txt")) dir.write(s.name, s.bytes);
  fuzz::expect_errors([&] {
    const auto rec = open_tum_sequence(dir.path());
    for (std::size_t i = 0; i < rec->size(); ++i) {
      fuzz::expect_errors([&] { (void)rec->next(); });
    }
  });
  return 0;
}
