// Helpers shared by the tests: where the data is, temporary folders, running the CLI.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

namespace unstack::testing {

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
inline CommandResult run_unstack(const std::string& args, int timeout_s = 120) {
  const std::string cmd = "timeout " + std::to_string(timeout_s) + " " + UNSTACK_EXE + " " + args +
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
