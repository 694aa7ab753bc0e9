// libFuzzer target: binary PGM/PPM (io/pnm.hpp) — the header parser and both pixel readers.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "unstack/io/pnm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  const std::vector<std::uint8_t> bytes(data, data + size);
  fuzz::expect_errors([&] {
    const pnm::Header h = pnm::parse_header("<fuzz>", bytes);
    if (h.data_offset > bytes.size()) fuzz::fail("data_offset past the end of the input");
    if (h.width <= 0 || h.height <= 0 || h.maxval <= 0) fuzz::fail("header accepted bad numbers");
  });
  fuzz::expect_errors([&] {
    const auto img = pnm::decode_p5_u16le("<fuzz>", bytes);
    if (img.width() <= 0 || img.height() <= 0 ||
        img.size() != static_cast<std::size_t>(img.width()) * static_cast<std::size_t>(img.height())) {
      fuzz::fail("P5 image of inconsistent size");
    }
  });
  fuzz::expect_errors([&] { (void)pnm::decode_p5_u16le("<fuzz>", bytes, 4, 4); });
  fuzz::expect_errors([&] {
    const auto img = pnm::decode_p6("<fuzz>", bytes);
    if (img.size() != static_cast<std::size_t>(img.width()) * static_cast<std::size_t>(img.height())) {
      fuzz::fail("P6 image of inconsistent size");
    }
  });
  fuzz::expect_errors([&] { (void)pnm::decode_p6("<fuzz>", bytes, 4, 4); });
  return 0;
}
