// Typed errors raised at the boundaries (files, devices, configuration).
//
// Every error says where: the file, the frame index or byte offset, the config key. Bugs in callers
// are assertions, not these. The CLI maps each kind to a documented exit code (docs/CLI.md).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace unstack {

/// Exit codes of the `unstack` command. Stable: scripts at a robot depend on them.
enum class ExitCode : int {
  kOk = 0,
  kInternal = 1,    ///< a bug: an unexpected exception
  kUsage = 2,       ///< bad command line
  kInput = 3,       ///< an input file or recording is missing, unreadable or corrupt
  kConfig = 4,      ///< a configuration or calibration file is invalid
  kDevice = 5,      ///< no Kinect, or the Kinect stalled
  kInterrupted = 130,  ///< SIGINT / SIGTERM: outputs were flushed and closed
};

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
  [[nodiscard]] virtual ExitCode exit_code() const noexcept { return ExitCode::kInternal; }
};

/// An input file or recording is missing, unreadable or malformed. `path` names the file;
/// `frame` the frame index when the fault belongs to one frame (then the source can go on).
class InputError : public Error {
 public:
  InputError(std::string path, const std::string& what, std::optional<std::int64_t> frame = {});
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::optional<std::int64_t> frame() const noexcept { return frame_; }
  /// The fault alone, without the path and frame that what() puts before it.
  [[nodiscard]] const std::string& message() const noexcept { return message_; }
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kInput; }

 private:
  std::string path_;
  std::string message_;
  std::optional<std::int64_t> frame_;
};

/// One frame of a recording is corrupt. Contract: a source that throws this has already moved past
/// the bad frame, so the caller may report it and call next() again.
class FrameError : public InputError {
 public:
  using InputError::InputError;
  /// The fault of one file read for frame `frame` (same path and message, now with the frame).
  FrameError(const InputError& cause, std::int64_t frame)
      : InputError(cause.path(), cause.message(), frame) {}
};

/// A configuration or calibration value is invalid: `key` is the dotted path, e.g. `rgb.fx`.
class ConfigError : public Error {
 public:
  ConfigError(std::string path, std::string key, const std::string& what);
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kConfig; }

 private:
  std::string path_;
  std::string key_;
};

/// A device is absent, stalled or failed.
class DeviceError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kDevice; }
};

}  // namespace unstack
