// A fakenect dump played time_scale() times slower, for the tests that run `unstack live` under
// fakenect (test_live, test_live_plans).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"

namespace unstack::testing {

/// `src` played `factor` x time_scale() times slower: a copy (symlinks) whose host times are
/// stretched by that factor from the first one; `src` itself when the product is 1. fakenect paces
/// by the host times, so a sanitizer build (that much slower) sees frames at the rate a Release
/// build sees them; `factor` > 1 slows a test's recording further, for a test about what live
/// does with the frames it keeps rather than about keeping up on a busy machine.
inline std::filesystem::path slowed_dump(const std::filesystem::path& src,
                                         const std::filesystem::path& dst, double factor = 1.0) {
  namespace fs = std::filesystem;
  const double k = factor * time_scale();
  if (k == 1.0) return src;
  fs::create_directories(dst);
  std::ifstream in(src / "INDEX.txt");
  std::ofstream out(dst / "INDEX.txt");
  std::string name;
  double t0 = -1;
  while (std::getline(in, name)) {
    auto e = parse_dump_name(name);
    if (!e) continue;
    if (t0 < 0) t0 = e->host_time;
    const std::string renamed = dump_name(e->type, t0 + k * (e->host_time - t0), e->device_time);
    fs::create_symlink(src / name, dst / renamed);
    out << renamed << "\n";
  }
  return dst;
}

}  // namespace unstack::testing
