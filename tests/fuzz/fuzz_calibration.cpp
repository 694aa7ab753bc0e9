// libFuzzer target: a calibration YAML file (load_calibration), and the round trip: whatever
// load_calibration() accepts, save_calibration() must write so that it reads back equal.
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "unstack/core/calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  static fuzz::ScratchDir dir;
  dir.reset();
  const auto path =
      dir.write("calibration.yaml", std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::expect_errors([&] {
    const Calibration c = load_calibration(path.string());
    const auto again = (dir.path() / "again.yaml").string();
    save_calibration(c, again);
    Calibration back;
    try {
      back = load_calibration(again);
    } catch (const Error& e) {
      fuzz::fail(std::string("saved calibration does not load: ") + e.what());
    }
    if (!(back == c)) fuzz::fail("saved calibration loads back different (name '" + c.name + "')");
  });
  return 0;
}
