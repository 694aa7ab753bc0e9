// A minimal libfreenect program: reads N depth frames through the sync API and prints, per frame,
// its timestamp and the sum of its raw values. Run under Debian's `fakenect DUMP probe N` it shows
// that a dump is really in fakenect's format. Exits after N frames (fakenect would then block).
#include <libfreenect_sync.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 1;
  for (int i = 0; i < n; ++i) {
    void* depth = nullptr;
    std::uint32_t ts = 0;
    if (freenect_sync_get_depth(&depth, &ts, 0, FREENECT_DEPTH_11BIT) != 0) {
      std::fprintf(stderr, "probe: no depth frame %d\n", i);
      return 2;
    }
    const auto* px = static_cast<const std::uint16_t*>(depth);
    std::uint64_t sum = 0;
    for (int k = 0; k < 640 * 480; ++k) sum += px[k];
    std::printf("%u %llu\n", ts, static_cast<unsigned long long>(sum));
  }
  std::fflush(stdout);
  std::_Exit(0);  // do not wait for fakenect's playback thread
}
