// libFuzzer target: one PCD file as drivers/pcd loads it (open_pcd(): the project's own decoder,
// drivers/pcd/pcd_format.cpp, then the intrinsics fit) and every frame read from it.
#include <cstdint>
#include <string_view>

#include "fuzz_support.hpp"
#include "unstack/io/recordings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  static fuzz::ScratchDir dir;
  dir.reset();
  const auto path =
      dir.write("cloud.pcd", std::string_view(reinterpret_cast<const char*>(data), size));
  fuzz::expect_errors([&] {
    const auto rec = open_pcd(path);
    for (std::size_t i = 0; i < rec->size(); ++i) {
      fuzz::expect_errors([&] { (void)rec->next(); });
    }
  });
  return 0;
}
