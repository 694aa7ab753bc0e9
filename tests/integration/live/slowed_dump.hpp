// A fakenect dump played time_scale() times slower, for the tests that run `unstack live` under
// fakenect (test_live, test_live_plans).
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "test_support.hpp"
#include "unstack/io/fakenect.hpp"

namespace unstack::testing {

/// `src` played time_scale() times slower: a copy (symlinks) whose host times are stretched by that
/// factor from the first one; `src` itself when the scale is 1. fakenect paces by the host times,
/// so a sanitizer build (that much slower) sees frames at the rate a Release build sees them.
inline std::filesystem::path slowed_dump(const std::filesystem::path& src,
                                         const std::filesystem::path& dst) {
  namespace fs = std::filesystem;
  if (time_scale() == 1.0) return src;
  fs::create_directories(dst);
  std::ifstream in(src / "INDEX.txt");
  std::ofstream out(dst / "INDEX.txt");
  std::string name;
  double t0 = -1;
  while (std::getline(in, name)) {
    auto e = parse_dump_name(name);
    if (!e) continue;
    if (t0 < 0) t0 = e->host_time;
    const std::string renamed = dump_name(e->type, t0 + scaled(e->host_time - t0), e->device_time);
    fs::create_symlink(src / name, dst / renamed);
    out << renamed << "\n";
  }
  return dst;
}

}  // namespace unstack::testing
