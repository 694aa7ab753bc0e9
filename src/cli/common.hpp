// What several subcommands share: opening a source with an optional calibration file, progress
// on stderr, and stopping cleanly on SIGINT / SIGTERM.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "unstack/io/source.hpp"

namespace unstack::cli {

struct SourceOptions {
  std::string source;
  std::string calibration;  ///< a calibration YAML overriding the source's own; empty = none
};

/// Adds the SOURCE positional and --calibration to `app`.
void add_source_options(CLI::App& app, SourceOptions& options);
std::unique_ptr<Recording> open_source(const SourceOptions& options);

/// Installs SIGINT / SIGTERM handlers that set the flag returned by interrupted().
void install_interrupt_handlers();
bool interrupted();

/// A progress line on a terminal (rate and time left), or nothing when stderr is a log.
class Progress {
 public:
  Progress(std::string what, std::size_t total);
  void update(std::size_t done);
  void finish();

 private:
  std::string what_;
  std::size_t total_;
  double start_;
  double last_draw_ = 0;
  bool tty_;
};

}  // namespace unstack::cli
