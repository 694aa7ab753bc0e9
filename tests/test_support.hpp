// Helpers shared by the tests: where the data is, temporary folders, running the CLI.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>

namespace unstack::testing {

/// How many times slower than the Release build the code under test runs: the environment
/// variable UNSTACK_TEST_TIME_SCALE (default 1; values below 1 count as 1). Every time bound of
/// the tests (a hang guard, a deadline, and the product time limits a test checks, e.g. a stall
/// reported within the watchdog's --timeout) is multiplied by it, so a Release run keeps its exact
/// bounds and a sanitizer build (several times slower) gets proportionally longer ones.
/// The sanitizer builds set it per test through CTest (CMake cache UNSTACK_TEST_TIME_SCALE,
/// presets asan and tsan; docs/HARDENING.md, "Sanitizers").
inline double time_scale() {
  static const double scale = [] {
    const char* e = std::getenv("UNSTACK_TEST_TIME_SCALE");
    const double v = e != nullptr ? std::atof(e) : 1.0;
    return std::isfinite(v) && v > 1.0 ? v : 1.0;
  }();
  return scale;
}

/// `seconds` times time_scale().
inline double scaled(double seconds) { return seconds * time_scale(); }

/// `seconds` times time_scale(), rounded up to whole seconds (for `timeout N`).
inline int scaled_s(double seconds) { return static_cast<int>(std::ceil(scaled(seconds))); }

/// `seconds` times time_scale() as a command-line argument in seconds, exact to the millisecond.
inline std::string scaled_arg(double seconds) {
  std::ostringstream o;
  o << std::llround(scaled(seconds) * 1000.0) / 1000.0;
  return o.str();
}

/// The same duration in whole milliseconds, as the product reports it.
inline long long scaled_ms(double seconds) { return std::llround(scaled(seconds) * 1000.0); }

inline std::filesystem::path real_data(const std::string& rel) {
  return std::filesystem::path(UNSTACK_REAL_DATA_DIR) / rel;
}

/// Skips the current test with a clear message when a shared real capture is absent.
#define UNSTACK_REQUIRE_REAL_DATA(rel)                                                   \
  do {                                                                                   \
    if (!std::filesystem::exists(::unstack::testing::real_data(rel))) {                  \
      GTEST_SKIP() << "shared real data absent: " << ::unstack::testing::real_data(rel); \
    }                                                                                    \
  } while (0)

/// A fresh temporary folder removed with the object.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("unstack-test-" + std::to_string(rd()) + "-" + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& rel) const { return path_ / rel; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `unstack ARGS` (through the shell, with `timeout` so no test can hang) and captures output.
/// The time limit is `timeout_s` times time_scale().
inline CommandResult run_unstack(const std::string& args, int timeout_s = 120) {
  const std::string cmd = "timeout " + std::to_string(scaled_s(timeout_s)) + " " + UNSTACK_EXE + " " + args +
                          " 2>&1";
  CommandResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace unstack::testing
