// Helpers shared by the libFuzzer targets (docs/HARDENING.md).
//
// Contract of every target: unstack::Error and its subclasses (InputError, FrameError,
// ConfigError) are the expected answer to a bad input and are swallowed; anything else escaping
// LLVMFuzzerTestOneInput (another exception, a crash, a sanitizer report, a hang) is a finding.
// A target that checks a property (a round trip) calls fail() when it does not hold.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "unstack/core/error.hpp"

namespace unstack::fuzz {

/// Reports a broken property and aborts, so libFuzzer saves the input.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz property violated: %s\n", what.c_str());
  std::abort();
}

/// Runs `body`, treating unstack::Error as the expected outcome of a bad input.
template <class F>
void expect_errors(F&& body) {
  try {
    body();
  } catch (const Error&) {
  }
}

/// One folder per fuzzing process under $TMPDIR (or /tmp), emptied by reset() before each input
/// and removed at exit.
class ScratchDir {
 public:
  ScratchDir() {
    const char* tmp = std::getenv("TMPDIR");
    path_ = std::filesystem::path(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") /
            ("unstack-fuzz-" + std::to_string(::getpid()));
    reset();
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  /// Empties the folder (and recreates it).
  void reset() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
    std::filesystem::create_directories(path_);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  /// Writes `bytes` to `rel` inside the folder (creating a `labels/` subfolder when named). A
  /// file whose folder cannot be made (a file `labels` came first) is not written: the harness
  /// itself never throws. It did once, outside expect_errors(), and a CI run counted that as a
  /// finding (docs/HARDENING.md, finding 9).
  std::filesystem::path write(const std::string& rel, std::string_view bytes) const {
    const auto p = path_ / rel;
    std::error_code ec;
    std::filesystem::create_directories(p.parent_path(), ec);
    if (ec) return p;
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
  }

 private:
  std::filesystem::path path_;
};

/// One file of a multi-file input.
struct Section {
  std::string name;
  std::string_view bytes;
};

/// Splits a fuzz input that describes a folder. The input is the first file's bytes, then any
/// number of `\n@@ NAME\n` separators each followed by the bytes of file NAME:
///
///     d-1.000000-100.pgm\n            <- the first section (e.g. INDEX.txt)
///     @@ d-1.000000-100.pgm\n         <- a file
///     P5 4 4 65535\n<32 bytes>
///
/// Names are kept only when they are plain file names ([A-Za-z0-9._-], not "." or ".."), optionally
/// under `labels/`, so an input never writes outside the scratch folder. A file named `labels`
/// may come first; ScratchDir::write() then skips the `labels/N.png` sections after it.
inline std::vector<Section> split_sections(const std::uint8_t* data, std::size_t size,
                                           const std::string& first_name) {
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSep = "\n@@ ";
  std::vector<Section> out;
  std::size_t pos = all.find(kSep);
  out.push_back({first_name, all.substr(0, pos)});
  while (pos != std::string_view::npos) {
    const std::size_t name_begin = pos + kSep.size();
    const std::size_t name_end = all.find('\n', name_begin);
    if (name_end == std::string_view::npos) break;
    const std::size_t next = all.find(kSep, name_end);
    const std::string_view body =
        all.substr(name_end + 1, next == std::string_view::npos ? std::string_view::npos
                                                                : next - name_end - 1);
    std::string name(all.substr(name_begin, name_end - name_begin));
    std::string base = name.starts_with("labels/") ? name.substr(7) : name;
    bool ok = !base.empty() && base != "." && base != ".." && base.size() <= 100;
    for (const char c : base) {
      ok = ok && ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '.' || c == '_' || c == '-');
    }
    if (ok) out.push_back({std::move(name), body});
    pos = next;
  }
  return out;
}

}  // namespace unstack::fuzz
