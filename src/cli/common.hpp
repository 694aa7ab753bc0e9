// What several subcommands share: opening a source with an optional calibration file, progress
// on stderr, stopping cleanly on SIGINT / SIGTERM, and writing a JSON result file.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "unstack/core/error.hpp"
#include "unstack/io/source.hpp"
#include "unstack/segment/edge_model.hpp"
#include "unstack/segment/region_model.hpp"
#include "unstack/segment/segmentation.hpp"

namespace unstack::cli {

/// A bad option value found after parsing: exit code 2, like CLI11's own errors.
class UsageError : public Error {
 public:
  using Error::Error;
  [[nodiscard]] ExitCode exit_code() const noexcept override { return ExitCode::kUsage; }
};

/// Milliseconds on the steady clock (for timing work; differences only).
inline double now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct SourceOptions {
  std::string source;
  std::string calibration;  ///< a calibration YAML overriding the source's own; empty = none
};

/// Adds the SOURCE positional and --calibration to `app`.
void add_source_options(CLI::App& app, SourceOptions& options);
std::unique_ptr<Recording> open_source(const SourceOptions& options);

/// The segmenter's edge model for an --edge-model value: empty = edges.yml.gz in `models_dir`
/// (empty: config/models or $UNSTACK_MODELS), "none" = the rules alone (null), else a file.
/// Throws ConfigError naming the file when it is missing or unreadable.
std::shared_ptr<const EdgeModel> edge_model_option(const std::string& value,
                                                   const std::string& models_dir = {});

/// The segmenter's region model for a --region-model value: empty = regions.yml.gz in
/// `models_dir` (as above), "none" = no learned merge (null), else a file. Throws ConfigError
/// naming the file when it is missing or unreadable.
std::shared_ptr<const RegionModel> region_model_option(const std::string& value,
                                                       const std::string& models_dir = {});

/// Both of the segmenter's models (edge_model_option, region_model_option) into `config`.
void set_segmenter_models(SegmenterConfig& config, const std::string& models_dir = {},
                          const std::string& edge_value = {}, const std::string& region_value = {});

/// Installs SIGINT / SIGTERM handlers that set the flag returned by interrupted().
void install_interrupt_handlers();
bool interrupted();

/// Progress of long work on stderr. On a terminal: a bar with the count, the rate and the time left
/// (a count and a rate when the total is unknown, 0), redrawn at most 10 times a second and
/// replaced by a one-line summary at finish(). Not on a terminal: quiet. UNSTACK_PROGRESS=lines
/// prints that one summary line per stage instead, =bar forces the bar, =off silences it.
class Progress {
 public:
  Progress(std::string what, std::size_t total);
  void update(std::size_t done);
  void finish();

  /// The bar as drawn for `done` of `total` after `elapsed_s`, fitted to `columns` characters.
  [[nodiscard]] static std::string format_bar(const std::string& what, std::size_t done,
                                              std::size_t total, double elapsed_s, int columns);

 private:
  enum class Mode { kQuiet, kBar, kLines };
  std::string what_;
  std::size_t total_;
  double start_;
  double last_draw_ = 0;
  bool tty_;
  Mode mode_ = Mode::kQuiet;
  std::size_t done_ = 0;
  bool finished_ = false;
};

/// Writes `j` (nlohmann::json or ordered_json) to `path`, indented, with a final newline.
/// @throws InputError naming the file when it cannot be opened or the write fails (disk full).
template <class Json>
void write_json_file(const std::string& path, const Json& j, const std::string& what = "the JSON file") {
  std::ofstream out(path);
  if (!out) throw InputError(path, "cannot write " + what);
  out << j.dump(2) << "\n";
  if (!out) throw InputError(path, "writing " + what + " failed");
}

}  // namespace unstack::cli
