// libFuzzer target: one INDEX.txt file name of a fakenect dump (parse_dump_name), and the round
// trip through dump_name(): a name the parser accepts must be rewritable and read back the same.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "unstack/io/fakenect.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace unstack;
  const std::string name(reinterpret_cast<const char*>(data), size);
  fuzz::expect_errors([&] {
    const auto e = parse_dump_name(name);
    if (!e) return;
    if (e->file != name) fuzz::fail("entry file differs from the name");
    if (e->type != 'd' && e->type != 'r' && e->type != 'a') fuzz::fail("unknown entry type");
    if (!std::isfinite(e->host_time) || e->host_time < 0) fuzz::fail("bad host time accepted");
    const std::string again = dump_name(e->type, e->host_time, e->device_time);
    const auto back = parse_dump_name(again);
    if (!back) fuzz::fail("dump_name() wrote '" + again + "', which does not parse");
    if (back->type != e->type || back->device_time != e->device_time ||
        std::abs(back->host_time - e->host_time) > 5e-7 * (1.0 + e->host_time)) {
      fuzz::fail("round trip through '" + again + "' changed the entry");
    }
  });
  return 0;
}
